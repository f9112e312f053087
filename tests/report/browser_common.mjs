// browser_common.mjs — what the report browser tests share: Debian's chromium driven headless by
// playwright-core (pinned in tools/report/package.json), every request but file:// aborted, a
// pass/fail tally, and the checks that hold for any report page (no console or page error,
// nothing asked of the network, charts whose canvas pixels vary).
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';

export const chromium = '/usr/bin/chromium';

// Exits 77 (CTest SKIP_RETURN_CODE) without chromium, 1 without playwright-core.
export function requirePlaywright(source) {
  if (!fs.existsSync(chromium)) {
    console.log(`SKIP: ${chromium} is not installed (apt-get install chromium; tools/setup.sh does)`);
    process.exit(77);
  }
  const require = createRequire(path.join(source, 'tools/report/package.json'));
  try {
    return require('playwright-core');
  } catch (e) {
    console.log(`FAIL: playwright-core not found: run npm ci in ${path.join(source, 'tools/report')} (${e.message})`);
    process.exit(1);
  }
}

export class Tally {
  constructor() { this.failures = []; this.passed = 0; }
  check(ok, what) {
    if (ok) this.passed++;
    else { this.failures.push(what); console.log(`  FAIL ${what}`); }
  }
  finish() {
    console.log(`${this.passed} passed, ${this.failures.length} failed`);
    process.exit(this.failures.length ? 1 : 0);
  }
}

export function workDir() { return fs.mkdtempSync(path.join(os.tmpdir(), 'dl-report-')); }

// A fresh profile per run (playwright passes it as --user-data-dir).
export async function launch(playwright, work) {
  return playwright.chromium.launchPersistentContext(path.join(work, 'profile'), {
    executablePath: chromium,
    headless: true,
    viewport: { width: 1300, height: 900 },
    deviceScaleFactor: 1,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--no-first-run'],
  });
}

// Opens a report from disk and waits for its script to mark the body rendered.
export async function open(context, html, label, tally) {
  const page = await context.newPage();
  const errors = [];
  let blocked = 0;
  await page.route('**', (r) => (r.request().url().startsWith('file:') ? r.continue() : (blocked++, r.abort())));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  const t0 = Date.now();
  await page.goto('file://' + html, { waitUntil: 'load' });
  await page.waitForSelector('body[data-rendered="true"]', { timeout: 30000 });
  const loadMs = Date.now() - t0;
  const renderMs = await page.evaluate(() => window.driveline_report.render_ms);
  console.log(`${label}: load + render ${loadMs} ms (script ${renderMs.toFixed(0)} ms), ${blocked} requests blocked`);
  tally.check(errors.length === 0, `${label}: no console or page errors (${errors.join('; ')})`);
  tally.check(blocked === 0, `${label}: the page asked for nothing from the network`);
  return { page, loadMs, errors };
}

// Pixel variance of each chart's canvas (uPlot draws into one canvas per chart; the explain
// report's heat map and bars are a canvas too).
export async function chartsNotBlank(page, label, ids, tally) {
  const stats = await page.evaluate((ids) => ids.map((id) => {
    const box = document.getElementById(id);
    const canvas = box && box.querySelector('canvas');
    if (!canvas) return { id, present: !!box, variance: 0 };
    const px = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    let n = 0, sum = 0, sum2 = 0;
    for (let i = 0; i < px.length; i += 4) {
      const v = px[i + 3] === 0 ? 255 : (px[i] + px[i + 1] + px[i + 2]) / 3; // transparent = page white
      sum += v; sum2 += v * v; n++;
    }
    const mean = sum / n;
    return { id, present: true, variance: sum2 / n - mean * mean, canvas: true };
  }), ids);
  for (const s of stats) {
    tally.check(s.present && s.canvas, `${label}: chart ${s.id} present with a canvas`);
    // Measured: an empty uPlot chart (no series drawn) comes out at 0, the run report's charts at
    // 1700-6900 on the bundled recordings (uPlot's axis labels are HTML, outside the canvas).
    tally.check(s.variance > 200, `${label}: chart ${s.id} not blank (pixel variance ${s.variance.toFixed(1)} > 200)`);
  }
  return stats;
}
