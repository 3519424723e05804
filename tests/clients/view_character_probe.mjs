// The audition page on a user's character (or the reference head), in headless Chromium: generates one
// clip in panel A and reports what it shows.
//
// Usage: node tests/clients/view_character_probe.mjs URL PLAN_JSON [--screenshot OUT.png]
//   PLAN_JSON: {"query": {ocean, seed, duration, model}, "times": [s, ...], "moveHead": [degrees,
//   [x, y, z]] (optional), "toggleAt": s (optional: untick and tick "Eyes" there), "wholeBody": true
//   (optional: click "Whole body" before the screenshot)}.
// Prints one JSON object: {"result" (the server's answer), "message" (what the panel says),
//   "rotations": [{NODE: [x,y,z,w], ...} per time] (the eyes the clip turns), "weights": [{TARGET: weight,
//   ...} per time] (the morph targets it moves, where no eye joint turns), "pixels": [[grey, ...]
//   per time] (the main view alone, every 2nd pixel of every 2nd row), "insetPixels": [[grey, ...] per
//   time] (the eyes' inset, every pixel), "inset": its camera and the eyes (window.gazeexportView.insetView),
//   "movedInset": the same once the head is turned by moveHead's degrees about up and moved by its
//   offset (null without moveHead), "insetDisabledBeforeClip": whether "Eyes" was disabled before Generate,
//   "toggle" (null without toggleAt): {"enabled": whether "Eyes" is enabled once the clip shows, "redrawn":
//   {"main", "inset"}: the inset's rectangle and border (cornerPixels) drawn without and with the inset at
//   toggleAt, "states": [{"checked", "shown" (insetView's), "pixels" (the same rectangle as the page's own
//   frame drew it)}] with "Eyes" as the page opens (ticked), once clicked, and clicked again},
//   "errors": [console and page errors]}.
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

// Paused at ``time``: the corner drawn without and with the inset, then what the page shows there with "Eyes"
// as it opens, after a click on it (as a user unticks it) and after a second click.
async function untickAndTick(page, view, eyesBox, time) {
  const nextFrames = () => page.evaluate(() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))));
  await view('pixels', time);
  const redrawn = { main: await view('cornerPixels', false), inset: await view('cornerPixels', true) };
  const state = async () => {
    await nextFrames();
    return { checked: await eyesBox.isChecked(), shown: (await view('insetView')).shown, pixels: await view('cornerPixels') };
  };
  const states = [await state()];
  for (let click = 0; click < 2; click++) {
    await eyesBox.click();
    states.push(await state());
  }
  return { enabled: await eyesBox.isEnabled(), redrawn, states };
}
const timer = setTimeout(() => { console.error('timed out after 90 s'); process.exit(1); }, 90_000);
const browser = await launchChromium();
try {
  const { page, errors } = await openViewPage(browser, url);
  const view = (name, ...args) => page.evaluate(([n, a]) => window.gazeexportView[n]('A', ...a), [name, args]);
  const eyesBox = page.locator('.panel .inset').first();
  const insetDisabledBeforeClip = await eyesBox.isDisabled();
  const result = await page.evaluate((q) => window.gazeexportView.generate('A', q), plan.query);
  const message = await view('message');
  const rotations = [];
  const weights = [];
  const pixels = [];
  const insetPixels = [];
  let inset = null;
  let movedInset = null;
  let toggle = null;
  if (result) {
    for (const time of plan.times) {
      rotations.push(await view('eyeRotations', time));
      weights.push(await view('morphWeights', time));
      pixels.push(await view('pixels', time));
      insetPixels.push(await view('insetPixels', time));
    }
    inset = await view('insetView');
    if (plan.toggleAt !== undefined) toggle = await untickAndTick(page, view, eyesBox, plan.toggleAt);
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
  const report = { result, message, rotations, weights, pixels, insetPixels, inset, movedInset, insetDisabledBeforeClip, toggle };
  process.stdout.write(JSON.stringify({ ...report, errors }));
} finally {
  clearTimeout(timer);
  await browser.close();
}
