// Demo page for inertial-nav: replays the embedded synthetic walk on load,
// replays dropped/selected sensor logs, and runs live navigation from the
// phone's devicemotion events, with the navigation method picked in #method:
// PDR, or a learned model whose two files (weights .safetensors, metadata
// .json) are fetched once from /models/ (the package's own models/). All
// navigation and drawing happens in Rust (pkg/inertial_nav.js, built by
// scripts/build.mjs).
//
// Test hooks: window.inavReady, window.inavDone, window.inavFinal (the
// Replay summary at the end of an animation), window.inavSource (what is
// being replayed), window.inavError (last error message), window.inavLive
// (the live Navigator), window.inavWasm (the module, for tests),
// window.inavMethod (the method selected in #method: 'pdr', 'fused', 'dl-velocity' or
// 'dl-heading'; changing it resets inavDone and, unless live navigation runs,
// replays the demo walk with that method).
// URL parameter ?anim_s=N sets the replay animation length (0 = no animation).
import init, * as inav from '/pkg/inertial_nav.js';

const $ = (id) => document.getElementById(id);
const canvas = $('track');
const ui = {
  steps: $('steps'),
  distance: $('distance'),
  heading: $('heading'),
  position: $('position'),
  status: $('status'),
  error: $('error'),
  startLive: $('start-live'),
  replayDemo: $('replay-demo'),
  fileInput: $('log-file'),
  dropZone: $('drop-zone'),
  method: $('method'),
};

/** The methods of #method, as the page names them in its status line. */
const METHOD_LABELS = { pdr: 'PDR', fused: 'fused filter', 'dl-velocity': 'learned velocity', 'dl-heading': 'thesis heading model' };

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
let live = null; // { nav, events, started } while live navigation runs
let lastNav = null; // last Navigator (kept after stop so its track stays visible)
let redraw = null; // redraws the current view (after a resize)
const models = new Map(); // method -> Promise<{ weights: Uint8Array, metadata: string }>

// ---------------------------------------------------------------- helpers

function fitCanvas() {
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const rect = canvas.getBoundingClientRect();
  const w = Math.max(1, Math.round(rect.width * dpr));
  const h = Math.max(1, Math.round(rect.height * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
}

function fmt(v, digits, unit = '') {
  return Number.isFinite(v) ? `${v.toFixed(digits)}${unit}` : '–';
}

function showState(s) {
  if (!s) return;
  ui.steps.textContent = Number.isFinite(s.steps) ? String(s.steps) : '–';
  ui.distance.textContent = fmt(s.distance_m, 1, ' m');
  ui.heading.textContent = fmt(s.heading_deg, 0, '°');
  ui.position.textContent = Number.isFinite(s.x_m) && Number.isFinite(s.y_m)
    ? `${s.x_m.toFixed(1)}, ${s.y_m.toFixed(1)} m` : '–';
}

/** serde-wasm-bindgen turns some Rust structs into a JS Map; the page wants
 * plain objects either way. */
function plain(v) {
  return v instanceof Map ? Object.fromEntries(v) : v;
}

function setStatus(text) {
  ui.status.textContent = text;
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

/** Options for the methods that need no model (`undefined`: the default, pdr). */
function methodOptions(method) {
  return method === 'fused' ? { method: 'fused' } : undefined;
}

function selectedMethod() {
  const m = ui.method ? ui.method.value : 'pdr';
  return Object.hasOwn(METHOD_LABELS, m) ? m : 'pdr';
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
  if (method === 'pdr' || method === 'fused') return Promise.resolve(null);
  let p = models.get(method);
  if (!p) {
    p = (async () => {
      const [w, m] = await Promise.all([
        fetchOk(`/models/${method}.safetensors`),
        fetchOk(`/models/${method}.json`),
      ]);
      return { weights: new Uint8Array(await w.arrayBuffer()), metadata: await m.text() };
    })();
    models.set(method, p);
    p.catch(() => {
      if (models.get(method) === p) models.delete(method);
    });
  }
  return p;
}

// ---------------------------------------------------------------- replay

function stopLive() {
  if (!live) return;
  window.removeEventListener('devicemotion', onDeviceMotion);
  live = null;
  ui.startLive.textContent = 'Start live navigation';
  ui.startLive.classList.remove('live');
  ui.startLive.classList.add('primary');
}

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

/** Animate a Replay from its start to its end time over ANIM_S seconds. */
function playReplay(r, source, gen, method) {
  if (gen !== generation) {
    r.free();
    return;
  }
  const label = METHOD_LABELS[method];
  if (replay && replay !== r) replay.free();
  replay = r;
  window.inavDone = false;
  window.inavFinal = null;
  window.inavSource = source;

  const summary = plain(r.summary());
  const t0 = summary.start_t_s;
  const t1 = summary.end_t_s;
  let t = t0;
  redraw = () => {
    fitCanvas();
    r.draw(canvas, t);
  };
  setStatus(`Replaying ${source} (${label}): ${fmt(summary.duration_s, 0, ' s')} of walking`);
  const wallStart = performance.now();

  const frame = (now) => {
    if (gen !== generation) return; // superseded; r may already be freed
    try {
      const f = ANIM_S > 0 ? Math.min(1, Math.max(0, (now - wallStart) / (ANIM_S * 1000))) : 1;
      t = f >= 1 ? t1 : t0 + (t1 - t0) * f;
      redraw();
      showState(plain(r.stateAt(t)));
      if (f < 1) {
        requestAnimationFrame(frame);
        return;
      }
      const final = plain(r.summary());
      window.inavFinal = final;
      window.inavDone = true;
      window.inavWarning = final.truncated ?? null;
      setStatus(
        `${source} (${label}): ${final.steps} steps, ${fmt(final.distance_m, 1, ' m')} in ${fmt(final.duration_s, 0, ' s')}` +
        (final.landmarks ? `, ${final.landmarks} landmarks` : '') +
        (final.truncated ? ` (warning: ${final.truncated})` : ''),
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
    if (method !== 'pdr' && method !== 'fused') setStatus(`Loading the ${METHOD_LABELS[method]} model…`);
    const model = await loadModel(method);
    if (gen !== generation) return;
    const r = model
      ? inav.replaySynthetic(undefined, model.weights, model.metadata)
      : inav.replaySynthetic(methodOptions(method));
    playReplay(r, 'synthetic', gen, method);
  } catch (err) {
    if (gen !== generation) return;
    showError(err);
    setStatus(`Could not replay the demo walk (${METHOD_LABELS[method]})`);
  }
}

async function loadFile(file) {
  if (!file) return;
  const method = selectedMethod();
  const gen = beginReplay();
  setStatus(`Reading ${file.name}…`);
  try {
    const [bytes, model] = await Promise.all([
      file.arrayBuffer().then((b) => new Uint8Array(b)),
      loadModel(method),
    ]);
    if (gen !== generation) return;
    const r = model
      ? inav.replayLog(bytes, file.name, undefined, model.weights, model.metadata)
      : inav.replayLog(bytes, file.name, methodOptions(method));
    playReplay(r, file.name, gen, method);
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

function onDeviceMotion(event) {
  if (!live) return;
  const a = event.accelerationIncludingGravity;
  const r = event.rotationRate;
  live.events += 1;
  live.nav.pushDeviceMotion(
    event.timeStamp,
    num(a?.x), num(a?.y), num(a?.z),
    num(r?.alpha), num(r?.beta), num(r?.gamma),
  );
}

async function startLive() {
  if (live) {
    stopLive();
    setStatus('Live navigation stopped');
    return;
  }
  clearError();
  // iOS 13+: motion events need an explicit permission, asked from a click.
  const DME = window.DeviceMotionEvent;
  if (DME && typeof DME.requestPermission === 'function') {
    try {
      const answer = await DME.requestPermission();
      if (answer !== 'granted') {
        showError(`Motion sensor permission: ${answer}`);
        return;
      }
    } catch (err) {
      showError(err);
      return;
    }
  }
  if (!DME) {
    showError('This browser has no DeviceMotionEvent: live navigation needs a phone');
    return;
  }

  const method = selectedMethod();
  const gen = ++generation; // stops a running replay animation
  let nav;
  try {
    if (method !== 'pdr' && method !== 'fused') setStatus(`Loading the ${METHOD_LABELS[method]} model…`);
    const model = await loadModel(method);
    if (gen !== generation) return; // another action started meanwhile
    nav = model
      ? inav.Navigator.withModel(undefined, model.weights, model.metadata)
      : methodOptions(method) ? inav.Navigator.withOptions(methodOptions(method)) : new inav.Navigator();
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
  if (lastNav) lastNav.free();
  lastNav = nav;
  window.inavLive = nav;
  window.inavSource = 'live';
  live = { nav, events: 0, started: performance.now() };
  window.addEventListener('devicemotion', onDeviceMotion);
  ui.startLive.textContent = 'Stop live navigation';
  ui.startLive.classList.remove('primary');
  ui.startLive.classList.add('live');
  setStatus(window.isSecureContext ? `Live (${METHOD_LABELS[method]}): walk with the phone held in front of you`
    : 'Live: this page is not a secure context (https), the browser may send no motion events');

  redraw = () => {
    fitCanvas();
    nav.draw(canvas);
  };
  const frame = () => {
    if (gen !== generation) return;
    try {
      redraw();
      const s = plain(nav.state());
      showState(s);
      if (live && live.nav === nav) {
        if (live.events === 0 && performance.now() - live.started > 3000) {
          setStatus('Live: no motion events yet (no motion sensor, or permission blocked)');
        } else if (live.events > 0) {
          setStatus(`Live (${METHOD_LABELS[method]}): ${live.events} motion events${s.rejected ? `, ${s.rejected} rejected samples` : ''}`);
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
  ui.method.addEventListener('change', () => {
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
    const file = ui.fileInput.files && ui.fileInput.files[0];
    loadFile(file).finally(() => {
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
    const file = e.dataTransfer && e.dataTransfer.files && e.dataTransfer.files[0];
    loadFile(file);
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
  window.inavReady = true;
  ui.startLive.disabled = false;
  ui.replayDemo.disabled = false;
  ui.method.disabled = false;
  window.inavMethod = selectedMethod();
  replayDemo();
}

main();
