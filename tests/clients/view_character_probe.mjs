// The audition page on a user's character (or the reference head), in headless Chromium: generates one
// clip in panel A and reports what it shows.
//
// Usage: node tests/clients/view_character_probe.mjs URL PLAN_JSON [--screenshot OUT.png]
//   PLAN_JSON: {"query": {ocean, seed, duration, model}, "times": [s, ...], "moveHead": [degrees,
//   [x, y, z]] (optional), "wholeBody": true (optional: click "Whole body" before the screenshot)}.
// Prints one JSON object: {"result" (the server's answer), "message" (what the panel says),
//   "rotations": [{NODE: [x,y,z,w], ...} per time] (the eyes the clip turns), "weights": [{TARGET: weight,
//   ...} per time] (the morph targets it moves, where no eye joint turns), "pixels": [[grey, ...]
//   per time] (the main view alone, every 2nd pixel of every 2nd row), "insetPixels": [[grey, ...] per
//   time] (the eyes' inset, every pixel), "inset": its camera and the eyes (window.gazeexportView.insetView),
//   "movedInset": the same once the head is turned by moveHead's degrees about up and moved by its
//   offset (null without moveHead), "errors": [console and page errors]}.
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
  const view = (name, ...args) => page.evaluate(([n, a]) => window.gazeexportView[n]('A', ...a), [name, args]);
  const result = await page.evaluate((q) => window.gazeexportView.generate('A', q), plan.query);
  const message = await view('message');
  const rotations = [];
  const weights = [];
  const pixels = [];
  const insetPixels = [];
  let inset = null;
  let movedInset = null;
  if (result) {
    for (const time of plan.times) {
      rotations.push(await view('eyeRotations', time));
      weights.push(await view('morphWeights', time));
      pixels.push(await view('pixels', time));
      insetPixels.push(await view('insetPixels', time));
    }
    inset = await view('insetView');
    if (screenshot) {
      if (plan.wholeBody) await page.locator('.panel .framing').first().click();
      await page.evaluate(() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))));
      await writeFile(screenshot, await page.screenshot({ fullPage: true }));
    }
    if (plan.moveHead) {
      await view('moveHead', ...plan.moveHead);
      movedInset = await view('insetView');
    }
  }
  process.stdout.write(JSON.stringify({ result, message, rotations, weights, pixels, insetPixels, inset, movedInset, errors }));
} finally {
  clearTimeout(timer);
  await browser.close();
}
