// The npm package in Node, without a browser: pkg/ loaded with initSync, driven through the same
// Navigator a page uses, compared with the native CLI on the same recording.
//
// Run with `node --test tests/node/` after `node scripts/build.mjs` and
// `cargo build --release --bin inav` (scripts/test.mjs does both first). CI=true turns a missing
// ../shared/data into a failure.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { repoRoot } from '../../scripts/util.mjs';

const INAV = process.env.INAV_BIN || path.join(repoRoot, 'target', 'release', 'inav');
const XIO = path.resolve(repoRoot, '../shared/data/xio-gait');
const HAVE_SHARED = existsSync(path.join(XIO, 'short_walk.csv'));
const CI = process.env.CI === 'true';

const pkg = await import(path.join(repoRoot, 'pkg', 'inertial_nav.js'));
const wasm = pkg.initSync({ module: readFileSync(path.join(repoRoot, 'pkg', 'inertial_nav_bg.wasm')) });
const { Navigator } = pkg;

/** The rows of an x-io CSV (time s, gyroscope deg/s, accelerometer g), parsed by hand as a user would. */
function xioRows(file) {
  const [header, ...lines] = readFileSync(file, 'utf8').trim().split(/\r?\n/);
  const cols = header.split(',').map((h) => h.trim());
  const at = (name) => cols.findIndex((c) => c.startsWith(name));
  const ix = { t: at('Time'), gx: at('Gyroscope X'), gy: at('Gyroscope Y'), gz: at('Gyroscope Z'), ax: at('Accelerometer X'), ay: at('Accelerometer Y'), az: at('Accelerometer Z') };
  return lines.map((l) => {
    const f = l.split(',').map(Number);
    return Object.fromEntries(Object.entries(ix).map(([k, i]) => [k, f[i]]));
  });
}

describe('Navigator in Node', () => {
  for (const walk of ['short_walk', 'long_walk']) {
    it(`withOptions({ mode: 'foot' }) closes ${walk} like inav foot`, {
      skip: !HAVE_SHARED && !CI && `${XIO} not found (fails instead when CI=true)`,
    }, () => {
      const file = path.join(XIO, `${walk}.csv`);
      const ref = JSON.parse(execFileSync(INAV, ['foot', file, '--json'], { encoding: 'utf8' }));
      const nav = Navigator.withOptions({ mode: 'foot' });
      const G = 9.80665; // the x-io reader's standard gravity
      const DEG = Math.PI / 180;
      let steps = 0;
      nav.onStep(() => { steps += 1; });
      let first = null;
      for (const r of xioRows(file)) {
        nav.pushAccel(r.t, r.ax * G, r.ay * G, r.az * G);
        nav.pushGyro(r.t, r.gx * DEG, r.gy * DEG, r.gz * DEG);
        if (first === null) {
          const s = nav.state();
          if (Number.isFinite(s.t_s)) first = s; // the first integrated sample, as the CLI's path starts
        }
      }
      const s = nav.state();
      assert.equal(s.motion_mode, 'foot-mounted');
      const closure = Math.hypot(s.x_m - first.x_m, s.y_m - first.y_m);
      assert.ok(Math.abs(closure - ref.closure_m) < 1e-6, `closure ${closure} m in wasm vs ${ref.closure_m} m native`);
      assert.equal(s.steps, ref.steps);
      assert.equal(steps, ref.steps, 'one onStep call per stance phase');
      assert.equal(s.rejected, ref.rejected);
      assert.ok(Math.abs(s.distance_m - ref.stride_distance_m) < 1e-6);
    });
  }

  it('refuses invalid options with the same rule as the CLI', () => {
    const msg = (opts) => { try { Navigator.withOptions(opts); return null; } catch (e) { return e.message; } };
    const cliErr = (() => {
      try { execFileSync(INAV, ['replay', '--synthetic', '--json', '--step-length=-1'], { encoding: 'utf8', stdio: 'pipe' }); return ''; } catch (e) { return e.stderr; }
    })();
    // The default method is the fused filter: its handheld pipeline's stride, in the CLI and in JS.
    const rule = 'setting handheld.stride.step_length_m = -1: must be a step length in (0, 3] m';
    assert.ok(cliErr.includes(rule), cliErr);
    assert.equal(msg({ step_length_m: -1 }), `options: ${rule}`);
    assert.match(msg({ mode: 'foot', step_length_m: 0.7 }), /applies to mode 'handheld'/);
    assert.match(msg({ mode: 'skates' }), /unknown variant/);
    assert.equal(msg({ mode: 'handheld', step_length_m: 0.65 }), null);
    assert.equal(msg({ mode: 'foot', gyro_range_rps: 500 * Math.PI / 180 }), null);
    assert.match(msg({ mode: 'foot', gyro_range_rps: 0.5 }), /gyro_range_rps = 0.5: must be 0 \(unknown\) or in \[1, 100\] rad\/s/);
    assert.match(msg({ gyro_range_rps: 8.7 }), /applies to mode 'foot'/);
    assert.equal(msg({ mode: 'foot', gyro_delay_s: 0.01 }), null);
    assert.match(msg({ mode: 'foot', gyro_delay_s: 0.1 }), /gyro_delay_s = 0.1: must be in \[0, 0.05\] s/);
    assert.match(msg({ gyro_delay_s: 0.01 }), /applies to mode 'foot'/);
  });
});

/** The model files as a user of the package gets them: through its `./models/*` export
 * (self-reference by the package name), never from anywhere but the package itself. */
function packagedModel(name) {
  const file = (ext) => fileURLToPath(import.meta.resolve(`inertial-nav/models/${name}.${ext}`));
  return { weights: new Uint8Array(readFileSync(file('safetensors'))), metadata: readFileSync(file('json'), 'utf8') };
}

/** The message `f` throws, or null. */
function thrown(f) {
  try {
    const v = f();
    if (v && typeof v.free === 'function') v.free();
    return null;
  } catch (e) {
    return e instanceof Error ? e.message : String(e);
  }
}

describe('learned models in the package', () => {
  it('npm pack ships the model files', () => {
    const out = execFileSync('npm', ['pack', '--dry-run', '--json'], {
      cwd: repoRoot, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], shell: process.platform === 'win32',
    });
    const files = JSON.parse(out)[0].files.map((f) => f.path.replaceAll('\\', '/'));
    for (const f of ['models/dl-velocity.safetensors', 'models/dl-velocity.json', 'models/dl-heading.safetensors', 'models/dl-heading.json', 'models/README.md']) {
      assert.ok(files.includes(f), `${f} is not in the package: ${files.join(', ')}`);
    }
    for (const f of ['pkg/inertial_nav.js', 'pkg/inertial_nav_bg.wasm', 'pkg/index.js', 'pkg/index.d.ts', 'pkg/node.js']) assert.ok(files.includes(f), `${f} is not in the package`);
  });

  it('replaySynthetic with the packaged dl-velocity model matches inav replay --method dl-velocity', () => {
    const ref = JSON.parse(execFileSync(INAV, ['replay', '--synthetic', '--method', 'dl-velocity', '--json'], { encoding: 'utf8' }));
    const { weights, metadata } = packagedModel('dl-velocity');
    const r = pkg.replaySynthetic(undefined, weights, metadata);
    let s;
    try {
      s = r.summary();
    } finally {
      r.free();
    }
    // wasm and native tract kernels may differ in the last bits of a float: 1 mm, not 1e-6.
    assert.equal(s.steps, ref.steps);
    for (const k of ['distance_m', 'final_x_m', 'final_y_m']) {
      assert.ok(Math.abs(s[k] - ref[k]) <= 1e-3, `${k} ${s[k]} in wasm vs ${ref[k]} native`);
    }
    assert.ok(s.distance_m > 10, `the learned model walked only ${s.distance_m} m`);
    // The learned method, not PDR: PDR on the same walk goes elsewhere.
    const pdr = pkg.replaySynthetic({ method: 'pdr' });
    try {
      const p = pdr.summary();
      assert.ok(Math.hypot(p.final_x_m - s.final_x_m, p.final_y_m - s.final_y_m) > 0.1, 'same end point as PDR');
      // The default step detector recognises the synthetic phone, held flat in front, as in the hand.
      assert.equal(pdr.stateAt(p.end_t_s).carry_position, 'hand');
      assert.equal(pdr.stateAt(p.start_t_s).carry_position, null, 'not kept per step: only at the end');
    } finally {
      pdr.free();
    }
    const nav = Navigator.withModel(undefined, weights, metadata);
    try {
      assert.equal(typeof nav.state().steps, 'number');
    } finally {
      nav.free();
    }
  });

  it('refuses a truncated or mismatched model and keeps working', () => {
    const { weights, metadata } = packagedModel('dl-velocity');
    const truncated = weights.slice(0, Math.floor(weights.length / 2));
    const m1 = thrown(() => Navigator.withModel(undefined, truncated, metadata));
    assert.ok(m1 !== null, 'a truncated weights file was accepted');
    assert.match(m1, /weights|metadata/i, m1);
    const wrongWindow = JSON.stringify({ ...JSON.parse(metadata), window: 100 });
    const m2 = thrown(() => Navigator.withModel(undefined, weights, wrongWindow));
    assert.ok(m2 !== null, 'metadata with window 100 was accepted');
    assert.match(m2, /metadata|window/i, m2);
    assert.match(thrown(() => pkg.replaySynthetic(undefined, truncated, metadata)) ?? '', /weights|metadata/i);
    // Nothing broke: PDR and the intact model still load.
    assert.equal(thrown(() => Navigator.withOptions({})), null);
    assert.equal(thrown(() => Navigator.withModel(undefined, weights, metadata)), null);
    assert.match(thrown(() => Navigator.withOptions({ method: 'dl-velocity' })) ?? '', /needs its model/);
  });

  it('runs a window on the fused kernel (the default) and on tract, with the same outputs', () => {
    const { weights, metadata } = packagedModel('dl-velocity');
    const fused = new pkg.Model(weights, metadata);
    const tract = new pkg.Model(weights, metadata, 'tract');
    try {
      assert.equal(fused.engine, 'fused');
      assert.equal(tract.engine, 'tract');
      const [, T, C] = JSON.parse(metadata).input.shape;
      const win = new Float32Array(T * C).map((_, i) => Math.sin(i * 0.37) * 2);
      const a = fused.run(win);
      const b = tract.run(win);
      assert.equal(a.length, 4); // velocity (2), speed, the speed's log variance
      for (let i = 0; i < a.length; i++) assert.ok(Math.abs(a[i] - b[i]) < 1e-5, `${a} vs ${b}`);
      assert.match(thrown(() => fused.run(win.subarray(1))) ?? '', /expected/);
      assert.match(thrown(() => new pkg.Model(weights, metadata, 'gpu')) ?? '', /engine/);
    } finally {
      fused.free();
      tract.free();
    }
  });
});

describe('package size', () => {
  it('the whole wasm is at most 1.5 MB gzipped (issue 9: tract inside, the models beside it)', async () => {
    const { gzipSync } = await import('node:zlib');
    const wasm = readFileSync(path.join(repoRoot, 'pkg', 'inertial_nav_bg.wasm'));
    const gz = gzipSync(wasm, { level: 9 }).length;
    console.log(`pkg/inertial_nav_bg.wasm: ${wasm.length} bytes, ${gz} gzipped`);
    assert.ok(gz <= 1_500_000, `${gz} bytes gzipped`);
  });
});

describe('floors', () => {
  // Issue 34: a host with a barometer (a WebView app) pushes it; the floor stage says the floor.
  it('pushPressure: a lift ride up two storeys is two changes of kind lift; bad samples are refused and counted', () => {
    const nav = Navigator.withOptions({ method: 'pdr' });
    assert.equal(nav.floors().floor, 0);
    assert.equal(nav.floors().height_m, null);
    // 10 Hz: 5 s standing, 10 s riding up 6.6 m (0.8 hPa), 5 s standing; no step meanwhile.
    for (let k = 0; k <= 200; k++) {
      const t = k / 10;
      const up = Math.min(Math.max((t - 5) / 10, 0), 1);
      assert.equal(nav.pushPressure(t * 1000, 1000 - 0.8 * up), true, `sample ${k}`);
    }
    const f = nav.floors();
    assert.equal(f.floor, 2, JSON.stringify(f));
    assert.equal(f.changes, 2);
    assert.equal(f.last_change.kind, 'lift');
    assert.ok(Math.abs(f.height_m - 6.6) < 0.5, JSON.stringify(f));
    assert.equal(nav.pushPressure(20_100, NaN), false);
    assert.equal(nav.pushPressure(20_200, 5000), false);
    assert.equal(nav.pushPressure(19_000, 999.2), false);
    assert.deepEqual(nav.floors().rejections, { non_finite: 1, time_backwards: 1, out_of_range: 1, jump: 0 });
    assert.equal(nav.floors().floor, 2, 'a refused sample changed the floor');
    nav.setFloor(-1);
    assert.equal(nav.floors().floor, -1);
    assert.equal(nav.state().floor, -1);
    nav.free();
  });

  it('onFloorChange is called at each change; state() gives the floor and the height; without a barometer a lift ride from the accelerometer', () => {
    const nav = Navigator.withOptions({ method: 'pdr' });
    const seen = [];
    nav.onFloorChange((c) => { seen.push(c); throw new Error('a throwing callback does not reach the pipeline'); });
    assert.equal(nav.state().floor, 0);
    assert.equal(nav.state().height_m, null);
    // 100 Hz accelerometer, standing: 15 s, then 1.5 s at -0.4 m/s² (0.6 m/s down), 9 s riding,
    // 1.5 s at +0.4, 5 s standing: a ride down of about 6.3 m, two storeys.
    let t = 0;
    const segment = (dur, a) => {
      for (let k = 0; k < dur * 100; k++) {
        t += 10;
        assert.equal(nav.pushAccel(t / 1000, 0.3, 0.2, 9.81 + a + 0.02 * Math.sin(0.37 * t)), true);
      }
    };
    segment(15, 0); segment(1.5, -0.4); segment(9, 0); segment(1.5, 0.4); segment(5, 0);
    assert.equal(seen.length, 1, JSON.stringify(seen));
    assert.deepEqual([seen[0].from, seen[0].to, seen[0].kind], [0, -2, 'lift']);
    const st = nav.state();
    assert.equal(st.floor, -2);
    assert.equal(st.height_m, -6);
    assert.equal(nav.floors().lift.rides, 1);
    nav.onFloorChange(null);
    nav.free();
  });
});

// The 8-hour sessions (issue 13) run each in a process of their own: long_sessions.test.mjs.

describe('the default method', () => {
  // Issue 30: the default is `fused-dl` (docs/live.md); the package's entry loads its model in one
  // call, and falls back to `fused` with the reason when the model cannot be read.
  it('defaultNavigator() runs fused-dl with the packaged model, like inav replay by default', async () => {
    const entry = await import(path.join(repoRoot, 'pkg', 'node.js'));
    const { navigator, method, fallback } = await entry.defaultNavigator();
    assert.equal(method, 'fused-dl');
    assert.equal(fallback, null);
    const ref = JSON.parse(execFileSync(INAV, ['replay', '--synthetic', '--json'], { encoding: 'utf8' }));
    const { weights, metadata } = packagedModel('dl-velocity');
    const r = pkg.replaySynthetic({ method: 'fused' }, weights, metadata);
    try {
      const s = r.summary();
      assert.equal(s.steps, ref.steps);
      for (const k of ['distance_m', 'final_x_m', 'final_y_m']) assert.ok(Math.abs(s[k] - ref[k]) <= 1e-3, `${k} ${s[k]} in wasm vs ${ref[k]} from inav replay`);
    } finally {
      r.free();
    }
    assert.ok(navigator.fusedDiagnostics() !== null, 'the default navigator is the fused filter');
    navigator.free();
    // Without the model: fused, and why.
    const missing = await entry.defaultNavigator({}, { weights: new URL('file:///nonexistent/w.safetensors'), metadata: new URL('file:///nonexistent/m.json') });
    assert.equal(missing.method, 'fused');
    assert.match(missing.fallback, /could not be loaded/);
    assert.ok(missing.navigator.fusedDiagnostics() !== null);
    missing.navigator.free();
    // new Navigator() and withOptions({}) are the default without the model.
    const plain = new pkg.Navigator();
    assert.ok(plain.fusedDiagnostics() !== null);
    plain.free();
  });
});

describe('the default on a floor plan', () => {
  // Issue 31: with a plan and no method, the motion model is `gyro` (the steps on the gyroscope's
  // heading, held to magnetic north as it was at the start; docs/map.md).
  it("replaySyntheticOnPlan without a method is method 'gyro', not 'fused'; 'gyro' refuses a variant", () => {
    const plan = pkg.FloorPlan.synthetic();
    const run = (opts) => {
      const r = pkg.replaySyntheticOnPlan(plan, opts);
      try {
        return { s: r.summary(), map: r.mapDiagnostics() };
      } finally {
        r.free();
      }
    };
    // The declination given: without it each call takes the World Magnetic Model's of its moment.
    const d = { declination_deg: -5 };
    const [byDefault, gyro, fused] = [run(d), run({ method: 'gyro', ...d }), run({ method: 'fused', ...d })];
    assert.ok(byDefault.map.started && byDefault.s.steps > 20, JSON.stringify(byDefault));
    assert.deepEqual(byDefault.s, gyro.s);
    assert.notDeepEqual(byDefault.s, fused.s);
    // With the model and no method: 'gyro' with a share of the particles on the model's speed
    // (`map-gyro-dl`, docs/map.md), not the fused filter; 'pdr' takes no model.
    const { weights, metadata } = packagedModel('dl-velocity');
    const withModel = pkg.replaySyntheticOnPlan(plan, d, weights, metadata);
    const explicit = pkg.replaySyntheticOnPlan(plan, { method: 'gyro', ...d }, weights, metadata);
    const fusedDl = pkg.replaySyntheticOnPlan(plan, { method: 'fused', ...d }, weights, metadata);
    assert.deepEqual(withModel.summary(), explicit.summary());
    assert.notDeepEqual(withModel.summary(), fusedDl.summary());
    assert.notDeepEqual(withModel.summary(), gyro.s);
    const w = withModel.mapDiagnostics().speed_weight;
    assert.ok(w > 0 && w <= 1, `speed weight ${w}`);
    assert.equal(gyro.map.speed_weight, 0);
    assert.throws(() => pkg.replaySyntheticOnPlan(plan, { method: 'pdr', ...d }, weights, metadata), /not 'pdr'/);
    withModel.free();
    explicit.free();
    fusedDl.free();
    plan.free();
    assert.throws(() => Navigator.withOptions({ method: 'gyro', variant: 'marg' }), /variant applies to methods 'pdr' and 'fused'/);
    const nav = Navigator.withOptions({ method: 'gyro' });
    assert.equal(nav.fusedDiagnostics(), null, 'gyro is the handheld pipeline');
    nav.free();
  });
});

describe('package entry in Node', () => {
  // Issue 12: `import { Navigator } from 'inertial-nav'` works in Node with no wasm path and no
  // initSync (package.json "exports" → "node" → pkg/node.js). Run in a fresh process, so that
  // the initSync at the top of this file does not help.
  it('imports by the package name and navigates with no manual initialisation', () => {
    const code = [
      "import { Navigator, replaySynthetic } from 'inertial-nav';",
      'const nav = new Navigator();',
      'for (let k = 0; k < 400; k++) { nav.pushAccel(k / 100, 0, 0, 9.8 + 2 * Math.sin(k / 100 * 11)); nav.pushGyro(k / 100, 0, 0, 0); }',
      'const r = replaySynthetic();',
      'console.log(JSON.stringify({ steps: nav.state().steps, replay: r.summary().steps }));',
    ].join('\n');
    const out = execFileSync(process.execPath, ['--input-type=module', '-e', code], { cwd: repoRoot, encoding: 'utf8' });
    const v = JSON.parse(out);
    assert.ok(v.steps > 0, out);
    assert.equal(v.replay, pkg.replaySynthetic().summary().steps, out);
  });
});

describe('TypeScript types', () => {
  const dts = readFileSync(path.join(repoRoot, 'pkg', 'inertial_nav.d.ts'), 'utf8');
  const tsc = path.join(repoRoot, 'node_modules', 'typescript', 'bin', 'tsc');

  /** Type-checks `code` (JavaScript, checkJs) against the package as a user's project resolves
   * it (node_modules/inertial-nav → this repository); returns tsc's output, '' when clean. */
  function typecheck(code) {
    const dir = mkdtempSync(path.join(tmpdir(), 'inav-ts-'));
    try {
      mkdirp(path.join(dir, 'node_modules'));
      symlinkSync(repoRoot, path.join(dir, 'node_modules', 'inertial-nav'), 'dir');
      writeFileSync(path.join(dir, 'example.mjs'), code);
      writeFileSync(path.join(dir, 'tsconfig.json'), JSON.stringify({
        compilerOptions: {
          allowJs: true, checkJs: true, noEmit: true, module: 'esnext', moduleResolution: 'bundler',
          target: 'es2022', lib: ['esnext', 'dom'], types: [], skipLibCheck: false,
        },
        files: ['example.mjs'],
      }));
      try {
        execFileSync(process.execPath, [tsc, '-p', dir], { encoding: 'utf8', stdio: 'pipe' });
        return '';
      } catch (e) {
        return `${e.stdout}${e.stderr}`;
      }
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  }
  function mkdirp(d) {
    if (!existsSync(d)) execFileSync('mkdir', ['-p', d]);
  }

  it('the API names every type: no any and no bare Function outside wasm-bindgen\'s raw export table', () => {
    const api = dts.split('export type InitInput')[0];
    const bad = api.split('\n').filter((l) => /:\s*any\b|\bany\[\]|\bFunction\b/.test(l) && !l.trim().startsWith('*'));
    assert.deepEqual(bad, []);
    for (const t of ['NavOptions', 'NavState', 'StepEvent', 'Capabilities', 'ReplaySummary', 'Rejections', 'Attitude', 'PositionCovariance']) {
      assert.match(api, new RegExp(`export (interface|type) ${t}\\b`), t);
    }
  });

  it("the README's JavaScript example type-checks (tsc --noEmit), and a misspelt field does not", () => {
    const readme = readFileSync(path.join(repoRoot, 'README.md'), 'utf8');
    const example = readme.split('## Using it from JavaScript')[1].match(/```js\n([\s\S]*?)```/)[1];
    assert.equal(typecheck(example), '');
    // The check has teeth: a field the state does not have, an option that does not exist, a
    // callback that takes the wrong type.
    const wrong = typecheck([
      "import { Navigator } from 'inertial-nav';",
      'const nav = new Navigator();',
      'const d = nav.state().distanceM;',
      "Navigator.withOptions({ step_lenght_m: 0.7 });",
      'nav.onStep((s) => s.lengthM.toFixed(1));',
    ].join('\n'));
    for (const what of ["'distanceM'", "'step_lenght_m'", "'lengthM'"]) assert.ok(wrong.includes(what), `${what} not reported:\n${wrong}`);
  });
});
