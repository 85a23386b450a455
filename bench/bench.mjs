// `npm run bench`: the performance table of docs/PERFORMANCE.md. Every figure is a ratio against
// a peer measured in the same run on the same input (absolute times on shared machines are
// noise; the absolute numbers are printed for reference only).
//
//   1. Madgwick MARG update per sample from JavaScript: this library's wasm (AttitudeFilter)
//      against the npm package `ahrs` (pure JavaScript) on the same samples and β, and against
//      this library natively (bench/src/main.rs);
//   2. one model window (the shipped dl-velocity model) in wasm against onnxruntime-web (wasm
//      backend, one thread, the same model as ONNX), after warm-up, median of many runs;
//   3. whole-method replay throughput in wasm on a real IPIN trial, parsing timed apart;
//   4. size of the package's .wasm against onnxruntime-web's; cold start (instantiate → first
//      position) in Node and in headless Chromium;
//   5. wasm linear memory after an hour of replay;
//   6. one frame of the fused method's trail (`Navigator.trail()`) at 10 minutes and at 8 hours
//      of walking, against the copy of its trajectory (`trajectory()`) at the same moment;
//   7. the floor stage's share of a native replay (the lift detector, the altimeter).
//
// It installs its own dependencies (bench/package.json: ahrs, onnxruntime-web) into
// bench/node_modules, builds pkg/ and the native timer, and needs ../shared/data for item 3.
import { execFileSync } from 'node:child_process';
import { existsSync, readFileSync, readdirSync, statSync } from 'node:fs';
import { gzipSync, gunzipSync } from 'node:zlib';
import path from 'node:path';
import { createRequire } from 'node:module';
import { repoRoot, toolEnv } from '../scripts/util.mjs';
import { build } from '../scripts/build.mjs';

const BENCH = path.join(repoRoot, 'bench');
const IPIN = path.resolve(repoRoot, '../shared/data/ipin2023/IPIN2023_T3_TrainingTrial01_repetition01.txt.gz');
const npm = process.platform === 'win32' ? 'npm.cmd' : 'npm';

if (!existsSync(path.join(BENCH, 'node_modules', 'ahrs')) || !existsSync(path.join(BENCH, 'node_modules', 'onnxruntime-web'))) {
  console.error('bench: installing bench/package.json (ahrs, onnxruntime-web)');
  execFileSync(npm, ['install', '--no-audit', '--no-fund'], { cwd: BENCH, stdio: 'inherit', env: toolEnv() });
}
await build();
console.error('bench: native timings (cargo run --release --manifest-path bench/Cargo.toml)');
const native = JSON.parse(execFileSync('cargo', ['run', '--quiet', '--release', '--manifest-path', path.join(BENCH, 'Cargo.toml'), '--target-dir', path.join(repoRoot, 'target'), '--', ...(existsSync(IPIN) ? [IPIN] : [])],
  { cwd: repoRoot, encoding: 'utf8', env: toolEnv(), stdio: ['ignore', 'pipe', 'inherit'], maxBuffer: 1 << 24 }));

const wasmBytes = readFileSync(path.join(repoRoot, 'pkg', 'inertial_nav_bg.wasm'));
const pkg = await import(path.join(repoRoot, 'pkg', 'inertial_nav.js'));
const tInit0 = performance.now();
const exports = pkg.initSync({ module: wasmBytes });
const firstNav = new pkg.Navigator();
firstNav.pushAccel(0, 0, 0, 9.81);
firstNav.pushGyro(0, 0, 0, 0);
const firstState = firstNav.state();
const coldNodeMs = performance.now() - tInit0;
if (!Number.isFinite(firstState.x_m)) throw new Error('no first position');

const require = createRequire(path.join(BENCH, 'package.json'));
const AHRS = require('ahrs');
const ort = await import(require.resolve('onnxruntime-web'));

const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
const best = (runs, f) => Math.min(...Array.from({ length: runs }, () => { const t0 = performance.now(); f(); return performance.now() - t0; }));

// ---- 1. Madgwick (the sample formula of bench/src/main.rs)
const N = 200_000;
const S = new Float64Array(N * 9);
for (let i = 0; i < N; i++) {
  const t = i * 0.01;
  S.set([0.3 * Math.sin(1.3 * t), 0.2 * Math.cos(0.7 * t), 0.5 * Math.sin(0.31 * t),
    0.4 * Math.sin(11.3 * t), 0.3 * Math.cos(5.1 * t), 9.81 + 2 * Math.sin(11.3 * t),
    20 + Math.sin(0.2 * t), 2 * Math.cos(0.3 * t), -40], i * 9);
}
let sink = 0;
const wasmMs = best(7, () => {
  const f = new pkg.AttitudeFilter(0.1, 'marg');
  for (let i = 0; i < N; i++) {
    const o = i * 9;
    f.update(S[o], S[o + 1], S[o + 2], S[o + 3], S[o + 4], S[o + 5], S[o + 6], S[o + 7], S[o + 8], 0.01);
  }
  sink += f.quaternion()[0];
  f.free();
});
const ahrsMs = best(7, () => {
  const m = new AHRS({ sampleInterval: 100, algorithm: 'Madgwick', beta: 0.1, doInitialisation: false });
  for (let i = 0; i < N; i++) {
    const o = i * 9;
    m.update(S[o], S[o + 1], S[o + 2], S[o + 3], S[o + 4], S[o + 5], S[o + 6], S[o + 7], S[o + 8], 0.01);
  }
  sink += m.getQuaternion().w;
});
const wasmNs = (wasmMs / N) * 1e6;
const ahrsNs = (ahrsMs / N) * 1e6;

// ---- 2. One model window: wasm (the fused kernel, the default; tract's graph beside it) against
// onnxruntime-web (wasm, one thread)
const meta = JSON.parse(readFileSync(path.join(repoRoot, 'models', 'dl-velocity.json'), 'utf8'));
const [, T, C] = meta.input.shape;
const win = new Float32Array(T * C).map((_, i) => ((i * 7919) % 1000) / 500 - 1);
const modelBytes = readFileSync(path.join(repoRoot, 'models', 'dl-velocity.safetensors'));
const modelMeta = readFileSync(path.join(repoRoot, 'models', 'dl-velocity.json'), 'utf8');
const model = new pkg.Model(modelBytes, modelMeta);
const tractModel = new pkg.Model(modelBytes, modelMeta, 'tract');
const windowMs = (m) => {
  for (let i = 0; i < 20; i++) m.run(win);
  return median(Array.from({ length: 200 }, () => { const t0 = performance.now(); m.run(win); return performance.now() - t0; }));
};
const fusedMs = windowMs(model);
const tractMs = windowMs(tractModel);
ort.env.wasm.numThreads = 1;
const session = await ort.InferenceSession.create(readFileSync(path.join(repoRoot, 'models', 'dl-velocity.onnx')), { executionProviders: ['wasm'] });
const feeds = { [session.inputNames[0]]: new ort.Tensor('float32', win, [1, T, C]) };
for (let i = 0; i < 20; i++) await session.run(feeds);
const ortTimes = [];
for (let i = 0; i < 200; i++) {
  const t0 = performance.now();
  await session.run(feeds);
  ortTimes.push(performance.now() - t0);
}
const ortMs = median(ortTimes);
const outOrt = (await session.run(feeds))[session.outputNames[0]].data;
const diff = (m) => Math.max(...Array.from(m.run(win), (v, i) => Math.abs(v - outOrt[i])));
const maxDiff = Math.max(diff(model), diff(tractModel));

// ---- 3. Replay throughput in wasm, parsing apart
const replays = [];
let gunzipMs = NaN;
if (existsSync(IPIN)) {
  const bytes = new Uint8Array(readFileSync(IPIN));
  const nSamples = pkg.parseLog(bytes);
  const parseMs = best(5, () => { sink += pkg.parseLog(bytes); });
  // A peer for the replay in the same run: Node's own zlib (C) only inflating the same file, so
  // the replay's figure can be read apart from the machine's speed of the moment.
  gunzipMs = best(9, () => { sink += gunzipSync(bytes).length; });
  const w = readFileSync(path.join(repoRoot, 'models', 'dl-velocity.safetensors'));
  const m = readFileSync(path.join(repoRoot, 'models', 'dl-velocity.json'), 'utf8');
  for (const [name, run] of [
    ['pdr', () => pkg.replayLog(bytes, 'log', { method: 'pdr' })],
    ['fused', () => pkg.replayLog(bytes, 'log', { method: 'fused' })],
    ['dl-velocity', () => pkg.replayLog(bytes, 'log', undefined, w, m)],
  ]) {
    let duration = 0;
    const totalMs = best(5, () => { const r = run(); duration = r.summary().duration_s; r.free(); });
    const nat = native.replays[name];
    replays.push({ name, samples: nSamples, duration, parseMs, totalMs, navMs: totalMs - parseMs, nativeNavMs: nat ? nat.navigate_s * 1000 : NaN, nativeParseMs: nat ? nat.parse_s * 1000 : NaN });
  }
}

const f = (v, d = 1) => (Number.isFinite(v) ? v.toFixed(d) : '–');

// ---- 4. Sizes and cold start in Chromium
const gz = (b) => gzipSync(b, { level: 9 }).length;
const ortDist = path.dirname(require.resolve('onnxruntime-web'));
const ortWasm = readdirSync(ortDist).filter((f) => f.endsWith('.wasm')).map((f) => path.join(ortDist, f))
  .sort((a, b) => statSync(a).size - statSync(b).size);
const ortWasmFile = ortWasm.find((f) => /simd/.test(path.basename(f)) && !/jsep|jspi|asyncify/.test(path.basename(f))) ?? ortWasm[0];
const ortBytes = readFileSync(ortWasmFile);
let coldChromeMs = NaN;
try {
  const { chromium } = await import('playwright-core');
  const { findBrowser } = await import('../scripts/setup.mjs');
  const { startServer } = await import('../scripts/serve.mjs');
  const found = findBrowser([]);
  if (found) {
    const server = startServer(0, '127.0.0.1');
    await new Promise((r) => server.once('listening', r));
    const browser = await chromium.launch({ executablePath: found.path, headless: true, args: ['--headless', '--no-sandbox', '--disable-gpu'] });
    const page = await browser.newPage();
    const url = `http://localhost:${server.address().port}`;
    const html = `<!doctype html><script type="module">
      const t0 = performance.now();
      const m = await import('/pkg/inertial_nav.js');
      await m.default();
      const nav = new m.Navigator(); nav.pushAccel(0, 0, 0, 9.81); nav.pushGyro(0, 0, 0, 0);
      const s = nav.state();
      window.cold = Number.isFinite(s.x_m) ? performance.now() - t0 : NaN;
    </script>`;
    const times = [];
    await page.route(/\/cold\.html/, (r) => r.fulfill({ contentType: 'text/html', body: html }));
    for (let i = 0; i < 5; i++) {
      await page.goto(`${url}/cold.html?${i}`);
      await page.waitForFunction(() => window.cold !== undefined, null, { timeout: 30_000 });
      times.push(await page.evaluate(() => window.cold));
    }
    coldChromeMs = median(times);
    await browser.close();
    server.close();
  }
} catch (err) {
  console.error(`bench: no Chromium cold start (${err.message})`);
}

// ---- 5. Memory after an hour of replay at 100 Hz
const memBefore = exports.memory.buffer.byteLength;
const hour = pkg.Navigator.withOptions({ method: 'pdr' });
for (let i = 0; i < 360_000; i++) {
  const t = i / 100;
  hour.pushAccel(t, 0.2 * Math.sin(Math.PI * 1.8 * t), 5.6 + 2.5 * Math.sin(2 * Math.PI * 1.8 * t), 8.0);
  hour.pushGyro(t, 0.01, 0.02, 0.01 * Math.sin(0.1 * t));
}
const memAfter = exports.memory.buffer.byteLength;
const hourSteps = hour.state().steps;

// ---- 6. The trail a page draws each frame, at 10 min and at 8 h of walking (fused, 100 Hz)
const walker = pkg.Navigator.withOptions({ method: 'fused' });
const trailAt = [];
const memTrail0 = exports.memory.buffer.byteLength;
let ti = 0;
for (const until of [3600, 8 * 3600]) {
  for (; ti < until * 100; ti++) {
    const t = ti / 100;
    walker.pushAccel(t, 0.2 * Math.sin(Math.PI * 1.8 * t), 5.6 + 2.5 * Math.sin(2 * Math.PI * 1.8 * t), 8.0);
    walker.pushGyro(t, 0.01, 0.02, 0.2 * Math.sin(0.05 * t));
  }
  const time = (fn) => {
    const ms = [];
    for (let k = 0; k < 41; k++) {
      const w0 = performance.now();
      sink += fn().length;
      ms.push(performance.now() - w0);
    }
    return ms.sort((a, b) => a - b)[20];
  };
  trailAt.push({ s: until, trailMs: time(() => walker.trail()), copyMs: time(() => walker.trajectory()), points: walker.trajectory().length / 3, mem: exports.memory.buffer.byteLength });
}
const [t1h, t8h] = trailAt;

// ---- 7. The map-aided method (last: its 5,000-particle runs grow the linear memory the rows above measure): a site1 walk replayed on its floor's plan, and the plan reader
const MALL_FLOOR = path.resolve(repoRoot, '../shared/data/ms-indoor/site1/F1');
const MALL_LOG = path.join(MALL_FLOOR, '5dda0214c5b77e0006b17406.txt.gz');
const LARGEST_PLAN = path.resolve(repoRoot, '../shared/data/ms-indoor/site1/B1/geojson_map.json');
const mapRows = [];
if (existsSync(MALL_LOG) && existsSync(LARGEST_PLAN)) {
  const bytes = new Uint8Array(readFileSync(MALL_LOG));
  const planText = readFileSync(path.join(MALL_FLOOR, 'geojson_map.json'), 'utf8');
  const plan = pkg.FloorPlan.fromGeoJson(planText);
  const w = readFileSync(path.join(repoRoot, 'models', 'dl-velocity.safetensors'));
  const m = readFileSync(path.join(repoRoot, 'models', 'dl-velocity.json'), 'utf8');
  let duration = 0;
  // The peers in the same run: the same walk by the same motion model without the plan.
  const plainMs = best(5, () => { const r = pkg.replayLog(bytes, 'log', { method: 'gyro' }); duration = r.summary().duration_s; r.free(); });
  const plainFusedMs = best(5, () => { const r = pkg.replayLog(bytes, 'log', { method: 'fused' }); r.free(); });
  const plainDlMs = best(5, () => { const r = pkg.replayLog(bytes, 'log', { method: 'fused' }, w, m); r.free(); });
  for (const n of [1000, 5000]) {
    // The default with a plan: `map-gyro` (the steps on the gyroscope's heading; docs/map.md).
    const ms = best(5, () => { const r = pkg.replayLogOnPlan(bytes, 'log', plan, { declination_deg: -5.6, particles: { particles: n } }); r.free(); });
    const fusedMs = best(3, () => { const r = pkg.replayLogOnPlan(bytes, 'log', plan, { method: 'fused', declination_deg: -5.6, particles: { particles: n } }); r.free(); });
    const dlMs = best(3, () => { const r = pkg.replayLogOnPlan(bytes, 'log', plan, { method: 'fused', declination_deg: -5.6, particles: { particles: n } }, w, m); r.free(); });
    // With the model on the gyroscope's steps (`map-gyro-dl`, the default with a plan and a model).
    const gyroDlMs = best(3, () => { const r = pkg.replayLogOnPlan(bytes, 'log', plan, { declination_deg: -5.6, particles: { particles: n } }, w, m); r.free(); });
    // The same, the model on every other window (`speed_window_every` 2: a setting, not the default).
    const gyroDl2Ms = best(3, () => { const r = pkg.replayLogOnPlan(bytes, 'log', plan, { declination_deg: -5.6, particles: { particles: n, speed_window_every: 2 } }, w, m); r.free(); });
    mapRows.push([`map-aided replay (\`map-gyro\`, the default with a plan) of a ${f(duration, 0)} s site1 walk in wasm, parsing included, ${n} particles`, `${f(duration / (ms / 1000), 0)}× real time`, n === 1000 ? '≥ 1,000×' : '–',
      `${f(ms, 0)} ms, ${f(ms / plainMs, 2)}× the same replay without the plan (\`gyro\`, ${f(plainMs, 0)} ms); on the fused filter (\`map-fused\`) ${f(fusedMs, 0)} ms, ${f(fusedMs / plainFusedMs, 2)}× \`fused\` (${f(plainFusedMs, 0)} ms); with the dl-velocity model (\`map-fused-dl\`) ${f(dlMs, 0)} ms, ${f(duration / (dlMs / 1000), 0)}× real time, ${f(dlMs / plainDlMs, 2)}× \`fused-dl\` (${f(plainDlMs, 0)} ms); its speed on the gyroscope's steps (\`map-gyro-dl\`) ${f(gyroDlMs, 0)} ms, ${f(duration / (gyroDlMs / 1000), 0)}× real time, the model on every other window ${f(gyroDl2Ms, 0)} ms, ${f(duration / (gyroDl2Ms / 1000), 0)}×`]);
  }
  plan.free();
  const big = readFileSync(LARGEST_PLAN, 'utf8');
  let d = null;
  const readMs = best(5, () => { const p = pkg.FloorPlan.fromGeoJson(big); d = p.diagnostics(); p.free(); });
  const parseMs = best(5, () => { sink += JSON.parse(big).features.length; });
  mapRows.push([`plan reader, the largest floor (site1 B1, ${(big.length / 1024).toFixed(0)} KiB of GeoJSON) in wasm`, `${f(readMs, 1)} ms`, '–',
    `${f(readMs / parseMs, 1)}× the time of \`JSON.parse\` alone on it (${f(parseMs, 1)} ms); ${d.obstacles} obstacles, ${d.edges} edges, index ${(d.index_bytes / 1024).toFixed(0)} KiB`]);
}

// ---- the table
const rows = [
  ['Madgwick MARG update from JS: wasm vs `ahrs` (JS)', `${f(ahrsNs / wasmNs, 2)}× faster`, '≥ 3×', `wasm ${f(wasmNs, 0)} ns, ahrs ${f(ahrsNs, 0)} ns per update`],
  ['Madgwick MARG update: wasm from JS vs native', `${f(wasmNs / native.madgwick_ns_per_update, 2)}× native's time`, '–', `native ${f(native.madgwick_ns_per_update, 0)} ns`],
  ['model window (dl-velocity, 200 × 6): wasm (fused kernel, the default) / onnxruntime-web (wasm, 1 thread)', f(fusedMs / ortMs, 2), '≤ 1.0', `fused ${f(fusedMs, 2)} ms, ort ${f(ortMs, 2)} ms, native ${f(native.model_window_ms, 2)} ms; outputs agree to ${maxDiff.toExponential(1)}`],
  ['model window: wasm (tract-core graph, the reference engine) / onnxruntime-web', f(tractMs / ortMs, 2), '–', `tract ${f(tractMs, 2)} ms; native ${f(native.model_window_tract_ms, 2)} ms`],
  ...replays.map((r) => [`\`${r.name}\` replay of a ${f(r.duration, 0)} s IPIN trial in wasm, parsing included`, `${f(r.duration / (r.totalMs / 1000), 0)}× real time`, r.name === 'pdr' ? '≥ 5,000×' : r.name === 'fused' ? '≥ 500×' : '–',
    `${f(r.samples / (r.totalMs / 1000) / 1e6, 2)} M samples/s; parse ${f(r.parseMs, 0)} ms + navigate ${f(r.navMs, 0)} ms (native: ${f(r.nativeParseMs, 0)} + ${f(r.nativeNavMs, 0)} ms); ${f(r.totalMs / gunzipMs, 2)}× the time Node's zlib takes only to inflate the file (${f(gunzipMs, 1)} ms)`]),
  ...mapRows,
  ...(native.floor_stage ? [['floor stage in the native `pdr` replay of the IPIN trial: the lift rides looked for in every accelerometer sample (no barometer) / no floor work', f(native.floor_stage.lift_s / native.floor_stage.none_s, 3), 'in the noise (≤ 1.05)',
    `lift detector ${f(native.floor_stage.lift_s * 1000, 2)} ms, with the barometer instead (its altimeter) ${f(native.floor_stage.barometer_s * 1000, 2)} ms (${f(native.floor_stage.barometer_s / native.floor_stage.none_s, 3)}×), neither ${f(native.floor_stage.none_s * 1000, 2)} ms; best of 5, interleaved`]] : []),
  ['package .wasm gzipped / onnxruntime-web\'s', f(gz(wasmBytes) / gz(ortBytes), 2), '≤ 0.33', `${(wasmBytes.length / 1024).toFixed(0)} KiB raw, ${(gz(wasmBytes) / 1024).toFixed(0)} KiB gz; ${path.basename(ortWasmFile)} ${(ortBytes.length / 1024).toFixed(0)} KiB raw, ${(gz(ortBytes) / 1024).toFixed(0)} KiB gz`],
  ['cold start, instantiate → first position, headless Chromium', `${f(coldChromeMs, 0)} ms`, '< 300 ms', 'median of 5 page loads (module fetch and compile included)'],
  ['cold start in Node (initSync → first position)', `${f(coldNodeMs, 0)} ms`, '–', ''],
  ['wasm linear memory after an hour of replay (100 Hz)', `${(memAfter / 1048576).toFixed(1)} MiB`, 'bounded', `${(memBefore / 1048576).toFixed(1)} MiB before; ${hourSteps} steps`],
  ['`fused` trail, one frame (`Navigator.trail()`: the smoother\'s ring smoothed again, the trail copied out) at 8 h of walking / at 1 h', f(t8h.trailMs / t1h.trailMs, 2), 'bounded',
    `8 h: ${f(t8h.trailMs, 2)} ms for ${t8h.points} points, of which copying as many points out (\`trajectory()\`) ${f(t8h.copyMs, 2)} ms; 1 h: ${f(t1h.trailMs, 2)} ms, ${t1h.points} points (copy ${f(t1h.copyMs, 2)} ms); ring pass alone (trail − copy) ${f(t8h.trailMs - t8h.copyMs, 2)} / ${f(t1h.trailMs - t1h.copyMs, 2)} ms; linear memory ${(memTrail0 / 1048576).toFixed(1)} → ${(t1h.mem / 1048576).toFixed(1)} → ${(t8h.mem / 1048576).toFixed(1)} MiB`],
];
console.log(`| measure | result | goal | details |\n|---|---|---|---|\n${rows.map((r) => `| ${r.join(' | ')} |`).join('\n')}`);
console.log(`\n(${process.version}, ${new Date().toISOString()}; sink ${sink.toFixed(3)})`);
