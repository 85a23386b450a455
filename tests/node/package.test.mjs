// The npm package in Node, without a browser: pkg/ loaded with initSync, driven through the same
// Navigator a page uses, compared with the native CLI on the same recording.
//
// Run with `node --test tests/node/` after `node scripts/build.mjs` and
// `cargo build --release --bin inav` (scripts/test.mjs does both first). CI=true turns a missing
// ../shared/data into a failure.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { repoRoot } from '../../scripts/util.mjs';

const INAV = process.env.INAV_BIN || path.join(repoRoot, 'target', 'release', 'inav');
const XIO = path.resolve(repoRoot, '../shared/data/xio-gait');
const HAVE_SHARED = existsSync(path.join(XIO, 'short_walk.csv'));
const CI = process.env.CI === 'true';

const pkg = await import(path.join(repoRoot, 'pkg', 'inertial_nav.js'));
pkg.initSync({ module: readFileSync(path.join(repoRoot, 'pkg', 'inertial_nav_bg.wasm')) });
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
    const rule = 'setting stride.step_length_m = -1: must be a step length in (0, 3] m';
    assert.ok(cliErr.includes(rule), cliErr);
    assert.equal(msg({ stepLengthM: -1 }), `options: ${rule}`);
    assert.match(msg({ mode: 'foot', stepLengthM: 0.7 }), /applies to mode 'handheld'/);
    assert.match(msg({ mode: 'skates' }), /unknown variant/);
    assert.equal(msg({ mode: 'handheld', stepLengthM: 0.65 }), null);
  });
});
