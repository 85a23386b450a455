// Full test suite, set-up included (`npm test`), stopping at the first failure. Jobs on one
// line of the plan run side by side where they do not compete for the same resource (a
// build directory, the CPU while a real-time browser test runs):
//
//   1. set-up: the wasm target
//   2. one pool on the 2 cores: the native build (cargo test --profile ci --no-run, cargo build
//      --profile ci --bin inav; Cargo.toml's `ci` profile: release with tract-core
//      unoptimised; the CLI is the reference of the Node and browser tests,
//      INAV_BIN=target/ci/inav), then the native tests (cargo test --profile ci) | the wasm test
//      build (cargo test --profile dist --target wasm32-unknown-unknown --test wasm --no-run) |
//      npm ci and (root on Debian, no browser found) apt-get install chromium | cargo install
//      wasm-bindgen-cli (fresh machines only)
//   3. the wasm tests: wasm-bindgen-test in headless Node (runner set in .cargo/config.toml)
//   4. node scripts/build.mjs: pkg/ for the browser
//   5. node --test tests/node/: the package in Node (initSync), against the CLI
//   6. the browser files without real-time feeds, two at a time: Playwright (harness.mjs) and
//      the Chromium/Chrome that setup.mjs's findBrowser() finds
//   7. tests/browser/live.test.mjs alone (real-time sensor feeds)
import path from 'node:path';
import { existsSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import { run, prefixedRun, isMain, repoRoot } from './util.mjs';
import { ensureBrowser, ensureNodeModules, ensureTarget, ensureWasmBindgen } from './setup.mjs';
import { build } from './build.mjs';

const WASM_TEST = ['--profile', 'dist', '--target', 'wasm32-unknown-unknown', '--test', 'wasm'];

/** Runs the named jobs side by side; fails (after all have ended) with the first failure. */
async function together(jobs) {
  const results = await Promise.allSettled(jobs.map(([label, fn]) => fn(prefixedRun(label))));
  const failed = results.find((r) => r.status === 'rejected');
  if (failed) throw failed.reason;
}

const steps = [
  ['set-up', async () => {
    await ensureTarget();
  }],
  // One pool on the 2 cores: each build has stretches of one crate at a time (tract-core, the
  // library, a test binary's link), which the others fill. The native tests start as soon as
  // their build is done, beside the wasm build's tail; npm ci and chromium's apt-get (mostly
  // downloads and unpacking) and wasm-bindgen-cli's install (on a fresh machine) beside them.
  ['native build and tests | wasm test build | npm and the browser | wasm-bindgen-cli', async () => {
    await together([
      ['native', async (r) => {
        await r('cargo', ['test', '--profile', 'ci', '--no-run']);
        await r('cargo', ['build', '--profile', 'ci', '--bin', 'inav']);
        await r('cargo', ['test', '--profile', 'ci']);
      }],
      ['wasm build', (r) => r('cargo', ['test', ...WASM_TEST, '--no-run'])],
      ['npm', async (r) => {
        await ensureNodeModules(r);
        await ensureBrowser(r);
      }],
      ['wasm-bindgen-cli', (r) => ensureWasmBindgen(r)],
    ]);
  }],
  ['wasm tests (node)', () => run('cargo', ['test', ...WASM_TEST])],
  ['build pkg/', () => build()],
  // Not beside the browser tests: the 8-hour sessions' four processes slowed a page's timer
  // loop below what browser.test.mjs's dispatched-events test needs (381 of 400 events).
  ['package tests (node)', () => run(process.execPath, ['--test', 'tests/node/'])],
  // The browser files that feed nothing in real time, two at a time; then live.test.mjs alone:
  // its real-time feeds resample unevenly on a busy machine (57 steps instead of 66 beside
  // browser.test.mjs on 2 cores).
  ['browser tests without real-time feeds', () => {
    const files = readdirSync(path.join(repoRoot, 'tests', 'browser')).filter((f) => f.endsWith('.test.mjs') && f !== 'live.test.mjs').sort();
    return run(process.execPath, ['--test', '--test-concurrency=2', ...files.map((f) => path.join('tests', 'browser', f))]);
  }],
  ['browser tests with real-time feeds (live.test.mjs)', () => run(process.execPath, ['--test', '--test-concurrency=1', path.join('tests', 'browser', 'live.test.mjs')])],
];

export async function test() {
  // The Node and browser tests compare with the CLI of the native build above.
  process.env.INAV_BIN ??= path.join(repoRoot, 'target', 'ci', process.platform === 'win32' ? 'inav.exe' : 'inav');
  // The native data tests list themselves here when they skip (tests/common/shared.rs).
  const skipped = path.join(repoRoot, 'target', 'tmp', 'skipped-data-tests.txt');
  rmSync(skipped, { force: true });
  const t00 = Date.now();
  for (const [i, [name, fn]] of steps.entries()) {
    const t0 = Date.now();
    console.log(`\n=== [${i + 1}/${steps.length}] ${name} ===`);
    await fn();
    console.log(`=== [${i + 1}/${steps.length}] ${name}: ok (${((Date.now() - t0) / 1000).toFixed(1)} s) ===`);
  }
  console.log(`\nnpm test: ${((Date.now() - t00) / 1000).toFixed(0)} s, set-up included`);
  const names = existsSync(skipped) ? readFileSync(skipped, 'utf8').split('\n').filter(Boolean) : [];
  if (names.length > 0) {
    console.log(`\nall tests passed, but ${names.length} native data tests were SKIPPED (no ../shared/data; CI=true makes them fail):`);
    for (const n of [...new Set(names)].sort()) console.log(`  skipped: ${n}`);
  } else {
    console.log('\nall tests passed');
  }
}

if (isMain(import.meta.url)) {
  test().catch((err) => {
    console.error(`\nFAILED: ${err.message}`);
    process.exit(1);
  });
}
