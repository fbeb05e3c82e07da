// pamctl live scope: the browser side (issue 22).
// Live: GET /meta, then Server-Sent Events from GET /stream (event "frame" with rows, loop timing
// and the supervisor's state; event "end"). Offline: GET /log.csv of a finished run, or a local
// log.csv picked with "Open log.csv…" (FileReader: no server needed for the data).
// Rows are kept column-wise in a bounded buffer (the newest maxRows rows), so a long run cannot
// exhaust the browser's memory. Only what is served is used: no network, no CDN.
'use strict';
(function () {
  const params = new URLSearchParams(location.search);
  const MAX_ROWS = clampInt(params.get('maxRows'), 100000, 1000, 2000000);
  const MIN_DRAW_MS = 33; // at most about 30 redraws a second
  const COLORS = ['#1f5fa8', '#d1495b', '#2a9d4b', '#e08a00', '#7b4fb0', '#8c564b', '#c2408f', '#138d9c',
    '#5f6b7a', '#9a9a1f'];

  // What the tests read (page.evaluate(() => window.scopeState)).
  const state = (window.scopeState = {
    rows: 0, // rows received (accepted) since the data source was opened
    lastT: null, // t of the last row
    frames: 0, // SSE frames received
    safe: false, // the supervisor is (or the log shows it was) in the safe state
    ended: false, // the stream said "end", or the offline log is fully loaded
    mode: '', // live | offline | file | none
    connection: 'starting',
    buffered: 0, // rows held in the buffer (<= maxRows)
    maxRows: MAX_ROWS,
    seqGaps: 0, // frames missed according to seq
    status: null, // the end event's status
    panels: [], // ids of the panels shown
    draws: 0,
    error: null,
    paused: false,
    zoomed: false, // a drag set the x range (live: paused until Resume)
    zoom: null, // {min, max} of that range
    zoomSource: null, // offline: 'server' when the zoom re-read the window from the log at full resolution
    finishing: null, // live: what the run does between its last row and the end ("writing results")
    over: false, // live: the run is over (the end event, or pamctl is gone): no reconnecting
    history: [], // the badge's states in turn: live, finishing, ended
    fdi: null, // with the fault diagnosis: {columns: {fdi.g_*: threshold}, isolation: null | {code, component, joint, t}}
  });

  // The panels as drawn, for the tests: id, series labels, x range, points per series.
  window.scopePanels = () =>
    panels.map((p) => ({
      id: p.id,
      series: p.series.slice(),
      xMin: p.plot ? p.plot.scales.x.min : null,
      xMax: p.plot ? p.plot.scales.x.max : null,
      points: p.plot && p.plot.data ? p.plot.data[0].length : 0,
    }));

  // The residual panel, for the tests: each CUSUM column's threshold and its largest
  // statistic / threshold over the rows held, and the isolation as labelled.
  window.scopeFdi = () => {
    if (!state.fdi || !buf) return null;
    const peaks = {};
    for (const [c, h] of Object.entries(state.fdi.columns)) {
      if (!colIndex.has(c)) continue;
      const col = buf.cols[colIndex.get(c)];
      let m = -Infinity;
      for (let i = 0; i < buf.len; i++) if (col[i] > m) m = col[i];
      peaks[c] = { threshold: h, peak: buf.len ? m / h : null };
    }
    return { peaks, isolation: state.fdi.isolation, label: $('fdi-isolation') ? $('fdi-isolation').textContent : null };
  };

  // t of every buffered row, for the tests
  window.scopeTimes = () => (buf ? Array.from(buf.cols[0].subarray(0, buf.len)) : []);

  const $ = (id) => document.getElementById(id);
  let columns = []; // column names, "t" first
  let colIndex = new Map();
  let buf = null;
  let panels = []; // {id, title, series: [names], el, plot}
  let picked = new Set();
  let defaults = new Set();
  let panelOf = new Map(); // column -> default panel id
  let paused = false;
  let zoom = null; // {min, max}: the x range a drag chose
  let zoomBuf = null; // offline: {buf, min, max} the window read again from the server's log
  let offlineStride = 1; // offline: every k-th row of the log is in buf
  let units = {}; // column -> unit (from /meta, else signalUnits())
  let cmdPairs = []; // [cmd column index, command column index, cmd name] not (yet) known to differ
  let cmdDiffers = new Set(); // cmd.* columns that differ from the command somewhere: drawn
  // The fault diagnosis (/meta's "fdi": the run's thresholds, the component names): the residual
  // panel plots each CUSUM statistic over its threshold, so 1 is the alarm line.
  let fdiMeta = null; // {columns: {name: threshold}, components: [name by code]}
  let fdiAlarm = -1; // fdi.alarm's column index (the component's code, latched once isolated)
  let fdiJoint = -1; // fdi.joint's (1-based)
  let needRebuild = false;
  const CMD_SAME = 0.005; // cmd.* within 0.5 % (at least 0.005) of the command is the same line
  const FULL_ROWS = 8000; // a window of at most this many rows is drawn row by row
  let windowS = 10;
  let dirty = false;
  let lastDraw = 0;
  let lastSeq = null;
  let es = null;
  let generation = 0; // bumps when the data source changes (a late callback of the old one is ignored)

  // ---------- the bounded column buffer ----------
  // Columns as Float64Arrays that grow by doubling up to 1.25 maxRows; then the oldest rows are
  // dropped (one copy every maxRows / 4 rows), so the newest maxRows rows are always held.
  class ColumnBuffer {
    constructor(ncols, maxRows) {
      this.ncols = ncols;
      this.max = maxRows;
      this.maxCap = Math.ceil(maxRows * 1.25) + 16;
      this.cap = Math.min(this.maxCap, 4096);
      this.cols = [];
      for (let c = 0; c < ncols; c++) this.cols.push(new Float64Array(this.cap));
      this.len = 0;
      this.discarded = 0;
    }
    grow() {
      this.cap = Math.min(this.maxCap, this.cap * 2);
      this.cols = this.cols.map((old) => {
        const a = new Float64Array(this.cap);
        a.set(old.subarray(0, this.len));
        return a;
      });
    }
    push(row) {
      if (this.len === this.cap) {
        if (this.cap < this.maxCap) this.grow();
        else this.compact();
      }
      const i = this.len;
      for (let c = 0; c < this.ncols; c++) {
        const v = row[c];
        this.cols[c][i] = typeof v === 'number' ? v : v == null || v === '' ? NaN : Number(v);
      }
      this.len++;
    }
    compact() {
      // keep the newest max rows; the copy happens once every cap - max rows
      const off = this.len - this.max;
      for (const col of this.cols) col.copyWithin(0, off, this.len);
      this.len = this.max;
      this.discarded += off;
    }
    lowerBound(t) {
      // first index with t column >= t
      const tc = this.cols[0];
      let lo = 0,
        hi = this.len;
      while (lo < hi) {
        const mid = (lo + hi) >> 1;
        if (tc[mid] < t) lo = mid + 1;
        else hi = mid;
      }
      return lo;
    }
  }

  function clampInt(s, dflt, lo, hi) {
    const v = parseInt(s, 10);
    if (!Number.isFinite(v)) return dflt;
    return Math.min(hi, Math.max(lo, v));
  }

  // ---------- signal groups ----------
  function jointCount(meta) {
    let n = 0;
    for (const c of columns) {
      const m = /^q(\d+)$/.exec(c);
      if (m) n = Math.max(n, +m[1]);
    }
    if (meta && Number.isInteger(meta.dof) && meta.dof > 0) return meta.dof;
    return n;
  }

  // The units of pamctl's columns from their names (the server sends them in /meta; a file
  // opened with "Open log.csv…" has only its header).
  function signalUnits(names) {
    const u = {};
    for (const c of names) {
      if (/^(q|qd|e|meas\.q)\d+$/.test(c)) u[c] = 'rad';
      else if (/^(dq|dqd|s|meas\.dq)\d+$/.test(c)) u[c] = 'rad/s';
      else if (/^ddqd\d+$/.test(c)) u[c] = 'rad/s^2';
      else if (/^(cmd\.)?u\d+$/.test(c)) u[c] = 'V';
      else if (/^(cmd\.)?tau\d+$/.test(c)) u[c] = 'N m';
      else if (c.startsWith('plant.P_')) u[c] = 'Pa';
    }
    return u;
  }
  // "[unit]" when the series share one unit
  function unitOf(series) {
    const us = new Set(series.map((c) => units[c] || ''));
    if (us.size !== 1) return '';
    const [x] = us;
    return x ? ` [${x}]` : '';
  }

  function definePanels(meta) {
    const has = (c) => colIndex.has(c);
    const n = jointCount(meta);
    const defs = [];
    const range = (f) => {
      const out = [];
      for (let j = 1; j <= n; j++) for (const c of f(j)) if (has(c)) out.push(c);
      return out;
    };
    for (let j = 1; j <= n; j++) {
      const s = [`q${j}`, `qd${j}`].filter(has);
      if (s.length) defs.push({ id: `joint-${j}`, title: `joint ${j}: q<sub>${j}</sub> and q<sub>d,${j}</sub> [rad]`, series: s });
    }
    defs.push({ id: 'e', title: 'tracking error e', series: range((j) => [`e${j}`]) });
    defs.push({ id: 's', title: 'sliding variable s', series: range((j) => [`s${j}`]) });
    const torque = !has('u1') && has('tau1');
    defs.push({
      id: 'command',
      title: torque ? 'command &tau;' : 'command u',
      series: range((j) => [`u${j}`, `tau${j}`, `cmd.u${j}`, `cmd.tau${j}`]),
    });
    defs.push({ id: 'pressures', title: 'pressures', series: columns.filter((c) => c.startsWith('plant.P_')) });
    for (const d of defs) if (!d.id.startsWith('joint-')) d.title += unitOf(d.series.filter((c) => !c.startsWith('cmd.')));
    if (fdiMeta) {
      // encoder, chambers, torque per joint, as the diagnosis logs them; each over its threshold
      const series = columns.filter((c) => c in fdiMeta.columns);
      const scale = {};
      for (const c of series) scale[c] = 1 / fdiMeta.columns[c];
      const h = fdiMeta.threshold || {};
      const hs = ['encoder', 'chamber', 'torque'].filter((k) => Number.isFinite(h[k])).map((k) => `${k} ${fmt(h[k])}`);
      defs.push({
        id: 'fdi',
        title: `fault diagnosis: CUSUM statistic / threshold <span class="k">(1 = alarm; thresholds ${hs.join(', ')})</span>`,
        series,
        scale,
        fdi: true,
      });
    }
    const out = defs.filter((d) => d.series.length);
    panelOf = new Map();
    for (const d of out) for (const c of d.series) panelOf.set(c, d.id);
    defaults = new Set(panelOf.keys());
    return out;
  }

  // ---------- setup for a set of columns ----------
  function setColumns(names, meta) {
    columns = names.slice();
    colIndex = new Map(columns.map((c, i) => [c, i]));
    if (columns[0] !== 't') throw new Error(`the first column is '${columns[0]}', not 't'`);
    buf = new ColumnBuffer(columns.length, MAX_ROWS);
    state.rows = 0;
    state.lastT = null;
    state.buffered = 0;
    state.frames = 0;
    state.seqGaps = 0;
    lastSeq = null;
    clearSafe();
    units = { ...signalUnits(columns), ...((meta && meta.units) || {}) };
    cmdDiffers = new Set();
    cmdPairs = [];
    for (const c of columns) {
      const m = /^cmd\.(.+)$/.exec(c);
      if (m && colIndex.has(m[1])) cmdPairs.push([colIndex.get(c), colIndex.get(m[1]), c]);
    }
    zoom = null;
    zoomBuf = null;
    offlineStride = 1;
    setupFdi(meta);
    const defs = definePanels(meta);
    picked = new Set(defaults);
    buildPicker();
    buildPanels(defs);
  }

  // The residual panel exists when /meta gives thresholds for CUSUM columns the log has.
  function setupFdi(meta) {
    const f = meta && meta.fdi && typeof meta.fdi === 'object' ? meta.fdi : null;
    const cols = {};
    if (f && f.columns && typeof f.columns === 'object')
      for (const [c, h] of Object.entries(f.columns)) if (colIndex.has(c) && Number.isFinite(h) && h > 0) cols[c] = h;
    fdiMeta = Object.keys(cols).length
      ? { columns: cols, threshold: f.threshold || {}, components: Array.isArray(f.components) ? f.components : [] }
      : null;
    fdiAlarm = fdiMeta && colIndex.has('fdi.alarm') ? colIndex.get('fdi.alarm') : -1;
    fdiJoint = fdiMeta && colIndex.has('fdi.joint') ? colIndex.get('fdi.joint') : -1;
    state.fdi = fdiMeta ? { columns: { ...cols }, isolation: null } : null;
  }

  // The diagnosis' decision, from the first row whose fdi.alarm names a component (it stays set).
  function checkIsolation(r) {
    const code = Math.round(+r[fdiAlarm]);
    if (!(code > 0)) return;
    const joint = fdiJoint >= 0 ? Math.round(+r[fdiJoint]) : 0;
    const component = fdiMeta.components[code] || `component ${code}`;
    state.fdi.isolation = { code, component, joint, t: +r[0] };
    showIsolation();
    dirty = true;
  }

  function showIsolation() {
    const el = $('fdi-isolation');
    if (!el || !state.fdi) return;
    const iso = state.fdi.isolation;
    el.classList.toggle('alarm', !!iso);
    el.textContent = iso
      ? `isolated: ${iso.component}${iso.joint > 0 ? ` ${iso.joint}` : ''} (first row with it: t = ${iso.t.toFixed(3)} s)`
      : 'no fault isolated';
  }

  function buildPicker() {
    const box = $('picker-groups');
    box.textContent = '';
    const groups = new Map();
    for (const c of columns.slice(1)) {
      const dot = c.indexOf('.');
      const g = dot > 0 ? c.slice(0, dot) : 'signals';
      if (!groups.has(g)) groups.set(g, []);
      groups.get(g).push(c);
    }
    for (const [g, cs] of groups) {
      const fs = document.createElement('fieldset');
      const lg = document.createElement('legend');
      lg.textContent = g;
      fs.appendChild(lg);
      for (const c of cs) {
        const lab = document.createElement('label');
        const cb = document.createElement('input');
        cb.type = 'checkbox';
        cb.value = c;
        cb.checked = picked.has(c);
        cb.dataset.testid = `pick-${c}`;
        cb.addEventListener('change', () => {
          if (cb.checked) picked.add(c);
          else picked.delete(c);
          rebuildPanels();
        });
        lab.appendChild(cb);
        lab.appendChild(document.createTextNode(' ' + c));
        fs.appendChild(lab);
      }
      box.appendChild(fs);
    }
    updatePickedCount();
  }

  function updatePickedCount() {
    $('picked-count').textContent = `(${picked.size} of ${Math.max(0, columns.length - 1)} shown)`;
  }

  function setPicked(set) {
    picked = new Set(set);
    for (const cb of $('picker-groups').querySelectorAll('input[type=checkbox]')) cb.checked = picked.has(cb.value);
    rebuildPanels();
  }

  let baseDefs = [];
  function buildPanels(defs) {
    baseDefs = defs;
    rebuildPanels();
  }

  function rebuildPanels() {
    for (const p of panels) p.plot && p.plot.destroy();
    const main = $('panels');
    main.textContent = '';
    panels = [];
    // cmd.* is drawn only where it differs from the command (else it hides under it): one line per signal
    needRebuild = false;
    const defs = baseDefs.map((d) => {
      const series = d.series.filter((c) => picked.has(c) && (!c.startsWith('cmd.') || cmdDiffers.has(c)));
      const hidden = d.series.filter((c) => picked.has(c) && c.startsWith('cmd.') && !cmdDiffers.has(c));
      const title = hidden.length ? `${d.title} <span class="k">(${hidden.join(', ')}: the same within 0.5 %, not drawn)</span>` : d.title;
      return { ...d, series, title };
    });
    const other = columns.slice(1).filter((c) => picked.has(c) && !panelOf.has(c));
    if (other.length) defs.push({ id: 'other', title: 'other signals' + unitOf(other), series: other });
    for (const d of defs) {
      if (!d.series.length) continue;
      const el = document.createElement('section');
      el.className = 'panel';
      el.dataset.testid = `panel-${d.id}`;
      el.id = `panel-${d.id}`;
      const h = document.createElement('h2');
      h.innerHTML = d.title; // titles are ours (joint numbers only), never a column name
      el.appendChild(h);
      if (d.fdi) {
        const iso = document.createElement('div');
        iso.className = 'fdi-isolation';
        iso.id = 'fdi-isolation';
        iso.dataset.testid = 'fdi-isolation';
        iso.setAttribute('role', 'status');
        el.appendChild(iso);
      }
      const plotEl = document.createElement('div');
      plotEl.className = 'plot';
      el.appendChild(plotEl);
      main.appendChild(el);
      panels.push({ ...d, el, plotEl, plot: null });
    }
    state.panels = panels.map((p) => p.id);
    showIsolation();
    updatePickedCount();
    for (const p of panels) createPlot(p);
    dirty = true;
    draw(true);
  }

  function plotWidth(p) {
    return Math.max(300, Math.floor(p.el.clientWidth - 24));
  }

  function createPlot(p) {
    const series = [{ label: 't [s]', value: (u, v) => (v == null ? '–' : v.toFixed(3)) }];
    p.series.forEach((c, k) => {
      const ref = /^qd\d+$/.test(c) || /^dqd\d+$/.test(c);
      series.push({
        label: p.scale && p.scale[c] ? `${c} / ${fmt(1 / p.scale[c])}` : c,
        stroke: COLORS[k % COLORS.length],
        width: ref ? 1.5 : 1.75,
        dash: ref ? [7, 4] : undefined,
        points: { show: false },
        spanGaps: false,
        value: (u, v) => (v == null ? '–' : fmt(v)),
      });
    });
    const opts = {
      width: plotWidth(p),
      height: 210,
      series,
      scales: { x: { time: false } },
      axes: [
        { label: 't [s]', labelSize: 18, size: 36, stroke: '#333', grid: { stroke: '#e6e6e6' }, ticks: { stroke: '#ccc' } },
        { size: 64, stroke: '#333', grid: { stroke: '#e6e6e6' }, ticks: { stroke: '#ccc' }, values: (u, vs) => vs.map(fmtAxis) },
      ],
      // A drag zooms every panel (zoomTo): live, it pauses the view until Resume.
      cursor: { sync: { key: 'pamctl-scope' }, drag: { x: true, y: false, setScale: false } },
      legend: { live: true },
      hooks: {
        draw: p.fdi ? [drawAlarmLine] : [],
        setSelect: [
          (u) => {
            if (!(u.select.width > 2)) return;
            const a = u.posToVal(u.select.left, 'x');
            const b = u.posToVal(u.select.left + u.select.width, 'x');
            u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
            if (Number.isFinite(a) && Number.isFinite(b) && b > a) zoomTo(a, b);
          },
        ],
      },
    };
    // the residual panel: from 0, the alarm line (1) always in view
    if (p.fdi) opts.scales.y = { range: (u, mn, mx) => [0, Math.max(1.25, Number.isFinite(mx) ? mx * 1.05 : 0)] };
    const data = [new Float64Array(0), ...p.series.map(() => new Float64Array(0))];
    p.plot = new uPlot(opts, data, p.plotEl);
    // a double click undoes the zoom: live, back to the run (as Resume); else the whole log
    p.plot.over.addEventListener('dblclick', () => {
      if (!zoom) return;
      if (paused && state.mode === 'live' && !state.over) $('pause').click();
      else unzoom();
    });
    p.plot.root.dataset.testid = `plot-${p.id}`;
  }

  // The residual panel's alarm line at 1 and, once isolated, a mark at the first row that says so.
  function drawAlarmLine(u) {
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    const y = Math.round(u.valToPos(1, 'y', true));
    ctx.save();
    ctx.lineWidth = Math.max(1, devicePixelRatio);
    ctx.strokeStyle = '#b3261e';
    ctx.setLineDash([8 * devicePixelRatio, 5 * devicePixelRatio]);
    if (y >= top && y <= top + height) {
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
    }
    const iso = state.fdi && state.fdi.isolation;
    if (iso) {
      const x = Math.round(u.valToPos(iso.t, 'x', true));
      if (x >= left && x <= left + width) {
        ctx.setLineDash([]);
        ctx.beginPath();
        ctx.moveTo(x, top);
        ctx.lineTo(x, top + height);
        ctx.stroke();
        const d = devicePixelRatio;
        ctx.font = `bold ${12 * d}px sans-serif`;
        ctx.textAlign = 'left'; // uPlot's axes leave theirs set
        ctx.textBaseline = 'alphabetic';
        const label = `${iso.component}${iso.joint > 0 ? ` ${iso.joint}` : ''}`;
        const w = ctx.measureText(label).width;
        const tx = x + 6 * d + w > left + width ? x - w - 6 * d : x + 6 * d;
        const ty = y - 6 * d > top + 16 * d ? y - 6 * d : top + 16 * d; // just above the alarm line
        ctx.fillStyle = 'rgba(255, 255, 255, 0.85)';
        ctx.fillRect(tx - 2 * d, ty - 12 * d, w + 4 * d, 16 * d);
        ctx.fillStyle = '#b3261e';
        ctx.fillText(label, tx, ty);
      }
    }
    ctx.restore();
  }

  // live, a window of windowS: [t1 - W, t1], or [t0, t0 + W] until W has passed; else the data's
  // range (set by uPlot; a drag zooms while nothing redraws: paused, or offline)
  function liveRange() {
    if (zoom) return { min: zoom.min, max: zoom.max };
    if (state.mode !== 'live' || !(windowS > 0) || !buf || !buf.len) return null;
    const t0 = buf.cols[0][0];
    const t1 = buf.cols[0][buf.len - 1];
    const lo = Math.max(t0, t1 - windowS);
    return { min: lo, max: Math.max(t1, lo + windowS) };
  }

  function fmt(v) {
    const a = Math.abs(v);
    if (a >= 1e4 && a < 1e9) return a >= 1e6 ? `${+(v / 1e6).toPrecision(5)}M` : `${+(v / 1e3).toPrecision(5)}k`;
    if (a !== 0 && (a < 1e-3 || a >= 1e9)) return v.toExponential(3);
    const t = v.toPrecision(5);
    return t.includes('.') && !t.includes('e') ? t.replace(/0+$/, '').replace(/\.$/, '') : t;
  }
  function fmtAxis(v) {
    if (v == null) return '';
    const a = Math.abs(v);
    if (a >= 1e9) return v.toExponential(1);
    if (a >= 1e6) return `${+(v / 1e6).toPrecision(4)}M`;
    if (a >= 1e4) return `${+(v / 1e3).toPrecision(4)}k`;
    if (a !== 0 && a < 1e-3) return v.toExponential(1);
    return String(+v.toPrecision(6));
  }

  // ---------- drawing ----------
  // The rows drawn, [i0, i1) of `b`: the zoom's (with the row before and after), else the window's.
  function windowData(b) {
    const len = b.len;
    if (zoom) return [Math.max(0, b.lowerBound(zoom.min) - 1), Math.min(len, b.lowerBound(zoom.max) + 1)];
    let i0 = 0;
    if (windowS > 0 && len) i0 = b.lowerBound(b.cols[0][len - 1] - windowS);
    return [i0, len];
  }

  // For [i0, i1): either every row, or min/max per bucket of rows (two points per bucket, in time order),
  // so that a spike stays visible however long the window.
  function extract(buf, i0, i1, cols, BUCKETS, scales) {
    const n = i1 - i0;
    const T = buf.cols[0];
    if (n <= Math.max(2 * BUCKETS, zoom ? FULL_ROWS : 0)) {
      const x = T.slice(i0, i1);
      const ys = cols.map((c, k) => {
        const src = buf.cols[c];
        const f = scales ? scales[k] : 1;
        const y = new Array(n);
        for (let i = 0; i < n; i++) {
          const v = src[i0 + i];
          y[i] = Number.isFinite(v) ? v * f : null;
        }
        return y;
      });
      return [x, ...ys];
    }
    const step = n / BUCKETS;
    const x = new Float64Array(2 * BUCKETS);
    const ys = cols.map(() => new Array(2 * BUCKETS));
    for (let b = 0; b < BUCKETS; b++) {
      const a = i0 + Math.floor(b * step);
      const e = Math.min(i1, i0 + Math.floor((b + 1) * step));
      x[2 * b] = T[a];
      x[2 * b + 1] = T[Math.max(a, e - 1)];
      cols.forEach((c, k) => {
        const src = buf.cols[c];
        let mn = Infinity,
          mx = -Infinity,
          imn = -1,
          imx = -1;
        for (let i = a; i < e; i++) {
          const v = src[i];
          if (v < mn) { mn = v; imn = i; }
          if (v > mx) { mx = v; imx = i; }
        }
        const y = ys[k];
        if (scales) { mn *= scales[k]; mx *= scales[k]; } // a positive factor: the order stays
        if (imn < 0) { y[2 * b] = null; y[2 * b + 1] = null; }
        else if (imn <= imx) { y[2 * b] = mn; y[2 * b + 1] = mx; }
        else { y[2 * b] = mx; y[2 * b + 1] = mn; }
      });
    }
    return [x, ...ys];
  }

  function draw(force) {
    if (!buf || (!force && (!dirty || paused))) return;
    if (needRebuild) return rebuildPanels(); // it draws
    dirty = false;
    lastDraw = performance.now();
    const src = zoom && zoomBuf && zoomBuf.min === zoom.min && zoomBuf.max === zoom.max ? zoomBuf.buf : buf;
    const [i0, i1] = windowData(src);
    const range = liveRange();
    for (const p of panels) {
      if (!p.plot) continue;
      const buckets = Math.max(200, Math.round(p.plot.bbox.width / devicePixelRatio)); // one per pixel column
      const data = extract(src, i0, i1, p.series.map((c) => colIndex.get(c)), buckets, p.scale ? p.series.map((c) => p.scale[c] || 1) : null);
      p.plot.setData(data, true);
      if (range) p.plot.setScale('x', range);
    }
    // the legend shows the newest values unless the cursor is over the plot (after uPlot's commit)
    setTimeout(() => {
      for (const p of panels) {
        const n = p.plot && p.plot.data ? p.plot.data[0].length : 0;
        if (n && !(p.plot.cursor.left >= 0)) p.plot.setLegend({ idx: n - 1 });
      }
    }, 0);
    state.draws++;
  }

  function tick(now) {
    if (dirty && !paused && now - lastDraw >= MIN_DRAW_MS) draw(false);
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
  // a background tab gets no animation frames: keep the status current all the same
  setInterval(() => {
    if (dirty && !paused && document.hidden) draw(false);
  }, 500);

  let resizeTimer = null;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => {
      for (const p of panels) if (p.plot) p.plot.setSize({ width: plotWidth(p), height: 210 });
    }, 100);
  });

  // ---------- status ----------
  function setConnection(s) {
    state.connection = s;
    const el = $('connection');
    el.textContent = s;
    el.className = /live|ended: ok|loaded/.test(s) ? 'ok' : /error|disconnected|failed|ended/.test(s) ? 'bad' : '';
  }

  // The badge and the controls: LIVE only while the run is; FINISHING; ENDED once it is over.
  function setRunState() {
    const mode = $('mode');
    let text = state.mode;
    if (state.mode === 'live' && state.over) text = 'ended';
    else if (state.mode === 'live' && state.finishing) text = 'finishing';
    mode.textContent = text;
    mode.className = `badge ${text}`;
    mode.dataset.state = text;
    if (state.history[state.history.length - 1] !== text) state.history.push(text);
    const running = state.mode === 'live' && !state.over;
    $('pause').disabled = !running;
    if (!running && paused) {
      paused = false;
      state.paused = false;
    }
    $('pause').textContent = paused ? 'Resume' : 'Pause';
    $('pause').classList.toggle('on', paused);
    updateView();
  }

  // What the view shows: following the run, paused, zoomed.
  function updateView() {
    const el = $('view-state');
    const running = state.mode === 'live' && !state.over;
    let text = '';
    if (running && paused && zoom) text = 'paused — zoomed (Resume: back to live)';
    else if (running && paused) text = 'paused (Resume: back to live)';
    else if (zoom) text = `zoomed: ${fmt(zoom.max - zoom.min)} s${state.zoomSource === 'server' ? ', full resolution from the log' : ''}`;
    el.textContent = text;
    el.hidden = !text;
    el.className = `view-state${paused ? ' paused' : ''}`;
    $('reset-zoom').hidden = !(zoom && !running);
    state.paused = paused;
    state.zoomed = !!zoom;
    state.zoom = zoom ? { ...zoom } : null;
    state.view = text;
  }

  function zoomTo(min, max) {
    if (!buf) return;
    if (zoom && zoom.min === min && zoom.max === max) return; // the other panels' copies of the same drag
    zoom = { min, max };
    state.zoomSource = null;
    if (state.mode === 'live' && !state.over) paused = true;
    setRunState();
    draw(true);
    if (state.mode === 'offline' && offlineStride > 1) fetchWindow(min, max);
  }

  function unzoom() {
    zoom = null;
    zoomBuf = null;
    state.zoomSource = null;
    updateView();
    draw(true);
  }

  // Offline, a zoom into a thinned log: the window again from the server, at full resolution.
  let windowGen = 0;
  async function fetchWindow(min, max) {
    const gen = ++windowGen;
    try {
      const r = await fetch(`/log.csv?t0=${min}&t1=${max}&max=${Math.max(FULL_ROWS, MAX_ROWS)}`, { cache: 'no-store' });
      if (!r.ok) throw new Error(`${r.status} ${r.statusText}`);
      const text = await r.text();
      if (gen !== windowGen || !zoom || zoom.min !== min || zoom.max !== max) return;
      const lines = text.split('\n');
      const b = new ColumnBuffer(columns.length, Math.max(lines.length, 1000));
      const nc = columns.length;
      const row = new Array(nc);
      let lastT = -Infinity;
      for (let i = 1; i < lines.length; i++) {
        if (!lines[i]) continue;
        const f = lines[i].split(',');
        for (let c = 0; c < nc; c++) row[c] = f[c] === undefined || f[c] === '' ? NaN : +f[c];
        if (!(row[0] > lastT)) continue;
        lastT = row[0];
        b.push(row);
      }
      zoomBuf = { buf: b, min, max };
      state.zoomSource = 'server';
      state.zoomRows = b.len;
      updateView();
      draw(true);
    } catch (e) {
      note(`zoom: GET /log.csv window: ${e.message} (the thinned rows are shown)`);
    }
  }

  function setMeta(meta, label) {
    $('scenario').textContent = meta.scenario || label || '–';
    $('controller').textContent = meta.controller || '–';
    $('dof').textContent = String(jointCount(meta) || '–');
    $('period').textContent = meta.period ? `${+(meta.period * 1000).toPrecision(4)} ms` : '–';
    const live = state.mode === 'live';
    $('loop-timing').hidden = !live; // loop timing exists only for a live run
    setRunState();
    document.title = `pamctl scope: ${meta.scenario || label || ''}`;
  }

  let statusDirty = false;
  function updateStatus() {
    if (statusDirty) return;
    statusDirty = true;
    setTimeout(() => {
      statusDirty = false;
      $('tnow').textContent = state.lastT == null ? '–' : `${state.lastT.toFixed(3)} s`;
      $('nrows').textContent = String(state.rows);
      $('nframes').textContent = String(state.frames);
    }, 100);
  }

  function setLoop(loop) {
    const us = (v) => (v == null || !Number.isFinite(v) ? '–' : `${(+v).toFixed(1)} µs`);
    const n = (v) => (v == null ? '–' : String(v));
    $('lat-p99').textContent = us(loop.latency_p99_us);
    $('lat-max').textContent = us(loop.latency_max_us);
    $('overruns').textContent = n(loop.overruns);
    $('dropped-rows').textContent = n(loop.dropped_rows);
    $('dropped-frames').textContent = n(loop.dropped_frames);
    $('loop-timing').classList.toggle('warn', !!(loop.overruns || loop.dropped_rows || loop.dropped_frames));
  }

  function clearLoop() {
    for (const id of ['lat-p99', 'lat-max', 'overruns', 'dropped-rows', 'dropped-frames']) $(id).textContent = '–';
    $('loop-timing').classList.remove('warn');
  }

  function showSafe(reason, t) {
    const first = !state.safe;
    state.safe = true;
    if (!first && state.safeReason) return; // latched: the first reason and time stay
    // the time once: the supervisor's reason may say "at t = … s" itself
    state.safeReason = String(reason || 'safe state').replace(/[,;:]?\s*\(?\s*(?:\bat\s+)?\bt\s*=\s*[-+0-9.eE]+(?:\s*s\b)?\s*\)?/g, '').trim() || 'safe state';
    state.safeTime = t;
    $('safe-reason').textContent = state.safeReason;
    $('safe-time').textContent = t == null || !Number.isFinite(+t) ? '' : `at t = ${(+t).toFixed(3)} s`;
    $('safe-banner').hidden = false;
    document.body.classList.add('is-safe');
  }

  function clearSafe() {
    state.safe = false;
    state.safeReason = null;
    state.safeTime = null;
    $('safe-banner').hidden = true;
    document.body.classList.remove('is-safe');
  }

  function note(s) {
    $('note').textContent = s || '';
    $('note').title = s || '';
  }

  // ---------- data in ----------
  // cmd.* that differs from its command somewhere is drawn from then on
  function checkCmd(r) {
    for (let k = 0; k < cmdPairs.length; k++) {
      const [ci, ui, name] = cmdPairs[k];
      const a = +r[ci], b = +r[ui];
      if (r[ci] == null || r[ci] === '' || (Number.isNaN(a) && Number.isNaN(b))) continue;
      // the D/A's quantization (a few mV) is no difference; a saturation is
      if (Math.abs(a - b) <= CMD_SAME * Math.max(1, Math.abs(a), Math.abs(b))) continue;
      cmdDiffers.add(name);
      cmdPairs.splice(k--, 1);
      needRebuild = true;
      dirty = true;
    }
  }

  function pushRows(rows) {
    const nc = columns.length;
    let accepted = 0;
    for (const r of rows) {
      if (!Array.isArray(r) || !r.length) continue;
      const t = typeof r[0] === 'number' ? r[0] : Number(r[0]);
      if (!Number.isFinite(t)) continue;
      if (state.lastT != null && t <= state.lastT) continue; // a reconnect's history again: already held
      if (r.length !== nc) {
        const rr = r.slice(0, nc);
        while (rr.length < nc) rr.push(NaN);
        buf.push(rr);
      } else buf.push(r);
      if (cmdPairs.length) checkCmd(r);
      if (fdiAlarm >= 0 && !state.fdi.isolation) checkIsolation(r);
      state.lastT = t;
      accepted++;
    }
    state.rows += accepted;
    state.buffered = buf.len;
    if (accepted) {
      dirty = true;
      updateStatus();
    }
  }

  function onFrame(ev, gen) {
    if (gen !== generation) return;
    let f;
    try {
      f = JSON.parse(ev.data);
    } catch (e) {
      note(`a frame that is not JSON: ${e.message}`);
      return;
    }
    state.frames++;
    if (Number.isInteger(f.seq)) {
      if (lastSeq != null && f.seq > lastSeq + 1) state.seqGaps += f.seq - lastSeq - 1;
      lastSeq = f.seq;
    }
    if (Array.isArray(f.rows)) pushRows(f.rows);
    if (f.loop) setLoop(f.loop);
    if (f.supervisor && f.supervisor.safe) showSafe(f.supervisor.reason, f.supervisor.time);
    if (f.finishing && !state.finishing && !state.over) {
      state.finishing = String(f.finishing);
      setConnection(`finishing: ${state.finishing}`);
      setRunState();
    }
    updateStatus();
  }

  function connectLive(gen) {
    setConnection('connecting');
    es = new EventSource('/stream');
    es.addEventListener('open', () => {
      if (gen !== generation || state.ended) return;
      setConnection(state.finishing ? `finishing: ${state.finishing}` : 'live');
    });
    es.addEventListener('frame', (ev) => onFrame(ev, gen));
    es.addEventListener('end', (ev) => {
      if (gen !== generation) return;
      let st = '?';
      try {
        st = JSON.parse(ev.data).status;
      } catch (e) {
        st = String(ev.data);
      }
      state.ended = true;
      state.over = true;
      state.status = st;
      setConnection(`ended: ${st}`);
      note('the run is over; this page keeps its data (once pamctl exits, a reload finds no server)');
      es.close();
      setRunState();
      dirty = true;
      draw(true);
    });
    es.addEventListener('error', async () => {
      if (gen !== generation || state.ended || state.over) return;
      setConnection(es.readyState === EventSource.CLOSED ? 'disconnected' : 'reconnecting…');
      // pamctl gone (its /meta does not answer): the run is over; stop reconnecting, keep the data
      let alive = false;
      try {
        alive = (await fetch('/meta', { cache: 'no-store' })).ok;
      } catch (e) {
        alive = false;
      }
      if (alive || gen !== generation || state.ended) return;
      es.close();
      state.over = true;
      setConnection('pamctl exited');
      note('the run is over: pamctl is no longer running; this page keeps its data');
      setRunState();
      draw(true);
    });
  }

  function closeLive() {
    if (es) {
      es.close();
      es = null;
    }
  }

  // CSV: a header line, then numbers; an empty field is a missing value (NaN).
  function loadCsvText(text, meta, label) {
    const t0 = performance.now();
    let nl = text.indexOf('\n');
    if (nl < 0) nl = text.length;
    const header = text.slice(0, nl).replace(/\r$/, '').split(',').map((s) => s.trim());
    setColumns(header, meta);
    // rows beyond the buffer: keep every k-th so that the whole run fits (the safe state is
    // looked for in every row)
    let lines = 0;
    for (let i = nl; i >= 0 && i < text.length; i = text.indexOf('\n', i + 1)) lines++;
    const stride = Math.max(1, Math.ceil(lines / MAX_ROWS));
    offlineStride = stride;
    const safeCol = colIndex.has('loop.safe') ? colIndex.get('loop.safe') : -1;
    let safeT = null;
    const nc = header.length;
    const row = new Array(nc);
    let k = 0;
    let pos = nl + 1;
    let last = null;
    const firstT = [];
    while (pos < text.length) {
      let end = text.indexOf('\n', pos);
      if (end < 0) end = text.length;
      const line = text.slice(pos, end);
      pos = end + 1;
      if (!line || line === '\r') continue;
      const f = line.split(',');
      if (k < 2) firstT.push(+f[0]);
      if (safeCol >= 0 && safeT == null && +f[safeCol] >= 0.5) safeT = +f[0];
      if (fdiAlarm >= 0 && !state.fdi.isolation && +f[fdiAlarm] >= 1) checkIsolation(f); // every row, as the safe state
      if (k++ % stride !== 0) {
        last = f;
        continue;
      }
      last = null;
      for (let c = 0; c < nc; c++) row[c] = f[c] === undefined || f[c] === '' ? NaN : +f[c];
      pushRowRaw(row);
    }
    if (last) {
      // the last row is always shown
      for (let c = 0; c < nc; c++) row[c] = last[c] === undefined || last[c] === '' ? NaN : +last[c];
      pushRowRaw(row);
    }
    state.buffered = buf.len;
    state.ended = true;
    state.period = firstT.length === 2 && firstT[1] > firstT[0] ? +(firstT[1] - firstT[0]).toPrecision(6) : null;
    if (meta && meta.safe && meta.safe.reason) showSafe(meta.safe.reason, meta.safe.time); // metrics.json's
    else if (safeT != null) showSafe('loop.safe = 1 in the log (the supervisor stopped the controller)', safeT);
    dirty = true;
    draw(true);
    updateStatus();
    const ms = performance.now() - t0;
    note(`${label}: ${k} rows${stride > 1 ? `, every ${stride}th shown` : ''} (${ms.toFixed(0)} ms)`);
  }

  function pushRowRaw(row) {
    const t = row[0];
    if (!Number.isFinite(t) || (state.lastT != null && t <= state.lastT)) return;
    buf.push(row);
    if (cmdPairs.length) checkCmd(row);
    if (fdiAlarm >= 0 && !state.fdi.isolation) checkIsolation(row);
    state.lastT = t;
    state.rows++;
  }

  async function loadOffline(meta, gen) {
    setConnection('loading /log.csv');
    const r = await fetch('/log.csv');
    if (!r.ok) throw new Error(`GET /log.csv: ${r.status} ${r.statusText}`);
    const text = await r.text();
    if (gen !== generation) return;
    loadCsvText(text, meta, 'log.csv');
    setConnection('loaded');
  }

  function openFile(file) {
    const gen = ++generation;
    closeLive();
    const reader = new FileReader();
    setConnection(`reading ${file.name}`);
    reader.onload = () => {
      if (gen !== generation) return;
      try {
        state.mode = 'file';
        state.ended = false;
        state.over = false;
        state.finishing = null;
        state.status = null;
        clearLoop();
        setWindow(0);
        loadCsvText(String(reader.result), null, file.name);
        setMeta({ scenario: file.name, period: state.period }, file.name);
        setConnection('loaded');
      } catch (e) {
        fail(`${file.name}: ${e.message}`);
      }
    };
    reader.onerror = () => fail(`${file.name}: ${reader.error && reader.error.message}`);
    reader.readAsText(file);
  }

  function fail(msg) {
    state.error = msg;
    setConnection('error');
    note(msg);
  }

  // ---------- controls ----------
  $('pause').addEventListener('click', () => {
    paused = !paused;
    if (!paused) {
      zoom = null; // Resume: back to live, the window following the newest rows
      zoomBuf = null;
    }
    setRunState();
    if (!paused) draw(true);
  });
  $('reset-zoom').addEventListener('click', unzoom);
  $('window').addEventListener('change', (e) => {
    windowS = +e.target.value;
    if (zoom) {
      zoom = null; // a window chosen replaces the zoom
      zoomBuf = null;
      state.zoomSource = null;
      updateView();
    }
    draw(true);
  });
  $('file').addEventListener('change', (e) => {
    const f = e.target.files && e.target.files[0];
    if (f) openFile(f);
  });
  $('pick-defaults').addEventListener('click', () => setPicked(defaults));
  $('pick-none').addEventListener('click', () => setPicked([]));

  function setWindow(s) {
    windowS = s;
    $('window').value = String(s);
  }

  // ---------- start ----------
  async function start() {
    const gen = generation;
    let meta = null;
    try {
      const r = await fetch('/meta', { cache: 'no-store' });
      if (r.ok) meta = await r.json();
    } catch (e) {
      meta = null;
    }
    if (gen !== generation) return; // a file was opened meanwhile
    if (!meta) {
      state.mode = 'none';
      setMeta({}, '');
      setConnection('no server');
      note('no run to show: open a log.csv');
      return;
    }
    try {
      state.mode = meta.mode === 'live' ? 'live' : 'offline';
      const signals = Array.isArray(meta.signals) ? meta.signals : null;
      if (state.mode === 'live') {
        if (!signals) throw new Error('/meta has no signals');
        setColumns(signals, meta);
        setMeta(meta);
        connectLive(gen);
      } else {
        setWindow(0);
        setMeta(meta);
        await loadOffline(meta, gen);
        setMeta(meta);
      }
    } catch (e) {
      console.error(e.stack);
      fail(e.message);
    }
  }
  start();
})();
