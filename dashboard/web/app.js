// demlab dashboard page: loads the run so far (/api/state), then applies the stream (/api/events,
// Server-Sent Events). Plain JS, SVG and canvas; no library, no network beyond this dashboard.
'use strict';

const run = {
  runId: '', steps: new Map(), hold: { index: -1, drops: [] }, chainStats: new Map(),
  frame: null, network: null, verdict: null, status: {}, seq: 0,
  shown: {},   // load index -> {closed_ms, shown_ms}: when a closed point reached the screen
};
const $ = (id) => document.getElementById(id);
const SVGNS = 'http://www.w3.org/2000/svg';

// ---- token: from the URL's fragment (#token=...), kept for this tab's reloads
function token() { return sessionStorage.getItem('demlab-token') || ''; }
(function takeTokenFromHash() {
  const m = location.hash.match(/token=([A-Za-z0-9_-]+)/);
  if (m) { sessionStorage.setItem('demlab-token', m[1]); history.replaceState(null, '', location.pathname); }
})();
function api(path) { const t = token(); return path + (t ? '?token=' + encodeURIComponent(t) : ''); }

// ---- applying state and updates
function applyStep(p) {
  const old = run.steps.get(p.index);
  run.steps.set(p.index, p);
  if (p.closed && !(old && old.closed) && live) run.pendingShown.push(p);
}
function applyState(s) {
  if (s.status.run_id && s.status.run_id !== run.runId) { run.steps.clear(); run.chainStats.clear(); }
  // the server's points win; points the page has and the server lost (a restarted dashboard without
  // --results) are kept, as long as it is the same run
  for (const p of s.steps) applyStep(p);
  run.runId = s.status.run_id || run.runId;
  run.hold = { index: s.hold.index, drops: s.hold.drop_mm.slice() };
  for (const c of s.chain_stats) run.chainStats.set(c.load_index, c);
  if (s.frame) run.frame = s.frame;
  if (s.network) run.network = s.network;
  run.verdict = s.verdict;
  run.status = s.status;
  $('events').replaceChildren();
  for (const e of s.events) addEvent(e);
  run.seq = s.seq;
  dirty();
}
function applyUpdate(u) {
  if (u.status) run.status = u.status;
  if (u.status && u.status.run_id && u.status.run_id !== run.runId && run.runId) { reload(); return; }
  if (u.status && u.status.run_id) run.runId = u.status.run_id;
  if (u.closed) applyStep(u.closed);
  switch (u.type) {
    case 'progress':
      applyStep(u.step);
      if (u.hold.index !== run.hold.index) run.hold = { index: u.hold.index, drops: [] };
      run.hold.drops.push(u.hold.drop_mm);
      dirty('status', 'curve', 'hold');
      return;
    case 'frame': run.frame = u.frame; dirty('status', 'curve', 'network'); return;
    case 'chains': run.chainStats.set(u.stats.load_index, u.stats); run.network = u.network; dirty('network', 'chainstats'); return;
    case 'verdict': run.verdict = u.verdict; dirty('status', 'curve'); return;
    case 'event': addEvent(u.event); return;
    case 'status': dirty('status'); return;
    case 'resync': reload(); return;
  }
  dirty('status', 'curve');
}
function addEvent(e) {
  const li = document.createElement('li');
  li.textContent = new Date(e.ms).toLocaleTimeString() + ' [' + e.level + '] ' + e.text;
  $('events').appendChild(li);
}

// ---- the connection: stream first (buffered), then the state, then the buffered updates past its seq
let source = null, live = false, buffered = [];
run.pendingShown = [];
function connect() {
  if (source) source.close();
  live = false;
  buffered = [];
  source = new EventSource(api('/api/events'));
  source.onopen = () => reload();
  source.onmessage = (m) => {
    const u = JSON.parse(m.data);
    const seq = Number(m.lastEventId);
    if (!live) { buffered.push([seq, u]); return; }
    run.seq = seq;
    applyUpdate(u);
  };
  source.onerror = () => {
    live = false;
    if (run.status.state === 'finished') setBanner('finished', 'run finished; the dashboard has stopped');
    else setBanner('unreachable', 'dashboard unreachable — retrying (the run goes on without it)');
    // EventSource retries by itself (retry: 1000); when the server refuses, check why
    if (source.readyState === EventSource.CLOSED) setTimeout(checkAccess, 1000);
  };
}
async function reload() {
  live = false;
  let r;
  try { r = await fetch(api('/api/state'), { cache: 'no-store' }); } catch (e) { return; }
  if (r.status === 401 || r.status === 403) { askToken(r.status); return; }
  if (!r.ok) return;
  const s = await r.json();
  applyState(s);
  for (const [seq, u] of buffered) if (seq > s.seq) applyUpdate(u);
  buffered = [];
  live = true;
}
async function checkAccess() {
  try {
    const r = await fetch(api('/api/state'), { cache: 'no-store' });
    if (r.status === 401 || r.status === 403) { askToken(r.status); return; }
  } catch (e) { /* still unreachable */ }
  connect();
}
function askToken(status) {
  if (source) source.close();
  $('token-form').hidden = false;
  $('token-error').textContent = status === 403 && token() ? 'wrong token' : '';
  setBanner('waiting', 'needs the token');
}
$('token-form').addEventListener('submit', (ev) => {
  ev.preventDefault();
  sessionStorage.setItem('demlab-token', $('token-input').value.trim());
  $('token-form').hidden = true;
  connect();
});

// ---- drawing: only the panels whose data changed, at most 4 times a second (a browser left open on
// a run must cost the machine little: the solver may be sharing it)
const kDrawEveryMs = 250;
const stale = new Set();
let scheduled = false, lastDraw = 0;
function dirty(...panels) {
  for (const p of (panels.length ? panels : ['status', 'curve', 'hold', 'network', 'chainstats'])) stale.add(p);
  if (scheduled) return;
  scheduled = true;
  setTimeout(() => requestAnimationFrame(() => { scheduled = false; lastDraw = Date.now(); draw(); }),
             Math.max(0, lastDraw + kDrawEveryMs - Date.now()));
}
function draw() {
  const todo = new Set(stale);
  stale.clear();
  if (todo.has('status')) drawStatus();
  if (todo.has('curve')) drawCurve();
  if (todo.has('hold')) drawHold();
  if (todo.has('network')) drawNetwork();
  if (todo.has('chainstats')) drawChainStats();
  const now = Date.now();
  for (const p of run.pendingShown) run.shown[p.index] = { closed_ms: p.closed_ms, shown_ms: now };
  run.pendingShown = [];
}
function setBanner(state, text) { const b = $('banner'); b.dataset.state = state; b.textContent = text; }
function liveness(el, ageMs, text) {
  if (ageMs === null || ageMs === undefined) { el.textContent = 'not seen'; el.className = 'silent'; return; }
  el.textContent = text || (ageMs < 3000 ? 'alive' : 'silent ' + Math.round(ageMs / 1000) + ' s');
  el.className = ageMs < 3000 ? 'alive' : ageMs < 8000 ? 'silent' : 'dead';
}
function drawStatus() {
  const s = run.status;
  $('run-id').textContent = run.runId ? 'run ' + run.runId : '';
  if (live || s.state) {
    const texts = { waiting: 'waiting for the solver', running: 'running', finished: 'run finished', gone: 'run gone: the solver has gone silent' };
    if (live) setBanner(s.state, texts[s.state] || s.state);
  }
  $('st-step').textContent = s.load_index >= 0 ? (s.load_index + 1) + (s.loads_total ? ' / ' + s.loads_total : '') : (s.phase || '–');
  $('st-load').textContent = s.load_kpa !== undefined ? s.load_kpa.toFixed(3) + ' kPa' : '–';
  $('st-chunk').textContent = s.chunk !== undefined ? s.chunk + ' / ' + s.max_chunks : '–';
  $('st-rate').textContent = s.steps_per_s ? s.steps_per_s.toExponential(2) : '–';
  $('st-eta').textContent = s.eta_s >= 0 && s.state === 'running' ? '≤ ' + Math.round(s.eta_s) + ' s' : '–';
  liveness($('st-solver'), s.solver_age_ms);
  const c = $('st-controller');
  c.textContent = s.controller || '–';
  c.className = s.controller === 'lost' ? 'dead' : s.controller === 'unknown' ? 'silent' : 'alive';
  liveness($('st-analyzer'), s.analyzer_age_ms);
  const v = run.verdict, vd = $('verdict');
  vd.dataset.known = v && v.known && (v.failure || v.complete || v.error) ? 'true' : 'false';
  vd.dataset.failure = v && v.failure ? 'true' : 'false';
  vd.dataset.complete = v && v.complete ? 'true' : 'false';
  if (v && v.failure) vd.textContent = 'Bearing failure between ' + v.load_before_kpa.toFixed(3) + ' and ' + v.load_after_kpa.toFixed(3) +
      ' kPa (settlement ' + v.settlement_mm.toFixed(2) + ' mm)' + (v.complete ? '' : ', the run goes on to confirm it') + ': ' + v.reason;
  else if (v && v.complete) vd.textContent = 'Run complete: no bearing failure detected';
  else if (v && v.error) vd.textContent = 'Run stopped: ' + v.error;
}

// A small SVG plot: axes with ticks, then whatever `body` adds in data coordinates.
function plot(svg, xr, yr, xlabel, ylabel, flipY, body) {
  const W = 520, H = 320, L = 55, R = 12, T = 10, B = 38;
  svg.replaceChildren();
  const el = (name, attrs, text) => {
    const e = document.createElementNS(SVGNS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    svg.appendChild(e);
    return e;
  };
  const pad = (r) => (r[0] === r[1] ? [r[0] - 1, r[1] + 1] : r);
  xr = pad(xr); yr = pad(yr);
  const sx = (x) => L + (x - xr[0]) / (xr[1] - xr[0]) * (W - L - R);
  const sy = (y) => flipY ? T + (y - yr[0]) / (yr[1] - yr[0]) * (H - T - B) : H - B - (y - yr[0]) / (yr[1] - yr[0]) * (H - T - B);
  for (const [r, isX] of [[xr, true], [yr, false]]) {
    const step = niceStep((r[1] - r[0]) / 5);
    for (let v = Math.ceil(r[0] / step) * step; v <= r[1] + 1e-12; v += step) {
      const label = Math.abs(v) < 1e-12 ? '0' : +v.toPrecision(6) + '';
      if (isX) { el('line', { x1: sx(v), x2: sx(v), y1: T, y2: H - B, class: 'grid' }); el('text', { x: sx(v), y: H - B + 14, 'text-anchor': 'middle' }, label); }
      else { el('line', { x1: L, x2: W - R, y1: sy(v), y2: sy(v), class: 'grid' }); el('text', { x: L - 4, y: sy(v) + 4, 'text-anchor': 'end' }, label); }
    }
  }
  el('line', { x1: L, x2: W - R, y1: H - B, y2: H - B, class: 'axis' });
  el('line', { x1: L, x2: L, y1: T, y2: H - B, class: 'axis' });
  el('text', { x: (L + W - R) / 2, y: H - 6, 'text-anchor': 'middle' }, xlabel);
  el('text', { x: 12, y: (T + H - B) / 2, transform: 'rotate(-90 12 ' + (T + H - B) / 2 + ')', 'text-anchor': 'middle' }, ylabel);
  body(el, sx, sy, T, H - B);
}
function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(raw || 1)));
  for (const m of [1, 2, 5, 10]) if (raw <= m * p) return m * p;
  return 10 * p;
}
function range(vals, lo0) {
  let lo = lo0 !== undefined ? lo0 : Infinity, hi = -Infinity;
  for (const v of vals) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  return isFinite(lo) && isFinite(hi) ? [lo, hi] : [0, 1];
}
function polyline(el, pts, cls) {
  if (pts.length) el('polyline', { points: pts.map((p) => p[0].toFixed(1) + ',' + p[1].toFixed(1)).join(' '), class: cls });
}

function drawCurve() {
  const svg = $('curve');
  const pts = [...run.steps.values()].sort((a, b) => a.index - b.index);
  const v = run.verdict;
  const loads = pts.map((p) => p.load_kpa);
  if (v && v.failure) loads.push(v.load_after_kpa);
  plot(svg, range(loads, 0), range(pts.map((p) => p.settlement_mm), 0), 'foundation pressure [kPa]', 'settlement [mm]', true, (el, sx, sy, top, bottom) => {
    if (v && v.failure)
      el('rect', { x: sx(v.load_before_kpa), width: Math.max(2, sx(v.load_after_kpa) - sx(v.load_before_kpa)), y: top, height: bottom - top, class: 'failure', id: 'failure-band' });
    polyline(el, pts.map((p) => [sx(p.load_kpa), sy(p.settlement_mm)]), 'line');
    for (const p of pts)
      el('circle', { cx: sx(p.load_kpa), cy: sy(p.settlement_mm), r: 3.5, class: 'point', 'data-index': p.index, 'data-load': p.load_kpa,
                     'data-settlement': p.settlement_mm, 'data-closed': p.closed });
  });
  svg.dataset.points = pts.length;
  svg.dataset.closed = pts.filter((p) => p.closed).length;
}
function drawHold() {
  const d = run.hold.drops;
  $('hold-label').textContent = run.hold.index >= 0 ? 'load step ' + (run.hold.index + 1) + ', ' + d.length + ' chunks' : '–';
  plot($('hold'), [0, Math.max(1, d.length)], range(d, 0), 'chunk of the hold', 'drop since the hold began [mm]', true, (el, sx, sy) => {
    polyline(el, d.map((y, k) => [sx(k + 1), sy(y)]), 'line');
    for (let k = 0; k < d.length; ++k) el('circle', { cx: sx(k + 1), cy: sy(d[k]), r: 2, class: 'point' });
  });
  $('hold').dataset.chunks = d.length;
}
function drawChainStats() {
  const cs = [...run.chainStats.values()].sort((a, b) => a.load_index - b.load_index);
  const maxChains = Math.max(1, ...cs.map((c) => c.chains));
  plot($('chainstats'), range(cs.map((c) => c.load_kpa), 0), [0, maxChains], 'foundation pressure [kPa]', 'chains (blue), load share × max (orange)', false, (el, sx, sy) => {
    polyline(el, cs.map((c) => [sx(c.load_kpa), sy(c.chains)]), 'line');
    polyline(el, cs.map((c) => [sx(c.load_kpa), sy(c.load_share * maxChains)]), 'line2');
    for (const c of cs) el('circle', { cx: sx(c.load_kpa), cy: sy(c.chains), r: 2.5, class: 'point', 'data-load-index': c.load_index, 'data-chains': c.chains });
  });
  $('chainstats').dataset.reports = cs.length;
}

// ---- the force-chain network: particles (x-z plane) and chains through their centres
const view = { scale: 1, dx: 0, dy: 0, ox: 0, oz: 0 };
function drawNetwork() {
  const cv = $('network'), g = cv.getContext('2d'), f = run.frame;
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.clearRect(0, 0, cv.width, cv.height);
  if (!f || !f.x_mm) return;
  let zmax = 0;
  for (const z of f.z_mm) zmax = Math.max(zmax, z);
  zmax = Math.max(zmax, f.foundation.z_mm + 12);
  const fit = Math.min(cv.width / f.box_width_mm, cv.height / zmax) * 0.95;
  const s = fit * view.scale;
  view.ox = (cv.width - f.box_width_mm * fit) / 2;
  view.oz = cv.height - 4;
  const X = (x) => view.ox + x * s + view.dx;
  const Z = (z) => view.oz - z * s + view.dy;
  g.fillStyle = '#d9d9d9';
  for (let k = 0; k < f.x_mm.length; ++k) { g.beginPath(); g.arc(X(f.x_mm[k]), Z(f.z_mm[k]), Math.max(0.5, f.r_mm[k] * s * 0.9), 0, 2 * Math.PI); g.fill(); }
  const fd = f.foundation;
  g.fillStyle = '#555';
  g.fillRect(X(fd.x_mm - fd.width_mm / 2), Z(fd.z_mm + 10), fd.width_mm * s, 10 * s);
  g.strokeStyle = '#888'; g.lineWidth = 1;
  g.strokeRect(X(0), Z(zmax), f.box_width_mm * s, zmax * s);
  let chains = 0;
  const n = run.network;
  if (n && n.offsets.length > 1) {
    const at = new Map();
    for (let k = 0; k < f.id.length; ++k) at.set(f.id[k], k);
    g.strokeStyle = '#c2261a'; g.lineWidth = Math.max(1, 1.5 * view.scale);
    for (let c = 0; c + 1 < n.offsets.length; ++c) {
      g.beginPath();
      let started = false;
      for (let q = n.offsets[c]; q < n.offsets[c + 1]; ++q) {
        const k = at.get(n.ids[q]);
        if (k === undefined) continue;
        if (!started) { g.moveTo(X(f.x_mm[k]), Z(f.z_mm[k])); started = true; } else g.lineTo(X(f.x_mm[k]), Z(f.z_mm[k]));
      }
      g.stroke();
      chains += started ? 1 : 0;
    }
  }
  cv.dataset.frame = f.frame_id;
  cv.dataset.chains = chains;
  $('net-label').textContent = 'frame ' + f.frame_id + (f.load_index >= 0 ? ' at load step ' + (f.load_index + 1) : '') + ', ' + f.x_mm.length + ' particles, ' + chains + ' chains';
}
(function panZoom() {
  const cv = $('network');
  let drag = null;
  cv.addEventListener('mousedown', (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener('mouseup', () => { drag = null; });
  window.addEventListener('mousemove', (e) => {
    if (!drag) return;
    const k = cv.width / cv.clientWidth;
    view.dx += (e.clientX - drag[0]) * k; view.dy += (e.clientY - drag[1]) * k;
    drag = [e.clientX, e.clientY];
    drawNetwork();
  });
  cv.addEventListener('wheel', (e) => {
    e.preventDefault();
    const f = Math.exp(-e.deltaY * 0.001), r = cv.getBoundingClientRect(), k = cv.width / cv.clientWidth;
    const mx = (e.clientX - r.left) * k, my = (e.clientY - r.top) * k;
    // zoom about the pointer: the point under it stays there
    view.dx = mx - view.ox - (mx - view.ox - view.dx) * f;
    view.dy = my - view.oz + (view.oz + view.dy - my) * f;
    view.scale *= f;
    drawNetwork();
  }, { passive: false });
  cv.addEventListener('dblclick', () => { view.scale = 1; view.dx = 0; view.dy = 0; drawNetwork(); });
})();

window.demlabDashboard = run;   // for the browser tests and the latency measurement
connect();
