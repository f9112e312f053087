// explain.js — draws the explain report from the JSON blob that `driveline explain --report`
// inlines (layout: tools/driveline/report/explain_report.hpp). The blob's "explain" member is the
// `explain --json` document, shown as it is: every table cell that shows a number keeps the JSON's
// value in data-value and its path in data-key, so a test can hold the page against the JSON.
// uPlot draws the traces and spectra; the heat map and the held-out bars are plain canvas.
'use strict';

(function () {
  const t0 = performance.now();
  const data = JSON.parse(document.getElementById('report-data').textContent);
  const ex = data.explain;
  const colors = { TI: '#1a7f37', TO: '#cf222e', SB: '#8250df' };
  const before = '#999999', after = '#0969da', recorded = '#222222';
  const $ = (id) => document.getElementById(id);
  const fmt = (v, d) => (v === null || v === undefined || !Number.isFinite(Number(v)) ? '-' : Number(v).toFixed(d));
  const sig = (v, d) => (v === null || v === undefined || !Number.isFinite(Number(v)) ? '-' : Number(v).toPrecision(d));
  const pct = (v, d) => (v === null || v === undefined ? '-' : (100 * v).toFixed(d) + ' %');
  const el = (tag, attrs, text) => {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  };
  // A number cell bound to its place in the JSON document.
  const num = (key, value, text) => el('td', { 'data-key': key, 'data-value': JSON.stringify(value === undefined ? null : value) }, text);
  const row = (cells) => { const tr = el('tr'); tr.append(...cells); return tr; };
  const head = (names) => row(names.map((n, i) => el('th', { class: i === 0 ? 'l' : '' }, n)));
  const pageWidth = () => Math.max(600, Math.min(1248, document.body.clientWidth - 32));
  const charts = {};
  const events = data.events || [];
  const heldoutCount = events.filter((e) => e.heldout).length;

  // The channel the plots open on: with a finding, the one whose held-out NRMSE fell most (where the
  // added physics shows); without, the channel of the worst cell (where the mismatch is).
  function defaultChannel(available) {
    const rows = (ex.heldout || []).filter((h) => h.event === 'all' && available.includes(h.channel) && h.nrmse_before > 0);
    if ((ex.findings || []).length && rows.length) {
      const gain = (h) => 1 - h.nrmse_after / h.nrmse_before;
      return rows.reduce((a, b) => (gain(b) > gain(a) ? b : a)).channel;
    }
    return ex.worst_cell && available.includes(ex.worst_cell.channel) ? ex.worst_cell.channel : available[0];
  }

  // ---- summary and verdict ----
  function summary() {
    const s = data.source, r = ex.replay || {};
    const found = (ex.findings || []).map((f) => f.effect);
    const v = $('verdict');
    if (ex.verdict === 'missing_physics') {
      v.classList.add('missing');
      v.textContent = `Missing physics: ${found.join(', ')}. Held-out NRMSE ${fmt(ex.base_nrmse, 4)} → ${fmt(ex.final_nrmse, 4)}`;
    } else if (ex.verdict === 'no_significant_mismatch') {
      v.classList.add('none');
      v.textContent = `No significant mismatch: no candidate effect improved the held-out events beyond the noise (held-out NRMSE ${fmt(ex.final_nrmse, 4)})`;
    } else {
      v.textContent = 'Replay only: no search for missing physics was run';
    }
    const rows = [
      ['vehicle file (believed)', s.vehicle], ['analyzer configuration', s.analyzer], ['DBC', s.dbc], ['recording', s.log],
      ['replay input', `${r.input === 'torque_request' ? 'engine-torque request' : r.input}, read ${fmt(1e3 * r.input_advance_s, 1)} ms ahead (${r.input_advance_fitted ? 'fitted' : 'given'})`],
      ['frames', `${r.recorded_frames} recorded, ${r.simulated_frames} simulated`],
      ['events', `${r.events} (${heldoutCount} held out, ${events.length - heldoutCount} for training)`],
      ['search', ex.replays !== undefined ? `${ex.replays} replays in ${fmt(ex.wall_s, 1)} s` : 'not run'],
      ['wall time', `${fmt(s.wall_s, 1)} s`],
    ];
    if (ex.capped) rows.push(['note', 'the search stopped at its effect limit: more may be missing']);
    if (ex.drifting && ex.drifting.length) rows.push(['note', `parameters that drift across classes: ${ex.drifting.join(', ')}`]);
    for (const [k, val] of rows) $('summary').append(el('div', {}, k), el('div', { class: k === 'note' ? 'warn' : '' }, String(val)));
    $('subtitle').textContent = `${s.log} — explained against ${s.vehicle}`;
  }

  // ---- findings ----
  function findings() {
    const t = $('findings-table');
    const list = ex.findings || [];
    if (!list.length) {
      $('findings-note').textContent = ex.rounds
        ? 'No effect passed every test (dBIC, held-out gain, detection floor, margin over the runner-up): the vehicle file explains this recording within its noise.'
        : 'The search was not run (--replay-only).';
      return;
    }
    $('findings-note').textContent = 'In the order added. Fitted on the training half of the events; NRMSE on the held-out half, before and after the round that added it.';
    t.append(head(['effect', 'parameter', 'fitted', '± 1σ', 'NRMSE before', 'NRMSE after', 'held-out gain', 'what it is']));
    list.forEach((f, i) => {
      const names = Object.keys(f.params);
      names.forEach((p, k) => {
        const tr = el('tr');
        if (k === 0) tr.append(el('td', { class: 'l', rowspan: names.length, 'data-key': `findings.${i}.effect`, 'data-value': JSON.stringify(f.effect) }, f.effect));
        tr.append(el('td', { class: 'l' }, p), num(`findings.${i}.params.${p}`, f.params[p], sig(f.params[p], 4)),
          num(`findings.${i}.params_sigma.${p}`, f.params_sigma[p], sig(f.params_sigma[p], 2)));
        if (k === 0) {
          for (const key of ['nrmse_before', 'nrmse_after']) {
            const c = num(`findings.${i}.${key}`, f[key], fmt(f[key], 4));
            c.rowSpan = names.length;
            tr.append(c);
          }
          const g = num(`findings.${i}.validation_gain`, f.validation_gain, pct(f.validation_gain, 1));
          g.rowSpan = names.length;
          const w = el('td', { class: 'wrap', rowspan: names.length }, f.explanation);
          tr.append(g, w);
        }
        t.append(tr);
      });
    });
  }

  // ---- localisation ----
  const bands = ['slow', 'body', 'shuffle', 'pitch', 'above'];
  const classes = ['TI', 'TO', 'SB', 'drive', 'coast'];
  function heatCells(subset) {
    const d = ex.located_detail || {};
    if (subset === 'pooled') return d.pooled || [];
    const [gear, lockup] = subset.split('/');
    return (d.split || []).filter((c) => String(c.gear) === gear && String(c.lockup) === lockup);
  }
  function heatmap() {
    const d = ex.located_detail || {};
    const subsets = ['pooled'];
    for (const c of d.split || []) {
      const k = `${c.gear}/${c.lockup}`;
      if (!subsets.includes(k)) subsets.push(k);
    }
    for (const s of subsets) {
      const [g, l] = s.split('/');
      $('heat-subset').append(el('option', { value: s }, s === 'pooled' ? 'pooled over gears and lock-up' : `gear ${g === '0' ? 'any' : g}, lock-up ${l === 'null' ? 'any' : l}`));
    }
    const channels = (d.channels || []).filter((c) => c.windows > 0).map((c) => c.channel);
    const box = $('chart-heatmap');
    const cw = Math.max(26, Math.floor((pageWidth() - 170) / (bands.length * classes.length)));
    const ch = 26, left = 150, top = 46;
    const canvas = el('canvas');
    canvas.width = left + cw * bands.length * classes.length + 10;
    canvas.height = top + ch * channels.length + 8;
    box.append(canvas);
    const draw = () => {
      const measure = $('heat-measure').value;
      const cells = heatCells($('heat-subset').value);
      const ctx = canvas.getContext('2d');
      ctx.fillStyle = '#fff';
      ctx.fillRect(0, 0, canvas.width, canvas.height);
      let maxv = 0;
      for (const c of cells) maxv = Math.max(maxv, c[measure] || 0);
      ctx.font = '11px system-ui, sans-serif';
      ctx.textBaseline = 'middle';
      ctx.fillStyle = '#222';
      classes.forEach((cls, i) => {
        ctx.textAlign = 'center';
        ctx.fillText(cls, left + cw * bands.length * (i + 0.5), 12);
        bands.forEach((b, j) => {
          ctx.save();
          ctx.translate(left + cw * (i * bands.length + j + 0.5), 34);
          ctx.fillStyle = '#555';
          ctx.fillText(cw >= 40 ? b : b.slice(0, 5), 0, 0);
          ctx.restore();
        });
      });
      channels.forEach((name, r) => {
        ctx.textAlign = 'right';
        ctx.fillStyle = '#222';
        ctx.fillText(name, left - 6, top + ch * (r + 0.5));
        classes.forEach((cls, i) => bands.forEach((b, j) => {
          const c = cells.find((x) => x.channel === name && x.event === cls && x.band === b);
          const x = left + cw * (i * bands.length + j), y = top + ch * r;
          if (!c) {
            ctx.fillStyle = '#f6f6f6';
          } else {
            const f = maxv > 0 ? Math.sqrt((c[measure] || 0) / maxv) : 0; // sqrt: small shares stay visible
            ctx.fillStyle = `rgb(${255 - Math.round(40 * f)}, ${Math.round(255 - 190 * f)}, ${Math.round(255 - 235 * f)})`;
          }
          ctx.fillRect(x + 1, y + 1, cw - 2, ch - 2);
          if (c && maxv > 0 && (c[measure] || 0) / maxv > 0.05) {
            ctx.fillStyle = (c[measure] || 0) / maxv > 0.5 ? '#fff' : '#333';
            ctx.textAlign = 'center';
            ctx.fillText(measure === 'share' ? (100 * c.share).toFixed(0) : sig(c[measure], 2), x + cw / 2, y + ch / 2);
          }
        }));
      });
      ctx.strokeStyle = '#888';
      for (let i = 1; i < classes.length; i++) {
        const x = left + cw * bands.length * i;
        ctx.beginPath(); ctx.moveTo(x, 4); ctx.lineTo(x, canvas.height); ctx.stroke();
      }
    };
    $('heat-subset').addEventListener('change', draw);
    $('heat-measure').addEventListener('change', draw);
    draw();
    $('located-summary').textContent = d.summary || '';
    // Top cells: the pooled list with its detail.
    const t = $('located-table');
    t.append(head(['#', 'channel', 'event', 'band', 'share', 'energy / signal', 'excess', 'windows']));
    (ex.located || []).slice(0, 12).forEach((c, i) => {
      const det = (d.pooled || []).find((p) => p.channel === c.channel && p.event === c.event && p.band === c.band) || {};
      t.append(row([el('td', { class: 'l' }, String(i + 1)), el('td', { class: 'l', 'data-key': `located.${i}.channel`, 'data-value': JSON.stringify(c.channel) }, c.channel),
        el('td', { class: 'l', 'data-key': `located.${i}.event`, 'data-value': JSON.stringify(c.event) }, c.event),
        el('td', { class: 'l', 'data-key': `located.${i}.band`, 'data-value': JSON.stringify(c.band) }, c.band),
        num(`located.${i}.share`, c.share, pct(c.share, 1)), el('td', {}, sig(det.value, 3)), el('td', {}, sig(det.excess, 3)),
        el('td', {}, String(det.windows ?? '-'))]));
    });
  }

  function romTable() {
    const t = $('rom-table');
    t.append(head(['type', 'gear', 'lock-up', 'shuffle Hz rec', 'sim', 'Δ', 'ζ rec', 'sim', 'Δ', 'lash ° rec', 'sim', 'Δ', 'n rec/sim']));
    (ex.rom_compare || []).forEach((c, i) => {
      const cells = [el('td', { class: 'l' }, c.type), el('td', {}, String(c.gear)), el('td', { class: 'l' }, c.lockup ?? 'pooled')];
      for (const [k, d] of [['shuffle_hz', 3], ['shuffle_zeta', 3], ['lash_deg', 2]]) {
        const s = c[k];
        cells.push(num(`rom_compare.${i}.${k}.recorded`, s.recorded, fmt(s.recorded, d)), num(`rom_compare.${i}.${k}.simulated`, s.simulated, fmt(s.simulated, d)),
          num(`rom_compare.${i}.${k}.rel_diff`, s.rel_diff, s.rel_diff === null ? '-' : `${(100 * s.rel_diff).toFixed(1)} %`));
      }
      cells.push(el('td', {}, `${c.shuffle_hz.recorded_count}/${c.shuffle_hz.simulated_count}`));
      t.append(row(cells));
    });
  }

  // ---- held-out fit ----
  function heldout() {
    const rowsAll = (ex.heldout || []).filter((h) => h.event === 'all');
    const t = $('heldout-table');
    t.append(head(['channel', 'event', 'NRMSE before', 'after', 'change', 'samples']));
    (ex.heldout || []).forEach((h, i) => {
      const change = h.nrmse_before > 0 ? h.nrmse_after / h.nrmse_before - 1 : null;
      t.append(row([el('td', { class: 'l' }, h.channel), el('td', { class: 'l' }, h.event), num(`heldout.${i}.nrmse_before`, h.nrmse_before, fmt(h.nrmse_before, 4)),
        num(`heldout.${i}.nrmse_after`, h.nrmse_after, fmt(h.nrmse_after, 4)), el('td', {}, change === null ? '-' : `${(100 * change).toFixed(1)} %`),
        el('td', {}, String(h.samples))]));
    });
    const box = $('chart-heldout');
    if (!rowsAll.length) { box.textContent = 'no held-out fit (the search was not run)'; return; }
    const canvas = el('canvas');
    const bh = 14, left = 130, w = 460;
    canvas.width = left + w + 70;
    canvas.height = 20 + rowsAll.length * (2 * bh + 10);
    box.append(canvas);
    const ctx = canvas.getContext('2d');
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const maxv = Math.max(...rowsAll.map((h) => Math.max(h.nrmse_before || 0, h.nrmse_after || 0)), 1e-12);
    ctx.font = '11px system-ui, sans-serif';
    ctx.textBaseline = 'middle';
    rowsAll.forEach((h, r) => {
      const y = 10 + r * (2 * bh + 10);
      ctx.fillStyle = '#222';
      ctx.textAlign = 'right';
      ctx.fillText(h.channel, left - 6, y + bh);
      [[h.nrmse_before, before], [h.nrmse_after, after]].forEach(([v, c], k) => {
        const len = Number.isFinite(v) ? (w * v) / maxv : 0;
        ctx.fillStyle = c;
        ctx.fillRect(left, y + k * bh, Math.max(1, len), bh - 2);
        ctx.fillStyle = '#333';
        ctx.textAlign = 'left';
        ctx.fillText(fmt(v, 4), left + len + 4, y + k * bh + bh / 2 - 1);
      });
    });
  }

  // ---- whole recording ----
  function markerHook(dashedTrain) {
    return (u) => {
      const ctx = u.ctx, b = u.bbox;
      ctx.save();
      ctx.lineWidth = Math.max(1, devicePixelRatio);
      for (const e of events) {
        if (e.t_s < u.scales.x.min || e.t_s > u.scales.x.max) continue;
        const x = u.valToPos(e.t_s, 'x', true);
        ctx.strokeStyle = colors[e.type] || '#000';
        ctx.setLineDash(dashedTrain && !e.heldout ? [4 * devicePixelRatio, 4 * devicePixelRatio] : []);
        ctx.beginPath(); ctx.moveTo(x, b.top); ctx.lineTo(x, b.top + b.height); ctx.stroke();
      }
      ctx.restore();
    };
  }
  function bandSeries(specs) {
    const series = [{ label: 't (s)' }], ys = [], bandsOut = [];
    for (const s of specs) {
      series.push({ label: s.label, stroke: s.color, width: 1, spanGaps: false, points: { show: false } });
      ys.push(s.max);
      series.push({ label: s.label + ' (min)', stroke: s.color, width: 1, spanGaps: false, points: { show: false } });
      ys.push(s.min);
      bandsOut.push({ series: [series.length - 2, series.length - 1], fill: s.color + '44' });
    }
    return { series, ys, bands: bandsOut };
  }
  function hideMinLegend(u) {
    u.root.querySelectorAll('.u-legend .u-series').forEach((r) => { if (r.textContent.includes('(min)')) r.style.display = 'none'; });
  }
  function overview() {
    const ov = data.overview || { names: [] };
    const chans = [...new Set(ov.names.map((n) => n.split('/')[0]))];
    for (const c of chans) $('ov-channel').append(el('option', { value: c }, c));
    if (!chans.length) { $('chart-overview-rec').textContent = 'no trace'; return; }
    $('ov-channel').value = defaultChannel(chans);
    $('ov-width').textContent = `${fmt(ov.width_s * 1e3, 0)} ms`;
    const n = ov.min.length ? ov.min[0].length : 0;
    const xs = Array.from({ length: n }, (_, i) => (i + 0.5) * ov.width_s);
    const pick = (c, part) => { const k = ov.names.indexOf(`${c}/${part}`); return { min: ov.min[k], max: ov.max[k] }; };
    const draw = () => {
      const c = $('ov-channel').value;
      for (const id of ['chart-overview-rec', 'chart-overview-res']) { if (charts[id]) charts[id].destroy(); $(id).textContent = ''; }
      const rec = bandSeries([{ label: `${c} recorded`, color: recorded, ...pick(c, 'recorded') }]);
      const res = bandSeries([{ label: 'residual, believed vehicle', color: before, ...pick(c, 'before') },
        { label: 'residual, with the added effects', color: after, ...pick(c, 'after') }]);
      const common = { width: pageWidth(), scales: { x: { time: false } }, legend: { live: false }, cursor: { sync: { key: 'ov' }, drag: { x: true, y: false } } };
      charts['chart-overview-rec'] = new uPlot({ ...common, title: `${c}, recorded`, height: 180, series: rec.series, bands: rec.bands,
        axes: [{}, { size: 60 }], hooks: { draw: [markerHook(true)], setScale: [syncOv] } }, [xs, ...rec.ys], $('chart-overview-rec'));
      charts['chart-overview-res'] = new uPlot({ ...common, title: `${c}, residual (recorded - simulated)`, height: 200, series: res.series, bands: res.bands,
        axes: [{}, { size: 60 }], hooks: { draw: [markerHook(true)], setScale: [syncOv] } }, [xs, ...res.ys], $('chart-overview-res'));
      hideMinLegend(charts['chart-overview-rec']);
      hideMinLegend(charts['chart-overview-res']);
    };
    let syncing = false;
    function syncOv(u, key) {
      if (key !== 'x' || syncing) return;
      syncing = true;
      for (const id of ['chart-overview-rec', 'chart-overview-res']) {
        const o = charts[id];
        if (o && o !== u) o.setScale('x', { min: u.scales.x.min, max: u.scales.x.max });
      }
      syncing = false;
    }
    $('ov-channel').addEventListener('change', draw);
    draw();
  }

  // ---- evidence: the worst held-out events ----
  function evidence() {
    const list = ex.evidence || [];
    const box = $('evidence');
    if (!list.length) { box.textContent = 'No evidence: the search was not run (--replay-only).'; return; }
    const chans = [...new Set(list.flatMap((e) => e.traces.map((t) => t.channel)))];
    for (const c of chans) $('ev-channel').append(el('option', { value: c }, c));
    $('ev-channel').value = defaultChannel(chans);
    list.forEach((e, i) => {
      box.append(el('h3', {}, `${e.type} in gear ${e.gear} at ${fmt(e.t_event_s, 2)} s — misfit score ${fmt(e.score_before, 2)} before, ${fmt(e.score_after, 2)} after`));
      const g = el('div', { class: 'grid2' });
      g.append(el('div', { id: `chart-ev-${i}-trace`, class: 'chart' }), el('div', { id: `chart-ev-${i}-res`, class: 'chart' }),
        el('div', { id: `chart-ev-${i}-spec`, class: 'chart' }));
      box.append(g);
    });
    const third = Math.floor((pageWidth() - 32) / 3);
    const draw = () => {
      const c = $('ev-channel').value;
      list.forEach((e, i) => {
        for (const id of [`chart-ev-${i}-trace`, `chart-ev-${i}-res`, `chart-ev-${i}-spec`]) { if (charts[id]) charts[id].destroy(); $(id).textContent = ''; }
        const tr = e.traces.find((t) => t.channel === c);
        const sp = e.spectra.find((s) => s.channel === c);
        if (!tr) { $(`chart-ev-${i}-trace`).textContent = `${c}: not in this event`; return; }
        charts[`chart-ev-${i}-trace`] = new uPlot({
          title: `${c} around the event (s from the trigger)`, width: third, height: 230, scales: { x: { time: false } }, legend: { live: false },
          series: [{ label: 't (s)' }, { label: 'recorded', stroke: recorded, width: 1.2 }, { label: 'before', stroke: before, width: 1.2, dash: [5, 3] },
            { label: 'after', stroke: after, width: 1.4 }],
          axes: [{}, { size: 60 }],
        }, [e.t_s, tr.recorded, tr.before, tr.after], $(`chart-ev-${i}-trace`));
        const minus = (a, b) => a.map((v, k) => (v === null || b[k] === null ? null : v - b[k]));
        charts[`chart-ev-${i}-res`] = new uPlot({
          title: `${c} residual (recorded - simulated)`, width: third, height: 230, scales: { x: { time: false } }, legend: { live: false },
          series: [{ label: 't (s)' }, { label: 'before', stroke: before, width: 1.2 }, { label: 'after', stroke: after, width: 1.4 }],
          axes: [{}, { size: 60 }],
        }, [e.t_s, minus(tr.recorded, tr.before), minus(tr.recorded, tr.after)], $(`chart-ev-${i}-res`));
        if (!sp) return;
        const pos = (a) => a.map((v) => (v > 0 ? v : null)); // a log axis has no zero
        charts[`chart-ev-${i}-spec`] = new uPlot({
          title: `${c} residual amplitude spectrum`, width: third, height: 230, legend: { live: false },
          scales: { x: { time: false }, y: { distr: 3 } },
          series: [{ label: 'Hz' }, { label: 'before', stroke: before, width: 1.2 }, { label: 'after', stroke: after, width: 1.4 }],
          axes: [{}, { size: 70 }],
        }, [sp.freq_hz, pos(sp.before), pos(sp.after)], $(`chart-ev-${i}-spec`));
      });
    };
    $('ev-channel').addEventListener('change', draw);
    draw();
  }

  // ---- the search ----
  function search() {
    const rounds = ex.rounds || [];
    if (!rounds.length) { $('search-note').textContent = 'Not run (--replay-only).'; return; }
    $('search-note').textContent = 'Each round fits every candidate not yet added on the training half, with the nuisance parameters; a candidate passes on dBIC < -10, a held-out gain above the noise, its detection floor and a margin over the runner-up. Nuisances: ' +
      Object.keys((rounds[0].candidates[0] || {}).params || {}).filter((p) => ['input_advance_s', 'gear_train_stiffness_scale', 'body_mount_damping_scale'].includes(p)).join(', ');
    rounds.forEach((r, i) => {
      $('rounds').append(el('h3', {}, `Round ${i + 1}: ${r.added.length ? 'added ' + r.added.join(' + ') : 'nothing passed; the search ended'}${r.rival ? ' (runner-up ' + r.rival + ')' : ''}`));
      const t = el('table');
      t.append(head(['candidate', 'dBIC', 'held-out gain', 'above floor', 'passes', 'parameters']));
      r.candidates.forEach((c, k) => {
        const params = Object.entries(c.params).map(([p, v]) => `${p} ${sig(v, 4)}`).join(', ');
        t.append(row([el('td', { class: 'l' }, c.effect), num(`rounds.${i}.candidates.${k}.delta_bic`, c.delta_bic, fmt(c.delta_bic, 1)),
          num(`rounds.${i}.candidates.${k}.validation_gain`, c.validation_gain, pct(c.validation_gain, 1)),
          el('td', {}, c.above_floor ? 'yes' : 'no'), el('td', { class: c.passes ? 'pass' : 'fail' }, c.passes ? 'yes' : 'no'),
          el('td', { class: 'l' }, params)]));
      });
      $('rounds').append(el('div', { class: 'scroll' }, undefined));
      $('rounds').lastChild.append(t);
    });
    const cons = ex.consistency || [];
    if (!cons.length) { $('consistency').textContent = 'No effect added: nothing to check.'; return; }
    const t = el('table');
    t.append(head(['effect', 'parameter', 'subset', 'value', '± 1σ']));
    cons.forEach((c, i) => t.append(row([el('td', { class: 'l' }, c.effect), el('td', { class: 'l' }, c.param), el('td', { class: 'l' }, c.subset),
      num(`consistency.${i}.value`, c.value, sig(c.value, 4)), num(`consistency.${i}.sigma`, c.sigma, sig(c.sigma, 2))])));
    $('consistency').append(t);
  }

  summary();
  findings();
  heatmap();
  romTable();
  heldout();
  overview();
  evidence();
  search();
  window.driveline_report = { charts, render_ms: performance.now() - t0 };
  document.body.dataset.rendered = 'true';
})();
