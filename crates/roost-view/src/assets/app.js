// roost view: the page. Receives binary frames (layout in roost-view's
// frame.rs) over one WebSocket, draws the arena on a canvas, keeps the Phi
// chart (one line per kind of site), and sends JSON commands. No libraries:
// everything it needs is here.
'use strict';

const COLOURS = { state: ['#3b82f6', '#f59e0b', '#a855f7'], informed: '#ef4444', driven: '#22d3ee',
  heading: '#ffffff', selected: '#fde047', floor: '#808080', wall: '#4b5563', bg: '#1e2228', light: '#facc15' };
// Frame layout version 2: a 44-byte fixed header, then one f32 Phi per kind.
const FLAG_INFORMED = 4, FLAG_DRIVEN = 8, FRAME_VERSION = 2, FIXED_HEADER = 44, HISTORY_MAX = 4000;
// Chart lines of kinds other than black and white: their floor greys would
// vanish against the chart's grey, so each gets a hue.
const KIND_HUES = ['#dc2626', '#2563eb', '#16a34a', '#9333ea', '#ea580c', '#0891b2', '#be185d', '#65a30d'];

const $ = (id) => document.getElementById(id);
const arena = $('arena'), ctx = arena.getContext('2d', { alpha: false });
const chart = $('chart'), cctx = chart.getContext('2d');

const S = {
  ws: null, scenario: null, frame: null, series: null,
  history: { t: [], phi: [] },
  view: { zoom: 1, panX: 0, panY: 0 },
  drag: null, pendingPlace: null, needsDraw: true,
  errors: [], framesReceived: 0, lastBytes: 0,
  perf: { t0: performance.now(), frames: 0, tick0: 0, draws: 0, text: '' },
};

// ---------- connection ----------
function connect() {
  const ws = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => { $('status').textContent = 'connected'; };
  ws.onclose = (e) => { $('status').textContent = `disconnected${e.reason ? ': ' + e.reason : ''} (reload to reconnect)`; };
  ws.onmessage = (e) => {
    if (typeof e.data === 'string') onText(JSON.parse(e.data));
    else onFrame(e.data);
  };
  S.ws = ws;
}

function send(obj) {
  if (S.ws && S.ws.readyState === WebSocket.OPEN) S.ws.send(JSON.stringify(obj));
}

function onText(msg) {
  if (msg.type === 'scenario') {
    S.scenario = msg;
    S.series = null;
    S.history = { t: [], phi: (msg.kinds || []).map(() => []) };
    const replay = msg.mode === 'replay';
    $('mode').textContent = replay ? `replay of seed ${msg.seed}` : 'live';
    $('replay-controls').hidden = !replay;
    for (const id of ['arena-pick', 'robots', 'informed', 'profile', 'reset']) $(id).disabled = replay;
    if (msg.arena) $('arena-pick').value = String(msg.arena);
    $('robots').value = msg.robots;
    $('robots').max = msg.max_robots;
    $('informed').value = msg.informed;
    // Informed groups beyond the paper's ρ_I: named beside the slider, which
    // sets only the paper's informed robots.
    const others = (msg.groups || []).filter(g => g.name !== 'informed');
    $('informed-out').textContent = Number(msg.informed).toFixed(2) +
      others.map(g => ` + ${g.name} ${g.count}`).join('');
    $('informed-out').title = others.length
      ? `the slider sets ρ_I; the scenario's groups (${others.map(g => `${g.name}: ${g.count} robots, resting on ${g.accepts.join(', ')}`).join('; ')}) stay as they are; ${msg.informed_total} informed robots in all`
      : '';
    $('profile').value = msg.profile;
    $('speed').value = String(msg.speed);
    $('slider').max = Math.max(0, msg.frames - 1);
    $('seed').textContent = msg.seed;
    $('n').textContent = msg.robots;
    $('arena-name').textContent = msg.arena ? ['I', 'II', 'III'][msg.arena - 1] : 'custom';
    $('profile-name').textContent = msg.profile;
    kindsLegend(msg.kinds || []);
    phiReadout(msg.kinds || []);
    S.needsDraw = true;
  } else if (msg.type === 'series') {
    S.series = { t: msg.ticks, phi: msg.phi };
  } else if (msg.type === 'error') {
    S.errors.push(msg.message);
    $('error').textContent = msg.message;
    clearTimeout(S.errorTimer);
    S.errorTimer = setTimeout(() => { $('error').textContent = ''; }, 6000);
  }
}

function onFrame(buf) {
  const dv = new DataView(buf);
  if (buf.byteLength < FIXED_HEADER || dv.getUint8(0) !== 1 || dv.getUint8(1) !== FRAME_VERSION) return;
  const n = dv.getUint32(4, true), kinds = dv.getUint32(40, true), header = FIXED_HEADER + 4 * kinds;
  if (buf.byteLength !== header + 6 * n) return;
  const f = {
    playing: (dv.getUint16(2, true) & 1) !== 0,
    replay: (dv.getUint16(2, true) & 2) !== 0,
    n,
    tick: dv.getUint32(8, true) + dv.getUint32(12, true) * 4294967296,
    scale: dv.getFloat32(16, true),
    phi: Array.from(new Float32Array(buf, FIXED_HEADER, kinds)),
    selected: dv.getInt32(28, true),
    index: dv.getUint32(32, true),
    frames: dv.getUint32(36, true),
    xs: new Int16Array(buf, header, n),
    ys: new Int16Array(buf, header + 2 * n, n),
    hd: new Uint8Array(buf, header + 4 * n, n),
    fl: new Uint8Array(buf, header + 5 * n, n),
  };
  let informed = 0;
  for (let i = 0; i < n; i++) if (f.fl[i] & FLAG_INFORMED) informed++;
  f.informed = informed;
  S.frame = f;
  S.framesReceived++;
  S.lastBytes = buf.byteLength;
  S.perf.frames++;
  if (!f.replay) {
    const h = S.history, last = h.t.length ? h.t[h.t.length - 1] : -1;
    if (f.tick > last && h.phi.length === f.phi.length) {
      h.t.push(f.tick);
      f.phi.forEach((p, k) => h.phi[k].push(p));
      if (h.t.length > HISTORY_MAX) {
        // Halve the resolution rather than forget the start of the run.
        const keep = (_, i, a) => i % 2 === 0 || i === a.length - 1;
        h.t = h.t.filter(keep);
        h.phi = h.phi.map((ys) => ys.filter(keep));
      }
    } else if (f.tick < last || h.phi.length !== f.phi.length) {
      S.history = { t: [f.tick], phi: f.phi.map((p) => [p]) };
    }
  } else if (document.activeElement !== $('slider')) {
    $('slider').value = f.index;
  }
  updateReadout();
  S.needsDraw = true;
}

function updateReadout() {
  const f = S.frame;
  $('tick').textContent = f.tick;
  $('time').textContent = (f.tick / 10).toFixed(1);
  $('informed-count').textContent = f.informed;
  f.phi.forEach((p, k) => { const el = $(`phi-${k}`); if (el) el.textContent = p.toFixed(2); });
  $('play').textContent = f.playing ? 'Pause' : 'Play';
  const sel = f.selected;
  $('toggle-informed').disabled = sel < 0 || f.replay;
  $('release').disabled = sel < 0 || f.replay;
  if (sel >= 0 && sel < f.n) {
    const r = robot(sel);
    $('selected-text').textContent = `robot ${sel}: (${r.x.toFixed(2)}, ${r.y.toFixed(2)}) m, ` +
      `${['random walk', 'stay', 'leave'][r.state]}${r.informed ? ', informed' : ''}${r.driven ? ', tele-operated' : ''}`;
  } else {
    $('selected-text').textContent = 'No robot selected.';
  }
  const now = performance.now(), dt = (now - S.perf.t0) / 1000;
  if (dt >= 1) {
    const tps = (f.tick - S.perf.tick0) / dt;
    S.perf.text = `${(S.perf.frames / dt).toFixed(0)} frames/s received · ${(S.perf.draws / dt).toFixed(0)} draws/s · ` +
      `${Math.max(0, tps).toFixed(0)} ticks/s · ${(S.lastBytes / 1024).toFixed(1)} KiB/frame · ` +
      `draw ${(S.perf.drawMs || 0).toFixed(1)} ms`;
    S.perf.t0 = now; S.perf.frames = 0; S.perf.draws = 0; S.perf.tick0 = f.tick;
    $('perf').textContent = S.perf.text;
  }
}

function robot(i) {
  const f = S.frame;
  return { x: f.xs[i] * f.scale, y: f.ys[i] * f.scale, heading: f.hd[i] * Math.PI / 128,
    state: f.fl[i] & 3, informed: (f.fl[i] & FLAG_INFORMED) !== 0, driven: (f.fl[i] & FLAG_DRIVEN) !== 0 };
}

// ---------- view transform: metres <-> CSS pixels of the canvas ----------
function size() { return { w: arena.clientWidth, h: arena.clientHeight }; }
function pxPerMetre() {
  const { w, h } = size();
  const r = S.scenario ? S.scenario.radius : 1;
  return (Math.min(w, h) / 2 - 8) / (r * 1.02) * S.view.zoom;
}
function toCanvas(x, y) {
  const { w, h } = size(), k = pxPerMetre();
  return [w / 2 + S.view.panX + x * k, h / 2 + S.view.panY - y * k];
}
function toWorld(px, py) {
  const { w, h } = size(), k = pxPerMetre();
  return [(px - w / 2 - S.view.panX) / k, -(py - h / 2 - S.view.panY) / k];
}

// ---------- drawing ----------
function resize() {
  const dpr = window.devicePixelRatio || 1;
  for (const c of [arena, chart]) {
    const w = Math.round(c.clientWidth * dpr), h = Math.round(c.clientHeight * dpr);
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
  }
  S.needsDraw = true;
}

function draw() {
  const dpr = window.devicePixelRatio || 1, { w, h } = size();
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = COLOURS.bg;
  ctx.fillRect(0, 0, w, h);
  const sc = S.scenario, f = S.frame;
  if (!sc) return;
  const k = pxPerMetre();
  const [cx, cy] = toCanvas(0, 0);
  ctx.beginPath(); ctx.arc(cx, cy, sc.radius * k, 0, 2 * Math.PI);
  ctx.fillStyle = COLOURS.floor; ctx.fill();
  if (sc.walls !== false) {
    ctx.lineWidth = Math.max(2, 0.08 * k); ctx.strokeStyle = COLOURS.wall; ctx.stroke();
  }
  // Lights: a yellow disc, its reach as a ring.
  for (const l of sc.lights || []) {
    const [lx, ly] = toCanvas(l.x, l.y);
    ctx.beginPath(); ctx.arc(lx, ly, l.reach * k, 0, 2 * Math.PI);
    ctx.lineWidth = 1; ctx.strokeStyle = COLOURS.light; ctx.stroke();
    ctx.beginPath(); ctx.arc(lx, ly, Math.max(4, 0.12 * k), 0, 2 * Math.PI);
    ctx.fillStyle = COLOURS.light; ctx.fill();
  }
  for (const s of sc.sites) {
    const [sx, sy] = toCanvas(s.x, s.y);
    ctx.beginPath(); ctx.arc(sx, sy, s.radius * k, 0, 2 * Math.PI);
    ctx.fillStyle = readingGrey(s.reading === undefined ? (s.colour === 'black' ? 0 : 1) : s.reading); ctx.fill();
  }
  if (!f || f.n !== sc.robots) return;
  const n = f.n, r = sc.body_radius * k, q = f.scale * k, ox = cx, oy = cy;
  const px = new Float32Array(n), py = new Float32Array(n), vis = new Uint8Array(n);
  for (let i = 0; i < n; i++) {
    const x = ox + f.xs[i] * q, y = oy - f.ys[i] * q;
    px[i] = x; py[i] = y;
    vis[i] = x > -r * 3 && y > -r * 3 && x < w + r * 3 && y < h + r * 3 ? 1 : 0;
  }
  // One path per colour: a few thousand fill calls would dominate the frame.
  const small = r < 1.5;
  for (let s = 0; s < 3; s++) {
    ctx.beginPath();
    for (let i = 0; i < n; i++) {
      if (!vis[i] || (f.fl[i] & 3) !== s) continue;
      if (small) ctx.rect(px[i] - 1, py[i] - 1, 2, 2);
      else { ctx.moveTo(px[i] + r, py[i]); ctx.arc(px[i], py[i], r, 0, 2 * Math.PI); }
    }
    ctx.fillStyle = COLOURS.state[s]; ctx.fill();
  }
  const ringW = Math.max(1, r * 0.3);
  for (const [flag, colour, dash] of [[FLAG_INFORMED, COLOURS.informed, false], [FLAG_DRIVEN, COLOURS.driven, true]]) {
    ctx.beginPath();
    let any = false;
    const rr = (small ? 1.5 : r) + ringW * (dash ? 1.8 : 0.6);
    for (let i = 0; i < n; i++) {
      if (!vis[i] || !(f.fl[i] & flag)) continue;
      ctx.moveTo(px[i] + rr, py[i]); ctx.arc(px[i], py[i], rr, 0, 2 * Math.PI); any = true;
    }
    if (any) {
      ctx.lineWidth = ringW; ctx.strokeStyle = colour;
      ctx.setLineDash(dash ? [3, 2] : []); ctx.stroke(); ctx.setLineDash([]);
    }
  }
  if (r >= 2) {
    ctx.beginPath();
    for (let i = 0; i < n; i++) {
      if (!vis[i]) continue;
      const a = f.hd[i] * Math.PI / 128;
      ctx.moveTo(px[i], py[i]); ctx.lineTo(px[i] + Math.cos(a) * r, py[i] - Math.sin(a) * r);
    }
    ctx.lineWidth = Math.max(1, r * 0.22); ctx.strokeStyle = COLOURS.heading; ctx.stroke();
  }
  if (f.selected >= 0 && f.selected < n) {
    const i = f.selected, rs = Math.max(r, 3) + 5;
    ctx.beginPath(); ctx.arc(px[i], py[i], rs, 0, 2 * Math.PI);
    ctx.lineWidth = 2; ctx.strokeStyle = COLOURS.selected; ctx.stroke();
  }
  S.perf.draws++;
}

function drawChart() {
  const dpr = window.devicePixelRatio || 1, w = chart.clientWidth, h = chart.clientHeight;
  cctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  cctx.fillStyle = '#9ca3af'; cctx.fillRect(0, 0, w, h);
  const L = 30, R = 8, T = 8, B = 20, pw = w - L - R, ph = h - T - B;
  const data = S.series || S.history;
  const tmax = Math.max(10, S.series ? data.t[data.t.length - 1] || 10 : (data.t[data.t.length - 1] || 10));
  cctx.strokeStyle = '#6b7280'; cctx.lineWidth = 1; cctx.fillStyle = '#111827';
  cctx.font = '11px sans-serif'; cctx.textAlign = 'right'; cctx.textBaseline = 'middle';
  for (const v of [0, 0.25, 0.5, 0.75, 1]) {
    const y = T + ph * (1 - v);
    cctx.beginPath(); cctx.moveTo(L, y); cctx.lineTo(L + pw, y); cctx.stroke();
    cctx.fillText(v.toFixed(2), L - 3, y);
  }
  cctx.textAlign = 'left'; cctx.textBaseline = 'alphabetic';
  cctx.fillText('0 s', L, h - 5);
  cctx.textAlign = 'right';
  cctx.fillText(`${(tmax / 10).toFixed(0)} s`, L + pw, h - 5);
  cctx.textAlign = 'center';
  const kinds = S.scenario && S.scenario.kinds ? S.scenario.kinds : [];
  cctx.fillText(kinds.length > 3 ? 'Φ per kind (legend below)' : kinds.map((k) => `Φ ${k.name}`).join('  '), L + pw / 2, h - 5);
  const line = (ys, colour) => {
    if (!ys) return;
    cctx.beginPath();
    for (let i = 0; i < data.t.length; i++) {
      const x = L + pw * data.t[i] / tmax, y = T + ph * (1 - ys[i]);
      if (i === 0) cctx.moveTo(x, y); else cctx.lineTo(x, y);
    }
    cctx.strokeStyle = colour; cctx.lineWidth = 1.6; cctx.stroke();
  };
  // Darkest last, so black stays on top as in the paper's figures.
  const order = kinds.map((k, i) => i).sort((a, b) => kinds[b].reading - kinds[a].reading);
  for (const k of order) line(data.phi[k], kindLineColour(kinds[k], k));
  if (S.frame) {
    const x = L + pw * Math.min(1, S.frame.tick / tmax);
    cctx.beginPath(); cctx.moveTo(x, T); cctx.lineTo(x, T + ph);
    cctx.strokeStyle = '#b91c1c'; cctx.lineWidth = 1; cctx.stroke();
  }
}

function loop() {
  if (S.needsDraw) {
    S.needsDraw = false;
    const t0 = performance.now();
    draw();
    drawChart();
    // Smoothed cost of one redraw, for the perf readout and tests.
    S.perf.drawMs = 0.9 * (S.perf.drawMs || 0) + 0.1 * (performance.now() - t0);
  }
  if (S.pendingPlace) {
    send(S.pendingPlace);
    S.pendingPlace = null;
  }
  requestAnimationFrame(loop);
}

// ---------- pointer: select, drag robots, pan, zoom ----------
function eventPos(e) {
  const b = arena.getBoundingClientRect();
  return [e.clientX - b.left, e.clientY - b.top];
}

function pick(px, py) {
  const f = S.frame, sc = S.scenario;
  if (!f || !sc) return -1;
  const [x, y] = toWorld(px, py);
  const reach = Math.max(sc.body_radius * 1.3, 6 / pxPerMetre());
  let best = -1, bestD = reach * reach;
  for (let i = 0; i < f.n; i++) {
    const dx = f.xs[i] * f.scale - x, dy = f.ys[i] * f.scale - y, d = dx * dx + dy * dy;
    if (d < bestD) { bestD = d; best = i; }
  }
  return best;
}

arena.addEventListener('pointerdown', (e) => {
  arena.focus();
  const [px, py] = eventPos(e);
  const i = pick(px, py);
  arena.setPointerCapture(e.pointerId);
  if (i >= 0) {
    send({ type: 'select', robot: i });
    S.drag = { robot: i, replay: S.frame.replay };
  } else {
    S.drag = { pan: true, x0: e.clientX, y0: e.clientY, panX: S.view.panX, panY: S.view.panY };
  }
});
arena.addEventListener('pointermove', (e) => {
  const d = S.drag;
  if (!d) return;
  if (d.pan) {
    S.view.panX = d.panX + e.clientX - d.x0;
    S.view.panY = d.panY + e.clientY - d.y0;
    S.needsDraw = true;
  } else if (!d.replay) {
    const [x, y] = toWorld(...eventPos(e));
    // At most one place per animation frame.
    S.pendingPlace = { type: 'place', robot: d.robot, x, y };
  }
});
const endDrag = () => {
  if (S.pendingPlace) { send(S.pendingPlace); S.pendingPlace = null; }
  S.drag = null;
};
arena.addEventListener('pointerup', endDrag);
arena.addEventListener('pointercancel', endDrag);
arena.addEventListener('wheel', (e) => {
  e.preventDefault();
  const [px, py] = eventPos(e);
  const [wx, wy] = toWorld(px, py);
  S.view.zoom = Math.min(400, Math.max(0.5, S.view.zoom * Math.exp(-e.deltaY * 0.0015)));
  // Keep the point under the cursor where it is.
  const [nx, ny] = toCanvas(wx, wy);
  S.view.panX += px - nx; S.view.panY += py - ny;
  S.needsDraw = true;
}, { passive: false });
arena.addEventListener('dblclick', () => { S.view = { zoom: 1, panX: 0, panY: 0 }; S.needsDraw = true; });

// ---------- keyboard: drive the selected robot ----------
const DRIVE_KEYS = { ArrowUp: 'forward', ArrowLeft: 'left', ArrowRight: 'right', ArrowDown: 'still' };
function selected() { return S.frame && S.frame.selected >= 0 && !S.frame.replay ? S.frame.selected : -1; }
function toggleInformed() {
  const i = selected();
  if (i >= 0) send({ type: 'informed', robot: i, value: !robot(i).informed });
}
function release() {
  const i = selected();
  if (i >= 0) { send({ type: 'release', robot: i }); send({ type: 'select', robot: null }); }
}
window.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
  const i = selected();
  if (DRIVE_KEYS[e.key] && i >= 0) {
    e.preventDefault();
    if (!e.repeat) send({ type: 'drive', robot: i, motion: DRIVE_KEYS[e.key] });
  } else if (e.key === 'i' || e.key === 'I') toggleInformed();
  else if (e.key === 'Escape') release();
  else if (e.key === ' ') { e.preventDefault(); $('play').click(); }
});
window.addEventListener('keyup', (e) => {
  const i = selected();
  if (DRIVE_KEYS[e.key] && i >= 0) send({ type: 'drive', robot: i, motion: 'still' });
});

// ---------- controls ----------
$('play').addEventListener('click', () => send({ type: S.frame && S.frame.playing ? 'pause' : 'play' }));
$('step').addEventListener('click', () => send({ type: 'step' }));
$('speed').addEventListener('change', () => send({ type: 'speed', ticks_per_second: Number($('speed').value) }));
$('reset').addEventListener('click', () => send({ type: 'reset', seed: Math.floor(Math.random() * 2 ** 32) }));
$('toggle-informed').addEventListener('click', toggleInformed);
$('release').addEventListener('click', release);
$('informed').addEventListener('input', () => { $('informed-out').textContent = Number($('informed').value).toFixed(2); });
function configure() {
  const robots = Math.round(Number($('robots').value));
  const max = S.scenario ? S.scenario.max_robots : 20000;
  if (!(robots >= 1 && robots <= max)) {
    onText({ type: 'error', message: `N = ${$('robots').value}: the viewer simulates 1 to ${max} robots` });
    return;
  }
  send({ type: 'configure', arena: Number($('arena-pick').value), robots,
    informed: Number($('informed').value), profile: $('profile').value });
}
for (const id of ['arena-pick', 'robots', 'informed', 'profile']) $(id).addEventListener('change', configure);
$('slider').addEventListener('input', () => send({ type: 'seek', frame: Number($('slider').value) }));

// ---------- debug hook for tests and the console ----------
window.__roost = {
  get connected() { return !!S.ws && S.ws.readyState === WebSocket.OPEN; },
  get tick() { return S.frame ? S.frame.tick : -1; },
  get robots() { return S.frame ? S.frame.n : 0; },
  get informedCount() { return S.frame ? S.frame.informed : -1; },
  get playing() { return !!(S.frame && S.frame.playing); },
  get selected() { return S.frame ? S.frame.selected : -1; },
  get scenario() { return S.scenario; },
  get phi() { return S.frame ? S.frame.phi.slice() : []; },
  get chartLines() { return (S.series || S.history).phi.length; },
  get framesReceived() { return S.framesReceived; },
  get frameBytes() { return S.lastBytes; },
  get perf() { return S.perf.text; },
  get draws() { return S.perf.draws; },
  get drawMs() { return S.perf.drawMs || 0; },
  errors: S.errors,
  view: () => ({ ...S.view }),
  robot: (i) => (S.frame && i >= 0 && i < S.frame.n ? robot(i) : null),
  // Page coordinates (for mouse events) of a point in metres.
  toClient: (x, y) => {
    const b = arena.getBoundingClientRect(), [px, py] = toCanvas(x, y);
    return { x: b.left + px, y: b.top + py };
  },
  send,
};

new ResizeObserver(resize).observe(arena);
new ResizeObserver(resize).observe(chart);
resize();
connect();
requestAnimationFrame(loop);

// A kind's ground reading as the grey it is drawn in (0 black, 1 white).
function readingGrey(r) {
  const v = Math.round(255 * Math.min(1, Math.max(0, r)));
  return `rgb(${v},${v},${v})`;
}

// The colour of kind k's line in the chart: black and white as the paper
// draws them, any other kind a hue of its own.
function kindLineColour(kind, k) {
  if (kind.name === 'black') return '#000000';
  if (kind.name === 'white') return '#ffffff';
  return KIND_HUES[k % KIND_HUES.length];
}

// The arena's kinds of site: a swatch in the reading's grey (the floor) and
// a bar in the chart line's colour.
function kindsLegend(kinds) {
  const el = $('kinds-legend');
  if (!el) return;
  el.textContent = '';
  if (kinds.length === 0) return;
  el.append('sites:');
  kinds.forEach((k, i) => {
    const sw = document.createElement('span');
    sw.className = 'swatch';
    sw.style.background = readingGrey(k.reading);
    const bar = document.createElement('span');
    bar.className = 'line-key';
    bar.style.background = kindLineColour(k, i);
    el.append(sw, `${k.name} (${k.reading})`, bar);
  });
}

// One "Φ kind value" entry per kind in the readout, updated per frame.
function phiReadout(kinds) {
  const el = $('phi-readout');
  el.textContent = '';
  kinds.forEach((k, i) => {
    const sw = document.createElement('span');
    sw.className = 'swatch';
    sw.style.background = readingGrey(k.reading);
    const v = document.createElement('b');
    v.id = `phi-${i}`;
    v.textContent = '0.00';
    el.append(sw, `Φ ${k.name} `, v, ' ');
  });
}
