// The audition page on a user's character, in headless Chromium: generates one clip in panel A and
// reports what it shows.
//
// Usage: node tests/clients/view_character_probe.mjs URL PLAN_JSON [--screenshot OUT.png]
//   PLAN_JSON: {"query": {ocean, seed, duration, model}, "times": [s, ...]}.
// Prints one JSON object: {"result" (the server's answer), "message" (what the panel says),
//   "rotations": [{NODE: [x,y,z,w], ...} per time] (the eyes the clip turns), "pixels": [[grey, ...]
//   per time] (the head canvas, every 2nd pixel of every 2nd row), "errors": [console and page errors]}.
// Exit code 1 with a message on stderr when the page cannot be driven (90 s timeout).

import { writeFile } from 'node:fs/promises';
import { launchChromium, openViewPage } from './chromium.mjs';

const [url, planJson, ...rest] = process.argv.slice(2);
const screenshot = rest[0] === '--screenshot' ? rest[1] : null;
if (!url || !planJson) {
  console.error('usage: view_character_probe.mjs URL PLAN_JSON [--screenshot OUT.png]');
  process.exit(1);
}
const plan = JSON.parse(planJson);
const timer = setTimeout(() => { console.error('timed out after 90 s'); process.exit(1); }, 90_000);
const browser = await launchChromium();
try {
  const { page, errors } = await openViewPage(browser, url);
  const result = await page.evaluate((q) => window.gazeexportView.generate('A', q), plan.query);
  const message = await page.evaluate(() => window.gazeexportView.message('A'));
  const rotations = [];
  const pixels = [];
  if (result) {
    for (const time of plan.times) {
      rotations.push(await page.evaluate((t) => window.gazeexportView.eyeRotations('A', t), time));
      pixels.push(await page.evaluate((t) => window.gazeexportView.pixels('A', t), time));
    }
  }
  if (screenshot) await writeFile(screenshot, await page.screenshot({ fullPage: true }));
  process.stdout.write(JSON.stringify({ result, message, rotations, pixels, errors }));
} finally {
  clearTimeout(timer);
  await browser.close();
}
