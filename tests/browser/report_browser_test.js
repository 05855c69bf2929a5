// Opens a run's report.html from file:// in headless Chromium (Debian's package) through
// playwright-core (npm; scripts/install-deps.sh --tests puts both in place) and checks what a
// person would see: the page loads with no console error and no page error, the 3D canvas draws
// non-blank pixels, and the warnings of run.json are on the page. Keeps a screenshot.
// Usage: node report_browser_test.js RUN_DIR SCREENSHOT.png
// Exit: 0 pass, 1 a check failed, 77 skipped (no Chromium or no playwright-core: says which).
'use strict';
const fs = require('fs');
const path = require('path');

const [runDir, screenshot] = process.argv.slice(2);
if (!runDir || !screenshot) {
  console.error('usage: node report_browser_test.js RUN_DIR SCREENSHOT.png');
  process.exit(2);
}
let playwright;
try {
  playwright = require(process.env.HAIR_PLAYWRIGHT || 'playwright-core');
} catch (e) {
  console.log('SKIPPED: playwright-core is not installed (scripts/install-deps.sh --tests)');
  process.exit(77);
}
const chromium = process.env.HAIR_CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(chromium)) {
  console.log('SKIPPED: no Chromium at ' + chromium + ' (scripts/install-deps.sh --tests)');
  process.exit(77);
}

function fail(message) {
  console.error('FAILED: ' + message);
  process.exitCode = 1;
}

(async () => {
  // No GPU here: WebGL through SwiftShader, which Chromium only allows when asked.
  const browser = await playwright.chromium.launch({
    executablePath: chromium,
    args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist', '--no-sandbox'],
  });
  try {
    const page = await browser.newPage({viewport: {width: 1100, height: 1400}});
    const problems = [];
    page.on('console', (m) => { if (m.type() === 'error') problems.push('console error: ' + m.text()); });
    page.on('pageerror', (e) => problems.push('page error: ' + e.message));
    page.on('requestfailed', (r) => problems.push('failed to load ' + r.url()));
    const url = 'file://' + path.resolve(runDir, 'report.html');
    await page.goto(url, {waitUntil: 'load'});
    await page.waitForFunction(() => window.hairViewer !== undefined || document.getElementById('viewer-status') === null ||
                                      !/Loading/.test(document.getElementById('viewer-status').textContent), null, {timeout: 20000});
    for (const p of problems) fail(p);

    const viewer = await page.evaluate(() => (window.hairViewer ? window.hairViewer.drawnPixels() : null));
    const status = await page.evaluate(() => { const s = document.getElementById('viewer-status'); return s ? s.textContent : ''; });
    if (!viewer) {
      fail('no 3D view: ' + status);
    } else {
      console.log('canvas: ' + viewer.drawn + ' of ' + viewer.total + ' pixels drawn');
      if (viewer.drawn < viewer.total * 0.01) fail('the 3D canvas is blank (' + viewer.drawn + ' pixels drawn)');
    }

    // Every warning of run.json, and its error, is on the page.
    const run = JSON.parse(fs.readFileSync(path.join(runDir, 'run.json'), 'utf8'));
    const expected = [].concat(run.warnings || [], (run.hair && run.hair.warnings) || []);
    const text = await page.evaluate(() => document.body.innerText);
    for (const w of expected) if (!text.includes(w)) fail('warning not shown: ' + w);
    console.log('warnings shown: ' + expected.length);
    const images = await page.evaluate(() => Array.from(document.images).map((i) => [i.src, i.naturalWidth]));
    for (const [src, width] of images) if (width === 0) fail('picture not loaded: ' + src);
    console.log('pictures: ' + images.length);
    await page.screenshot({path: screenshot, fullPage: false});
    console.log('screenshot: ' + screenshot);
  } finally {
    await browser.close();
  }
})().catch((e) => { fail(e.stack || String(e)); });
