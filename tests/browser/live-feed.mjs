// What the real-time browser tests share (live.test.mjs, live-sources.test.mjs): the DevTools
// Protocol's sensor emulation (Emulation.setSensorOverrideEnabled / setSensorOverrideReadings),
// so that Chromium itself fires devicemotion and deviceorientationabsolute (and feeds the Generic
// Sensor API) from the readings, the feeds (the synthetic walk, a recorded IPIN log in real time)
// and the page's live controls.
//
// Chromium fires devicemotion only once accelerometer, linear acceleration and gyroscope all have
// readings, at its own rate (every 16 ms), and rounds the values it hands to the page
// (acceleration to 0.1 m/s², rotation rate to 0.1 °/s); the overrides must be on before the page
// starts listening.
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { gunzipSync } from 'node:zlib';
import { repoRoot } from '../../scripts/util.mjs';
import { env, cli, WALK_FN, MM, WAIT_MS } from './harness.mjs';

/** The IPIN segment the live tests feed starts here, s into the log: the walk has begun (its
 * first steps at 56 s, the first landmark at 61 s). */
export const T0 = 55;

export const G = 9.81;
export const SENSORS = ['accelerometer', 'linear-acceleration', 'gyroscope', 'absolute-orientation'];

/** Rotates vector v by unit quaternion q = [w, x, y, z]. */
export function rotate([w, x, y, z], [vx, vy, vz]) {
  // t = 2 q_v × v; v' = v + w t + q_v × t
  const tx = 2 * (y * vz - z * vy), ty = 2 * (z * vx - x * vz), tz = 2 * (x * vy - y * vx);
  return [vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx)];
}
export const conj = ([w, x, y, z]) => [w, -x, -y, -z];
export const mul = ([aw, ax, ay, az], [bw, bx, by, bz]) => [
  aw * bw - ax * bx - ay * by - az * bz,
  aw * bx + ax * bw + ay * bz - az * by,
  aw * by - ax * bz + ay * bw + az * bx,
  aw * bz + ax * by - ay * bx + az * bw,
];

/** Turns on the sensor overrides of `types` for `page` (before the page listens). */
export async function emulate(page, types = SENSORS) {
  const cdp = await page.context().newCDPSession(page);
  // The Generic Sensor API clamps its frequency to the sensor's: say 60 Hz (the default
  // metadata of an emulated sensor delivers about 10 Hz).
  const metadata = { available: true, minimumFrequency: 1, maximumFrequency: 60 };
  for (const type of types) await cdp.send('Emulation.setSensorOverrideEnabled', { enabled: true, type, metadata });
  const set = (type, reading) => cdp.send('Emulation.setSensorOverrideReadings', { type, reading });
  /** Sets the readings: accel (m/s², with gravity) and gyro (rad/s) as [x, y, z], q as [w, x, y, z]
   * device → ENU; the linear acceleration is accel minus gravity in the device frame. With
   * `changed` (a Set of 'accel', 'gyro', 'q'), only the overrides those change are sent. */
  const reading = async ({ accel, gyro, q }, changed = null) => {
    const sends = [];
    const has = (k) => changed === null || changed.has(k);
    if (accel && (has('accel') || has('q'))) {
      const xyz = { x: accel[0], y: accel[1], z: accel[2] };
      if (has('accel')) sends.push(set('accelerometer', { xyz }));
      const up = q ? rotate(conj(q), [0, 0, G]) : [0, 0, G];
      sends.push(set('linear-acceleration', { xyz: { x: accel[0] - up[0], y: accel[1] - up[1], z: accel[2] - up[2] } }));
    }
    if (gyro && has('gyro')) sends.push(set('gyroscope', { xyz: { x: gyro[0], y: gyro[1], z: gyro[2] } }));
    if (q && has('q') && types.includes('absolute-orientation')) sends.push(set('absolute-orientation', { quaternion: { w: q[0], x: q[1], y: q[2], z: q[3] } }));
    await Promise.all(sends);
  };
  return { cdp, reading };
}

export const walkFn = eval(WALK_FN); // eslint-disable-line no-eval

/** Feeds the walk of WALK_FN (at wall-clock time) for `ms` as the emulated sensors, every ~10 ms:
 * the acceleration times `sign` (−1: as WebKit delivers it), the rates in rad/s, and the
 * absolute orientation `q` when given. */
export async function feedWalk(reading, ms, { sign = 1, q } = {}) {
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
export async function startLive(page, method = 'pdr') {
  await page.waitForFunction(() => !document.getElementById('method').disabled, null, { timeout: WAIT_MS });
  if ((await page.inputValue('#method')) !== method) await page.selectOption('#method', method);
  await page.click('#start-live');
  await page.waitForFunction(() => window.inavLive && window.inavSource === 'live', null, { timeout: WAIT_MS });
}

/** Stops live navigation (and so its recording: no event reaches the navigator after it) and
 * returns the recording's text. */
export async function stopLive(page) {
  await page.click('#start-live');
  await page.waitForFunction(() => window.inavRecording instanceof Blob, null, { timeout: WAIT_MS });
  return page.evaluate(() => window.inavRecording.text());
}

/** The live trajectory as [[t, x, y], …]. */
export async function liveTrajectory(page) {
  const flat = await page.evaluate(() => Array.from(window.inavLive.trajectory()));
  const pts = [];
  for (let i = 0; i + 2 < flat.length; i += 3) pts.push([flat[i], flat[i + 1], flat[i + 2]]);
  return pts;
}

/** Writes `text` to a temporary file and replays it with the CLI (JSON with the trajectory). */
export function replayText(text, name, ...args) {
  const file = path.join(env.tmp, name);
  writeFileSync(file, text);
  return cli('replay', file, '--json', '--trajectory', '--method', 'pdr', ...args);
}

let wasmPkg = null;

/** Replays `text` with the package's own wasm in Node (`replayLog`, method `pdr`): the path as
 * `[[t, x, y], …]`. The same wasm the page runs, so the same arithmetic to the bit. */
export async function replayTextWasm(text, name) {
  if (!wasmPkg) {
    wasmPkg = await import(path.join(repoRoot, 'pkg', 'inertial_nav.js'));
    wasmPkg.initSync({ module: readFileSync(path.join(repoRoot, 'pkg', 'inertial_nav_bg.wasm')) });
  }
  const replay = wasmPkg.replayLog(Buffer.from(text), name, { method: 'pdr' });
  const flat = Array.from(replay.path());
  replay.free();
  const pts = [];
  for (let i = 0; i + 2 < flat.length; i += 3) pts.push([flat[i], flat[i + 1], flat[i + 2]]);
  return pts;
}

/** Asserts that two trajectories have the same points at the same times and lie within `tol`
 * metres of each other (default 1 mm); returns the largest distance, m. */
export function assertSameTrajectory(live, ref, what, tol = MM) {
  assert.equal(live.length, ref.length, `${what}: ${live.length} live points vs ${ref.length} replayed`);
  let worst = 0;
  for (let i = 0; i < live.length; i++) {
    assert.ok(Math.abs(live[i][0] - ref[i][0]) < 1e-9, `${what}: point ${i} at t ${live[i][0]} vs ${ref[i][0]}`);
    worst = Math.max(worst, Math.hypot(live[i][1] - ref[i][1], live[i][2] - ref[i][2]));
  }
  assert.ok(worst <= tol, `${what}: trajectories differ by ${worst} m (> ${tol} m)`);
  return worst;
}

/** ACCE, GYRO and AHRS records of a GetSensorData log between t0 and t1 (app time, s), in time order. */
export function ipinSegment(file, t0, t1) {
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
export async function feedSegment(reading, seg, state, t0) {
  const wall0 = performance.now();
  let i = 0;
  const changed = new Set();
  while (i < seg.length) {
    const tLog = t0 + (performance.now() - wall0) / 1000;
    changed.clear();
    while (i < seg.length && seg[i].t <= tLog) {
      state[seg[i].kind] = seg[i].v;
      changed.add(seg[i].kind);
      i += 1;
    }
    if (changed.size > 0) await reading(state, changed);
    await new Promise((r) => setTimeout(r, 3));
  }
}
