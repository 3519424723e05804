// Headless Chromium as the probes drive it: Debian's /usr/bin/chromium through playwright-core, with
// software WebGL (SwiftShader) so pages render on machines without a GPU.

import { chromium } from 'playwright-core';

export const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader'];

export function launchChromium() {
  return chromium.launch({ executablePath: '/usr/bin/chromium', args: CHROMIUM_ARGS });
}

// Opens ``url`` in a new page of ``browser`` (1100 x 800) and waits for the audition page's
// window.gazeexportView; returns {page, errors}, errors collecting console errors and page errors.
export async function openViewPage(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1100, height: 800 } });
  const errors = [];
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(url);
  await page.waitForFunction(() => window.gazeexportView !== undefined);
  return { page, errors };
}
