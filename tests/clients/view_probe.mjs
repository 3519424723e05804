// The audition page in headless Chromium: drives gazeexport view's page as a user would and
// reports what it played.
//
// Usage: node tests/clients/view_probe.mjs URL PLAN_JSON [--screenshot OUT.png]
//   PLAN_JSON: {"A": {query}, "B": {query}, "times": [s, ...], "bad": {query}, "form": {"A": {field: value}}};
//   a query has ocean, seed, duration (s) and model; "form" (optional) types values into a panel's
//   controls first (as a user would, e.g. gaze_range), which its Generate then sends. A and B are
//   generated (Generate, as the page's form does), left playing for a moment, then each eye's local rotation is read at each time; then
//   "bad" is generated in panel A and the message the page shows is read.
// Prints one JSON object: {"client", "results": {A, B} (the server's answers), "messages": {A, B} (what
// each panel says once its clip plays), "rotations":
//   {A: [{LeftEye: [x,y,z,w], RightEye: [...]}, ...], B: [...]}, "played": {A: seconds, B: ...},
//   "bad": {text, error}, "errors": [console and page errors before the bad request]}.
// Exit code 1 with a message on stderr when the page cannot be driven (60 s timeout).

import { writeFile } from 'node:fs/promises';
import { launchChromium, openViewPage } from './chromium.mjs';

const [url, planJson, ...rest] = process.argv.slice(2);
const screenshot = rest[0] === '--screenshot' ? rest[1] : null;
if (!url || !planJson) {
  console.error('usage: view_probe.mjs URL PLAN_JSON [--screenshot OUT.png]');
  process.exit(1);
}
const plan = JSON.parse(planJson);
const timer = setTimeout(() => { console.error('timed out after 60 s'); process.exit(1); }, 60_000);
const browser = await launchChromium();
try {
  const { page, errors } = await openViewPage(browser, url);
  const results = {};
  for (const [name, fields] of Object.entries(plan.form || {})) {
    const form = page.locator('section.panel').nth(name === 'A' ? 0 : 1).locator('form.controls');
    for (const [field, value] of Object.entries(fields)) await form.locator(`[name="${field}"]`).fill(value);
  }
  for (const name of ['A', 'B']) {
    results[name] = await page.evaluate(([n, q]) => window.gazeexportView.generate(n, q), [name, plan[name]]);
  }
  const messages = await page.evaluate(() => ({ A: window.gazeexportView.message('A').text, B: window.gazeexportView.message('B').text }));
  const started = await page.evaluate(() => ({ A: window.gazeexportView.now('A'), B: window.gazeexportView.now('B') }));
  // both clips play on their own: wait (up to 20 s, however slowly a loaded machine renders) until each has
  // advanced by more than 0.5 s of clip time
  const advanced = (s) => ({ A: window.gazeexportView.now('A') - s.A, B: window.gazeexportView.now('B') - s.B });
  await page.waitForFunction(
    (s) => Math.min(window.gazeexportView.now('A') - s.A, window.gazeexportView.now('B') - s.B) > 0.5,
    started, { timeout: 20_000 },
  ).catch(() => {});  // a clip that does not play is reported (played), not a probe failure
  const played = await page.evaluate(advanced, started);
  if (screenshot) await writeFile(screenshot, await page.screenshot({ fullPage: true }));
  const rotations = {};
  for (const name of ['A', 'B']) {
    rotations[name] = await page.evaluate(([n, times]) => times.map((t) => window.gazeexportView.eyeRotations(n, t)), [name, plan.times]);
  }
  const clean = [...errors]; // the bad request below logs its 400 on the console, as browsers do
  await page.evaluate((q) => window.gazeexportView.generate('A', q), plan.bad);
  const bad = await page.evaluate(() => window.gazeexportView.message('A'));
  const client = `Chromium ${browser.version()}`;
  process.stdout.write(JSON.stringify({ client, results, messages, rotations, played, bad, errors: clean }));
} finally {
  clearTimeout(timer);
  await browser.close();
}
