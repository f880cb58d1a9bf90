// robosoc match analysis: replay simulator, raw-data viewer, statistics and charts
// (spec system.md §2.4–2.7). Plain JavaScript, no build step; the server is the robosoc binary.
'use strict';

const CHUNK = 240;            // frames per /api/frames request
const PREDICT_S = 0.5;        // look-ahead of the drawn predictions (s)
const TRAIL_FRAMES = 120;     // frames of trail behind each object
const TEAM_FILL = { blue: '#2f6fdf', yellow: '#f2c811', home: '#2f6fdf', away: '#f2c811' };

const S = {
  meta: null,
  cur: null,          // current frame number (always one that exists)
  step: 1,            // the viewer's "step by" size (spec §2.4 default 1)
  playing: false,
  playT0: 0, playN0: 0, speed: 1,
  source: 'tracked',
  chunks: new Map(),  // `${source}:${index}` -> { frames: Map(n -> frame), complete, pending, at }
  tab: 'replay',
  statsBusy: false,
};

const $ = (id) => document.getElementById(id);

// ---- time and frame arithmetic (pure; exported for the tests) ----

/** Frame shown at wall-clock `now` (ms) when playing from frame n0 at t0 (spec §2.5: frame n at
 *  t0 + (n − n0)·T, skipping frames rather than slowing down). */
function frameAt(n0, t0, now, rate, speed) {
  return n0 + Math.floor(((now - t0) / 1000) * rate * speed + 1e-9);
}

/** mm:ss.cc of a frame number. */
function clockOf(n, rate) {
  const t = n / rate;
  const m = Math.floor(t / 60);
  const s = t - 60 * m;
  return `${String(m).padStart(2, '0')}:${s.toFixed(2).padStart(5, '0')}`;
}

/** A frame number from "1234" or "mm:ss[.s]"; null when neither. */
function parseFrame(text, rate) {
  const t = String(text).trim();
  if (t === '') return null;
  const mm = /^(\d+):(\d+(?:\.\d*)?)$/.exec(t);
  if (mm) {
    const sec = parseFloat(mm[2]);
    if (sec >= 60) return null;
    return Math.round((parseInt(mm[1], 10) * 60 + sec) * rate);
  }
  return /^\d+$/.test(t) ? parseInt(t, 10) : null;
}

/** The existing frame nearest to n (spec §2.4: a seek to a missing frame goes to the nearest). */
function nearest(runs, n) {
  if (!runs.length) return null;
  let best = null, bestD = Infinity;
  for (const [a, b] of runs) {
    const c = Math.min(Math.max(n, a), b);
    const d = Math.abs(c - n);
    if (d < bestD) { best = c; bestD = d; }
    if (a > n) break;
  }
  return best;
}

/** The frame reached by stepping k frames from cur: stops at the first and last frames, and
 *  lands on the next existing frame in the direction of travel when the target is a gap. */
function stepFrom(runs, cur, k) {
  if (!runs.length) return null;
  const first = runs[0][0], last = runs[runs.length - 1][1];
  const t = Math.min(Math.max(cur + k, first), last);
  for (let i = 0; i < runs.length; i++) {
    const [a, b] = runs[i];
    if (t >= a && t <= b) return t;
    if (t < a) return k >= 0 ? a : runs[i - 1][1];
  }
  return last;
}

/** Wraps degrees into (−180, 180]. */
function wrapDeg(d) {
  let x = ((d + 180) % 360 + 360) % 360 - 180;
  return x === -180 ? 180 : x;
}

window.robosoc = { S, frameAt, clockOf, parseFrame, nearest, stepFrom, wrapDeg, goTo, stepBy };

// ---- data ----

async function getJSON(url) {
  const r = await fetch(url);
  const body = await r.json().catch(() => ({ error: `${r.status} ${r.statusText}` }));
  if (!r.ok) throw new Error(body.error || `${r.status}`);
  return body;
}

function chunkKey(n) { return `${S.source}:${Math.floor(n / CHUNK)}`; }

/** The frame record if loaded; otherwise starts loading its chunk and returns null. */
function frame(n) {
  const key = chunkKey(n);
  let c = S.chunks.get(key);
  const stale = c && !c.complete && !c.pending && performance.now() - c.at > 150;
  if (!c || stale) {
    c = c || { frames: new Map(), complete: false, pending: false, at: 0 };
    S.chunks.set(key, c);
    loadChunk(key, Math.floor(n / CHUNK) * CHUNK, c);
  }
  return c.frames.get(n) || null;
}

async function loadChunk(key, from, c) {
  if (c.pending) return;
  c.pending = true;
  const source = S.source;
  try {
    const d = await getJSON(`/api/frames?from=${from}&to=${from + CHUNK}&source=${source}`);
    for (const f of d.frames) c.frames.set(f.n, f);
    // A chunk is final once the match has frames beyond it (or is over).
    c.complete = S.meta.finished || S.meta.last >= from + CHUNK;
  } catch (e) {
    $('status').textContent = `cannot load frames: ${e.message}`;
  } finally {
    c.pending = false;
    c.at = performance.now();
    if (source === S.source) render();
  }
}

async function loadMeta() {
  const m = await getJSON('/api/meta');
  const wasLive = S.meta && S.meta.live;
  S.meta = m;
  if (!m.runs.length) return;
  if (S.cur === null) S.cur = m.first;
  if (m.live && $('follow').checked) S.cur = m.last;
  if (wasLive && !m.live) $('status').textContent = 'match over';
}

// ---- navigation ----

function goTo(n, exact) {
  const m = S.meta;
  if (!m || !m.runs.length) return;
  const t = exact ? n : nearest(m.runs, n);
  if (t === null) return;
  S.cur = t;
  render();
}

function stepBy(k) {
  if (!S.meta || S.cur === null) return;
  stopPlay();
  if (S.meta.live) $('follow').checked = false;
  goTo(stepFrom(S.meta.runs, S.cur, k), true);
}

function startPlay() {
  if (!S.meta) return;
  if (S.cur >= S.meta.last && !S.meta.live) S.cur = S.meta.first;
  S.playing = true;
  S.playT0 = performance.now();
  S.playN0 = S.cur;
  $('play').textContent = '■ stop';
  requestAnimationFrame(tick);
}

function stopPlay() {
  S.playing = false;
  $('play').textContent = '▶ play';
}

function tick(now) {
  if (!S.playing) return;
  const m = S.meta;
  const n = frameAt(S.playN0, S.playT0, now, m.frame_rate, S.speed);
  S.lastTick = now;
  if (n >= m.last) {
    goTo(m.last);
    if (!m.live) { stopPlay(); return; }
  } else {
    goTo(n);
  }
  // Keep the next chunk coming before it is needed.
  frame(Math.min(S.cur + Math.ceil(m.frame_rate * S.speed), m.last));
  requestAnimationFrame(tick);
}

// ---- drawing ----

let view = null; // world → canvas transform

function setupView(canvas) {
  const f = S.meta.field;
  const margin = Math.max(f.goal_depth, 0.02) + 0.05 * f.length;
  const w = f.length + 2 * margin, h = f.width + 0.1 * f.width;
  const scale = Math.min(canvas.width / w, canvas.height / h);
  view = {
    scale,
    ox: canvas.width / 2,
    oy: canvas.height / 2,
  };
}

const X = (x) => view.ox + x * view.scale;
const Y = (y) => view.oy - y * view.scale;

function drawField(ctx) {
  const f = S.meta.field;
  const L = f.length / 2, W = f.width / 2, c = f.corner || 0;
  ctx.fillStyle = '#1d5e2a';
  ctx.fillRect(0, 0, ctx.canvas.width, ctx.canvas.height);
  ctx.strokeStyle = '#f4f4f4';
  ctx.lineWidth = Math.max(1, (f.line_width || 0.01) * view.scale);
  // Boundary with the cut corners and the goals.
  const gw = (f.goal_width || 0.4) / 2, gd = f.goal_depth || 0.1;
  ctx.beginPath();
  ctx.moveTo(X(-L + c), Y(W));
  ctx.lineTo(X(L - c), Y(W));
  ctx.lineTo(X(L), Y(W - c));
  ctx.lineTo(X(L), Y(gw));
  ctx.lineTo(X(L + gd), Y(gw));
  ctx.lineTo(X(L + gd), Y(-gw));
  ctx.lineTo(X(L), Y(-gw));
  ctx.lineTo(X(L), Y(-W + c));
  ctx.lineTo(X(L - c), Y(-W));
  ctx.lineTo(X(-L + c), Y(-W));
  ctx.lineTo(X(-L), Y(-W + c));
  ctx.lineTo(X(-L), Y(-gw));
  ctx.lineTo(X(-L - gd), Y(-gw));
  ctx.lineTo(X(-L - gd), Y(gw));
  ctx.lineTo(X(-L), Y(gw));
  ctx.lineTo(X(-L), Y(W - c));
  ctx.closePath();
  ctx.stroke();
  // Halfway line, centre circle, goal and penalty areas.
  ctx.beginPath();
  ctx.moveTo(X(0), Y(W)); ctx.lineTo(X(0), Y(-W));
  ctx.stroke();
  if (f.centre_circle_radius > 0) {
    ctx.beginPath();
    ctx.arc(X(0), Y(0), f.centre_circle_radius * view.scale, 0, 2 * Math.PI);
    ctx.stroke();
  }
  for (const s of [-1, 1]) {
    for (const [d, w] of [[f.goal_area_depth, f.goal_area_width], [f.penalty_area_depth, f.penalty_area_width]]) {
      if (!(d > 0 && w > 0)) continue;
      ctx.strokeRect(Math.min(X(s * L), X(s * (L - d))), Y(w / 2), d * view.scale, w * view.scale);
    }
  }
}

function teamColour(team) {
  const m = S.meta;
  const c = team === 'away' ? m.away_colour : m.home_colour;
  return TEAM_FILL[c] || c || TEAM_FILL[team];
}

/** A readable number colour on the object's jacket. */
function textOn(o) {
  if (!o.valid) return '#333';
  const c = teamColour(o.team);
  return c === TEAM_FILL.blue || /blue/i.test(c) ? '#fff' : '#000';
}

function robotSize(o) {
  const r = S.meta.robots.find((r) => r.team === o.team && r.id === o.id);
  return r ? r.size : 0.075;
}

function drawObject(ctx, o, opts) {
  const x = X(o.x), y = Y(o.y);
  ctx.globalAlpha = o.valid ? 1 : 0.35;
  if (o.key === 'ball') {
    const r = Math.max(3, S.meta.ball_radius * view.scale);
    ctx.fillStyle = o.valid ? '#ff7f0e' : '#999';
    ctx.beginPath(); ctx.arc(x, y, r, 0, 2 * Math.PI); ctx.fill();
  } else if (S.meta.field.length > 20) {
    // People on a football pitch: a disc with the shirt number (no heading in the data).
    const r = 9;
    ctx.fillStyle = o.valid ? teamColour(o.team) : '#bbb';
    ctx.strokeStyle = '#111';
    ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.arc(x, y, r, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    ctx.fillStyle = textOn(o);
    ctx.font = 'bold 10px sans-serif';
    ctx.textAlign = 'center'; ctx.textBaseline = 'middle';
    ctx.fillText(String(o.id), x, y);
  } else {
    const s = Math.max(8, robotSize(o) * view.scale);
    ctx.save();
    ctx.translate(x, y);
    ctx.rotate(-(o.theta || 0));
    ctx.fillStyle = o.valid ? '#202020' : '#888';
    ctx.fillRect(-s / 2, -s / 2, s, s);
    ctx.fillStyle = o.valid ? teamColour(o.team) : '#bbb';
    ctx.fillRect(-s / 2 + s * 0.1, -s / 2 + s * 0.1, s * 0.8, s * 0.8);
    if (o.theta !== null && o.theta !== undefined) {
      ctx.strokeStyle = '#d62728';
      ctx.lineWidth = Math.max(2, s * 0.12);
      ctx.beginPath(); ctx.moveTo(0, 0); ctx.lineTo(s * 0.55, 0); ctx.stroke();
    }
    ctx.restore();
    ctx.fillStyle = textOn(o);
    ctx.font = `bold ${Math.max(10, s * 0.5)}px sans-serif`;
    ctx.textAlign = 'center'; ctx.textBaseline = 'middle';
    ctx.fillText(String(o.id), x, y);
    if (opts.labels && o.state) {
      const parts = o.state.split('/');
      ctx.fillStyle = '#fff';
      ctx.font = '11px sans-serif';
      ctx.fillText(parts.slice(-2).join('/'), x, y - s * 0.9 - 6);
    }
  }
  if (opts.predictions && o.valid && o.vx !== null && o.vx !== undefined) {
    ctx.strokeStyle = '#fff';
    ctx.setLineDash([4, 3]);
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(x, y);
    const px = X(o.x + o.vx * PREDICT_S), py = Y(o.y + o.vy * PREDICT_S);
    ctx.lineTo(px, py);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.beginPath(); ctx.arc(px, py, 3, 0, 2 * Math.PI); ctx.stroke();
  }
  ctx.globalAlpha = 1;
}

function drawTrails(ctx, n) {
  const paths = new Map();
  for (let k = Math.max(S.meta.first, n - TRAIL_FRAMES); k <= n; k++) {
    const f = frame(k);
    if (!f) continue;
    for (const o of f.objects) {
      if (!o.valid) continue;
      if (!paths.has(o.key)) paths.set(o.key, { team: o.team, pts: [] });
      paths.get(o.key).pts.push([X(o.x), Y(o.y)]);
    }
  }
  ctx.lineWidth = 1.5;
  for (const [key, p] of paths) {
    ctx.strokeStyle = key === 'ball' ? '#ffb070' : teamColour(p.team);
    ctx.globalAlpha = 0.7;
    ctx.beginPath();
    p.pts.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
    ctx.stroke();
  }
  ctx.globalAlpha = 1;
}

function drawReplay(f) {
  const canvas = $('field');
  const ctx = canvas.getContext('2d');
  setupView(canvas);
  drawField(ctx);
  if (!f) {
    ctx.fillStyle = '#fff'; ctx.font = '16px sans-serif';
    ctx.textAlign = 'left'; ctx.textBaseline = 'top';
    ctx.fillText('loading…', 20, 20);
    return;
  }
  if ($('trails').checked) drawTrails(ctx, f.n);
  const opts = { labels: $('labels').checked, predictions: $('predictions').checked };
  for (const o of f.objects) drawObject(ctx, o, opts);
}

// ---- raw-data viewer ----

const fmt = (v, d) => (v === null || v === undefined || Number.isNaN(v) ? '–' : Number(v).toFixed(d));
const deg360 = (r) => (r === null || r === undefined ? null : ((r * 180 / Math.PI) % 360 + 360) % 360);

function previousFrame(n) {
  const runs = S.meta.runs;
  if (n <= S.meta.first) return null;
  return stepFrom(runs, n, -1) === n ? null : stepFrom(runs, n, -1);
}

function drawRaw(f) {
  const body = $('raw-table').querySelector('tbody');
  if (!f) { body.innerHTML = '<tr><td colspan="15">loading…</td></tr>'; return; }
  const pn = previousFrame(f.n);
  const p = pn === null ? null : frame(pn);
  $('raw-frame').textContent = f.n;
  $('raw-parity').textContent = f.parity % 2 ? 'odd' : 'even';
  $('raw-prev').textContent = pn === null ? 'none' : pn;
  const rows = [];
  for (const o of f.objects) {
    const q = p ? p.objects.find((x) => x.key === o.key) : null;
    const a = deg360(o.theta), b = q ? deg360(q.theta) : null;
    let w = null;
    if (a !== null && b !== null && q.valid && o.valid) w = wrapDeg(a - b) * S.meta.frame_rate / (f.n - pn);
    const v = o.vx === null || o.vx === undefined ? null : Math.hypot(o.vx, o.vy);
    rows.push(`<tr data-key="${o.key}" class="${o.valid ? '' : 'invalid'}">` +
      `<td>${o.key}</td><td>${o.valid ? 'yes' : 'no'}</td>` +
      `<td data-f="px">${fmt(o.px, 1)}</td><td data-f="py">${fmt(o.py, 1)}</td>` +
      `<td>${fmt(q && q.px, 1)}</td><td>${fmt(q && q.py, 1)}</td>` +
      `<td data-f="x">${fmt(o.x * 100, 2)}</td><td data-f="y">${fmt(o.y * 100, 2)}</td>` +
      `<td>${q ? fmt(q.x * 100, 2) : '–'}</td><td>${q ? fmt(q.y * 100, 2) : '–'}</td>` +
      `<td data-f="angle">${fmt(a, 1)}</td><td>${fmt(b, 1)}</td><td data-f="omega">${fmt(w, 1)}</td>` +
      `<td>${fmt(v, 3)}</td><td class="small">${o.state || ''}</td></tr>`);
  }
  body.innerHTML = rows.join('');
}

function drawBounds() {
  const m = S.meta, f = m.field, cam = m.camera;
  const L = f.length / 2, W = f.width / 2, gw = f.goal_width / 2, gd = f.goal_depth;
  const px = (x, y) => {
    if (!cam) return ['–', '–'];
    const s = cam.focal_px / cam.height_m;
    let u = cam.cx + s * x, v = cam.cy - s * y;
    if (cam.k1) {
      const hd = Math.hypot(cam.cx, cam.cy);
      const dx = u - cam.cx, dy = v - cam.cy;
      const k = 1 + cam.k1 * (dx * dx + dy * dy) / (hd * hd);
      u = cam.cx + dx * k; v = cam.cy + dy * k;
    }
    return [u.toFixed(1), v.toFixed(1)];
  };
  const pts = [
    ['field, top left', -L, W], ['field, top right', L, W],
    ['field, bottom right', L, -W], ['field, bottom left', -L, -W],
    ['left goal, top post', -L, gw], ['left goal, bottom post', -L, -gw], ['left goal, back', -L - gd, 0],
    ['right goal, top post', L, gw], ['right goal, bottom post', L, -gw], ['right goal, back', L + gd, 0],
  ];
  $('bounds-table').querySelector('tbody').innerHTML = pts.map(([n, x, y]) => {
    const [u, v] = px(x, y);
    return `<tr><td>${n}</td><td>${(x * 100).toFixed(1)}</td><td>${(y * 100).toFixed(1)}</td><td>${u}</td><td>${v}</td></tr>`;
  }).join('');
}

// ---- statistics ----

function statsQuery() {
  const rate = S.meta.frame_rate;
  const q = new URLSearchParams();
  const from = parseFrame($('stats-from').value, rate);
  const to = parseFrame($('stats-to').value, rate);
  if ($('stats-from').value.trim() && from === null) throw new Error('from: a frame number or mm:ss');
  if ($('stats-to').value.trim() && to === null) throw new Error('to: a frame number or mm:ss');
  if (from !== null) q.set('from', from);
  if (to !== null) q.set('to', to);
  q.set('source', $('stats-source').value);
  q.set('smoothing', $('stats-smoothing').value);
  if ($('stats-ball').value.trim()) q.set('ball_distance', $('stats-ball').value.trim());
  return q;
}

const mmss = (s) => {
  const t = Math.floor(s + 1e-9);
  return `${String(Math.floor(t / 60)).padStart(2, '0')}:${String(t % 60).padStart(2, '0')}`;
};

async function computeStats() {
  if (S.statsBusy) return;
  S.statsBusy = true;
  $('stats-error').textContent = '';
  try {
    const r = await getJSON(`/api/stats?${statsQuery()}`);
    S.lastStats = r;
    const cell = (f, v, d) => `<td data-f="${f}" data-v="${v}">${d}</td>`;
    $('stats-info').textContent = `frames ${r.from_frame}..${r.to_frame} (${mmss((r.to_frame - r.from_frame) / r.frame_rate)}), positions ${r.source}, smoothing ${r.smoothing}, ${r.preset} thresholds` +
      (S.meta.live ? ' — live: the last 15 frames are provisional (spec §2.2)' : '');
    $('stats-table').querySelector('tbody').innerHTML = r.robots.map((l) =>
      `<tr data-key="${l.team}:${l.id}"><td>${l.team}</td><td>${l.id}</td>` +
      cell('active_s', l.active_s, mmss(l.active_s)) + cell('active_pct', l.active_pct, l.active_pct.toFixed(1)) +
      cell('on_ball_s', l.on_ball_s, mmss(l.on_ball_s)) + cell('on_ball_pct', l.on_ball_pct, l.on_ball_pct.toFixed(1)) +
      cell('distance_m', l.distance_m, l.distance_m.toFixed(2)) +
      cell('linear_work_j', l.linear_work_j, l.linear_work_j.toPrecision(3)) +
      cell('rotational_work_j', l.rotational_work_j, l.rotational_work_j.toPrecision(3)) +
      cell('total_work_j', l.total_work_j, l.total_work_j.toPrecision(3)) +
      cell('max_speed', l.max_speed, l.max_speed.toFixed(2)) + cell('max_speed_frame', l.max_speed_frame, l.max_speed_frame) +
      cell('avg_speed', l.avg_speed, l.avg_speed.toFixed(3)) +
      cell('avg_angular_speed_deg', l.avg_angular_speed_deg, l.avg_angular_speed_deg.toFixed(1)) +
      cell('avg_acceleration', l.avg_acceleration, l.avg_acceleration.toFixed(2)) +
      cell('sprints', l.sprints, l.sprints) + cell('accelerations', l.accelerations, l.accelerations) +
      cell('untracked_s', l.untracked_s, l.untracked_s.toFixed(2)) + '</tr>').join('');
  } catch (e) {
    $('stats-error').textContent = e.message;
  } finally {
    S.statsBusy = false;
  }
  if (S.tab === 'stats' && S.meta.live && $('stats-auto').checked) setTimeout(computeStats, 100);
}

// ---- charts ----

function chartURL() {
  const rate = S.meta.frame_rate;
  const q = new URLSearchParams();
  q.set('chart', $('chart-kind').value);
  q.set('source', $('source').value === 'truth' ? 'truth' : 'tracked');
  q.set('intervals', $('chart-intervals').value);
  if ($('chart-var').value.trim()) q.set('var', $('chart-var').value.trim());
  if ($('chart-vs').value.trim()) q.set('vs', $('chart-vs').value.trim());
  q.set('object', $('chart-object').value.trim() || 'ball');
  q.set('stat', $('chart-stat').value);
  const from = parseFrame($('chart-from').value, rate), to = parseFrame($('chart-to').value, rate);
  if (from !== null) q.set('from', from);
  if (to !== null) q.set('to', to);
  return `/api/chart?${q}`;
}

async function drawChart() {
  $('chart-error').textContent = '';
  const url = chartURL();
  $('chart-link').href = url;
  // Fetch first so an error message can be shown instead of a broken image.
  const r = await fetch(url);
  if (!r.ok) {
    const b = await r.json().catch(() => ({}));
    $('chart-error').textContent = b.error || `${r.status}`;
    return;
  }
  const blob = await r.blob();
  const img = $('chart-img');
  if (img.dataset.url) URL.revokeObjectURL(img.dataset.url);
  img.dataset.url = URL.createObjectURL(blob);
  img.src = img.dataset.url;
}

// ---- page ----

/** The referee's events (kick-offs, goals, free balls, halves) as seek targets. */
function fillEvents() {
  const m = S.meta;
  const sel = $('events');
  const have = sel.options.length - 1;
  for (const e of m.events.slice(have)) {
    const o = document.createElement('option');
    o.value = e.frame;
    o.textContent = `${clockOf(e.frame, m.frame_rate)} ${e.kind.replace('_', ' ')}${e.kind === 'goal' ? ` ${e.score[0]}-${e.score[1]}` : ''}`;
    sel.appendChild(o);
  }
}

/** The newest frame at or before n already in the cache (no loading). */
function latestLoaded(n) {
  for (let k = n; k >= Math.max(S.meta.first, n - 2 * CHUNK); k--) {
    const c = S.chunks.get(chunkKey(k));
    const f = c && c.frames.get(k);
    if (f) return f;
  }
  return null;
}

function render() {
  const m = S.meta;
  if (!m || S.cur === null) return;
  let f = null;
  const LV = window.robosocLive;
  if (m.live && $('follow').checked && LV && LV.L.cur) {
    // Following a live match: the WebSocket stream, interpolated between its last two frames.
    f = LV.interpolated(performance.now());
    S.cur = f.n;
  } else {
    f = frame(S.cur);
  }
  // Following a live match, the newest frame may not have arrived yet: show the newest that
  // has (a fraction of a second behind, like a jitter buffer).
  if (!f && m.live && $('follow').checked) {
    f = latestLoaded(S.cur);
    if (f) S.cur = f.n;
  }
  S.shown = f ? f.n : null;
  $('frame-number').textContent = S.cur;
  $('clock').textContent = `${clockOf(S.cur, m.frame_rate)} / ${clockOf(m.last, m.frame_rate)}`;
  if (f) $('score').textContent = `${m.home_team || 'home'} ${f.score[0]} – ${f.score[1]} ${m.away_team || 'away'}`;
  if (S.tab === 'replay') drawReplay(f);
  if (S.tab === 'raw') drawRaw(f);
}

function setTab(name) {
  S.tab = name;
  document.querySelectorAll('#tabs button').forEach((b) => b.classList.toggle('active', b.dataset.tab === name));
  document.querySelectorAll('.tab').forEach((t) => t.classList.toggle('active', t.id === `tab-${name}`));
  if (name === 'stats' && !S.lastStats) computeStats();
  if (name === 'stats' && S.meta.live && $('stats-auto').checked) computeStats();
  if (name === 'charts' && !$('chart-img').src) drawChart();
  render();
}

function bind() {
  document.querySelectorAll('#tabs button').forEach((b) => b.addEventListener('click', () => setTab(b.dataset.tab)));
  $('first').onclick = () => { stopPlay(); goTo(S.meta.first); };
  $('last').onclick = () => { stopPlay(); goTo(S.meta.last); };
  $('back').onclick = () => stepBy(-S.step);
  $('forward').onclick = () => stepBy(S.step);
  $('play').onclick = () => (S.playing ? stopPlay() : startPlay());
  $('step').onchange = () => {
    const v = parseInt($('step').value, 10);
    S.step = v >= 1 ? v : 1;
    $('step').value = S.step;
  };
  const seek = () => {
    const n = parseFrame($('seek').value, S.meta.frame_rate);
    if (n === null) { $('status').textContent = 'seek: a frame number or mm:ss'; return; }
    $('status').textContent = '';
    stopPlay();
    if (S.meta.live) $('follow').checked = false;
    goTo(n);
  };
  $('go').onclick = seek;
  $('seek').addEventListener('keydown', (e) => { if (e.key === 'Enter') seek(); });
  $('speed').onchange = () => {
    S.speed = parseFloat($('speed').value);
    if (S.playing) { S.playT0 = performance.now(); S.playN0 = S.cur; }
  };
  $('source').onchange = () => { S.source = $('source').value; render(); };
  $('events').onchange = () => {
    const n = parseInt($('events').value, 10);
    $('events').value = '';
    if (Number.isNaN(n)) return;
    stopPlay();
    if (S.meta.live) $('follow').checked = false;
    goTo(n);
  };
  for (const id of ['trails', 'predictions', 'labels']) $(id).onchange = render;
  $('stats-form').addEventListener('submit', (e) => { e.preventDefault(); computeStats(); });
  $('stats-here').onclick = () => { $('stats-from').value = S.cur; };
  $('chart-form').addEventListener('submit', (e) => { e.preventDefault(); drawChart(); });
  document.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
    const second = Math.round(S.meta.frame_rate);
    if (e.key === ' ') { e.preventDefault(); S.playing ? stopPlay() : startPlay(); }
    else if (e.key === 'ArrowRight') { e.preventDefault(); stepBy(e.shiftKey ? second : S.step); }
    else if (e.key === 'ArrowLeft') { e.preventDefault(); stepBy(e.shiftKey ? -second : -S.step); }
    else if (e.key === 'Home') { e.preventDefault(); stopPlay(); goTo(S.meta.first); }
    else if (e.key === 'End') { e.preventDefault(); stopPlay(); goTo(S.meta.last); }
  });
}

async function main() {
  bind();
  try {
    await loadMeta();
  } catch (e) {
    $('status').textContent = `cannot load the match: ${e.message}`;
    return;
  }
  const m = S.meta;
  $('label').textContent = m.label;
  $('mode').textContent = m.live ? 'LIVE' : 'replay';
  $('mode').classList.toggle('live', m.live);
  $('follow-box').hidden = !m.live;
  $('stats-auto-box').hidden = !m.live;
  for (const sel of [$('source'), $('stats-source')]) {
    sel.innerHTML = m.sources.map((s) => `<option value="${s}">${s}</option>`).join('');
  }
  S.source = $('source').value;
  fillEvents();
  drawBounds();
  if (!m.runs.length) $('status').textContent = 'no frames yet';
  render();
  if (m.live) {
    $('control-tab').hidden = false;
    window.robosocLive.bindPanel();
    window.robosocLive.connectLive();
    const animate = () => {
      if (S.meta.live && $('follow').checked && S.tab === 'replay') render();
      requestAnimationFrame(animate);
    };
    requestAnimationFrame(animate);
    const poll = async () => {
      try { await loadMeta(); } catch (e) { $('status').textContent = `server: ${e.message}`; }
      $('mode').textContent = S.meta.live ? 'LIVE' : 'replay (match over)';
      $('mode').classList.toggle('live', S.meta.live);
      if (S.cur === null && S.meta.runs.length) S.cur = S.meta.first;
      fillEvents();
      render();
      if (S.meta.live) setTimeout(poll, 100);
    };
    poll();
  }
  document.body.dataset.ready = '1';
}

main();
