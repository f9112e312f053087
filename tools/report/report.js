// report.js — draws the run report from the JSON blob that `driveline analyze --report` inlines
// (layout: tools/driveline/report/run_report.hpp). uPlot draws the time series; the per-gear
// error bars and the lash loop are drawn on uPlot's canvas in its draw hook (axes, scales and
// sizing stay uPlot's). No network, no storage: everything is in this file.
'use strict';

(function () {
  const data = JSON.parse(document.getElementById('report-data').textContent);
  const analysis = data.analysis;
  const events = analysis.events;
  const colors = { TI: '#1a7f37', TO: '#cf222e', SB: '#8250df' };
  const $ = (id) => document.getElementById(id);
  const fmt = (v, d) => (v === null || v === undefined ? '-' : Number(v).toFixed(d));
  const el = (tag, attrs, text) => {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  };
  const pageWidth = () => Math.max(600, Math.min(1248, document.body.clientWidth - 32));
  const charts = {}; // container id -> uPlot, for the browser test and the zoom sync

  // ---- summary ----
  function summary() {
    const s = data.source;
    const d = analysis.diagnostics;
    const span = s.span_s ? `${fmt(s.span_s[0], 1)} – ${fmt(s.span_s[1], 1)} s (${fmt(s.span_s[1] - s.span_s[0], 1)} s)` : 'no grid rows';
    const rows = [
      ['configuration', s.config], ['DBC', s.dbc], ['recording', s.log], ['span', span],
      ['frames', `${d.frames} (log lines ${s.lines}, malformed ${s.malformed_lines}, unknown ids ${d.unknown_ids}, decode failures ${d.decode_failures})`],
      ['grid', `${d.rows} rows at ${s.grid_rate_hz} Hz`],
      ['events', `${events.length} (triggers TI ${d.detector.triggers_ti}, TO ${d.detector.triggers_to}, SB ${d.detector.triggers_sb})`],
      ['rejected', `no gear ${d.detector.rejected_no_gear}, shift ${d.detector.rejected_shift}, ratio ${d.detector.rejected_ratio}, busy ${d.detector.rejected_busy}, undecided at the end ${d.detector.rejected_truncated}`],
      ['ROM outliers', `shuffle ${d.rom.shuffle_rejected}, lash ${d.rom.lash_rejected}`],
      ['warnings', `${d.warnings.length}`],
    ];
    if (s.lash_mismatches > 0 || s.events_without_plots > 0)
      rows.push(['report', `lash curves withheld ${s.lash_mismatches}, events without plots ${s.events_without_plots}`]);
    for (const [k, v] of rows) {
      $('summary').append(el('div', {}, k), el('div', {}, String(v)));
    }
    $('subtitle').textContent = `${s.log} — analysed in ${fmt(s.wall_s, 2)} s`;
    // Events by type and gear.
    const gears = [...new Set(events.map((e) => e.gear))].sort((a, b) => a - b);
    const t = $('events-by-gear');
    const head = el('tr');
    head.append(el('th', { class: 'l' }, 'type'), ...gears.map((g) => el('th', {}, `gear ${g}`)), el('th', {}, 'all'));
    t.append(head);
    for (const type of ['TI', 'TO', 'SB']) {
      const tr = el('tr');
      tr.append(el('td', { class: 'l' }, type));
      for (const g of gears) tr.append(el('td', {}, String(events.filter((e) => e.type === type && e.gear === g).length)));
      tr.append(el('td', {}, String(events.filter((e) => e.type === type).length)));
      t.append(tr);
    }
    const diag = $('diagnostics');
    const warn = el('div');
    for (const w of d.warnings) warn.append(el('div', { class: 'warn' }, `${w.file}${w.line ? ':' + w.line : ''}: ${w.message}`));
    diag.append(warn, el('pre', {}, JSON.stringify(d, null, 1)));
  }

  // ---- timeline ----
  const zoomGroup = [];
  let syncing = false;
  function syncX(u) {
    if (syncing) return;
    syncing = true;
    for (const c of zoomGroup) if (c !== u) c.setScale('x', { min: u.scales.x.min, max: u.scales.x.max });
    syncing = false;
  }
  function wheelZoom(u) {
    u.over.addEventListener('wheel', (e) => {
      e.preventDefault();
      const { min, max } = u.scales.x;
      const r = max - min;
      if (e.shiftKey) {
        const d = 0.1 * r * Math.sign(e.deltaY || e.deltaX);
        u.setScale('x', { min: min + d, max: max + d });
      } else {
        const f = e.deltaY < 0 ? 0.8 : 1.25;
        const x = u.posToVal(e.offsetX, 'x');
        u.setScale('x', { min: x - (x - min) * f, max: x + (max - x) * f });
      }
    }, { passive: false });
  }

  // Lock-up shading from the tcc_state channel's per-bucket min/max (2 locked, 0/1 open or slipping).
  function lockupRuns(tl) {
    const k = tl.names.indexOf('tcc_state');
    const runs = [];
    if (k < 0) return runs;
    const lo = tl.min[k], hi = tl.max[k];
    let cur = null;
    for (let i = 0; i < lo.length; i++) {
      const state = lo[i] === null ? null : lo[i] >= 2 ? 'locked' : hi[i] <= 1 ? 'open' : 'mixed';
      if (cur && cur.state === state) { cur.end = (i + 1) * tl.width_s; continue; }
      cur = { state, start: i * tl.width_s, end: (i + 1) * tl.width_s };
      runs.push(cur);
    }
    return runs.filter((r) => r.state === 'locked' || r.state === 'open');
  }

  function timelineChart(id, title, xs, specs, yLabel, runs, markerEvents) {
    const series = [{ label: 't (s)' }];
    const ys = [];
    const bands = [];
    for (const s of specs) {
      series.push({ label: s.label, stroke: s.color, width: 1, spanGaps: false, points: { show: false } });
      ys.push(s.max);
      series.push({ label: s.label + ' (min)', stroke: s.color, width: 1, spanGaps: false, points: { show: false } });
      ys.push(s.min);
      bands.push({ series: [series.length - 2, series.length - 1], fill: s.color + '33' });
    }
    const box = el('div', { id, class: 'chart' });
    $('timeline').append(box);
    const opts = {
      title, width: pageWidth(), height: 170, series, bands,
      scales: { x: { time: false } },
      axes: [{}, { label: yLabel, size: 60 }],
      legend: { live: false },
      cursor: { sync: { key: 'timeline' }, drag: { x: true, y: false } },
      hooks: {
        drawClear: [(u) => {
          const ctx = u.ctx, b = u.bbox;
          ctx.save();
          for (const r of runs) {
            const x0 = Math.max(b.left, u.valToPos(r.start, 'x', true));
            const x1 = Math.min(b.left + b.width, u.valToPos(r.end, 'x', true));
            if (x1 <= x0) continue;
            ctx.fillStyle = r.state === 'locked' ? 'rgba(46,160,67,0.13)' : 'rgba(255,140,0,0.16)';
            ctx.fillRect(x0, b.top, x1 - x0, b.height);
          }
          ctx.restore();
        }],
        draw: [(u) => {
          const ctx = u.ctx, b = u.bbox;
          ctx.save();
          ctx.lineWidth = Math.max(1, devicePixelRatio);
          const { min, max } = u.scales.x;
          const shown = markerEvents.filter((e) => e.t_s >= min && e.t_s <= max);
          // Zoomed out over many events full-height lines would hide the traces: ticks at the top.
          const tall = shown.length * 10 * devicePixelRatio < b.width ? b.height : 8 * devicePixelRatio;
          for (const e of shown) {
            const x = u.valToPos(e.t_s, 'x', true);
            ctx.strokeStyle = colors[e.type] || '#000';
            ctx.beginPath();
            ctx.moveTo(x, b.top);
            ctx.lineTo(x, b.top + tall);
            ctx.stroke();
          }
          ctx.restore();
        }],
        setScale: [(u, key) => { if (key === 'x') syncX(u); }],
        ready: [wheelZoom],
      },
    };
    const u = new uPlot(opts, [xs, ...ys], box);
    // One legend entry per channel: the max series carries the name, the min series is hidden there.
    u.root.querySelectorAll('.u-legend .u-series').forEach((row) => {
      if (row.textContent.includes('(min)')) row.style.display = 'none';
    });
    charts[id] = u;
    zoomGroup.push(u);
  }

  function timeline() {
    const tl = data.timeline;
    const ch = (name) => {
      const k = tl.names.indexOf(name);
      return { min: tl.min[k], max: tl.max[k], any: tl.min[k].some((v) => v !== null) };
    };
    const xs = tl.min[0].map((_, i) => (i + 0.5) * tl.width_s);
    $('bucket-width').textContent = `${tl.min[0].length} buckets of ${fmt(tl.width_s * 1000, 1)} ms`;
    const runs = lockupRuns(tl);
    const spec = (name, label, color) => Object.assign(ch(name), { label, color });
    const keep = (specs) => specs.filter((s) => s.any);
    timelineChart('chart-pedal', 'Pedal', xs, keep([spec('pedal_pct', 'pedal %', '#0969da')]), '%', runs, events);
    timelineChart('chart-speeds', 'Speeds at the TIS plane', xs,
      keep([spec('diff_tis_rpm', 'diff × i_gear × i_fd', '#8250df'), spec('tos_tis_rpm', 'TOS × i_gear', '#bf8700'),
        spec('engine_rpm', 'engine', '#999999'), spec('tis_rpm', 'TIS', '#0969da')]),
      'rpm', runs, events);
    timelineChart('chart-torque', 'Propeller-shaft torque', xs, keep([spec('prop_torque_nm', 'prop torque', '#cf222e')]), 'Nm', runs, events);
    timelineChart('chart-seat', 'Seat acceleration', xs, keep([spec('seat_g', 'seat accel', '#1a7f37')]), 'g', runs, events);
    // One value per window: only the buckets a window ended in (the rest are empty, not gaps).
    const v = data.vdv;
    const keepIdx = v.min[0].map((_, i) => i).filter((i) => v.max[0][i] !== null || v.max[1][i] !== null);
    const pick = (a) => keepIdx.map((i) => a[i]);
    timelineChart('chart-vdv', 'VDV and TWVDV per 1.5 s window (window end)', keepIdx.map((i) => (i + 0.5) * v.width_s),
      [{ label: 'VDV', color: '#0969da', min: pick(v.min[0]), max: pick(v.max[0]) },
        { label: 'TWVDV', color: '#cf222e', min: pick(v.min[1]), max: pick(v.max[1]) }], 'm/s^1.75', runs, events);
  }

  // ---- per event ----
  const plotOf = new Map(data.event_plots.map((p) => [`${p.type}@${p.t_s}`, p]));
  let selected = -1;

  function lineChart(id, xs, series, ys, xLabel, yLabel, extraDraw) {
    const box = $(id);
    if (charts[id]) { charts[id].destroy(); delete charts[id]; }
    box.textContent = '';
    const u = new uPlot({
      width: Math.min(600, pageWidth() / 2 - 10), height: 300,
      scales: { x: { time: false } }, series: [{ label: xLabel }, ...series],
      axes: [{ label: xLabel }, { label: yLabel, size: 60 }],
      hooks: extraDraw ? { draw: [extraDraw] } : {},
    }, [xs, ...ys], box);
    charts[id] = u;
    return u;
  }

  function noPlot(id, text) {
    if (charts[id]) { charts[id].destroy(); delete charts[id]; }
    $(id).textContent = '';
    $(id).append(el('div', { class: 'muted', style: 'width:590px;height:60px' }, text));
  }

  // A scatter (x not sorted) on uPlot's axes: scales from the data's extent, drawing in the hook.
  function scatterChart(id, xRange, yRange, xLabel, yLabel, draw, width, xSplits) {
    const box = $(id);
    if (charts[id]) { charts[id].destroy(); delete charts[id]; }
    box.textContent = '';
    const pad = (r) => { const d = (r[1] - r[0]) * 0.06 || Math.abs(r[0]) * 0.1 || 1; return [r[0] - d, r[1] + d]; };
    const xr = xSplits ? xRange : pad(xRange), yr = pad(yRange);
    const u = new uPlot({
      width: width || Math.min(600, pageWidth() / 2 - 10), height: 300, legend: { show: false },
      cursor: { drag: { x: false, y: false } },
      scales: { x: { time: false, range: () => xr }, y: { range: () => yr } },
      series: [{}, { stroke: 'transparent' }],
      axes: [{ label: xLabel, splits: xSplits }, { label: yLabel, size: 60 }],
      hooks: { draw: [draw] },
    }, [xr, [null, null]], box);
    charts[id] = u;
    return u;
  }

  function showEvent(i) {
    if (i < 0 || i >= events.length) return;
    selected = i;
    $('ev-select').value = String(i);
    for (const tr of $('events-table').querySelectorAll('tbody tr')) tr.classList.toggle('sel', Number(tr.dataset.i) === i);
    const e = events[i];
    const p = plotOf.get(`${e.type}@${e.t_s}`) || {};
    $('ev-info').textContent = `${e.type} at ${fmt(e.t_s, 3)} s, gear ${e.gear}, lock-up ${e.lockup}; shuffle: ${p.shuffle_status || '-'}` +
      `${e.freq_hz !== null ? ` ${fmt(e.freq_hz, 3)} Hz, zeta ${fmt(e.zeta, 3)}` : ''}; lash: ${p.lash_status || '-'}` +
      `${p.lash ? ` ${fmt(p.lash.lash_deg, 2)} ± ${fmt(p.lash.lash_sigma_deg, 2)} deg` : ''}`;
    const s = p.shuffle;
    if (s) {
      const xs = s.bandpassed.map((_, k) => s.t0_s + k * s.dt_s);
      lineChart('chart-shuffle', xs,
        [{ label: `${s.signal} band-passed ${fmt(s.band_hz[0], 1)}-${fmt(s.band_hz[1], 1)} Hz`, stroke: '#555', width: 1 },
          { label: `fit ${fmt(s.freq_hz, 2)} Hz, zeta ${fmt(s.zeta, 3)}`, stroke: '#cf222e', width: 2 }],
        [s.bandpassed, s.fit], 's after the trigger', s.signal.endsWith('_nm') ? 'Nm' : 'rpm');
    } else {
      noPlot('chart-shuffle', `no shuffle fit for this event (${p.shuffle_status || 'not analysed'})`);
    }
    const l = p.lash;
    if (l) {
      const tmin = Math.min(...l.torque_nm), tmax = Math.max(...l.torque_nm);
      const dmin = Math.min(...l.displacement_deg, l.coast.intercept_deg), dmax = Math.max(...l.displacement_deg, l.drive.intercept_deg);
      scatterChart('chart-lash', [tmin, tmax], [dmin, dmax], 'torque at the TIS plane less the free-play offset (Nm)', 'displacement (deg)', (u) => {
        const ctx = u.ctx, b = u.bbox;
        const X = (v) => u.valToPos(v, 'x', true), Y = (v) => u.valToPos(v, 'y', true);
        ctx.save();
        ctx.beginPath();
        ctx.rect(b.left, b.top, b.width, b.height);
        ctx.clip();
        ctx.strokeStyle = '#0969da';
        ctx.lineWidth = devicePixelRatio;
        ctx.beginPath();
        l.torque_nm.forEach((t, k) => (k ? ctx.lineTo(X(t), Y(l.displacement_deg[k])) : ctx.moveTo(X(t), Y(l.displacement_deg[k]))));
        ctx.stroke();
        for (const [line, color] of [[l.coast, '#cf222e'], [l.drive, '#1a7f37']]) {
          ctx.strokeStyle = color;
          ctx.lineWidth = 2 * devicePixelRatio;
          ctx.setLineDash([]);
          ctx.beginPath();
          ctx.moveTo(X(line.torque_lo_nm), Y(line.intercept_deg + line.slope_deg_per_nm * line.torque_lo_nm));
          ctx.lineTo(X(line.torque_hi_nm), Y(line.intercept_deg + line.slope_deg_per_nm * line.torque_hi_nm));
          ctx.stroke();
          ctx.lineWidth = devicePixelRatio; // extended to zero torque, dashed
          ctx.setLineDash([5 * devicePixelRatio, 4 * devicePixelRatio]);
          ctx.beginPath();
          ctx.moveTo(X(tmin), Y(line.intercept_deg + line.slope_deg_per_nm * tmin));
          ctx.lineTo(X(tmax), Y(line.intercept_deg + line.slope_deg_per_nm * tmax));
          ctx.stroke();
        }
        // The lash span: the two intercepts at zero torque.
        ctx.setLineDash([]);
        ctx.strokeStyle = '#000';
        ctx.lineWidth = 2 * devicePixelRatio;
        ctx.beginPath();
        ctx.moveTo(X(0), Y(l.coast.intercept_deg));
        ctx.lineTo(X(0), Y(l.drive.intercept_deg));
        ctx.stroke();
        ctx.fillStyle = '#000';
        ctx.font = `${12 * devicePixelRatio}px sans-serif`;
        ctx.fillText(`lash ${fmt(l.lash_deg, 2)} deg`, X(0) + 6 * devicePixelRatio, Y((l.coast.intercept_deg + l.drive.intercept_deg) / 2));
        ctx.restore();
      });
    } else {
      noPlot('chart-lash', `no lash loop for this event (${p.lash_status || 'not analysed'})`);
    }
  }

  function eventsSection() {
    const sel = $('ev-select');
    events.forEach((e, i) => sel.append(el('option', { value: String(i) }, `#${i + 1} ${e.type} ${fmt(e.t_s, 2)} s gear ${e.gear}`)));
    sel.addEventListener('change', () => showEvent(Number(sel.value)));
    $('ev-prev').addEventListener('click', () => showEvent(Math.max(0, selected - 1)));
    $('ev-next').addEventListener('click', () => showEvent(Math.min(events.length - 1, selected + 1)));
    const cols = [['#', null], ['type', 'type'], ['t_s', 't_s', 3], ['gear', 'gear'], ['lockup', 'lockup'], ['tcc', 'tcc'],
      ['ramp Nm/s', 'ramp_rate_nm_s', 0], ['peak Nm', 'peak_torque_nm', 0], ['pp TIS rpm', 'pp_tiss_rpm', 1],
      ['pp seat g', 'pp_seat_g', 3], ['f Hz', 'freq_hz', 3], ['zeta', 'zeta', 3], ['VDV', 'vdv', 3], ['TWVDV', 'twvdv', 3],
      ['shuffle', null], ['lash deg', null]];
    const t = $('events-table');
    const head = el('thead');
    const hr = el('tr');
    for (const [h] of cols) hr.append(el('th', {}, h));
    head.append(hr);
    const body = el('tbody');
    events.forEach((e, i) => {
      const p = plotOf.get(`${e.type}@${e.t_s}`) || {};
      const tr = el('tr', { 'data-i': String(i) });
      for (const [h, k, d] of cols) {
        let text;
        if (h === '#') text = String(i + 1);
        else if (h === 'shuffle') text = p.shuffle_status || '-';
        else if (h === 'lash deg') text = p.lash && p.lash_status === 'ok' ? fmt(p.lash.lash_deg, 2) : (p.lash_status === 'not_run' ? '' : p.lash_status || '');
        else text = d === undefined ? String(e[k]) : fmt(e[k], d);
        tr.append(el('td', {}, text));
      }
      tr.addEventListener('click', () => {
        showEvent(i);
        for (const c of zoomGroup) c.setScale('x', { min: e.t_s - 4, max: e.t_s + 6 });
      });
      body.append(tr);
    });
    t.append(head, body);
    // The first event with both curves, else with a lash loop (TI only, the rarer), else with a fit.
    const having = (test) => events.findIndex((e) => { const p = plotOf.get(`${e.type}@${e.t_s}`); return p && test(p); });
    let first = having((p) => p.shuffle && p.lash);
    if (first < 0) first = having((p) => p.lash);
    if (first < 0) first = having((p) => p.shuffle);
    if (events.length) showEvent(Math.max(0, first));
    else { noPlot('chart-shuffle', 'no events'); noPlot('chart-lash', 'no events'); }
  }

  // ---- per gear ----
  const buckets = [['ti', 'TI locked', colors.TI, true], ['to', 'TO locked', colors.TO, true],
    ['ti_open', 'TI open', colors.TI, false], ['to_open', 'TO open', colors.TO, false]];

  function gearTable() {
    const t = $('gear-table');
    const head = el('tr');
    for (const h of ['gear', 'bucket', 'f Hz', 'f 95 %', 'zeta', 'zeta 95 %', 'n', 'status']) head.append(el('th', { class: h === 'bucket' ? 'l' : '' }, h));
    head.append(el('th', {}, 'lash deg'), el('th', {}, 'lash 95 %'), el('th', {}, 'lash n'), el('th', {}, 'lash status'),
      el('th', {}, 'k drive Nm/deg'), el('th', {}, 'k coast Nm/deg'));
    t.append(head);
    // Every number cell carries its JSON path and the JSON value, for the browser test.
    const num = (path, v, d) => el('td', { 'data-key': path, 'data-value': v === null ? 'null' : String(v) }, fmt(v, d));
    const ci = (path, v, d) => el('td', { 'data-key': path, 'data-value': v === null ? 'null' : JSON.stringify(v) },
      v === null ? '-' : `[${fmt(v[0], d)}, ${fmt(v[1], d)}]`);
    for (const [gear, g] of Object.entries(analysis.rom)) {
      let firstRow = true;
      for (const [key, label] of buckets) {
        const s = g[key];
        if (!firstRow && s.n === 0) continue;
        const tr = el('tr');
        const p = `rom.${gear}.${key}`;
        tr.append(el('td', {}, firstRow ? gear : ''), el('td', { class: 'l' }, label), num(`${p}.freq_hz`, s.freq_hz, 3),
          ci(`${p}.freq_ci95_hz`, s.freq_ci95_hz, 3), num(`${p}.zeta`, s.zeta, 3), ci(`${p}.zeta_ci95`, s.zeta_ci95, 3),
          el('td', { 'data-key': `${p}.n`, 'data-value': String(s.n) }, String(s.n)), el('td', { 'data-key': `${p}.status`, 'data-value': JSON.stringify(s.status) }, s.status));
        if (firstRow) {
          const q = `rom.${gear}`;
          tr.append(num(`${q}.lash_deg`, g.lash_deg, 2), ci(`${q}.lash_ci95_deg`, g.lash_ci95_deg, 2),
            el('td', { 'data-key': `${q}.lash_n`, 'data-value': String(g.lash_n) }, String(g.lash_n)),
            el('td', { 'data-key': `${q}.lash_status`, 'data-value': JSON.stringify(g.lash_status) }, g.lash_status),
            num(`${q}.k_drive_nm_deg`, g.k_drive_nm_deg, 1), num(`${q}.k_coast_nm_deg`, g.k_coast_nm_deg, 1));
        }
        t.append(tr);
        firstRow = false;
      }
    }
  }

  // Error bars per gear: the median (dot, hollow when the value is withheld), the 95 % interval
  // (bar), the single events (small dots).
  function gearChart(id, items) {
    const gears = Object.keys(analysis.rom).map(Number);
    if (!gears.length) { noPlot(id, 'no gear with results'); return; }
    const ys = [];
    for (const it of items) {
      if (it.v !== null) ys.push(it.v);
      if (it.ci) ys.push(...it.ci);
      ys.push(...it.singles);
    }
    if (!ys.length) { noPlot(id, 'no values'); return; }
    const xr = [Math.min(...gears) - 0.5, Math.max(...gears) + 0.5];
    scatterChart(id, xr, [Math.min(...ys), Math.max(...ys)], 'gear', '', (u) => {
      const ctx = u.ctx;
      const X = (v) => u.valToPos(v, 'x', true), Y = (v) => u.valToPos(v, 'y', true);
      const r = devicePixelRatio;
      ctx.save();
      for (const it of items) {
        const x = X(it.x);
        ctx.fillStyle = it.color + '88';
        for (const v of it.singles) { ctx.beginPath(); ctx.arc(x + 7 * r, Y(v), 2 * r, 0, 7); ctx.fill(); }
        ctx.strokeStyle = it.color;
        ctx.lineWidth = 2 * r;
        if (it.ci) {
          ctx.beginPath();
          ctx.moveTo(x, Y(it.ci[0])); ctx.lineTo(x, Y(it.ci[1]));
          ctx.moveTo(x - 4 * r, Y(it.ci[0])); ctx.lineTo(x + 4 * r, Y(it.ci[0]));
          ctx.moveTo(x - 4 * r, Y(it.ci[1])); ctx.lineTo(x + 4 * r, Y(it.ci[1]));
          ctx.stroke();
        }
        if (it.v !== null) {
          ctx.beginPath(); ctx.arc(x, Y(it.v), 4.5 * r, 0, 7);
          if (it.solid) { ctx.fillStyle = it.color; ctx.fill(); } else { ctx.fillStyle = '#fff'; ctx.fill(); ctx.stroke(); }
        }
      }
      ctx.restore();
    }, 400, () => gears);
  }

  function gearCharts() {
    const offsets = { ti: -0.27, to: -0.09, ti_open: 0.09, to_open: 0.27 };
    const eventBucket = (e) => (e.type === 'TI' ? 'ti' : 'to') + (e.lockup === 'open' ? '_open' : '');
    const shuffleItems = (field, ciField) => {
      const items = [];
      for (const [gear, g] of Object.entries(analysis.rom)) {
        for (const [key, , color, locked] of buckets) {
          const s = g[key];
          if (s.n === 0) continue;
          const singles = events.filter((e) => e.type !== 'SB' && e.gear === Number(gear) && eventBucket(e) === key && e[field] !== null).map((e) => e[field]);
          items.push({ x: Number(gear) + offsets[key], v: s[field], ci: s[ciField], singles, color, solid: locked });
        }
      }
      return items;
    };
    gearChart('chart-gear-freq', shuffleItems('freq_hz', 'freq_ci95_hz'));
    gearChart('chart-gear-zeta', shuffleItems('zeta', 'zeta_ci95'));
    const lashItems = [];
    for (const [gear, g] of Object.entries(analysis.rom)) {
      if (g.lash_n === 0) continue;
      const singles = data.event_plots.filter((p) => p.gear === Number(gear) && p.lash_status === 'ok' && p.lash).map((p) => p.lash.lash_deg);
      lashItems.push({ x: Number(gear), v: g.lash_deg, ci: g.lash_ci95_deg, singles, color: '#0969da', solid: true });
    }
    gearChart('chart-gear-lash', lashItems);
  }

  // |H1| per gear (log scale, left) and its coherence (dashed, right), from the --frf accumulator.
  function frfChart() {
    const frf = data.frf || {};
    const gears = Object.keys(frf);
    const sk = data.frf_skipped || {};
    $('frf-note').textContent = `${sk.ti_windows || 0} TI windows; skipped ${sk.unclean || 0} unclean, ${sk.truncated || 0} cut short, ${sk.refused || 0} refused. ` +
      gears.map((g) => `gear ${g}: ${frf[g].windows} windows, ${frf[g].segments} segments`).join('; ');
    if (!gears.length) { noPlot('chart-frf', 'no clean TI window: no FRF'); return; }
    const palette = ['#0969da', '#cf222e', '#1a7f37', '#8250df', '#bf8700', '#57606a'];
    const xs = frf[gears[0]].f_hz;
    const series = [{ label: 'f (Hz)' }];
    const ys = [];
    gears.forEach((g, k) => {
      const c = palette[k % palette.length];
      const same = frf[g].f_hz.length === xs.length; // one segment length for all gears
      series.push({ label: `|H1| gear ${g}`, stroke: c, width: 1.5, scale: 'mag' });
      ys.push(same ? frf[g].h1_mag_g_per_nm.map((v) => (v > 0 ? v : null)) : xs.map(() => null));
      series.push({ label: `coherence gear ${g}`, stroke: c, width: 1, dash: [4, 3], scale: 'coh' });
      ys.push(same ? frf[g].coherence : xs.map(() => null));
    });
    const box = $('chart-frf');
    box.textContent = '';
    charts['chart-frf'] = new uPlot({
      width: pageWidth(), height: 280, series,
      scales: { x: { time: false }, mag: { distr: 3 }, coh: { range: [0, 1] } },
      axes: [{ label: 'Hz' },
        { scale: 'mag', label: '|H1| g/Nm', size: 70, values: (u, vals) => vals.map((v) => (v === null ? '' : v.toExponential(0))) },
        { scale: 'coh', side: 1, label: 'coherence', grid: { show: false } }],
    }, [xs, ...ys], box);
  }

  const t0 = performance.now();
  summary();
  timeline();
  eventsSection();
  gearTable();
  gearCharts();
  frfChart();
  window.driveline_report = { charts, render_ms: performance.now() - t0, showEvent };
  document.body.dataset.rendered = 'true';
})();
