// Demo page for inertial-nav: replays the embedded synthetic walk on load,
// replays dropped/selected sensor logs and recorded sessions, and runs live
// navigation from the phone's devicemotion and orientation events (or the
// Generic Sensor API), recording them on request, with the navigation method picked in #method:
// PDR, or a learned model whose two files (weights .safetensors, metadata
// .json) are fetched once from /models/ (the package's own models/). All
// navigation and drawing happens in Rust (pkg/inertial_nav.js, built by
// scripts/build.mjs).
//
// Test hooks: window.inavReady, window.inavDone, window.inavFinal (the
// Replay summary at the end of an animation), window.inavSource (what is
// being replayed), window.inavError (last error message), window.inavLive
// (the live Navigator), window.inavWasm (the module, for tests),
// window.inavMethod (the method selected in #method: 'fused-dl' (the default), 'pdr', 'fused', 'dl-velocity' or
// 'dl-heading'; changing it resets inavDone and, unless live navigation runs,
// replays the demo walk with that method).
// window.inavCapabilities (what the live browser delivers: sensors, rates),
// window.inavRecording (the Blob of the last recorded session), window.inavRenderer
// (the Renderer on #track), window.inavCdf (landmark errors per method after a replay),
// window.inavPlan ({ name, synthetic, diagnostics } of the floor plan in use, or null),
// window.inavMap (the map-aided replay's MapDiagnostics at its end, or null).
// Floor plans: the demo walk is replayed on the synthetic plan the library generates
// (FloorPlan.synthetic()); a GeoJSON plan dropped or opened (alone or beside a log) becomes the
// plan, and a log is then replayed on it with the map-aided method (replayLogOnPlan), the
// selected method beside it placed on the plan.
// URL parameters: ?anim_s=N sets the replay animation length (0 = no
// animation); ?record starts recording with live navigation;
// ?accel_sign=spec|inverted overrides the platform's acceleration sign guess.
import init, * as inav from '/pkg/inertial_nav.js';

const $ = (id) => document.getElementById(id);
const canvas = $('track');
const ui = {
  steps: $('steps'),
  distance: $('distance'),
  heading: $('heading'),
  position: $('position'),
  carry: $('carry'),
  floor: $('floor'),
  north: $('north'),
  uncertainty: $('uncertainty'),
  status: $('status'),
  error: $('error'),
  startLive: $('start-live'),
  replayDemo: $('replay-demo'),
  fileInput: $('log-file'),
  dropZone: $('drop-zone'),
  method: $('method'),
  source: $('source'),
  mode: $('mode'),
  speed: $('speed'),
  compare: $('compare'),
  follow: $('follow'),
  progress: $('progress'),
  cdf: $('cdf'),
  skipBad: $('skip-bad'),
  record: $('record'),
  download: $('download'),
  particles: $('particles'),
  planName: $('plan-name'),
  declination: $('declination'),
  clearPlan: $('clear-plan'),
};

/** The methods of #method, as the page names them in its status line. */
const METHOD_LABELS = { 'fused-dl': 'fused filter + learned speed', pdr: 'PDR', gyro: 'gyroscope heading', 'gyro-dl': 'gyroscope heading + learned speed', fused: 'fused filter', 'dl-velocity': 'learned velocity', 'dl-heading': 'thesis heading model' };
/** The model file each method needs (none for the others). */
const MODEL_OF = { 'fused-dl': 'dl-velocity', 'gyro-dl': 'dl-velocity', 'dl-velocity': 'dl-velocity', 'dl-heading': 'dl-heading' };
/** The methods whose model is for the plan only: off a plan, `gyro-dl` is `gyro` (the learned
 * speed on the gyroscope's steps is the map-aided `map-gyro-dl`; docs/map.md). */
const PLAN_ONLY_MODEL = new Set(['gyro-dl']);

const params = new URLSearchParams(location.search);
const ANIM_S = params.has('anim_s') ? Math.max(0, Math.min(120, Number(params.get('anim_s')) || 0)) : 4;

window.inavReady = false;
window.inavDone = false;
window.inavFinal = null;
window.inavSource = null;
window.inavError = null;
window.inavLive = null;
window.inavMethod = selectedMethod();

let generation = 0; // bumped to cancel whatever animation loop is running
let replay = null; // current Replay (freed when replaced)
let replayExtras = []; // [{ label, r }]: the compared methods' Replays of the same input
let live = null; // { nav, events, started } while live navigation runs
let lastNav = null; // last Navigator (kept after stop so its track stays visible)
let redraw = null; // redraws the current view (after a resize)
let renderer = null; // the Renderer on #track (drag, pinch, wheel; double-click fits)
const models = new Map(); // method -> Promise<{ weights: Uint8Array, metadata: string }>
let plan = null; // { fp: FloorPlan, name, synthetic }: the floor plan drawn now
let userPlan = null; // the plan the user opened (logs are replayed on it), or null
let methodChosen = false; // whether the user picked a method (a plan then keeps it)
let syntheticPlan = null; // FloorPlan.synthetic(), made once

// ---------------------------------------------------------------- helpers

function fmt(v, digits, unit = '') {
  return Number.isFinite(v) ? `${v.toFixed(digits)}${unit}` : '–';
}

/** Writes `text` into `el` only when it differs (an unchanged readout costs no layout or paint). */
function setText(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

function showState(s) {
  if (!s) return;
  setText(ui.steps, Number.isFinite(s.steps) ? String(s.steps) : '–');
  setText(ui.distance, fmt(s.distance_m, 1, ' m'));
  setText(ui.heading, fmt(s.heading_deg, 0, '°'));
  setText(ui.position, Number.isFinite(s.x_m) && Number.isFinite(s.y_m)
    ? `${s.x_m.toFixed(1)}, ${s.y_m.toFixed(1)} m` : '–');
  // Recognised from the last 4 s of walking (the default step detector picks its detector by it).
  setText(ui.carry, s.carry_position ?? '–');
  // From the start floor (0): the barometer's, or a lift ride the accelerometer saw.
  setText(ui.floor, Number.isFinite(s.floor) ? String(s.floor) : '–');
}

/** How sure the live estimate is (method fused): whether the absolute heading has been fixed
 * (before it, the map direction is the first field sample's) and the position's 1σ (the larger
 * semi-axis of the ellipse drawn at the dot). */
function showCertainty(diag, cov) {
  setText(ui.north, diag ? (diag.heading_fixed ? 'fixed' : 'provisional') : '–');
  const fixed = diag ? String(Boolean(diag.heading_fixed)) : '';
  if (ui.north.dataset.fixed !== fixed) ui.north.dataset.fixed = fixed;
  if (cov && Number.isFinite(cov.ee_m2) && Number.isFinite(cov.nn_m2)) {
    const m = (cov.ee_m2 + cov.nn_m2) / 2;
    const d = Math.sqrt(((cov.ee_m2 - cov.nn_m2) / 2) ** 2 + (cov.en_m2 ?? 0) ** 2);
    setText(ui.uncertainty, fmt(Math.sqrt(Math.max(m + d, 0)), 1, ' m'));
  } else {
    setText(ui.uncertainty, '–');
  }
}

/** serde-wasm-bindgen turns some Rust structs into a JS Map; the page wants
 * plain objects either way. */
function plain(v) {
  return v instanceof Map ? Object.fromEntries(v) : v;
}

function setStatus(text) {
  setText(ui.status, text);
}

function errorMessage(err) {
  if (err instanceof Error) return err.message;
  if (typeof err === 'string') return err;
  try {
    return JSON.stringify(err);
  } catch {
    return String(err);
  }
}

function showError(err) {
  const msg = errorMessage(err);
  window.inavError = msg;
  ui.error.textContent = msg;
  ui.error.hidden = false;
}

function clearError() {
  window.inavError = null;
  ui.error.textContent = '';
  ui.error.hidden = true;
}

// ---------------------------------------------------------------- models

/** 'handheld' or 'foot' (#mode). */
function selectedMode() {
  return ui.mode && ui.mode.value === 'foot' ? 'foot' : 'handheld';
}

/** Options for the methods that need no model (`undefined`: the default, pdr). */
function methodOptions(method) {
  if (selectedMode() === 'foot') return { mode: 'foot' };
  if (method === 'gyro' || method === 'gyro-dl') return { method: 'gyro' };
  return method === 'fused' || method === 'fused-dl' ? { method: 'fused' } : { method: 'pdr' };
}

/** The options beside a model: `fused-dl` is the fused filter given the dl-velocity model; the
 * learned methods take the model's own. */
function modelOptions(method) {
  return method === 'fused-dl' ? { method: 'fused' } : {};
}

/** The model a method runs with off the plan: none for the plan-only ones. */
function offPlanModel(method, model) {
  return PLAN_ONLY_MODEL.has(method) ? null : model;
}

/** The label of `method` off the plan. */
function offPlanLabel(method) {
  return PLAN_ONLY_MODEL.has(method) ? METHOD_LABELS.gyro : METHOD_LABELS[method];
}

/** The model-free methods replayed beside the selected one when #compare is on. */
function comparedMethods(method) {
  if (!ui.compare?.checked || selectedMode() === 'foot') return [];
  return ['pdr', 'fused'].filter((m) => m !== method);
}

function selectedMethod() {
  const m = ui.method ? ui.method.value : 'pdr';
  return Object.hasOwn(METHOD_LABELS, m) ? m : 'fused-dl';
}

async function fetchOk(url) {
  let res;
  try {
    res = await fetch(url);
  } catch (err) {
    throw new Error(`Could not fetch ${url}: ${errorMessage(err)}`);
  }
  if (!res.ok) throw new Error(`Could not fetch ${url}: HTTP ${res.status}`);
  return res;
}

/** The learned model of `method`, fetched from /models/ once (a failed fetch
 * is retried next time); null for PDR, which needs none. */
function loadModel(method) {
  const file = MODEL_OF[method];
  if (!file || selectedMode() === 'foot') return Promise.resolve(null);
  let p = models.get(file);
  if (!p) {
    p = (async () => {
      const [w, m] = await Promise.all([
        fetchOk(`/models/${file}.safetensors`),
        fetchOk(`/models/${file}.json`),
      ]);
      return { weights: new Uint8Array(await w.arrayBuffer()), metadata: await m.text() };
    })();
    models.set(file, p);
    p.catch(() => {
      if (models.get(file) === p) models.delete(file);
    });
  }
  // The defaults without their model are `fused` and, on a plan, `map-gyro` (a clear fallback,
  // said in the status).
  if (method === 'fused-dl' || method === 'gyro-dl') {
    const without = method === 'fused-dl' ? 'the fused filter' : "the gyroscope's steps";
    return p.catch((err) => {
      setStatus(`The learned speed model could not be loaded (${errorMessage(err)}): ${without} run${method === 'fused-dl' ? 's' : ''} without it`);
      return null;
    });
  }
  return p;
}

// ---------------------------------------------------------------- floor plans

/** The demo's map-aided replay: declination 0 (the synthetic walk's field points to true north)
 * and 300 particles (its corridors are narrow; the page loads faster than with 1,000). */
const DEMO_MAP = { declination_deg: 0, particles: { particles: 300 } };

/** The motion methods the map-aided method runs on (the learned ones are not). */
const MAP_MOTION = new Set(['gyro-dl', 'gyro', 'fused-dl', 'fused', 'pdr']);

/** Whether `method` is run on the plan: a handheld motion method with a plan in use. */
function onPlan(method, p = plan) {
  return Boolean(p) && selectedMode() === 'handheld' && MAP_MOTION.has(method);
}

/** The map-aided method's options: the motion model's, the site's declination (#declination;
 * empty: the World Magnetic Model's at the plan's place, computed by the library). */
function planOptions(method, extra = {}) {
  const text = ui.declination?.value ?? '';
  const d = Number(text);
  const declination = text.trim() !== '' && Number.isFinite(d) ? { declination_deg: d } : {};
  // The motion model always named (the library's default on a plan would be `gyro`).
  return { ...methodOptions(method), ...declination, ...extra };
}

/** Draws `p` ({ fp, name, synthetic } or null) under the tracks. */
function usePlan(p) {
  plan = p;
  if (p) renderer.setPlan(p.fp); else renderer.clearPlan();
  renderer.setParticles(new Float64Array(0));
  window.inavPlan = p ? { name: p.name, synthetic: p.synthetic, diagnostics: plain(p.fp.diagnostics()) } : null;
}

/** The user's plan (or null: none), which the next logs are replayed on. */
function setUserPlan(p) {
  if (userPlan && userPlan !== p) userPlan.fp.free();
  userPlan = p;
  const wmm = p ? p.fp.declinationDeg() : undefined;
  ui.planName.textContent = p ? `${p.name}${wmm === undefined ? '' : `, declination ${fmt(wmm, 1, '°')} (WMM, today)`}` : 'none (the demo walk is shown on its own)';
  ui.clearPlan.disabled = !p;
}

/** The demo's plan: the synthetic walk's own, generated by the library. */
function demoPlan() {
  if (!syntheticPlan) syntheticPlan = inav.FloorPlan.synthetic();
  return { fp: syntheticPlan, name: 'synthetic demo plan', synthetic: true };
}

/** Reads a GeoJSON plan file; throws with the reader's message. */
async function readPlan(file) {
  const text = await file.text();
  const fp = inav.FloorPlan.fromGeoJson(text);
  const d = plain(fp.diagnostics());
  const name = `${file.name} (${d.obstacles} obstacles${d.degraded ? ', degraded: self-intersecting rings' : ''})`;
  return { fp, name, synthetic: false };
}

/** Whether `file` is a floor plan (GeoJSON) rather than a sensor log. */
function isPlanFile(file) {
  return /\.(geo)?json$/i.test(file.name) || file.type === 'application/geo+json' || file.type === 'application/json';
}

// ---------------------------------------------------------------- replay


/** Start a replay: stops live navigation and any running animation at once
 * (before the log or the model has loaded). Returns the generation that the
 * replay owns; it is abandoned if another action starts meanwhile. */
function beginReplay() {
  clearError();
  stopLive();
  const gen = ++generation;
  window.inavDone = false;
  window.inavFinal = null;
  return gen;
}

/** Seconds of animation for a replay of `duration_s` (#speed: fit into ANIM_S, or ×1, ×10, ×60). */
function animationSeconds(duration_s) {
  const v = ui.speed ? ui.speed.value : 'fit';
  if (v === 'fit' || ANIM_S === 0) return ANIM_S;
  const k = Number(v);
  return Number.isFinite(k) && k > 0 && Number.isFinite(duration_s) ? duration_s / k : ANIM_S;
}

/** Draws the landmark error CDFs of the replays that have them (#cdf), or hides it. */
function showCdf(replays) {
  const scored = replays.filter(({ r }) => r.landmarkErrors().length > 0);
  ui.cdf.hidden = scored.length === 0;
  window.inavCdf = null;
  if (scored.length === 0) return;
  const errs = scored.map(({ r }) => Array.from(r.landmarkErrors()));
  inav.drawCdf(ui.cdf, new Float64Array(errs.flat()), new Uint32Array(errs.map((e) => e.length)),
    scored.map(({ r, label }) => `${label} (${r.mapDiagnostics() ? 'on the plan' : 'start-pose'})`).join('\n'));
  window.inavCdf = Object.fromEntries(scored.map(({ label }, i) => [label, errs[i]]));
}

/** Animate a Replay (with `extras`, other methods on the same input, overlaid) from its start
 * to its end time at the speed of #speed, with a progress bar. */
function playReplay(r, source, gen, method, extras = []) {
  if (gen !== generation) {
    r.free();
    for (const e of extras) e.r.free();
    return;
  }
  const label = r.mapDiagnostics() ? `map + ${METHOD_LABELS[method]}` : offPlanLabel(method);
  if (replay && replay !== r) replay.free();
  for (const e of replayExtras) e.r.free();
  replay = r;
  replayExtras = extras;
  window.inavDone = false;
  window.inavFinal = null;
  window.inavSource = source;

  const summary = plain(r.summary());
  const t0 = summary.start_t_s;
  const t1 = summary.end_t_s;
  let t = t0;
  renderer.clearTracks();
  renderer.setFollow(false);
  renderer.fit();
  renderer.setTrack(selectedMode() === 'foot' ? 'foot-mounted' : label, r.path());
  for (const e of extras) renderer.setTrack(e.label, e.r.path());
  renderer.setLandmarks(r.landmarks());
  renderer.setGaps(r.gaps());
  renderer.setParticles(new Float64Array(0));
  ui.cdf.hidden = true;
  window.inavMap = null;
  redraw = () => {
    renderer.setTime(t);
    renderer.draw();
  };
  const anim = animationSeconds(summary.duration_s);
  setStatus(`Replaying ${source} (${label}): ${fmt(summary.duration_s, 0, ' s')} of walking`);
  const wallStart = performance.now();

  const frame = (now) => {
    if (gen !== generation) return; // superseded; r may already be freed
    try {
      const f = anim > 0 ? Math.min(1, Math.max(0, (now - wallStart) / (anim * 1000))) : 1;
      t = f >= 1 ? t1 : t0 + (t1 - t0) * f;
      ui.progress.value = f;
      redraw();
      const st = plain(r.stateAt(t));
      if (f < 1) {
        showState(st);
        requestAnimationFrame(frame);
        return;
      }
      const final = plain(r.summary());
      // At the end, the walk as the method finally tells it (the fused methods rescale the
      // distance walked so far as they learn the step length).
      showState({ ...st, distance_m: final.distance_m, x_m: final.final_x_m, y_m: final.final_y_m });
      showCdf([{ r, label }, ...extras]);
      const onPlanR = [r, ...extras.map((e) => e.r)].find((x) => x.mapDiagnostics());
      const map = onPlanR ? plain(onPlanR.mapDiagnostics()) : null;
      window.inavMap = map;
      if (map && ui.particles?.checked) {
        renderer.setParticles(onPlanR.particles());
        renderer.draw();
      }
      window.inavFinal = final;
      window.inavDone = true;
      window.inavWarning = final.truncated ?? (final.bad_lines ? `${final.bad_lines} malformed lines skipped` : null);
      setStatus(
        `${source} (${label}): ${final.steps} steps, ${fmt(final.distance_m, 1, ' m')} in ${fmt(final.duration_s, 0, ' s')}` +
        (final.landmarks ? `, ${final.landmarks} landmarks` : '') +
        (final.truncated ? ` (warning: ${final.truncated})` : '') +
        (final.bad_lines ? ` (warning: ${final.bad_lines} malformed line${final.bad_lines > 1 ? 's' : ''} skipped; the first: ${final.first_bad_line})` : ''),
      );
    } catch (err) {
      showError(err);
    }
  };
  requestAnimationFrame(frame);
}

async function replayDemo() {
  const method = selectedMethod();
  const gen = beginReplay();
  try {
    if (MODEL_OF[method]) setStatus(`Loading the ${METHOD_LABELS[method]} model…`);
    const model = await loadModel(method);
    if (gen !== generation) return;
    // The demo walk on its own plan: the selected method placed on it at the first landmark,
    // and beside it the map-aided method on the same motion model (declination 0: the
    // synthetic walk's field points to true north).
    const p = demoPlan();
    usePlan(p);
    const plainModel = offPlanModel(method, model);
    const r = plainModel
      ? inav.replaySynthetic(modelOptions(method), plainModel.weights, plainModel.metadata)
      : inav.replaySynthetic(methodOptions(method));
    r.placeOn(p.fp);
    const extras = [];
    if (onPlan(method, p)) {
      const m = model
        ? inav.replaySyntheticOnPlan(p.fp, planOptions(method, DEMO_MAP), model.weights, model.metadata)
        : inav.replaySyntheticOnPlan(p.fp, planOptions(method, DEMO_MAP));
      extras.push({ label: `map + ${METHOD_LABELS[method]}`, r: m });
    }
    for (const m of comparedMethods(method)) {
      const e = inav.replaySynthetic(methodOptions(m));
      e.placeOn(p.fp);
      extras.push({ label: METHOD_LABELS[m], r: e });
    }
    playReplay(r, 'synthetic', gen, method, extras);
  } catch (err) {
    if (gen !== generation) return;
    showError(err);
    setStatus(`Could not replay the demo walk (${METHOD_LABELS[method]})`);
  }
}

/** Opened or dropped files: a floor plan (GeoJSON) becomes the plan; a log is replayed (on the
 * plan, when one of the user's is in use). */
async function loadFiles(files) {
  const list = Array.from(files ?? []);
  const planFile = list.find(isPlanFile);
  const logFile = list.find((f) => !isPlanFile(f));
  if (planFile) {
    clearError();
    try {
      const p = await readPlan(planFile);
      setUserPlan(p);
      usePlan(p);
      // On a plan the best motion model is the gyroscope's steps with the learned speed
      // (`map-gyro-dl`, docs/map.md): a plan the user opens switches the default selection to
      // it; a method the user chose stays.
      if (ui.method && !methodChosen && ui.method.value === 'fused-dl') {
        ui.method.value = 'gyro-dl';
        window.inavMethod = 'gyro-dl';
      }
      if (!logFile) {
        beginReplay();
        renderer.clearTracks();
        renderer.setLandmarks(new Float64Array(0));
        renderer.fit();
        renderer.draw();
        redraw = () => renderer.draw();
        setStatus(`Floor plan ${p.name}: drop a log of a walk on it`);
        window.inavDone = true;
        return;
      }
    } catch (err) {
      showError(err);
      setStatus(`Could not read the floor plan ${planFile.name}`);
      if (!logFile) return;
    }
  }
  if (logFile) await loadFile(logFile);
}

async function loadFile(file) {
  if (!file) return;
  const method = selectedMethod();
  const gen = beginReplay();
  setStatus(`Reading ${file.name}…`);
  // The demo's plan is the demo walk's, not this log's: the log goes on the user's plan.
  usePlan(userPlan);
  try {
    const [bytes, model] = await Promise.all([
      file.arrayBuffer().then((b) => new Uint8Array(b)),
      loadModel(method),
    ]);
    if (gen !== generation) return;
    // The reader's rule for malformed lines, as `inav replay --skip-bad-lines`.
    const reader = ui.skipBad?.checked ? { skip_bad_lines: true } : {};
    const opts = (m) => ({ ...(methodOptions(m) ?? {}), ...reader });
    const plainModel = offPlanModel(method, model);
    const plainReplay = () => (plainModel
      ? inav.replayLog(bytes, file.name, { ...modelOptions(method), ...reader }, plainModel.weights, plainModel.metadata)
      : inav.replayLog(bytes, file.name, opts(method)));
    if (onPlan(method)) {
      let r = null;
      try {
        r = model
          ? inav.replayLogOnPlan(bytes, file.name, plan.fp, planOptions(method, reader), model.weights, model.metadata)
          : inav.replayLogOnPlan(bytes, file.name, plan.fp, planOptions(method, reader));
      } catch (err) {
        // A walk the plan cannot place is replayed without it (and the reason shown).
        showError(err);
      }
      if (r) {
        const beside = plainReplay();
        const extras = ui.compare?.checked && beside.placeOn(plan.fp) ? [{ label: offPlanLabel(method), r: beside }] : (beside.free(), []);
        playReplay(r, file.name, gen, method, extras);
        return;
      }
      usePlan(null);
    }
    const r = plainReplay();
    if (plan && !r.placeOn(plan.fp)) usePlan(null);
    const extras = comparedMethods(method).map((m) => ({ label: METHOD_LABELS[m], r: inav.replayLog(bytes, file.name, opts(m)) }));
    if (plan) for (const e of extras) e.r.placeOn(plan.fp);
    playReplay(r, file.name, gen, method, extras);
  } catch (err) {
    if (gen !== generation) return;
    showError(err);
    setStatus(`Could not replay ${file.name}`);
  }
}

// ---------------------------------------------------------------- live

function num(v) {
  // Missing sensor values (null) go to Rust as undefined (NaN for an f64
  // argument); Rust rejects and counts such samples.
  return v == null ? undefined : v;
}

/** WebKit (every browser on iOS and iPadOS) delivers accelerationIncludingGravity
 * with the opposite sign to the specification and Chromium; the library flips it
 * back when told (option accel_sign). ?accel_sign=spec|inverted overrides the guess. */
function platformAccelSign() {
  const forced = params.get('accel_sign');
  if (forced === 'spec' || forced === 'inverted') return forced;
  const ua = navigator.userAgent || '';
  const ios = /iPad|iPhone|iPod/.test(ua) || (/Macintosh/.test(ua) && navigator.maxTouchPoints > 1);
  return ios ? 'inverted' : 'spec';
}

/** What the page records about the device in a session's header. */
function deviceInfo() {
  return {
    user_agent: navigator.userAgent,
    platform: navigator.userAgentData?.platform ?? navigator.platform ?? null,
    language: navigator.language,
    screen: { width: screen.width, height: screen.height, device_pixel_ratio: window.devicePixelRatio || 1,
      orientation: screen.orientation?.type ?? null },
    started: new Date().toISOString(),
    time_origin_ms: performance.timeOrigin,
  };
}

function onDeviceMotion(event) {
  // A hidden page is not navigated: some browsers still deliver (stale or
  // throttled) events in the background; the pause is a gap instead.
  if (!live || document.hidden) return;
  const a = event.accelerationIncludingGravity;
  const r = event.rotationRate;
  live.events += 1;
  live.nav.pushDeviceMotion(
    event.timeStamp,
    num(a?.x), num(a?.y), num(a?.z),
    num(r?.alpha), num(r?.beta), num(r?.gamma),
    num(event.interval),
  );
}

function onDeviceOrientation(event) {
  if (!live || document.hidden) return;
  // With deviceorientationabsolute available, the plain event is relative in Chromium: skip it.
  if (event.type === 'deviceorientation' && live.absoluteEvents) return;
  live.events += 1;
  live.nav.pushDeviceOrientation(
    event.timeStamp, num(event.alpha), num(event.beta), num(event.gamma),
    event.type === 'deviceorientationabsolute' ? true : Boolean(event.absolute),
    num(event.webkitCompassHeading),
  );
}

function onVisibility(event) {
  if (live) live.nav.pushVisibility(event.timeStamp, document.hidden);
}

/** The Generic Sensor API sources (Chrome, Edge), started at `hz`; [] when the
 * browser has none or refuses them. */
function startGenericSensors(hz) {
  const sensors = [];
  const add = (Ctor, onReading) => {
    if (typeof Ctor !== 'function') return;
    try {
      const s = new Ctor({ frequency: hz, referenceFrame: 'device' });
      s.addEventListener('reading', () => {
        if (live) {
          live.events += 1;
          onReading(s);
        }
      });
      s.addEventListener('error', (e) => showError(`${Ctor.name}: ${e.error?.name ?? 'error'} ${e.error?.message ?? ''}`));
      s.start();
      sensors.push(s);
    } catch (err) {
      showError(`${Ctor.name}: ${errorMessage(err)}`);
    }
  };
  add(window.Accelerometer, (s) => live.nav.pushAccelerometer(s.timestamp, s.x, s.y, s.z));
  add(window.Gyroscope, (s) => live.nav.pushGyroscope(s.timestamp, s.x, s.y, s.z));
  add(window.AbsoluteOrientationSensor, (s) => {
    const q = s.quaternion;
    if (q) live.nav.pushAbsoluteOrientation(s.timestamp, q[0], q[1], q[2], q[3]);
  });
  return sensors;
}

/** iOS 13+ asks for motion and orientation permission, both from the same click:
 * both requests start before the first await. */
async function requestSensorPermission() {
  const asks = [window.DeviceMotionEvent, window.DeviceOrientationEvent]
    .filter((E) => E && typeof E.requestPermission === 'function')
    .map((E) => E.requestPermission());
  const answers = await Promise.all(asks);
  const refused = answers.find((a) => a !== 'granted');
  if (refused) throw new Error(`Motion sensor permission: ${refused}`);
}

function stopLive() {
  if (!live) return;
  window.removeEventListener('devicemotion', onDeviceMotion);
  window.removeEventListener('deviceorientation', onDeviceOrientation);
  window.removeEventListener('deviceorientationabsolute', onDeviceOrientation);
  document.removeEventListener('visibilitychange', onVisibility);
  for (const s of live.generic) s.stop();
  if (live.recording) stopRecording();
  if (live.onTap) canvas.removeEventListener('click', live.onTap);
  live = null;
  ui.startLive.textContent = 'Start live navigation';
  ui.startLive.classList.remove('live');
  ui.startLive.classList.add('primary');
  ui.record.disabled = true;
}

// ------------------------------------------------------------ recording

/** Moves what the navigator recorded into the file being built: small chunks are
 * gathered and folded into a Blob every MiB, so the page holds at most about a
 * MiB of it in JavaScript however long the session. */
function drainRecording(final = false) {
  const rec = live?.recording;
  if (!rec) return;
  const chunk = final ? live.nav.stopRecording() : live.nav.takeRecording();
  if (chunk && chunk.length) {
    rec.pending.push(chunk);
    rec.pendingBytes += chunk.length;
    rec.bytes += chunk.length;
  }
  if (rec.pendingBytes >= (1 << 20) || final) {
    rec.blobs.push(new Blob(rec.pending));
    rec.pending = [];
    rec.pendingBytes = 0;
  }
}

function startRecording() {
  if (!live || live.recording) return;
  live.nav.startRecording(deviceInfo());
  live.recording = { blobs: [], pending: [], pendingBytes: 0, bytes: 0, started: new Date() };
  window.inavRecording = null;
  ui.record.textContent = 'Stop recording';
  ui.record.classList.add('live');
  ui.download.hidden = true;
}

function stopRecording() {
  const rec = live?.recording;
  if (!rec) return;
  drainRecording(true);
  live.recording = null;
  const blob = new Blob(rec.blobs, { type: 'text/plain' });
  window.inavRecording = blob;
  const stamp = rec.started.toISOString().replace(/[:]/g, '-').replace(/\..*$/, '');
  if (ui.download.href) URL.revokeObjectURL(ui.download.href);
  ui.download.href = URL.createObjectURL(blob);
  ui.download.download = `inertial-nav-session-${stamp}.txt`;
  ui.download.textContent = `Download the recording (${(blob.size / 1024).toFixed(0)} KiB)`;
  ui.download.hidden = false;
  ui.record.textContent = 'Record';
  ui.record.classList.remove('live');
}

function ratesText(c) {
  const hz = (v) => (v == null ? '–' : `${v.toFixed(0)} Hz`);
  const parts = [`accelerometer ${c.accelerometer ? hz(c.accel_hz) : 'none'}`, `gyroscope ${c.gyroscope ? hz(c.gyro_hz) : 'none'}`,
    `orientation ${c.orientation === 'none' ? 'none' : `${hz(c.orientation_hz)} (${c.orientation})`}`];
  if (c.gaps) parts.push(`${c.gaps} pause${c.gaps > 1 ? 's' : ''}`);
  if (c.accel_sign_suggested && c.accel_sign_suggested !== c.accel_sign) parts.push('acceleration sign looks inverted');
  return parts.join(', ');
}

async function startLive() {
  if (live) {
    stopLive();
    setStatus('Live navigation stopped');
    return;
  }
  clearError();
  if (!window.isSecureContext) {
    // Browsers hide the motion sensor interfaces from insecure pages.
    showError('Motion sensors need a secure page: open it over https (or on localhost)');
    setStatus('Live navigation needs a secure context');
    return;
  }
  if (!window.DeviceMotionEvent && !window.Accelerometer) {
    showError('This browser has no motion sensor events: live navigation needs a phone');
    return;
  }
  try {
    await requestSensorPermission();
  } catch (err) {
    showError(err);
    setStatus('Live navigation needs the motion sensors');
    return;
  }

  const method = selectedMethod();
  if (method === 'dl-heading' && selectedMode() === 'handheld') {
    // A browser gives no raw magnetometer: this model replays logs only.
    showError('The thesis heading model needs a magnetometer, which browsers do not give: it replays logs only. Pick another method for live navigation.');
    return;
  }
  const source = ui.source.value === 'generic' && window.Accelerometer ? 'generic' : 'events';
  const accelSign = platformAccelSign();
  const gen = ++generation; // stops a running replay animation
  let nav;
  try {
    if (MODEL_OF[method]) setStatus(`Loading the ${METHOD_LABELS[method]} model…`);
    const model = await loadModel(method);
    if (gen !== generation) return; // another action started meanwhile
    const options = { ...(methodOptions(method) ?? {}), accel_sign: accelSign };
    if (userPlan && onPlan(method, userPlan)) {
      // On the user's plan: the map-aided method, started where the user taps (below).
      nav = model
        ? inav.Navigator.withPlan(userPlan.fp, planOptions(method, { accel_sign: accelSign }), model.weights, model.metadata)
        : inav.Navigator.withPlan(userPlan.fp, planOptions(method, { accel_sign: accelSign }));
    } else {
      const plainModel = offPlanModel(method, model);
      nav = plainModel
        ? inav.Navigator.withModel({ ...modelOptions(method), accel_sign: accelSign }, plainModel.weights, plainModel.metadata)
        : inav.Navigator.withOptions(options);
    }
  } catch (err) {
    if (gen !== generation) return;
    showError(err);
    setStatus(`Could not start live navigation (${METHOD_LABELS[method]})`);
    return;
  }
  if (replay) {
    replay.free();
    replay = null;
  }
  for (const e of replayExtras) e.r.free();
  replayExtras = [];
  if (lastNav) lastNav.free();
  lastNav = nav;
  window.inavLive = nav;
  window.inavSource = 'live';
  live = { nav, events: 0, started: performance.now(), generic: [], recording: null,
    absoluteEvents: 'ondeviceorientationabsolute' in window };
  if (source === 'generic') {
    live.generic = startGenericSensors(60);
  } else {
    window.addEventListener('devicemotion', onDeviceMotion);
    window.addEventListener(live.absoluteEvents ? 'deviceorientationabsolute' : 'deviceorientation', onDeviceOrientation);
  }
  document.addEventListener('visibilitychange', onVisibility);
  ui.startLive.textContent = 'Stop live navigation';
  ui.startLive.classList.remove('primary');
  ui.startLive.classList.add('live');
  ui.record.disabled = false;
  if (params.has('record')) startRecording();
  setStatus(window.isSecureContext ? `Live (${userPlan && onPlan(method, userPlan) ? METHOD_LABELS[method] : offPlanLabel(method)}): walk with the phone held in front of you`
    : 'Live: this page is not a secure context (https), the browser may send no motion events');

  renderer.clearTracks();
  // A log's landmarks belong to that log, not to this walk.
  renderer.setLandmarks(new Float64Array(0));
  const mapped = Boolean(plain(nav.mapDiagnostics()));
  usePlan(mapped ? userPlan : null);
  if (mapped) {
    // The walk starts on the plan where the user taps (once; the heading from the compass).
    live.onTap = (e) => {
      if (!live || live.nav !== nav) return;
      const rect = canvas.getBoundingClientRect();
      const [x_m, y_m] = renderer.toMetres(e.clientX - rect.left, e.clientY - rect.top);
      try {
        const at = plain(nav.startOnPlan({ x_m, y_m }));
        window.inavPlanStart = at;
        setStatus(`Live on the plan from (${fmt(at.x_m, 1)}, ${fmt(at.y_m, 1)}) m${at.snapped_m > 0 ? `, moved ${fmt(at.snapped_m, 1, ' m')} onto walkable ground` : ''}`);
      } catch (err) {
        showError(err);
      }
    };
    canvas.addEventListener('click', live.onTap);
    setStatus('Live on the plan: tap where you stand to start');
  }
  renderer.fit();
  renderer.setTime(NaN);
  renderer.setFollow(Boolean(ui.follow?.checked));
  ui.cdf.hidden = true;
  ui.progress.value = 0;
  const trackName = selectedMode() === 'foot' ? 'foot-mounted (live)' : `${mapped ? `map + ${METHOD_LABELS[method]}` : offPlanLabel(method)} (live${mapped ? ', matched to the plan' : method.startsWith('fused') ? ', smoothed trail' : ''})`;
  redraw = () => {
    // Behind the walker, the trail (method fused: the walk as everything so far tells it); the
    // dot is the filter's current position, with its 1σ ellipse.
    const map = mapped ? plain(nav.mapDiagnostics()) : null;
    // On a plan, nothing is drawn before the walk is put on it (the motion model's own frame).
    const trail = !mapped || map.started ? nav.trail() : new Float64Array(0);
    renderer.setTrack(trackName, trail);
    if (mapped) renderer.setParticles(map.started && ui.particles?.checked ? nav.particles() : new Float64Array(0));
    window.inavMap = map;
    renderer.setGaps(nav.gaps());
    const st = plain(nav.state());
    const cov = plain(nav.covariance());
    if (!mapped || map.started) renderer.setPose(st.x_m, st.y_m, (st.heading_deg * Math.PI) / 180, cov?.ee_m2, cov?.en_m2, cov?.nn_m2);
    // Every animation frame, but the walk moves a step at a time: an unchanged frame is neither
    // painted nor composited (docs/PERFORMANCE.md).
    renderer.drawIfChanged();
    showCertainty(plain(nav.fusedDiagnostics()), cov);
    window.inavTrailPoints = trail.length / 3;
  };
  const frame = () => {
    if (gen !== generation) return;
    try {
      drainRecording();
      redraw();
      const s = plain(nav.state());
      showState(s);
      if (live && live.nav === nav) {
        const c = plain(nav.capabilities());
        window.inavCapabilities = c;
        if (live.events === 0 && performance.now() - live.started > 3000) {
          setStatus(window.isSecureContext ? 'Live: no motion events yet (no motion sensor, or permission blocked)'
            : 'Live: no motion events: this page is not a secure context (https)');
        } else if (live.events > 0) {
          const onPlanNote = mapped ? (window.inavMap?.started ? ', on the plan' : ', tap where you stand on the plan') : '';
          setStatus(`Live (${mapped ? METHOD_LABELS[method] : offPlanLabel(method)}${onPlanNote}${live.recording ? ', recording' : ''}): ${ratesText(c)}${s.rejected ? `, ${s.rejected} rejected samples` : ''}`);
        }
      }
    } catch (err) {
      showError(err);
      return;
    }
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
}

// ---------------------------------------------------------------- wiring

function wire() {
  ui.startLive.addEventListener('click', () => startLive().catch(showError));
  ui.replayDemo.addEventListener('click', () => replayDemo());
  ui.record.addEventListener('click', () => (live?.recording ? stopRecording() : startRecording()));
  ui.clearPlan.addEventListener('click', () => {
    setUserPlan(null);
    if (!live) replayDemo();
  });
  ui.particles.addEventListener('change', () => {
    const onPlanR = replay && [replay, ...replayExtras.map((e) => e.r)].find((x) => x.mapDiagnostics());
    renderer.setParticles(onPlanR && ui.particles.checked && window.inavDone ? onPlanR.particles() : new Float64Array(0));
    if (redraw) redraw();
  });
  ui.follow.addEventListener('change', () => {
    if (renderer) renderer.setFollow(ui.follow.checked);
    if (redraw) redraw();
  });
  for (const el of [ui.mode, ui.compare]) {
    el.addEventListener('change', () => {
      ui.method.disabled = selectedMode() === 'foot';
      if (!live) replayDemo();
    });
  }
  ui.method.addEventListener('change', () => {
    methodChosen = true;
    const method = selectedMethod();
    window.inavMethod = method;
    window.inavDone = false;
    window.inavFinal = null;
    if (live) {
      setStatus(`Live navigation goes on with its method; ${METHOD_LABELS[method]} applies from the next start`);
      return;
    }
    replayDemo();
  });
  ui.fileInput.addEventListener('change', () => {
    loadFiles(ui.fileInput.files).finally(() => {
      ui.fileInput.value = ''; // selecting the same file again fires change again
    });
  });

  // Drops anywhere on the page load the file (and never navigate away).
  let depth = 0;
  document.addEventListener('dragenter', (e) => {
    e.preventDefault();
    depth += 1;
    ui.dropZone.classList.add('over');
  });
  document.addEventListener('dragleave', () => {
    depth = Math.max(0, depth - 1);
    if (depth === 0) ui.dropZone.classList.remove('over');
  });
  document.addEventListener('dragover', (e) => {
    e.preventDefault();
    if (e.dataTransfer) e.dataTransfer.dropEffect = 'copy';
  });
  document.addEventListener('drop', (e) => {
    e.preventDefault();
    depth = 0;
    ui.dropZone.classList.remove('over');
    loadFiles(e.dataTransfer && e.dataTransfer.files);
  });

  let resizeQueued = false;
  window.addEventListener('resize', () => {
    if (resizeQueued) return;
    resizeQueued = true;
    requestAnimationFrame(() => {
      resizeQueued = false;
      try {
        if (redraw) redraw();
      } catch (err) {
        showError(err);
      }
    });
  });
  window.addEventListener('unhandledrejection', (e) => showError(e.reason));
}

async function main() {
  wire();
  try {
    await init();
  } catch (err) {
    showError(`Could not load the WebAssembly module: ${errorMessage(err)}`);
    setStatus('');
    return;
  }
  window.inavWasm = inav;
  try {
    renderer = new inav.Renderer(canvas);
    renderer.attach();
  } catch (err) {
    showError(err);
    return;
  }
  window.inavRenderer = renderer;
  canvas.addEventListener('dblclick', () => { if (redraw) redraw(); });
  window.inavReady = true;
  ui.startLive.disabled = false;
  ui.replayDemo.disabled = false;
  ui.method.disabled = false;
  const genericOffered = typeof window.Accelerometer === 'function';
  ui.source.querySelector('option[value=generic]').disabled = !genericOffered;
  if (!genericOffered) ui.source.value = 'events';
  window.inavMethod = selectedMethod();
  setUserPlan(null);
  replayDemo();
}

main();
