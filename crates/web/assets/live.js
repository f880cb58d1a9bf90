// robosoc live stream client: the protobuf messages of proto/robosoc/live.proto decoded and
// encoded by hand (no build step, no library), the WebSocket connection, interpolation of the
// live view between frames, and the controller panel (thesis Figs 4.20 and 6.44).
'use strict';

// ---- protobuf wire format ----

class Reader {
  constructor(buf) { this.b = buf; this.p = 0; this.v = new DataView(buf.buffer, buf.byteOffset, buf.byteLength); }
  done() { return this.p >= this.b.length; }
  varint() {
    let x = 0, mul = 1;
    for (;;) {
      if (this.p >= this.b.length) throw new Error('truncated varint');
      const c = this.b[this.p++];
      x += (c & 0x7f) * mul;
      if (c < 0x80) return x;
      mul *= 128;
    }
  }
  tag() { const t = this.varint(); return [Math.floor(t / 8), t & 7]; }
  bytes() { const n = this.varint(); const s = this.b.subarray(this.p, this.p + n); this.p += n; return s; }
  string() { return new TextDecoder().decode(this.bytes()); }
  float() { const x = this.v.getFloat32(this.p, true); this.p += 4; return x; }
  double() { const x = this.v.getFloat64(this.p, true); this.p += 8; return x; }
  skip(w) {
    if (w === 0) this.varint(); else if (w === 1) this.p += 8; else if (w === 2) this.bytes(); else if (w === 5) this.p += 4;
    else throw new Error(`wire type ${w}`);
  }
}

/** Decodes a message with `fields`: number -> [name, kind, repeated?, sub-fields]. */
function decode(buf, fields) {
  const r = new Reader(buf), out = {};
  // proto3 leaves out zeros, false and empty strings: start from those.
  const zero = { varint: 0, bool: false, float: 0, double: 0, string: '' };
  for (const [, [name, kind, rep]] of Object.entries(fields)) {
    if (rep) out[name] = [];
    else if (kind in zero) out[name] = zero[kind];
  }
  while (!r.done()) {
    const [n, w] = r.tag();
    const f = fields[n];
    if (!f) { r.skip(w); continue; }
    const [name, kind, rep, sub] = f;
    let v;
    switch (kind) {
      case 'varint': v = r.varint(); break;
      case 'bool': v = r.varint() !== 0; break;
      case 'float': v = r.float(); break;
      case 'double': v = r.double(); break;
      case 'string': v = r.string(); break;
      case 'message': v = decode(r.bytes(), sub); break;
      default: r.skip(w);
    }
    if (rep) out[name].push(v); else out[name] = v;
  }
  return out;
}

const CHANGE = { 1: ['frame', 'varint'], 2: ['kind', 'string'], 3: ['team', 'varint'], 4: ['name', 'string'], 5: ['value', 'string'], 6: ['request_id', 'varint'] };
const EVENT = { 1: ['frame', 'varint'], 3: ['kind', 'string'], 4: ['team', 'varint'], 6: ['score_home', 'varint'], 7: ['score_away', 'varint'], 11: ['description', 'string'] };
const ROBOT = { 1: ['team', 'varint'], 2: ['id', 'varint'], 3: ['x', 'float'], 4: ['y', 'float'], 5: ['theta', 'float'], 6: ['vx', 'float'], 7: ['vy', 'float'], 8: ['omega', 'float'], 9: ['visible', 'bool'], 10: ['state_path', 'string'] };
const BALL = { 1: ['x', 'float'], 2: ['y', 'float'], 3: ['vx', 'float'], 4: ['vy', 'float'], 5: ['visible', 'bool'] };
const FRAME = {
  1: ['frame_number', 'varint'], 2: ['parity', 'varint'], 3: ['time', 'double'], 4: ['score_home', 'varint'], 5: ['score_away', 'varint'],
  6: ['half', 'varint'], 7: ['robots', 'message', true, ROBOT], 8: ['ball', 'message', false, BALL], 9: ['events', 'message', true, EVENT],
  10: ['changes', 'message', true, CHANGE], 11: ['paused', 'bool'], 12: ['sent_unix_us', 'varint'], 13: ['notice', 'bool'],
};
const HELLO = {
  1: ['role', 'string'], 2: ['frame_rate', 'double'], 3: ['decimation', 'varint'], 5: ['home_params', 'string'], 6: ['away_params', 'string'],
  7: ['home_strategy', 'string'], 8: ['away_strategy', 'string'], 9: ['paused', 'bool'], 10: ['home_motion', 'string'], 11: ['away_motion', 'string'],
  12: ['vision_thresholds', 'string'],
};
const SERVER = {
  1: ['hello', 'message', false, HELLO], 2: ['frame', 'message', false, FRAME],
  3: ['ack', 'message', false, { 1: ['request_id', 'varint'], 2: ['frame', 'varint'], 3: ['duplicate', 'bool'] }],
  4: ['reject', 'message', false, { 1: ['request_id', 'varint'], 2: ['reason', 'string'] }],
};

class Writer {
  constructor() { this.a = []; }
  varint(x) { while (x >= 128) { this.a.push((x % 128) | 128); x = Math.floor(x / 128); } this.a.push(x); return this; }
  tag(n, w) { return this.varint(n * 8 + w); }
  bytes(n, u8) { this.tag(n, 2).varint(u8.length); for (const c of u8) this.a.push(c); return this; }
  string(n, s) { return this.bytes(n, new TextEncoder().encode(s)); }
  double(n, x) { const b = new Uint8Array(8); new DataView(b.buffer).setFloat64(0, x, true); this.tag(n, 1); for (const c of b) this.a.push(c); return this; }
  u(n, x) { return this.tag(n, 0).varint(x); }
  out() { return new Uint8Array(this.a); }
}

const TEAM = { home: 1, away: 2 };

/** A ClientMessage: {id, setParam:{team,name,value}} | setStrategy | pause | resume | placeBall. */
function encodeCommand(id, c) {
  const w = new Writer().u(1, id);
  if (c.setParam) w.bytes(2, new Writer().u(1, TEAM[c.setParam.team]).string(2, c.setParam.name).string(3, c.setParam.value).out());
  else if (c.setStrategy) w.bytes(3, new Writer().u(1, TEAM[c.setStrategy.team]).string(2, c.setStrategy.name).out());
  else if (c.pause) w.bytes(4, new Uint8Array(0));
  else if (c.resume) w.bytes(5, new Uint8Array(0));
  else if (c.placeBall) w.bytes(6, new Writer().double(1, c.placeBall.x).double(2, c.placeBall.y).double(3, 0).double(4, 0).out());
  return w.out();
}

// ---- a tiny TOML reader for the parameter sets the server sends (sections, key = value) ----

function parseToml(text) {
  const out = [];
  let section = '';
  for (const raw of String(text || '').split('\n')) {
    const line = raw.trim();
    if (!line || line.startsWith('#')) continue;
    const s = /^\[([^\]]+)\]$/.exec(line);
    if (s) { section = s[1].trim(); continue; }
    const kv = /^([A-Za-z0-9_]+)\s*=\s*(.+)$/.exec(line);
    if (!kv) continue;
    const v = kv[2].trim();
    let type = 'string', value = v;
    if (v === 'true' || v === 'false') { type = 'bool'; value = v === 'true'; }
    else if (/^[-+]?[0-9.eE+-]+$/.test(v)) { type = 'number'; value = parseFloat(v); }
    else if (/^".*"$/.test(v)) value = JSON.parse(v);
    else if (/^\[[-+0-9.,\s]*\]$/.test(v)) type = 'array';
    else continue; // inline tables are not tuned from the panel
    out.push({ name: section ? `${section}.${kv[1]}` : kv[1], type, value });
  }
  return out;
}

// ---- the connection ----

const L = {
  ws: null, role: null, hello: null, prev: null, cur: null, curAt: 0, gapMs: 1000 / 60,
  nextId: Date.now() % 1e9, pending: new Map(), changes: new Map(), bytes: 0, frames: 0, paused: false,
};

function token() { return new URLSearchParams(location.search).get('token'); }

function connectLive(onFrame) {
  const q = new URLSearchParams();
  const t = token();
  if (t) q.set('token', t);
  const rate = new URLSearchParams(location.search).get('rate');
  if (rate) q.set('rate', rate);
  const ws = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws?${q}`);
  ws.binaryType = 'arraybuffer';
  L.ws = ws;
  ws.onmessage = (ev) => {
    const u8 = new Uint8Array(ev.data);
    L.bytes += u8.length;
    let m;
    try { m = decode(u8, SERVER); } catch (e) { console.warn('bad message', e); return; }
    if (m.hello) {
      L.hello = m.hello; L.role = m.hello.role; L.paused = m.hello.paused;
      L.gapMs = 1000 * (m.hello.decimation || 1) / (m.hello.frame_rate || 60);
      panelHello();
    } else if (m.frame) {
      const f = m.frame;
      for (const c of f.changes) noteChange(c);
      if (f.notice) { L.paused = f.paused; panelStatus(); return; }
      if (L.paused) { L.paused = false; panelStatus(); }
      L.frames++;
      L.prev = L.cur; L.cur = f; L.curAt = performance.now();
      if (L.prev) L.gapMs = Math.max(1, 1000 * (f.time - L.prev.time));
      if (onFrame) onFrame(f);
    } else if (m.ack) {
      const c = L.pending.get(m.ack.request_id);
      L.pending.delete(m.ack.request_id);
      setPanelMessage(`applied from frame ${m.ack.frame}${m.ack.duplicate ? ' (resend: applied once)' : ''}${c ? `: ${c}` : ''}`, false);
      refreshControl();
    } else if (m.reject) {
      L.pending.delete(m.reject.request_id);
      setPanelMessage(`refused: ${m.reject.reason}`, true);
    }
  };
  ws.onclose = () => { panelStatus('disconnected'); };
  ws.onerror = () => { panelStatus('connection refused (wrong token?)'); };
}

function command(c, label) {
  if (!L.ws || L.ws.readyState !== 1) { setPanelMessage('not connected', true); return; }
  const id = ++L.nextId;
  L.pending.set(id, label);
  L.ws.send(encodeCommand(id, c));
}

/** The live view between the last two frames received (drawn one frame interval behind, so
 *  decimated and jittery streams still move smoothly). */
function interpolated(now) {
  const a = L.prev, b = L.cur;
  if (!b) return null;
  const k = a ? Math.min(1, Math.max(0, (now - L.curAt) / L.gapMs)) : 1;
  const lerp = (x, y) => x + (y - x) * k;
  const lerpAngle = (x, y) => { let d = y - x; while (d > Math.PI) d -= 2 * Math.PI; while (d < -Math.PI) d += 2 * Math.PI; return x + d * k; };
  const objects = b.robots.map((r) => {
    const p = a && a.robots.find((q) => q.team === r.team && q.id === r.id);
    const team = r.team === 2 ? 'away' : 'home';
    return {
      key: `${team}:${r.id}`, team, id: r.id, valid: r.visible,
      x: p ? lerp(p.x, r.x) : r.x, y: p ? lerp(p.y, r.y) : r.y, theta: p ? lerpAngle(p.theta, r.theta) : r.theta,
      vx: r.vx, vy: r.vy, state: r.state_path,
    };
  });
  if (b.ball) {
    const p = a && a.ball;
    objects.push({ key: 'ball', team: '', id: 0, valid: b.ball.visible, x: p ? lerp(p.x, b.ball.x) : b.ball.x, y: p ? lerp(p.y, b.ball.y) : b.ball.y, theta: null, vx: b.ball.vx, vy: b.ball.vy });
  }
  return { n: b.frame_number, score: [b.score_home, b.score_away], objects, interpolated: k };
}

// ---- the controller panel ----

const GUI = [ // the thesis's tuning screen [Fig 4.20], as sliders
  ['roles.attack_line_pct', 'attack line (% of L)', 30, 90, 1],
  ['roles.dd_line_cm', 'DD-line limit (cm)', 15, 60, 1],
  ['roles.overlap_pct', 'overlap (% of W)', 0, 20, 0.5],
  ['defence.back_off_cm', 'defence back-off (cm)', 5, 40, 1],
  ['offence.back_off_cm', 'offence back-off (cm)', 5, 40, 1],
];

function noteChange(c) {
  if (L.changes.has(c.request_id)) return;
  L.changes.set(c.request_id, c);
  const li = document.createElement('li');
  const team = c.team === 1 ? 'home' : c.team === 2 ? 'away' : '';
  li.textContent = `frame ${c.frame}: ${c.kind.replace('_', ' ')} ${team} ${c.name} ${c.value}`.replace(/\s+/g, ' ').trim();
  li.dataset.request = c.request_id;
  const ul = document.getElementById('changes');
  if (ul) ul.prepend(li);
}

function setPanelMessage(text, bad) {
  const el = document.getElementById('panel-message');
  if (!el) return;
  el.textContent = text;
  el.className = bad ? 'error' : 'ok';
}

function panelStatus(extra) {
  const el = document.getElementById('panel-role');
  if (!el) return;
  el.textContent = extra || `${L.role || 'connecting'}${L.paused ? ' — match paused' : ''}`;
}

/** Re-reads the values in use (after a change, or another team chosen) so the panel shows
 *  what the match now runs with. */
async function refreshControl() {
  try {
    const r = await fetch('/api/control');
    if (!r.ok) return;
    const c = await r.json();
    L.hello = Object.assign({}, L.hello || {}, c);
    L.paused = c.paused;
    const focused = document.activeElement;
    // Do not rebuild under the user's hand while a slider is being dragged.
    if (!(focused && focused.type === 'range')) panelHello();
  } catch (e) { /* the next change retries */ }
}

function panelTeam() { return document.getElementById('panel-team').value; }

function currentParams() {
  const h = L.hello || {};
  const team = panelTeam();
  return { params: parseToml(team === 'away' ? h.away_params : h.home_params), motion: parseToml(team === 'away' ? h.away_motion : h.home_motion), strategy: team === 'away' ? h.away_strategy : h.home_strategy };
}

function inputFor(p, prefix) {
  const name = prefix + p.name;
  const id = `param-${name.replace(/\./g, '-')}`;
  const v = p.type === 'string' ? JSON.stringify(p.value) : String(p.value);
  if (p.type === 'bool') return `<label title="${name}"><input type="checkbox" id="${id}" data-param="${name}" data-type="bool" ${p.value ? 'checked' : ''}> ${name}</label>`;
  if (p.type === 'array') return `<label title="${name}">${name} <input type="text" id="${id}" data-param="${name}" data-type="array" value="${p.value}" size="14"></label>`;
  if (p.type === 'number') return `<label title="${name}">${name} <input type="number" step="any" id="${id}" data-param="${name}" data-type="number" value="${p.value}" size="7"></label>`;
  return `<label title="${name}">${name} <input type="text" id="${id}" data-param="${name}" data-type="string" value='${v.replace(/'/g, '&#39;')}' size="12"></label>`;
}

function panelHello() {
  panelStatus();
  const ctl = L.role === 'controller';
  const { params, motion, strategy } = currentParams();
  document.getElementById('panel-strategy').value = strategy || '';
  const sliders = GUI.map(([name, label, lo, hi, step]) => {
    const p = params.find((q) => q.name === name);
    const v = p ? p.value : '';
    return `<label>${label} <input type="range" id="slider-${name.replace(/\./g, '-')}" data-param="${name}" data-type="number" min="${lo}" max="${hi}" step="${step}" value="${v === '' ? lo : v}"> <output>${v === '' ? 'default' : v}</output></label>`;
  }).join('');
  const mode = params.find((q) => q.name === 'goalie.mode');
  const goalie = mode ? `<label>goalie mode <select id="param-goalie-mode" data-param="goalie.mode" data-type="string">${['conservative', 'normal', 'aggressive'].map((m) => `<option ${m === mode.value ? 'selected' : ''}>${m}</option>`).join('')}</select></label>` : '';
  document.getElementById('panel-gui').innerHTML = params.length ? goalie + sliders : '<p class="muted">this team\'s strategy has no behaviour parameters</p>';
  document.getElementById('panel-params').innerHTML = params.filter((p) => p.name !== 'goalie.mode').map((p) => inputFor(p, '')).join('');
  document.getElementById('panel-motion').innerHTML = motion.map((p) => inputFor(p, 'motion.')).join('');
  const vision = parseToml((L.hello || {}).vision_thresholds);
  document.getElementById('panel-vision').innerHTML = vision.length
    ? vision.map((p) => inputFor(p, 'vision.')).join('')
    : '<p class="muted">this match\'s vision stage has no colour classes (play with --vision camera)</p>';
  document.querySelectorAll('#tab-control input, #tab-control select, #tab-control button').forEach((el) => {
    if (el.id !== 'panel-team') el.disabled = !ctl;
  });
  document.getElementById('panel-note').hidden = ctl;
}

function bindPanel() {
  const tab = document.getElementById('tab-control');
  tab.addEventListener('change', (e) => {
    const el = e.target;
    if (el.id === 'panel-team') { refreshControl(); return; }
    if (el.id === 'panel-strategy') {
      command({ setStrategy: { team: panelTeam(), name: el.value } }, `${panelTeam()} strategy ${el.value}`);
      return;
    }
    const name = el.dataset.param;
    if (!name) return;
    if (name.startsWith('vision.')) {
      command({ setParam: { team: 'home', name, value: String(el.value) } }, `${name} = ${el.value} (LUT re-posted)`);
      return;
    }
    let value;
    if (el.dataset.type === 'bool') value = el.checked ? 'true' : 'false';
    else if (el.dataset.type === 'number' || el.dataset.type === 'array') value = String(el.value);
    else value = el.tagName === 'SELECT' ? JSON.stringify(el.value) : el.value;
    if (el.type === 'range' && el.nextElementSibling) el.nextElementSibling.textContent = el.value;
    command({ setParam: { team: panelTeam(), name, value } }, `${panelTeam()} ${name} = ${value}`);
  });
  tab.addEventListener('input', (e) => {
    if (e.target.type === 'range' && e.target.nextElementSibling) e.target.nextElementSibling.textContent = e.target.value;
  });
  document.getElementById('panel-pause').onclick = () => command({ pause: true }, 'pause');
  document.getElementById('panel-resume').onclick = () => command({ resume: true }, 'resume');
  document.getElementById('panel-ball').onclick = () => {
    const x = parseFloat(document.getElementById('panel-ball-x').value), y = parseFloat(document.getElementById('panel-ball-y').value);
    command({ placeBall: { x: x || 0, y: y || 0 } }, `ball to (${x}, ${y})`);
  };
}

window.robosocLive = { L, decode, encodeCommand, parseToml, SERVER, connectLive, interpolated, command, bindPanel, refreshControl };
