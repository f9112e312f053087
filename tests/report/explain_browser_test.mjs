// explain_browser_test.mjs — the explain report in a real browser (issue 11). `driveline explain`
// writes the JSON and the report of one run; the page must load without a console or page error
// and without a request, every chart must hold a canvas whose pixels vary, the blob it carries
// must be the --json document, and every table cell bound to the JSON (data-key) must hold the
// JSON's value and show it.
//
//   node explain_browser_test.mjs --bin BUILD/bin/driveline --source SRC --case asymmetry|control [--shots DIR]
// asymmetry: road_g4_73 against a vehicle file with its stiffness asymmetry switched off (found);
// control: the same recording against its own vehicle file (nothing missing).
// Exit 0 pass, 1 fail, 77 (CTest SKIP_RETURN_CODE) when /usr/bin/chromium is not installed.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { Tally, chartsNotBlank, launch, open, requirePlaywright, workDir } from './browser_common.mjs';

const args = process.argv.slice(2);
const opt = (name) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : undefined; };
const bin = opt('--bin'), source = opt('--source'), shots = opt('--shots'), name = opt('--case');
const playwright = requirePlaywright(source);
const tally = new Tally();
const check = (ok, what) => tally.check(ok, what);
const work = workDir();

function explain(label) {
  let vehicle = path.join(source, 'config/vehicle.yaml');
  if (label === 'asymmetry') {
    const yaml = fs.readFileSync(vehicle, 'utf8');
    const on = '  stiffness_asymmetry: true';
    if (!yaml.includes(on)) throw new Error(`${vehicle}: no "${on}" line to switch off`);
    vehicle = path.join(work, 'no_asymmetry.yaml');
    fs.writeFileSync(vehicle, yaml.replace(on, '  stiffness_asymmetry: false'));
  }
  const json = path.join(work, `${label}.json`), html = path.join(work, `${label}.html`);
  const t0 = Date.now();
  execFileSync(bin, ['explain', '--vehicle', vehicle, '--analyzer', path.join(source, 'config/analyzer.yaml'), '--log',
    path.join(source, 'data/recordings/road_g4_73.log.xz'), '--json', json, '--report', html, '-q'], { stdio: ['ignore', 'inherit', 'inherit'] });
  console.log(`${label}: explain ${((Date.now() - t0) / 1000).toFixed(1)} s, report ${(fs.statSync(html).size / 1e6).toFixed(2)} MB`);
  return { json: JSON.parse(fs.readFileSync(json, 'utf8')), html };
}

// How many bound cells each table must have, from the JSON alone.
function expectedCells(j) {
  let findings = 0;
  for (const f of j.findings) findings += 1 + 2 * Object.keys(f.params).length + 3;
  let rounds = 0;
  for (const r of j.rounds) rounds += 2 * r.candidates.length;
  return {
    'findings-table': findings, 'located-table': 4 * Math.min(12, j.located.length), 'rom-table': 9 * j.rom_compare.length,
    'heldout-table': 2 * j.heldout.length, rounds, consistency: 2 * j.consistency.length,
  };
}

async function cellsMatch(page, label, j) {
  for (const [id, want] of Object.entries(expectedCells(j))) {
    const cells = await page.$$eval(`#${id} [data-key]`, (tds) => tds.map((td) => ({ key: td.dataset.key, value: td.dataset.value, text: td.textContent })));
    check(cells.length === want, `${label}: ${cells.length} bound cells in #${id}, ${want} expected from the JSON`);
    for (const c of cells) {
      const expected = c.key.split('.').reduce((o, k) => (o === undefined || o === null ? undefined : o[k]), j);
      check(JSON.stringify(JSON.parse(c.value)) === JSON.stringify(expected === undefined ? null : expected),
        `${label}: ${c.key} = ${c.value} in the page, ${JSON.stringify(expected)} in the JSON`);
      check(c.text.length > 0 && (expected === null || c.text !== '-'), `${label}: ${c.key} shows "${c.text}"`);
    }
  }
}

// A canvas's pixels as a short hash: to see that a control redraws it.
const canvasHash = (page, id) => page.evaluate((id) => {
  const c = document.querySelector(`#${id} canvas`);
  const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let h = 0;
  for (let i = 0; i < px.length; i += 7) h = (h * 31 + px[i]) | 0;
  return h;
}, id);

const context = await launch(playwright, work);
try {
  const run = explain(name);
  const j = run.json;
  const { page } = await open(context, run.html, name, tally);
  const blob = await page.evaluate(() => JSON.parse(document.getElementById('report-data').textContent));
  check(JSON.stringify(blob.explain) === JSON.stringify(j), `${name}: the page's data is the --json document`);
  check(blob.format === 'driveline-explain-report' && blob.version === 1, `${name}: blob format and version`);
  const verdict = await page.textContent('#verdict');
  if (name === 'asymmetry') {
    check(j.verdict === 'missing_physics' && j.findings.length >= 1, `${name}: the JSON names the missing physics (${j.verdict})`);
    check(verdict.startsWith('Missing physics: ') && verdict.includes(j.findings[0].effect), `${name}: the verdict line names ${j.findings[0] && j.findings[0].effect} ("${verdict}")`);
  } else {
    check(j.verdict === 'no_significant_mismatch' && j.findings.length === 0, `${name}: the JSON finds nothing (${j.verdict})`);
    check(verdict.startsWith('No significant mismatch'), `${name}: the verdict line says nothing is missing ("${verdict}")`);
    check((await page.textContent('#findings-note')).includes('explains this recording'), `${name}: the findings say why there are none`);
  }
  const evidence = j.evidence.length;
  check(evidence > 0, `${name}: the JSON has worst held-out events (${evidence})`);
  const ids = ['chart-heatmap', 'chart-heldout', 'chart-overview-rec', 'chart-overview-res'];
  for (let i = 0; i < evidence; i++) ids.push(`chart-ev-${i}-trace`, `chart-ev-${i}-res`, `chart-ev-${i}-spec`);
  await chartsNotBlank(page, name, ids, tally);
  await cellsMatch(page, name, j);
  const nEvents = blob.events.length;
  check(nEvents === j.replay.events && blob.events.some((e) => e.heldout) && blob.events.some((e) => !e.heldout),
    `${name}: ${nEvents} events in the overview, ${j.replay.events} replayed, both halves present`);
  // The controls redraw: another heat-map subset, another evidence channel.
  const subsets = await page.$$eval('#heat-subset option', (o) => o.map((x) => x.value));
  check(subsets.length >= 2, `${name}: the heat map offers split subsets (${subsets.length})`);
  if (subsets.length >= 2) {
    const h0 = await canvasHash(page, 'chart-heatmap');
    await page.selectOption('#heat-measure', 'value');
    check((await canvasHash(page, 'chart-heatmap')) !== h0, `${name}: the heat map redraws for another measure`);
  }
  // The plots open where the added physics shows most (the largest held-out NRMSE drop), or with
  // nothing found, where the mismatch is (the worst cell's channel).
  const chans = await page.$$eval('#ev-channel option', (o) => o.map((x) => x.value));
  const all = j.heldout.filter((h) => h.event === 'all' && chans.includes(h.channel));
  const opensOn = j.findings.length
    ? all.reduce((a, b) => (1 - b.nrmse_after / b.nrmse_before > 1 - a.nrmse_after / a.nrmse_before ? b : a)).channel
    : j.worst_cell.channel;
  check((await page.inputValue('#ev-channel')) === opensOn && (await page.inputValue('#ov-channel')) === opensOn,
    `${name}: the plots open on ${opensOn}`);
  const other = chans.find((c) => c !== opensOn);
  if (other) {
    await page.selectOption('#ev-channel', other);
    const title = await page.textContent('#chart-ev-0-trace .u-title');
    check(title.startsWith(other), `${name}: the evidence redraws for ${other} ("${title}")`);
    await chartsNotBlank(page, `${name} (${other})`, ['chart-ev-0-trace', 'chart-ev-0-res', 'chart-ev-0-spec'], tally);
    await page.selectOption('#ev-channel', opensOn);
  }
  if (shots) {
    fs.mkdirSync(shots, { recursive: true });
    await page.selectOption('#heat-measure', 'share');
    await page.screenshot({ path: path.join(shots, `explain-${name}-full.png`), fullPage: true });
  }
} catch (e) {
  check(false, `exception: ${e.stack || e}`);
} finally {
  await context.close();
  fs.rmSync(work, { recursive: true, force: true });
}
tally.finish();
