// One 8-hour session of the package in a process of its own (run by long_sessions.test.mjs):
// `node tests/node/long_session.mjs MODE` prints one JSON line of what it measured. Alone in
// its process, the WebAssembly memory it reports is this session's, not what earlier tests grew.
//
// Memory is read after the first simulated minute, at half time (when the trajectory has
// reached its capacity and been decimated) and at the end.
//
// MODE: `pdr` and `fused` (a phone carried flat, its vertical acceleration bouncing at 1.8
// steps a second along a constant heading, 200 Hz, with a steady magnetometer for `fused`),
// `foot` (a foot-mounted sensor, 1.1 s strides of 0.6 s stance and 0.5 s swing, 100 Hz) and
// `recording` (a page's live session: devicemotion events at 60 Hz recorded while navigating,
// the recording drained every simulated minute as the page does).
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { repoRoot } from '../../scripts/util.mjs';

const pkg = await import(path.join(repoRoot, 'pkg', 'inertial_nav.js'));
const wasm = pkg.initSync({ module: readFileSync(path.join(repoRoot, 'pkg', 'inertial_nav_bg.wasm')) });
const { Navigator } = pkg;

const mode = process.argv[2];
const HOURS = Number(process.env.LONG_SESSION_HOURS ?? 8);
const CAPACITY = 10_000;
const STEP_HZ = 1.8;
const G = 9.80665;

const sessions = {
  pdr: { rate: 200, nav: () => Navigator.withOptions({ method: 'pdr', trajectory_capacity: CAPACITY }), push: handheld(false) },
  fused: { rate: 200, nav: () => Navigator.withOptions({ method: 'fused', trajectory_capacity: CAPACITY }), push: handheld(true) },
  // 100 Hz: the foot filter costs about 8 µs a sample in wasm here, and 8 hours at 200 Hz took 46 s.
  foot: { rate: 100, nav: () => Navigator.withOptions({ mode: 'foot', trajectory_capacity: CAPACITY }), push: foot },
  recording: { rate: 60, nav: () => Navigator.withOptions({ method: 'pdr', trajectory_capacity: CAPACITY }), push: deviceMotion, record: true },
};

/** A handheld phone, flat, walking along +y of the device; `mag`: a steady field too. */
function handheld(mag) {
  return (nav, t) => {
    nav.pushAccel(t, 0, 0, G + 2.5 * Math.sin(2 * Math.PI * STEP_HZ * t));
    nav.pushGyro(t, 0, 0, 0);
    if (mag) nav.pushMag(t, 0, 21, -43);
  };
}

/** A foot-mounted sensor: still in stance, a forward swing (surge up and back, pitch out and back). */
function foot(nav, t) {
  const phase = t % 1.1;
  let ax = 0, az = G, gy = 0;
  if (phase >= 0.6) {
    const u = (phase - 0.6) / 0.5;
    ax = 12 * Math.sin(2 * Math.PI * u);
    az = G + 4 * Math.sin(Math.PI * u);
    gy = 6 * Math.sin(2 * Math.PI * u);
  }
  nav.pushAccel(t, ax, 0, az);
  nav.pushGyro(t, 0, gy, 0);
}

/** A page's devicemotion event (m/s² with gravity, deg/s, ms), as the live page passes it. */
function deviceMotion(nav, t) {
  nav.pushDeviceMotion(t * 1000, 0, 0, G + 2.5 * Math.sin(2 * Math.PI * STEP_HZ * t), 0, 0, 0, 1000 / 60);
}

const s = sessions[mode];
if (!s) throw new Error(`mode ${mode}: one of ${Object.keys(sessions).join(', ')}`);
const nav = s.nav();
if (s.record) nav.startRecording();
const n = HOURS * 3600 * s.rate;
let before = null;
let recorded = 0;
let first = null;
let firstPoint = null;
// At half time every buffer has filled (the trajectory reached its capacity and was decimated,
// 2-3 hours in): from there on nothing may grow.
let half = null;
const t0 = performance.now();
for (let k = 0; k < n; k++) {
  const t = k / s.rate;
  s.push(nav, t);
  if (k > 0 && k % (60 * s.rate) === 0) {
    if (s.record) recorded += nav.takeRecording()?.length ?? 0;
    if (before === null) {
      before = wasm.memory.buffer.byteLength;
      first = nav.state();
      firstPoint = Array.from(nav.trajectory().slice(0, 3));
    }
    if (half === null && k >= n / 2) {
      // The trajectory's copy first: it is allocated in the module's memory, which may grow for it once.
      const points = nav.trajectory().length / 3;
      half = { memory: wasm.memory.buffer.byteLength, points, steps: nav.state().steps };
    }
  }
}
if (s.record) recorded += nav.stopRecording()?.length ?? 0;
const memoryAtEnd = wasm.memory.buffer.byteLength;
const state = nav.state();
const trajectory = nav.trajectory();
const tr = [trajectory[0], trajectory[1], trajectory[2]];
console.log(JSON.stringify({
  mode,
  hours: HOURS,
  samples: n,
  seconds: (performance.now() - t0) / 1000,
  memory_after_first_minute_bytes: before,
  memory_at_half_time_bytes: half.memory,
  points_at_half_time: half.points,
  steps_at_half_time: half.steps,
  memory_at_end_bytes: memoryAtEnd,
  points: trajectory.length / 3,
  capacity: CAPACITY,
  first_point: tr,
  first_point_after_first_minute: firstPoint,
  steps_after_first_minute: first.steps,
  steps: state.steps,
  distance_m: state.distance_m,
  x_m: state.x_m,
  y_m: state.y_m,
  recorded_bytes: recorded,
  rejections: nav.rejections(),
}));
