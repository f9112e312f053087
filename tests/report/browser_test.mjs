// browser_test.mjs — the run report in a real browser (issue 11): Debian's chromium, headless,
// driven by playwright-core (pinned in tools/report/package.json), every request but file://
// aborted. Per case: `driveline analyze` writes the JSON and the report of one recording; the
// page must load without a console error or page error, every chart container must hold a
// canvas whose pixels vary (not blank), and every per-gear table cell must equal the JSON's value.
//
//   node browser_test.mjs --bin BUILD/bin/driveline --source SRC --case rough_g4_73 [--shots DIR]
//   node browser_test.mjs --bin ... --source ... --hour [--shots DIR]     (the hour-long check)
//   node browser_test.mjs --daemon BUILD/bin/drivelined --source SRC --case rough_g4_73 [--shots DIR]
//     (the same checks on the report drivelined --report writes of a lossless replay, --json its JSON)
// Exit 0 pass, 1 fail, 77 (CTest SKIP_RETURN_CODE) when /usr/bin/chromium is not installed.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { Tally, chartsNotBlank as notBlank, launch, open as openPage, requirePlaywright, workDir } from './browser_common.mjs';

const args = process.argv.slice(2);
const opt = (name) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : undefined; };
const bin = opt('--bin'), source = opt('--source'), shots = opt('--shots'), name = opt('--case');
const hour = args.includes('--hour');
const daemon = opt('--daemon');
const playwright = requirePlaywright(source);
const work = workDir();
const tally = new Tally();
const check = (ok, what) => tally.check(ok, what);
const open = (context, html, label) => openPage(context, html, label, tally);
const chartsNotBlank = (page, label, ids) => notBlank(page, label, ids, tally);

// The report and the JSON of one recording, from one analyze run (so they describe the same run).
function analyze(label, logArg, stdinCmd) {
  const json = path.join(work, `${label}.json`), html = path.join(work, `${label}.html`);
  const cmd = [bin, 'analyze', '--config', path.join(source, 'config/analyzer.yaml'), '--log', logArg, '--json', json,
    '--report', html, '-q', '--max-errors', '3'].map((a) => `'${a}'`).join(' ');
  const t0 = Date.now();
  execFileSync('bash', ['-o', 'pipefail', '-c', stdinCmd ? `${stdinCmd} | ${cmd}` : cmd], { stdio: ['ignore', 'inherit', 'inherit'], maxBuffer: 1 << 26 });
  console.log(`${label}: analyze ${((Date.now() - t0) / 1000).toFixed(1)} s, report ${(fs.statSync(html).size / 1e6).toFixed(2)} MB`);
  return { json: JSON.parse(fs.readFileSync(json, 'utf8')), html };
}

// The report and the JSON of one lossless daemon replay (drivelined --report and --json at exit).
function replayed(label, log) {
  const json = path.join(work, `${label}.json`), html = path.join(work, `${label}.html`);
  const t0 = Date.now();
  execFileSync(daemon, ['--config', path.join(source, 'config/drivelined.yaml'), '--no-state', '--replay', log,
    '--rate', 'max', '--json', json, '--report', html], { stdio: ['ignore', 'ignore', 'pipe'], maxBuffer: 1 << 26 }); // its log only on failure
  console.log(`${label}: drivelined ${((Date.now() - t0) / 1000).toFixed(1)} s, report ${(fs.statSync(html).size / 1e6).toFixed(2)} MB`);
  return { json: JSON.parse(fs.readFileSync(json, 'utf8')), html };
}

// An hour of driving: the rough 4th-gear recording 25 times end to end, each copy shifted by 150 s.
function hourLong() {
  const log = path.join(source, 'data/recordings/rough_g4_73.log.xz');
  const copies = 25, shift = 143; // the recording spans 142.99 s: one drive, no time jump
  const awk = `awk -v off=$((i*${shift})) '{ t = substr($1, 2, length($1) - 2) + off; printf "(%.6f) %s %s\\n", t, $2, $3 }'`;
  return `for i in $(seq 0 ${copies - 1}); do xz -dc '${log}' | ${awk}; done`;
}

// Every [data-key] cell of the per-gear table against the JSON: numbers exactly (the page keeps
// the JSON's value in data-value, shows it rounded), intervals both ends, counts and statuses.
async function gearTableMatches(page, label, json) {
  const cells = await page.$$eval('#gear-table [data-key]', (tds) => tds.map((td) => ({ key: td.dataset.key, value: td.dataset.value, text: td.textContent })));
  const rom = json.rom;
  check(Object.keys(rom).length > 0, `${label}: the JSON has a ROM gear`);
  let expected = 0;
  for (const [gear, g] of Object.entries(rom)) {
    expected += 6 + ['ti', 'to', 'ti_open', 'to_open'].filter((k, i) => i === 0 || g[k].n > 0).length * 6;
  }
  check(cells.length === expected, `${label}: ${cells.length} per-gear cells, ${expected} expected`);
  for (const c of cells) {
    const want = c.key.split('.').slice(1).reduce((o, k) => o[k], rom);
    const got = JSON.parse(c.value);
    const same = JSON.stringify(got) === JSON.stringify(want);
    check(same, `${label}: ${c.key} = ${c.value} in the page, ${JSON.stringify(want)} in the JSON`);
    if (typeof want === 'number' && !Number.isInteger(want)) {
      const d = c.key.includes('lash') ? 2 : c.key.includes('_nm_deg') ? 1 : 3;
      check(c.text === want.toFixed(d), `${label}: ${c.key} shows ${c.text}, the JSON ${want.toFixed(d)}`);
    }
  }
}

const timelineCharts = ['chart-pedal', 'chart-speeds', 'chart-torque', 'chart-seat', 'chart-vdv'];
const gearCharts = ['chart-gear-freq', 'chart-gear-zeta', 'chart-gear-lash'];
const frfChart = 'chart-frf';
const context = await launch(playwright, work);
try {
  const label = hour ? 'hour' : daemon ? `daemon ${name}` : name;
  const log = path.join(source, 'data/recordings', `${name}.log.xz`);
  const run = hour ? analyze('hour', '-', hourLong()) : daemon ? replayed('daemon', log) : analyze(name, log);
  const size = fs.statSync(run.html).size;
  const { page, loadMs } = await open(context, run.html, label);
  await chartsNotBlank(page, label, timelineCharts);
  // Per event: the first event with a shuffle curve, then the first with a lash loop.
  for (const [id, key] of [['chart-shuffle', 'shuffle'], ['chart-lash', 'lash']]) {
    const i = await page.evaluate((key) => {
      const d = JSON.parse(document.getElementById('report-data').textContent);
      const p = d.event_plots.find((p) => p[key]);
      return p ? d.analysis.events.findIndex((e) => e.type === p.type && e.t_s === p.t_s) : -1;
    }, key);
    check(i >= 0, `${label}: some event has a ${key} curve`);
    if (i < 0) continue;
    await page.selectOption('#ev-select', String(i));
    await chartsNotBlank(page, `${label} event #${i + 1}`, [id]);
  }
  // Per gear: the shuffle charts always (a ROM gear exists), the lash chart when a gear has a lash.
  const withLash = Object.values(run.json.rom).some((g) => g.lash_n > 0);
  await chartsNotBlank(page, label, withLash ? gearCharts : gearCharts.slice(0, 2));
  if (Object.keys(run.json.rom).length) {
    const r = await page.evaluate(() => JSON.parse(document.getElementById('report-data').textContent).frf);
    check(Object.keys(r).length > 0, `${label}: an FRF for some gear`);
    if (Object.keys(r).length) await chartsNotBlank(page, label, [frfChart]);
  }
  if (!withLash) check((await page.textContent('#chart-gear-lash')).includes('no values'), `${label}: the lash chart says it has no values`);
  await gearTableMatches(page, label, run.json);
  const nEvents = await page.$$eval('#events-table tbody tr', (r) => r.length);
  check(nEvents === run.json.events.length, `${label}: ${nEvents} event rows, ${run.json.events.length} in the JSON`);
  if (hour) {
    const span = run.json.diagnostics.rows / 500;
    check(span > 3500, `${label}: the recording spans an hour (${span.toFixed(0)} s of grid rows)`);
    check(size < 10e6, `${label}: report ${(size / 1e6).toFixed(2)} MB < 10 MB`);
    check(loadMs < 10000, `${label}: rendered in ${loadMs} ms < 10 s (the target is 3 s; this bound is for a loaded CI)`);
  }
  if (shots) {
    fs.mkdirSync(shots, { recursive: true });
    await page.screenshot({ path: path.join(shots, `${label}-full.png`), fullPage: true });
    await page.locator('#timeline').screenshot({ path: path.join(shots, `${label}-timeline.png`) });
  }
} catch (e) {
  check(false, `exception: ${e.stack || e}`);
} finally {
  await context.close();
  fs.rmSync(work, { recursive: true, force: true });
}
tally.finish();
