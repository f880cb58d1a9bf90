// Browser tests of the match-analysis web app (issue 7 item 7): Playwright (core) drives Debian's
// Chromium against `robosoc serve` on a small simulated log and against `robosoc match --serve`.
//
//   node tests/browser/run.mjs [path/to/robosoc]
//
// Every expected value comes from the robosoc CLI on the same log (`export --csv`, `stats --json`),
// never from the page itself. Screenshots go to $SCREENSHOTS when it is set.
import { chromium } from 'playwright-core';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import assert from 'node:assert/strict';

const root = resolve(import.meta.dirname, '..', '..');
const bin = process.argv[2] ? resolve(process.argv[2])
  : [join(root, 'target/release/robosoc'), join(root, 'target/debug/robosoc')].find(existsSync);
if (!bin || !existsSync(bin)) {
  console.error('error: build robosoc first (cargo build --release -p robosoc) or pass its path');
  process.exit(2);
}
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
const shots = process.env.SCREENSHOTS;
const dir = mkdtempSync(join(tmpdir(), 'robosoc-browser-'));
const run = (...args) => execFileSync(bin, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });

let failures = 0;
const children = [];
async function test(name, fn) {
  const t0 = Date.now();
  try {
    await fn();
    console.log(`ok   ${name} (${Date.now() - t0} ms)`);
  } catch (e) {
    failures++;
    console.log(`FAIL ${name}\n${e.stack || e}`);
  }
}

/** Starts a robosoc server and resolves with its URL (port 0: the server says which). */
function serve(args) {
  return new Promise((res, rej) => {
    const p = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    children.push(p);
    let err = '';
    p.stderr.on('data', (d) => {
      err += d;
      const m = /serving (http:\/\/[^/\s]+\/)/.exec(err);
      if (m) res({ url: m[1], proc: p });
    });
    p.stdout.on('data', () => {});
    p.on('exit', (code) => rej(new Error(`robosoc ${args.join(' ')} exited ${code}: ${err}`)));
  });
}

const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b} (tolerance ${tol})`);

// ---- a small log, and what the CLI says about it ----
const log = join(dir, 'small.mcap');
run('match', '--seed', '5', '--duration', '40', '--log', log, '--json');
run('export', log, '--csv', join(dir, 'csv'));
const tracked = new Map(); // `${frame}/${team}:${id}` -> {x, y, theta}
for (const line of readFileSync(join(dir, 'csv', 'tracked.csv'), 'utf8').trim().split('\n').slice(1)) {
  const c = line.split(',');
  const key = c[2] === 'ball' ? 'ball' : `${c[3]}:${c[4]}`;
  tracked.set(`${c[0]}/${key}`, { x: +c[5], y: +c[6], theta: +c[7], visible: c[11] === '1' });
}
const statsCli = (...extra) => JSON.parse(run('stats', log, '--json', ...extra));

const browser = await chromium.launch({ executablePath: chromiumPath, args: ['--headless', '--no-sandbox'] });
try {
  const { url } = await serve(['serve', log, '--addr', '127.0.0.1:0']);
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(e.message));
  await page.goto(url);
  await page.waitForSelector('body[data-ready="1"]');
  const frameNo = async () => parseInt(await page.textContent('#frame-number'), 10);
  const waitFrame = async (n) => page.waitForFunction((n) => document.getElementById('frame-number').textContent === String(n), n);

  await test('the page loads on the first frame with the field and the default step of 1', async () => {
    assert.equal(await frameNo(), 0);
    assert.equal(await page.inputValue('#step'), '1');
    // The first frames arrive after the page: wait for them to be drawn.
    await page.waitForFunction(() => /0 – 0/.test(document.getElementById('score').textContent));
    // The canvas has drawn the robots, not only the field.
    await page.waitForFunction(() => {
      const c = document.getElementById('field');
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) if (d[i + 2] > 180 && d[i] < 100) n++; // blue jackets
      return n > 50;
    });
    if (shots) await page.screenshot({ path: join(shots, 'replay.png') });
  });

  await test('arrows, shift+arrows and the step size move by the right number of frames (spec 2.10 #9)', async () => {
    await page.keyboard.press('ArrowRight');
    await waitFrame(1);
    await page.keyboard.press('Shift+ArrowRight');
    await waitFrame(61);
    await page.keyboard.press('ArrowLeft');
    await waitFrame(60);
    await page.fill('#seek', '2115');
    await page.click('#go');
    await waitFrame(2115);
    await page.fill('#step', '60');
    await page.dispatchEvent('#step', 'change');
    await page.click('#forward');
    await waitFrame(2175);
    await page.click('#back');
    await waitFrame(2115);
    await page.click('#back');
    await waitFrame(2055);
    // Seeking by time: 0:30 is frame 1800 at 60 Hz.
    await page.fill('#seek', '0:30');
    await page.press('#seek', 'Enter');
    await waitFrame(1800);
  });

  await test('the events list seeks to the referee\'s events', async () => {
    const options = await page.$$eval('#events option', (o) => o.map((x) => [x.value, x.textContent]));
    assert.ok(options.length >= 3, JSON.stringify(options));
    assert.match(options[1][1], /^00:00\.00 half start/);
    const last = options[options.length - 1];
    await page.selectOption('#events', last[0]);
    await waitFrame(parseInt(last[0], 10));
  });

  await test('stepping stops at the first and last frames; a seek past the end goes to the last', async () => {
    await page.fill('#seek', '999999');
    await page.click('#go');
    await waitFrame(2399);
    await page.click('#forward');
    await page.waitForTimeout(100);
    assert.equal(await frameNo(), 2399);
    await page.keyboard.press('Home');
    await waitFrame(0);
    await page.click('#back');
    await page.waitForTimeout(100);
    assert.equal(await frameNo(), 0);
    await page.fill('#step', '1');
    await page.dispatchEvent('#step', 'change');
  });

  await test('the raw viewer wraps angle differences: 359° to 1° in one frame is +120 °/s (spec 2.10 #6)', async () => {
    const w = await page.evaluate(() => [window.robosoc.wrapDeg(1 - 359) * 60, window.robosoc.wrapDeg(359 - 1) * 60, window.robosoc.wrapDeg(180), window.robosoc.wrapDeg(-180)]);
    assert.deepEqual(w, [120, -120, 180, 180]);
  });

  await test('the raw-data viewer shows the logged positions of the current and previous frame', async () => {
    await page.click('[data-tab="raw"]');
    for (const n of [2115, 600]) {
      await page.fill('#seek', String(n));
      await page.click('#go');
      await waitFrame(n);
      await page.waitForFunction((n) => document.getElementById('raw-frame').textContent === String(n), n);
      assert.equal(await page.textContent('#raw-prev'), String(n - 1));
      for (const key of ['home:0', 'home:1', 'away:2', 'ball']) {
        const want = tracked.get(`${n}/${key}`);
        assert.ok(want, `frame ${n} ${key} in the CSV export`);
        const row = `#raw-table tr[data-key="${key}"]`;
        const x = parseFloat(await page.textContent(`${row} td[data-f="x"]`));
        const y = parseFloat(await page.textContent(`${row} td[data-f="y"]`));
        close(x, want.x * 100, 0.006, `${key} X cm at ${n}`);
        close(y, want.y * 100, 0.006, `${key} Y cm at ${n}`);
        if (key !== 'ball') {
          const a = parseFloat(await page.textContent(`${row} td[data-f="angle"]`));
          const wantDeg = ((want.theta * 180 / Math.PI) % 360 + 360) % 360;
          close(Math.min(Math.abs(a - wantDeg), 360 - Math.abs(a - wantDeg)), 0, 0.06, `${key} angle at ${n}`);
        }
      }
    }
    if (shots) await page.screenshot({ path: join(shots, 'raw.png'), fullPage: true });
    // Stepping forwards changes the positions to the next frame's.
    await page.keyboard.press('ArrowRight');
    await waitFrame(601);
    const want = tracked.get('601/home:1');
    await page.waitForFunction(() => document.getElementById('raw-frame').textContent === '601');
    close(parseFloat(await page.textContent('#raw-table tr[data-key="home:1"] td[data-f="x"]')), want.x * 100, 0.006, 'home:1 X at 601');
  });

  const compareStats = async (expected) => {
    await page.waitForFunction((n) => document.querySelectorAll('#stats-table tbody tr').length === n && !document.getElementById('stats-info').textContent.includes('…'), expected.robots.length);
    for (const r of expected.robots) {
      const row = `#stats-table tr[data-key="${r.team}:${r.id}"]`;
      for (const f of ['active_s', 'on_ball_s', 'distance_m', 'linear_work_j', 'rotational_work_j', 'total_work_j', 'max_speed', 'avg_speed', 'avg_angular_speed_deg', 'avg_acceleration', 'sprints', 'accelerations']) {
        const v = parseFloat(await page.getAttribute(`${row} td[data-f="${f}"]`, 'data-v'));
        close(v, r[f], 1e-9 * Math.max(1, Math.abs(r[f])), `${r.team}:${r.id} ${f}`);
      }
      const mmss = (s) => `${String(Math.floor(s / 60)).padStart(2, '0')}:${String(Math.floor(s) % 60).padStart(2, '0')}`;
      assert.equal(await page.textContent(`${row} td[data-f="active_s"]`), mmss(r.active_s));
      assert.equal(await page.textContent(`${row} td[data-f="distance_m"]`), r.distance_m.toFixed(2));
    }
  };

  await test('the statistics screen shows the numbers of robosoc stats --json, whole match and a window', async () => {
    await page.click('[data-tab="stats"]');
    await compareStats(statsCli());
    const info = await page.textContent('#stats-info');
    assert.match(info, /frames 0\.\.2400/);
    await page.fill('#stats-from', '0:05');
    await page.fill('#stats-to', '900');
    await page.click('#stats-compute');
    await page.waitForFunction(() => document.getElementById('stats-info').textContent.includes('frames 300..900'));
    await compareStats(statsCli('--from', '0:05', '--to', '900'));
    if (shots) await page.screenshot({ path: join(shots, 'stats.png'), fullPage: true });
    // A bad window is one clear message, not a broken table.
    await page.fill('#stats-to', '99999');
    await page.click('#stats-compute');
    await page.waitForFunction(() => document.getElementById('stats-error').textContent.includes('inside the log'));
  });

  await test('a chart renders, served as SVG', async () => {
    await page.click('[data-tab="charts"]');
    await page.waitForFunction(() => document.getElementById('chart-img').naturalWidth > 0);
    await page.selectOption('#chart-kind', 'work-share');
    await page.click('#chart-draw');
    await page.waitForFunction(() => document.getElementById('chart-img').naturalWidth === 720);
    const svg = await (await fetch(`${url}api/chart?chart=work-share`)).text();
    assert.match(svg, /^<svg/);
    assert.match(svg, /Share of the total work/);
    await page.selectOption('#chart-kind', 'compare');
    await page.selectOption('#chart-stat', 'max_speed');
    await page.click('#chart-draw');
    await page.waitForFunction(() => document.getElementById('chart-link').href.includes('stat=max_speed'));
    await page.waitForFunction(() => document.getElementById('chart-img').naturalHeight === 480);
    await page.selectOption('#chart-kind', 'series');
    await page.fill('#chart-var', 'nonsense');
    await page.click('#chart-draw');
    await page.waitForFunction(() => document.getElementById('chart-error').textContent.includes('unknown variable'));
    if (shots) await page.screenshot({ path: join(shots, 'charts.png'), fullPage: true });
  });

  await test('free-running replay keeps the recorded rate: 3600 frames in 60 s, ×2 and ×0.5 (spec 2.10 #10)', async () => {
    const pure = await page.evaluate(() => [
      window.robosoc.frameAt(0, 1000, 61000, 60, 1),
      window.robosoc.frameAt(100, 0, 30000, 60, 2),
      window.robosoc.frameAt(0, 0, 60000 - 16.6, 60, 1),
    ]);
    assert.deepEqual(pure, [3600, 3700, 3599]);
    await page.click('[data-tab="replay"]');
    for (const speed of ['1', '2', '0.5']) {
      await page.keyboard.press('Home');
      await page.selectOption('#speed', speed);
      const t = await page.evaluate(async () => {
        const S = window.robosoc.S;
        const start = parseInt(document.getElementById('frame-number').textContent, 10);
        document.getElementById('play').click();
        await new Promise((r) => setTimeout(r, 1500));
        // The frame on screen and the wall-clock time it was drawn for (a busy machine may
        // draw less often; the frame shown must still match its time).
        const n = parseInt(document.getElementById('frame-number').textContent, 10);
        const seconds = (S.lastTick - S.playT0) / 1000;
        document.getElementById('play').click();
        return { frames: n - start, seconds };
      });
      const want = t.seconds * 60 * parseFloat(speed);
      assert.ok(t.seconds > 1.0, `the replay kept drawing: ${t.seconds} s`);
      close(t.frames, want, 1.5, `frames played in ${t.seconds.toFixed(2)} s at ×${speed}`);
    }
  });

  await test('the page raised no script errors', async () => {
    assert.deepEqual(pageErrors, []);
  });
  await page.close();

  await test('real-time mode: a match played with --serve shows live and ends with the off-line statistics (spec 2.10 #12)', async () => {
    const liveLog = join(dir, 'live.mcap');
    const { url: liveUrl } = await serve(['match', '--seed', '9', '--duration', '6', '--log', liveLog, '--serve', '127.0.0.1:0']);
    const p = await browser.newPage({ viewport: { width: 1280, height: 900 } });
    await p.goto(liveUrl);
    await p.waitForSelector('body[data-ready="1"]');
    assert.equal(await p.textContent('#mode'), 'LIVE');
    const a = parseInt(await p.textContent('#frame-number'), 10);
    await p.waitForTimeout(1000);
    const b = parseInt(await p.textContent('#frame-number'), 10);
    assert.ok(b - a >= 40 && b - a <= 80, `live frames advance at about 60 per second: ${a} → ${b}`);
    // The newest frames are drawn, not a loading notice: within a few frames of the server's.
    for (let k = 0; k < 5; k++) {
      await p.waitForTimeout(300);
      const { shown, last } = await p.evaluate(async () => ({
        shown: window.robosoc.S.shown,
        last: (await (await fetch('/api/meta')).json()).last,
      }));
      assert.ok(shown !== null && last - shown <= 40, `live replay draws frame ${shown}, server has ${last}`);
    }
    await p.click('[data-tab="stats"]');
    await p.waitForFunction(() => document.querySelectorAll('#stats-table tbody tr').length === 6);
    if (shots) await p.screenshot({ path: join(shots, 'live-stats.png'), fullPage: true });
    await p.waitForFunction(() => document.getElementById('mode').textContent.includes('match over'), null, { timeout: 15000 });
    // The next refresh after the end covers every frame; it must equal the off-line result.
    await p.click('#stats-compute');
    await p.waitForFunction(() => document.getElementById('stats-info').textContent.includes('frames 0..360'));
    const off = JSON.parse(run('stats', liveLog, '--json'));
    const page0 = page;
    void page0;
    for (const r of off.robots) {
      const row = `#stats-table tr[data-key="${r.team}:${r.id}"]`;
      for (const f of ['active_s', 'distance_m', 'total_work_j', 'max_speed']) {
        const v = parseFloat(await p.getAttribute(`${row} td[data-f="${f}"]`, 'data-v'));
        close(v, r[f], 1e-9 * Math.max(1, Math.abs(r[f])), `live ${r.team}:${r.id} ${f}`);
      }
    }
    await p.close();
  });
  await test('two browsers on one live match: the controller moves a slider, the spectator and the log see it', async () => {
    const liveLog = join(dir, 'controlled.mcap');
    const token = 'browser-test-token';
    // 20 s of match: on a loaded machine two browsers take seconds to load, and the slider must
    // move while the match still runs (8 s failed once under load).
    const { url: u } = await serve(['match', '--home', 'stbc', '--seed', '4', '--duration', '20', '--log', liveLog, '--serve', '127.0.0.1:0', '--token', token]);
    const ctl = await browser.newPage({ viewport: { width: 1280, height: 900 } });
    const spec = await browser.newPage({ viewport: { width: 1280, height: 900 } });
    await ctl.goto(`${u}?token=${token}`);
    await spec.goto(u);
    for (const p of [ctl, spec]) {
      await p.waitForSelector('body[data-ready="1"]');
      await p.click('[data-tab="control"]');
    }
    await ctl.waitForFunction(() => document.getElementById('panel-role').textContent.startsWith('controller'));
    await spec.waitForFunction(() => document.getElementById('panel-role').textContent.startsWith('spectator'));
    const slider = '#slider-roles-attack_line_pct';
    // stbc's tuned attack line, 48.6 %, on a slider in steps of 1.
    assert.equal(await ctl.inputValue(slider), '49');
    assert.equal(await spec.isDisabled(slider), true, 'the spectator cannot move the slider');
    assert.equal(await ctl.isDisabled(slider), false);
    // The spectator's live view is drawn from the WebSocket stream.
    await spec.click('[data-tab="replay"]');
    await spec.waitForFunction(() => window.robosocLive.L.frames > 10);
    // proto3 zeros decode as zeros: the score reads 0 – 0, not "undefined".
    assert.match(await spec.textContent('#score'), /stbc 0 – 0 chaser/);
    await spec.click('[data-tab="control"]');
    await ctl.$eval(slider, (el) => { el.value = '80'; el.dispatchEvent(new Event('input', { bubbles: true })); el.dispatchEvent(new Event('change', { bubbles: true })); });
    await ctl.waitForFunction(() => /applied from frame \d+/.test(document.getElementById('panel-message').textContent));
    const applied = parseInt(/frame (\d+)/.exec(await ctl.textContent('#panel-message'))[1], 10);
    await spec.waitForFunction(() => document.querySelector('#changes li') !== null);
    const line = await spec.textContent('#changes li');
    assert.match(line, new RegExp(`frame ${applied}: set param home roles.attack_line_pct 80`));
    // The panel shows the values the match now runs with: the away chaser has none, home its
    // new attack line.
    await ctl.selectOption('#panel-team', 'away');
    await ctl.waitForFunction(() => document.getElementById('panel-gui').textContent.includes('no behaviour parameters'));
    await ctl.selectOption('#panel-team', 'home');
    await ctl.waitForFunction((s) => document.querySelector(s)?.value === '80', slider);
    const control = await (await fetch(`${u}api/control`)).json();
    assert.match(control.home_params, /attack_line_pct = 80/);
    if (shots) await ctl.screenshot({ path: join(shots, 'control.png'), fullPage: true });
    // A spectator's command is refused by the server even if the page were changed to send it.
    await spec.evaluate(() => window.robosocLive.command({ pause: true }, 'pause'));
    await spec.waitForFunction(() => document.getElementById('panel-message').textContent.includes('spectators may only watch'));
    await ctl.close();
    await spec.close();
    // The log records the change on the frame it took effect (the match plays on to its end).
    for (let k = 0; k < 300; k++) {
      try {
        if (JSON.parse(run('log', 'info', liveLog, '--json')).integrity === 'complete') break;
      } catch (e) { /* still being written */ }
      await new Promise((r) => setTimeout(r, 200));
    }
    run('export', liveLog, '--csv', join(dir, 'controlled-csv'));
    const changes = readFileSync(join(dir, 'controlled-csv', 'changes.csv'), 'utf8').trim().split('\n');
    assert.equal(changes.length, 2, changes.join('\n'));
    assert.match(changes[1], new RegExp(`^${applied},set_param,home,roles.attack_line_pct,80,`));
  });
} finally {
  await browser.close();
  for (const c of children) c.kill();
}
console.log(failures ? `${failures} browser test(s) failed` : 'all browser tests passed');
process.exit(failures ? 1 : 0);
