// The live path of the demo page as a phone drives it: the browser's own sensors, overridden
// through the DevTools Protocol's sensor emulation (Emulation.setSensorOverrideEnabled /
// setSensorOverrideReadings), so that Chromium itself fires devicemotion and
// deviceorientationabsolute (and feeds the Generic Sensor API) from the readings.
//
// Chromium fires devicemotion only once accelerometer, linear acceleration and gyroscope all have
// readings, at its own rate (every 16 ms), and rounds the values it hands to the page
// (acceleration to 0.1 m/s², rotation rate to 0.1 °/s); the overrides must be on before the page
// starts listening. The tests run concurrently (each in its own browser context): they are
// mostly waiting for real time to pass.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { gunzipSync } from 'node:zlib';
import { repoRoot } from '../../scripts/util.mjs';
import { useBrowser, env, cli, openPage, WALK_FN, IPIN_LOG, HAVE_SHARED, CI, MM, WAIT_MS } from './harness.mjs';

useBrowser();

const G = 9.81;
const SENSORS = ['accelerometer', 'linear-acceleration', 'gyroscope', 'absolute-orientation'];

/** Rotates vector v by unit quaternion q = [w, x, y, z]. */
function rotate([w, x, y, z], [vx, vy, vz]) {
  // t = 2 q_v × v; v' = v + w t + q_v × t
  const tx = 2 * (y * vz - z * vy), ty = 2 * (z * vx - x * vz), tz = 2 * (x * vy - y * vx);
  return [vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx)];
}
const conj = ([w, x, y, z]) => [w, -x, -y, -z];
const mul = ([aw, ax, ay, az], [bw, bx, by, bz]) => [
  aw * bw - ax * bx - ay * by - az * bz,
  aw * bx + ax * bw + ay * bz - az * by,
  aw * by - ax * bz + ay * bw + az * bx,
  aw * bz + ax * by - ay * bx + az * bw,
];

/** Turns on the sensor overrides of `types` for `page` (before the page listens). */
async function emulate(page, types = SENSORS) {
  const cdp = await page.context().newCDPSession(page);
  // The Generic Sensor API clamps its frequency to the sensor's: say 60 Hz (the default
  // metadata of an emulated sensor delivers about 10 Hz).
  const metadata = { available: true, minimumFrequency: 1, maximumFrequency: 60 };
  for (const type of types) await cdp.send('Emulation.setSensorOverrideEnabled', { enabled: true, type, metadata });
  const set = (type, reading) => cdp.send('Emulation.setSensorOverrideReadings', { type, reading });
  /** Sets the readings: accel (m/s², with gravity) and gyro (rad/s) as [x, y, z], q as [w, x, y, z]
   * device → ENU; the linear acceleration is accel minus gravity in the device frame. */
  const reading = async ({ accel, gyro, q }) => {
    const sends = [];
    if (accel) {
      const xyz = { x: accel[0], y: accel[1], z: accel[2] };
      sends.push(set('accelerometer', { xyz }));
      const up = q ? rotate(conj(q), [0, 0, G]) : [0, 0, G];
      sends.push(set('linear-acceleration', { xyz: { x: accel[0] - up[0], y: accel[1] - up[1], z: accel[2] - up[2] } }));
    }
    if (gyro) sends.push(set('gyroscope', { xyz: { x: gyro[0], y: gyro[1], z: gyro[2] } }));
    if (q && types.includes('absolute-orientation')) sends.push(set('absolute-orientation', { quaternion: { w: q[0], x: q[1], y: q[2], z: q[3] } }));
    await Promise.all(sends);
  };
  return { cdp, reading };
}

const walkFn = eval(WALK_FN); // eslint-disable-line no-eval

/** Feeds the walk of WALK_FN (at wall-clock time) for `ms` as the emulated sensors, every ~10 ms:
 * the acceleration times `sign` (−1: as WebKit delivers it), the rates in rad/s, and the
 * absolute orientation `q` when given. */
async function feedWalk(reading, ms, { sign = 1, q } = {}) {
  const w0 = performance.now();
  while (performance.now() - w0 < ms) {
    const s = walkFn(performance.now() / 1000);
    await reading({ accel: [s.x * sign, s.y * sign, s.z * sign], gyro: [s.alpha, s.beta, s.gamma].map((d) => (d * Math.PI) / 180), q });
    await new Promise((r) => setTimeout(r, 10));
  }
}

/** Starts live navigation in the page with `method` (with ?record, the session is recorded from
 * the start). The tests of the event path run `pdr`, whose bounds against the CLI were measured;
 * the default method (`fused-dl`) has its own test below. */
async function startLive(page, method = 'pdr') {
  await page.waitForFunction(() => !document.getElementById('method').disabled, null, { timeout: WAIT_MS });
  if ((await page.inputValue('#method')) !== method) await page.selectOption('#method', method);
  await page.click('#start-live');
  await page.waitForFunction(() => window.inavLive && window.inavSource === 'live', null, { timeout: WAIT_MS });
}

/** Stops live navigation (and so its recording: no event reaches the navigator after it) and
 * returns the recording's text. */
async function stopLive(page) {
  await page.click('#start-live');
  await page.waitForFunction(() => window.inavRecording instanceof Blob, null, { timeout: WAIT_MS });
  return page.evaluate(() => window.inavRecording.text());
}

/** The live trajectory as [[t, x, y], …]. */
async function liveTrajectory(page) {
  const flat = await page.evaluate(() => Array.from(window.inavLive.trajectory()));
  const pts = [];
  for (let i = 0; i + 2 < flat.length; i += 3) pts.push([flat[i], flat[i + 1], flat[i + 2]]);
  return pts;
}

/** Writes `text` to a temporary file and replays it with the CLI (JSON with the trajectory). */
function replayText(text, name, ...args) {
  const file = path.join(env.tmp, name);
  writeFileSync(file, text);
  return cli('replay', file, '--json', '--trajectory', '--method', 'pdr', ...args);
}

function assertSameTrajectory(live, ref, what) {
  assert.equal(live.length, ref.length, `${what}: ${live.length} live points vs ${ref.length} replayed`);
  let worst = 0;
  for (let i = 0; i < live.length; i++) {
    assert.ok(Math.abs(live[i][0] - ref[i][0]) < 1e-9, `${what}: point ${i} at t ${live[i][0]} vs ${ref[i][0]}`);
    worst = Math.max(worst, Math.hypot(live[i][1] - ref[i][1], live[i][2] - ref[i][2]));
  }
  assert.ok(worst <= MM, `${what}: trajectories differ by ${worst} m (> 1 mm)`);
  return worst;
}

/** ACCE, GYRO and AHRS records of a GetSensorData log between t0 and t1 (app time, s), in time order. */
function ipinSegment(file, t0, t1) {
  const out = [];
  for (const line of gunzipSync(readFileSync(file)).toString('utf8').split('\n')) {
    const f = line.split(';');
    if (f[0] !== 'ACCE' && f[0] !== 'GYRO' && f[0] !== 'AHRS') continue;
    const t = Number(f[1]);
    if (!(t >= t0 && t <= t1)) continue;
    if (f[0] === 'AHRS') {
      const [x, y, z] = [Number(f[6]), Number(f[7]), Number(f[8])];
      out.push({ t, kind: 'q', v: [Math.sqrt(Math.max(0, 1 - x * x - y * y - z * z)), x, y, z] });
    } else {
      out.push({ t, kind: f[0] === 'ACCE' ? 'accel' : 'gyro', v: [Number(f[3]), Number(f[4]), Number(f[5])] });
    }
  }
  return out.sort((a, b) => a.t - b.t);
}

/** Replays a log segment in real time as the emulated sensors: every ~3 ms the readings become
 * the latest record of each sensor at the log time reached (from `t0`); Chromium samples them at
 * its own pace (16 ms). */
async function feedSegment(reading, seg, state, t0) {
  const wall0 = performance.now();
  let i = 0;
  while (i < seg.length) {
    const tLog = t0 + (performance.now() - wall0) / 1000;
    let changed = false;
    while (i < seg.length && seg[i].t <= tLog) {
      state[seg[i].kind] = seg[i].v;
      i += 1;
      changed = true;
    }
    if (changed) await reading(state);
    await new Promise((r) => setTimeout(r, 3));
  }
}

describe('live start-up', { concurrency: true, timeout: 120_000 }, () => {
  it('a devicemotion event with a null rotationRate: steps on the accelerometer alone, the gyroscope reported missing', async () => {
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await startLive(page);
      await page.evaluate(async (walkSrc) => {
        const walk = eval(walkSrc); // eslint-disable-line no-eval
        const t0 = performance.now();
        while (performance.now() - t0 < 6000) {
          const s = walk(performance.now() / 1000);
          window.dispatchEvent(new DeviceMotionEvent('devicemotion', { accelerationIncludingGravity: { x: s.x, y: s.y, z: s.z }, rotationRate: null, interval: 10 }));
          await new Promise((r) => setTimeout(r, 10));
        }
      }, WALK_FN);
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const state = await page.evaluate(() => window.inavLive.state());
      assert.ok(caps.accelerometer && !caps.gyroscope, JSON.stringify(caps));
      assert.ok(state.steps >= 6, `${state.steps} steps in 6 s at 1.8 steps/s`);
      assert.equal(state.rejected, 0);
      await page.waitForFunction(() => /gyroscope none/.test(document.getElementById('status').textContent), null, { timeout: 5000 });
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('permission denied (iOS): a clear message, nothing started', async () => {
    const init = () => {
      const deny = async () => 'denied';
      window.DeviceMotionEvent.requestPermission = deny;
      window.DeviceOrientationEvent.requestPermission = async () => 'granted';
    };
    const { page, errors, close } = await openPage('?anim_s=0', { init });
    try {
      await page.click('#start-live');
      await page.waitForFunction(() => window.inavError, null, { timeout: WAIT_MS });
      assert.match(await page.evaluate(() => window.inavError), /permission: denied/);
      assert.equal(await page.evaluate(() => window.inavSource), 'synthetic');
      assert.equal(await page.textContent('#start-live'), 'Start live navigation');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('an insecure context (http on a host name): the page says why and starts nothing', async () => {
    const { page, errors, close } = await openPage('?anim_s=0', { base: env.insecureUrl });
    try {
      assert.equal(await page.evaluate(() => window.isSecureContext), false);
      await page.click('#start-live');
      await page.waitForFunction(() => window.inavError, null, { timeout: WAIT_MS });
      assert.match(await page.evaluate(() => window.inavError), /secure page/);
      assert.equal(await page.evaluate(() => window.inavLive), null);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});

// One at a time, before the long tests: a turn is timed by the driver against the browser's clock.
describe('rotations through the DevTools sensor emulation', { timeout: 120_000 }, () => {
  for (const [axis, k] of [['x', 0], ['y', 1], ['z', 2]]) {
    it(`a 90° turn about the device's ${axis} axis, fed as the gyroscope, turns the attitude 90° about ${axis}`, async () => {
      // No orientation override here: the heading reference would otherwise explain the turn.
      const { page, errors, close } = await openPage('?anim_s=0&record');
      try {
        const { reading } = await emulate(page, ['accelerometer', 'linear-acceleration', 'gyroscope']);
        // Flat, face up; gravity's reaction in the device frame as the device turns by θ.
        const up = (th) => [[0, Math.sin(th), Math.cos(th)], [-Math.sin(th), 0, Math.cos(th)], [0, 0, 1]][k].map((c) => c * G);
        const rate = Math.PI / 2; // rad/s, for 1 s
        await reading({ accel: up(0), gyro: [0, 0, 0] });
        await startLive(page);
        await page.waitForTimeout(1500);
        const q0 = await page.evaluate(() => window.inavLive.attitude());
        assert.ok(q0, 'no attitude after 1.5 s of events');
        const gyro = [0, 0, 0];
        gyro[k] = rate;
        const w0 = performance.now();
        for (let el = 0; el < 1; el = (performance.now() - w0) / 1000) {
          await reading({ accel: up(rate * el), gyro });
          await new Promise((r) => setTimeout(r, 4));
        }
        await reading({ accel: up(Math.PI / 2), gyro: [0, 0, 0] });
        await page.waitForTimeout(600);
        const text = await stopLive(page);
        const q1 = await page.evaluate(() => window.inavLive.attitude());
        // The turn as the page received it: Σ rate · dt over its devicemotion events (deg/s),
        // each event's rate over the interval since the previous one, as the filter integrates.
        let expected = 0;
        let prevT = null;
        for (const line of text.split('\n')) {
          const f = line.split(',');
          if (f[0] !== 'm') continue;
          const t = Number(f[1]);
          if (prevT !== null) expected += Number(f[5 + k]) * (t - prevT) / 1000;
          prevT = t;
        }
        // Relative rotation in the device frame: Δ = q0⁻¹ · q1.
        const d = mul(conj([q0.w, q0.x, q0.y, q0.z]), [q1.w, q1.x, q1.y, q1.z]);
        const s = Math.hypot(d[1], d[2], d[3]);
        const angle = (2 * Math.atan2(s, Math.abs(d[0])) * 180) / Math.PI;
        const ax = [d[1], d[2], d[3]].map((c) => (c / s) * Math.sign(d[0] || 1));
        const offAxis = (Math.acos(Math.min(1, Math.abs(ax[k]))) * 180) / Math.PI;
        // Bounds: the received turn is 90° give or take the driver's timing (two event intervals
        // at 90°/s: 3°); the attitude turns by what it received, within the quantisation and the
        // filter's pull toward the (consistent) accelerometer: 2°, about the same axis within 3°.
        // Swapped axes give an off-axis angle of 90°, a missing deg→rad factor 57 times the turn.
        assert.ok(Math.abs(expected - 90) < 8, `the page received a ${expected.toFixed(1)}° turn`);
        assert.ok(Math.abs(angle - expected) < 2, `attitude turned ${angle.toFixed(2)}° for ${expected.toFixed(2)}° received`);
        assert.ok(ax[k] > 0 && offAxis < 3, `turn axis ${ax.map((c) => c.toFixed(3))} is ${offAxis.toFixed(1)}° off device ${axis}`);
        assert.deepEqual(errors, []);
      } finally {
        await close();
      }
    });
  }

});

/** How long the hidden-page test keeps the page hidden, ms: many times the navigator's gap
 * threshold (`gap_s`, 1 s), and shorter than the recorded walk beside it. */
const HIDDEN_MS = 12_000;

/** The IPIN segment the live tests feed, s into the log: the walk has begun (first landmark at
 * 61 s). */
const T0 = 55;
const T1 = 115;
/** How long the default method's test feeds from T0, s: model windows and the trail's redraws
 * begin within it (the IPIN walk's first steps are at 56 s). */
const FUSED_S = 20;

describe('live sensors through the DevTools sensor emulation', { concurrency: true, timeout: 240_000 }, () => {

  it(`a recorded IPIN walk (${T1 - T0} s) fed as the browser's own sensors: the recording replays to the live path, which follows inav replay of the log`, {
    skip: !HAVE_SHARED && !CI && `${IPIN_LOG} not found (fails instead when CI=true)`,
  }, async () => {
    assert.ok(HAVE_SHARED, `${IPIN_LOG} is missing`);
    const seg = ipinSegment(IPIN_LOG, T0, T1);
    assert.ok(seg.length > 1000, `${seg.length} records between ${T0} and ${T1} s`);
    const { page, errors, close } = await openPage('?anim_s=0&record');
    try {
      const { reading } = await emulate(page);
      const state = { accel: seg.find((r) => r.kind === 'accel').v, gyro: seg.find((r) => r.kind === 'gyro').v, q: seg.find((r) => r.kind === 'q').v };
      // Held still (the first readings, no rotation) for a second and a half after the start,
      // so that the page has settled (its first frames, the first events) before the log's
      // clock runs: a stall there would drop log time the page never sees.
      await reading({ ...state, gyro: [0, 0, 0] });
      await startLive(page);
      await page.waitForTimeout(1500);
      await feedSegment(reading, seg, state, T0);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const text = await stopLive(page);
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const live = await liveTrajectory(page);
      mkdirSync(path.join(repoRoot, 'out', 'browser'), { recursive: true });
      await page.locator('#track').screenshot({ path: path.join(repoRoot, 'out', 'browser', 'live-ipin.png') });

      // What the browser delivered: all three streams, at Chromium's ~60 Hz, absolute orientation.
      assert.ok(caps.accelerometer && caps.gyroscope && caps.orientation === 'absolute', JSON.stringify(caps));
      assert.ok(caps.accel_hz > 50 && caps.accel_hz < 70, `accelerometer at ${caps.accel_hz} Hz`);
      assert.equal(caps.record_dropped, 0);
      assert.match(text, /^inertial-nav-session 1\n\{/);

      // 1. The recording, replayed by the CLI, is the live path (the same conversion, in order).
      const rec = replayText(text, 'live-ipin-session.txt');
      assertSameTrajectory(live, rec.trajectory, 'recording vs live');

      // 2. The live path against the CLI on the original log as a browser delivers it
      // (--sensors browser: 60 Hz, rounded, no magnetometer, the AHRS records as the heading
      // reference). The page saw the same walk on its own event clock, whose phase and jitter
      // the CLI cannot know. How much the phase alone moves a path was measured on all 40 IPIN
      // walks' 55-115 s (cargo run --release -p inertial-nav-research --bin browser_view, docs/browser.md): steps
      // and distance p95 3.6 %, max 8.3 %; end p95 3.9 %, max 14.1 % of the distance. The
      // driver's own ticks add jitter on top: quiet runs of this test here gave 65 to 69 steps
      // for 66 (up to +4.5 %). Bounds: the phase's worst case over the 40 walks, steps within
      // 8 % (+1) and distance within 8 %, the end within 15 % (its worst case, 14.1 %; twice its
      // p95, 8 %, failed a CI run here at 8.2 %: 3.80 m with 66 steps for 66, the reference
      // unchanged to 1e-15).
      const ref = cli('replay', IPIN_LOG, '--from', String(T0), '--to', String(T1), '--sensors', 'browser', '--method', 'pdr', '--json');
      const last = live[live.length - 1];
      const liveSteps = live.length - 1;
      const liveDist = live.slice(1).reduce((d, p, k) => d + Math.hypot(p[1] - live[k][1], p[2] - live[k][2]), 0);
      const endErr = Math.hypot(last[1] - ref.final_x_m, last[2] - ref.final_y_m);
      const mt = text.split('\n').filter((l) => l.startsWith('m,')).map((l) => Number(l.split(',')[1]));
      const maxGap = Math.max(...mt.slice(1).map((t, k) => t - mt[k]));
      console.log(`# live IPIN segment: ${liveSteps} steps (log ${ref.steps}), ${liveDist.toFixed(2)} m (log ${ref.distance_m.toFixed(2)}), end ${endErr.toFixed(2)} m from the log's; rates ${caps.accel_hz.toFixed(1)}/${caps.gyro_hz.toFixed(1)}/${caps.orientation_hz?.toFixed(1)} Hz, longest pause between motion events ${maxGap.toFixed(0)} ms`);
      assert.ok(ref.steps > 40, `reference: ${ref.steps} steps`);
      assert.ok(Math.abs(liveSteps - ref.steps) <= 0.08 * ref.steps + 1, `steps: live ${liveSteps} vs log ${ref.steps}`);
      assert.ok(Math.abs(liveDist - ref.distance_m) <= 0.08 * ref.distance_m, `distance: live ${liveDist} vs log ${ref.distance_m}`);
      assert.ok(endErr <= 0.15 * ref.distance_m, `end: live (${last[1]}, ${last[2]}) vs log (${ref.final_x_m}, ${ref.final_y_m}): ${endErr} m`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it(`a page hidden for ${HIDDEN_MS / 1000} s: no events used, no jump in the path, the pause counted as a gap`, async () => {
    // Headless Chromium keeps every page visible (Page.setWebLifecycleState, a minimised window
    // and a second tab in front all leave visibilityState "visible"), so the test hides the
    // page the way the browser reports it: document.hidden and visibilityState turn, and a
    // visibilitychange event fires. The sensors go on as they would on a phone in a pocket.
    const { page, errors, close } = await openPage('?anim_s=0&record');
    try {
      const { reading } = await emulate(page, ['accelerometer', 'linear-acceleration', 'gyroscope']);
      const feed = (ms) => feedWalk(reading, ms);
      await reading({ accel: [0, 5.6, 8.0], gyro: [0, 0, 0] });
      await startLive(page);
      await feed(6000);
      const setHidden = (hidden) => page.evaluate((h) => {
        Object.defineProperty(document, 'hidden', { configurable: true, get: () => h });
        Object.defineProperty(document, 'visibilityState', { configurable: true, get: () => (h ? 'hidden' : 'visible') });
        document.dispatchEvent(new Event('visibilitychange'));
      }, hidden);
      await setHidden(true);
      const before = await page.evaluate(() => window.inavLive.state());
      await feed(HIDDEN_MS);
      const during = await page.evaluate(() => window.inavLive.state());
      await setHidden(false);
      await feed(6000);
      const text = await stopLive(page);
      const after = await page.evaluate(() => window.inavLive.state());
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const live = await liveTrajectory(page);

      assert.ok(before.steps >= 5, `only ${before.steps} steps before hiding`);
      assert.equal(during.steps, before.steps, 'steps were counted while hidden');
      assert.ok(after.steps >= before.steps + 5, `walking did not resume: ${before.steps} → ${after.steps}`);
      assert.equal(caps.gaps, 1, JSON.stringify(caps));
      // The pause is marked in the trajectory, where the walk stopped being integrated.
      const gaps = await page.evaluate(() => Array.from(window.inavLive.gaps()));
      assert.equal(gaps.length, 4, `gaps ${gaps}`);
      assert.ok(gaps[1] - gaps[0] > HIDDEN_MS / 1000 - 1 && gaps[1] - gaps[0] < HIDDEN_MS / 1000 + 3, `a gap of ${gaps[1] - gaps[0]} s`);
      assert.ok(Math.hypot(gaps[2] - before.x_m, gaps[3] - before.y_m) <= 1.0, `gap at ${gaps.slice(2)}, walk stopped at ${before.x_m}, ${before.y_m}`);
      // No jump: every segment of the path is one step (≤ 1 m at the default 0.7 m step), and
      // the step that spans the pause starts where the path stopped.
      let longest = 0;
      for (let i = 1; i < live.length; i++) longest = Math.max(longest, Math.hypot(live[i][1] - live[i - 1][1], live[i][2] - live[i - 1][2]));
      assert.ok(longest <= 1.0, `a path segment of ${longest} m`);
      assert.ok(!live.some(([t]) => t > before.t_s + 1 && t < before.t_s + HIDDEN_MS / 1000 - 1), 'trajectory points inside the pause');
      // The recording marks the pause and replays to the same path, in the CLI and in the page.
      assert.match(text, /\nv,[0-9.]+,1\n/);
      assert.match(text, /\nv,[0-9.]+,0\n/);
      const replayed = replayText(text, 'hidden-session.txt');
      assertSameTrajectory(live, replayed.trajectory, 'recording vs live (hidden)');
      assert.equal(replayed.gaps.length, 1, `the replay's gaps: ${JSON.stringify(replayed.gaps)}`);
      assert.ok(Math.abs(replayed.gaps[0].from_t_s - gaps[0]) < 1e-9 && Math.abs(replayed.gaps[0].x_m - gaps[2]) <= MM);
      await page.uncheck('#compare');
      await page.setInputFiles('#log-file', { name: 'hidden-session.txt', mimeType: 'text/plain', buffer: Buffer.from(text) });
      await page.waitForFunction(() => window.inavDone === true && window.inavSource === 'hidden-session.txt', null, { timeout: WAIT_MS });
      const read = await page.evaluate(() => ({ final: window.inavFinal }));
      const last = live[live.length - 1];
      assert.equal(read.final.steps, live.length - 1, 'the page read back a different number of steps');
      assert.equal(read.final.gaps.length, 1, 'the page read back no gap');
      assert.ok(Math.abs(read.final.final_x_m - last[1]) <= MM && Math.abs(read.final.final_y_m - last[2]) <= MM, 'the page read back another end');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });


});

// After the long ones, so that the real-time walk above has the machine to itself (beside the
// light hidden-page test): more drivers at once made Chromium's events stall (236 ms).
describe('other live sources and platforms', { concurrency: true, timeout: 120_000 }, () => {
  // Here rather than beside the recorded IPIN walk: fed at once, the two real-time feeds on two
  // cores cost the pdr walk steps (58-60 of 66 in four of seven runs, against 64-66 alone).
  it(`the default method (fused-dl) live on the IPIN walk (${FUSED_S} s) as the browser's own sensors: the page draws the trail, the dot's 1σ ellipse and whether north is fixed`, {
    skip: !HAVE_SHARED && !CI && `${IPIN_LOG} not found (fails instead when CI=true)`,
  }, async () => {
    assert.ok(HAVE_SHARED, `${IPIN_LOG} is missing`);
    const seg = ipinSegment(IPIN_LOG, T0, T0 + FUSED_S);
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      const { reading } = await emulate(page);
      const state = { accel: seg.find((r) => r.kind === 'accel').v, gyro: seg.find((r) => r.kind === 'gyro').v, q: seg.find((r) => r.kind === 'q').v };
      await reading({ ...state, gyro: [0, 0, 0] });
      await startLive(page, 'fused-dl');
      await page.waitForTimeout(1500);
      await feedSegment(reading, seg, state, T0);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const shown = await page.evaluate(() => ({
        north: document.getElementById('north').textContent,
        sigma: document.getElementById('uncertainty').textContent,
        floor: document.getElementById('floor').textContent,
        trailPoints: window.inavTrailPoints,
      }));
      mkdirSync(path.join(repoRoot, 'out', 'browser'), { recursive: true });
      await page.locator('#track').screenshot({ path: path.join(repoRoot, 'out', 'browser', 'live-fused-trail.png') });
      await page.click('#start-live');
      // Stopped: nothing reaches the navigator any more, so what follows reads one state.
      const got = await page.evaluate(() => {
        const nav = window.inavLive;
        const diag = nav.fusedDiagnostics();
        return {
          trail: Array.from(nav.trail()),
          smoothed: Array.from(nav.smoothedTrajectory()),
          trajectory: Array.from(nav.trajectory()),
          diag: diag instanceof Map ? Object.fromEntries(diag) : diag,
          cov: nav.covariance(),
        };
      });
      const steps = got.trajectory.length / 3 - 1;
      let moved = 0;
      for (let k = 0; k < got.trail.length; k += 3) {
        moved = Math.max(moved, Math.hypot(got.trail[k + 1] - got.trajectory[k + 1], got.trail[k + 2] - got.trajectory[k + 2]));
      }
      console.log(`# fused live: ${steps} steps, trail ${got.trail.length / 3} points (${shown.trailPoints} drawn in the last frame), at most ${moved.toFixed(2)} m from the path; north ${shown.north}, 1σ ${shown.sigma}; heading sd ${got.diag.heading_sd_deg.toFixed(1)}°`);
      // A walk was shown (the log has 15 steps in these 20 s as a browser delivers them, `inav
      // replay --from 55 --to 75 --sensors browser`, the walker setting off at 61 s; the page's
      // clock and start-up cost a few). The step count itself is the event-path test's business.
      assert.ok(steps >= 8, `${steps} steps`);
      // The trail is the walk as everything so far tells it: the smoothed walk, a point per step.
      assert.equal(got.trail.length, got.trajectory.length);
      assert.equal(got.trail.length, got.smoothed.length);
      assert.ok(got.trail.every((v, k) => Math.abs(v - got.smoothed[k]) <= 1e-9), 'the trail is the smoothed walk');
      assert.ok(moved > 0.05, `the trail is not the path redrawn (${moved} m at most apart)`);
      assert.ok(shown.trailPoints >= steps - 5, `${shown.trailPoints} trail points drawn for ${steps} steps`);
      // The floor shown: the start floor (a walk on one floor, no barometer in a browser).
      assert.equal(shown.floor, '0');
      // How sure it is: the absolute orientation fixed north; the 1σ shown is the ellipse's.
      assert.equal(got.diag.heading_fixed, true);
      assert.equal(shown.north, 'fixed');
      const sigma = Math.sqrt((got.cov.ee_m2 + got.cov.nn_m2) / 2 + Math.hypot((got.cov.ee_m2 - got.cov.nn_m2) / 2, got.cov.en_m2));
      const shownSigma = Number(shown.sigma.replace(' m', ''));
      assert.ok(Number.isFinite(shownSigma) && shownSigma > 0 && Math.abs(shownSigma - sigma) <= 0.1 + 0.05 * sigma, `1σ shown ${shown.sigma}, filter ${sigma.toFixed(2)} m`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('WebKit: the inverted accelerationIncludingGravity of iOS is flipped back (the attitude stands upright)', async () => {
    const IPHONE = 'Mozilla/5.0 (iPhone; CPU iPhone OS 17_5 like Mac OS X) AppleWebKit/605.1.15 (KHTML, like Gecko) Version/17.5 Mobile/15E148 Safari/604.1';
    const run = async (userAgent, sign) => {
      const { page, errors, close } = await openPage('?anim_s=0&record', { userAgent });
      try {
        const { reading } = await emulate(page, ['accelerometer', 'linear-acceleration', 'gyroscope']);
        await reading({ accel: [0, 5.6 * sign, 8.0 * sign], gyro: [0, 0, 0] });
        await startLive(page);
        await feedWalk(reading, 8000, { sign });
        const text = await stopLive(page);
        const caps = await page.evaluate(() => window.inavLive.capabilities());
        const state = await page.evaluate(() => window.inavLive.state());
        const q = await page.evaluate(() => window.inavLive.attitude());
        assert.deepEqual(errors, []);
        return { caps, state, q, text };
      } finally {
        await close();
      }
    };
    // WebKit as iOS delivers it: negated; the page recognises the platform from its user agent.
    const ios = await run(IPHONE, -1);
    assert.equal(ios.caps.accel_sign, 'inverted');
    assert.equal(ios.caps.accel_sign_suggested, 'inverted');
    assert.match(ios.text, /"accel_sign":"inverted"/);
    // The phone is pitched up 35° with its screen up: the attitude's up axis in the device
    // frame (the third row of device → ENU) has a positive z and y, as under the specification.
    const { w, x, y, z } = ios.q;
    const upInDevice = [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)];
    assert.ok(upInDevice[2] > 0.6 && upInDevice[1] > 0.3, `device up ${upInDevice.map((c) => c.toFixed(2))}: the sign was not flipped`);
    assert.ok(ios.state.steps >= 8, `${ios.state.steps} steps in 8 s`);
    const chrome = await run(undefined, 1);
    assert.equal(chrome.caps.accel_sign, 'spec');
    // Steps come from the acceleration's norm, which the sign does not change: both walks count.
    assert.ok(chrome.state.steps >= 8, `${chrome.state.steps} steps in 8 s`);
    // The recording keeps the sign: replayed, it is the live path.
    assert.ok(replayText(ios.text, 'ios-session.txt').steps === ios.state.steps);
  });
});

describe('the Generic Sensor API', { timeout: 120_000 }, () => {
  // Alone: beside the fused-dl IPIN feed and the WebKit test, Chromium delivered its readings
  // too slowly for the steps (7 steps in 8 s in one of three fresh-machine runs, against 14).
  it('the Generic Sensor API (Accelerometer, Gyroscope, AbsoluteOrientationSensor) as the source: steps, absolute orientation, recorded', async () => {
    const { page, errors, close } = await openPage('?anim_s=0&record');
    try {
      const { reading } = await emulate(page);
      const q = [Math.cos(Math.PI / 8), 0, 0, Math.sin(Math.PI / 8)]; // 45° about up
      await reading({ accel: [0, 5.6, 8.0], gyro: [0, 0, 0], q });
      await page.selectOption('#source', 'generic');
      await startLive(page);
      await feedWalk(reading, 8000, { q });
      const text = await stopLive(page);
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const state = await page.evaluate(() => window.inavLive.state());
      assert.ok(caps.accelerometer && caps.gyroscope && caps.orientation === 'absolute', JSON.stringify(caps));
      // The overrides declare 60 Hz (without that metadata Chromium delivered about 10 Hz).
      // Measured: 60 Hz here alone, 34.7 Hz on a CI machine running the WebKit test beside
      // it; the bound only tells the declared rate from the default one.
      assert.ok(caps.accel_hz > 20, `accelerometer at ${caps.accel_hz} Hz`);
      assert.ok(state.steps >= 8, `${state.steps} steps in 8 s`);
      assert.match(text, /\na,[0-9.]+,/);
      assert.match(text, /\ng,[0-9.]+,/);
      assert.match(text, /\nq,[0-9.]+,/);
      assert.ok(!/\nm,/.test(text), 'devicemotion events were used as well');
      assertSameTrajectory(await liveTrajectory(page), replayText(text, 'generic-session.txt').trajectory, 'recording vs live (Generic Sensor API)');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});
