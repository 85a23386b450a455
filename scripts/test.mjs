// Full test suite, set-up included (`npm test`), stopping at the first failure. Jobs run side by
// side where they do not compete for the same resource (a build directory, the CPU while a
// real-time browser test runs):
//
//   1. set-up: the wasm target
//   2. one pool on the 2 cores:
//      - native: the CLI (cargo build --profile ci --no-default-features --bin inav; Cargo.toml's
//        `ci` profile: the release settings; without the `tract` feature, the reference engine,
//        which the wasm tests hold the kernel against; the CLI is the reference of the Node and
//        browser tests, INAV_BIN=target/ci/inav), then the test binaries (cargo test --profile ci
//        --no-default-features --no-run) and the native tests (the same without --no-run), both at
//        the lowest priority until the wasm side below is built;
//      - wasm: the wasm test build (cargo test --profile dist --target wasm32-unknown-unknown
//        --test wasm --no-run) | npm ci and (root on Debian, no browser found) apt-get install
//        chromium | cargo install wasm-bindgen-cli (fresh machines only); then, once the native
//        CLI is built (beside the native test build and tests), one after the other: the wasm
//        tests (wasm-bindgen-test in headless Node, runner set in .cargo/config.toml), node
//        scripts/build.mjs (pkg/ for the browser), node
//        --test tests/node/ (the package in Node, against the CLI), the browser files without
//        real-time feeds two at a time (Playwright, harness.mjs, and the Chromium/Chrome that
//        setup.mjs's findBrowser() finds)
//   3. the browser files with real-time sensor feeds, on an otherwise idle machine: live.test.mjs
//      (a recorded 60 s walk) beside live-sources.test.mjs, each its own Node process and browser
import path from 'node:path';
import { existsSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import { prefixedRun, isMain, repoRoot, reniceTree } from './util.mjs';
import { ensureBrowser, ensureNodeModules, ensureTarget, ensureWasmBindgen } from './setup.mjs';
import { build } from './build.mjs';

const WASM_TEST = ['--profile', 'dist', '--target', 'wasm32-unknown-unknown', '--test', 'wasm'];
// Natively without tract's graph (the `tract` feature): about 90 unit-s less to compile, tract-core
// on the build's critical path; the wasm tests (default features, as the package) compare the
// fused kernel with it on random windows and the fixtures.
const NATIVE = ['--profile', 'ci', '--no-default-features'];

/** Runs the named jobs side by side; fails (after all have ended) with the first failure. */
async function together(jobs) {
  const results = await Promise.allSettled(jobs.map(([label, fn]) => fn(prefixedRun(label))));
  const failed = results.find((r) => r.status === 'rejected');
  if (failed) throw failed.reason;
}

/** Runs `steps` ([name, fn] pairs) one after the other under one label, timing each. */
async function chain(label, steps) {
  for (const [name, fn] of steps) {
    const t0 = Date.now();
    console.log(`\n=== [${label}] ${name} ===`);
    await fn();
    console.log(`=== [${label}] ${name}: ok (${((Date.now() - t0) / 1000).toFixed(1)} s) ===`);
  }
}

/** The browser test files, those with real-time sensor feeds (`live*.test.mjs`) or the others. */
function browserFiles(feeds) {
  return readdirSync(path.join(repoRoot, 'tests', 'browser')).filter((f) => f.endsWith('.test.mjs') && f.startsWith('live') === feeds).sort()
    .map((f) => path.join('tests', 'browser', f));
}

const steps = [
  ['set-up', async () => {
    await ensureTarget();
  }],
  // One pool on the 2 cores. Each build has stretches of one crate at a time (tract-core, the
  // library, a test binary's link), which the others fill; npm ci and chromium's apt-get
  // (mostly downloads and unpacking) and wasm-bindgen-cli's install (on a fresh machine) go
  // beside them, and the native CLI. Once those are done, the wasm tests, pkg/, the package
  // tests and the browser files without real-time feeds (which wait on a browser and leave the
  // cores part idle) run beside the native test build (about 70 unit-s: the library's unit
  // tests, tests/native) and then the native tests (about 150 CPU-s, half of it the pins that
  // replay whole datasets with learned models).
  // Not beside live.test.mjs: with the native tests beside it, even at the lowest priority
  // (nice 19, SCHED_IDLE), its IPIN walk lost 5-10 of 66 steps (docs/PERFORMANCE.md).
  ['builds, then the native tests beside the wasm, package and browser tests', async () => {
    let nativeBuilt;
    const nativeBuild = new Promise((resolve) => { nativeBuilt = resolve; });
    let wasmBuilt;
    const wasmBuild = new Promise((resolve) => { wasmBuilt = resolve; });
    await together([
      ['native', async (r) => {
        // The CLI first: the JavaScript steps need only it (and the wasm build), so they run
        // beside the test binaries' build (the library's unit tests, tests/native) instead of
        // waiting for it. The same units as `cargo test` builds for its bin (no rebuild).
        try {
          await r('cargo', ['build', ...NATIVE, '--bin', 'inav']);
          nativeBuilt(null);
        } catch (err) {
          nativeBuilt(err);
          throw err;
        }
        // Then the test binaries, at the lowest priority while the wasm side (its build,
        // wasm-bindgen-cli, npm and the browser) is busy: the JavaScript steps wait on all of
        // those, nothing needs the native tests before live.test.mjs, and beside them at equal
        // priority a fresh machine's wasm build ended at 499 s (docs/PERFORMANCE.md). Once the
        // wasm side is done, back to normal priority (root can; elsewhere it stays low).
        // The same for the native tests, if the wasm side is still busy when they start.
        let current = null;
        let wasmDone = false;
        wasmBuild.then(() => {
          wasmDone = true;
          if (current?.exitCode === null) reniceTree(current.pid, 0);
        });
        const low = () => ({ niceness: wasmDone ? 0 : 19, onSpawn: (c) => { current = c; } });
        await r('cargo', ['test', ...NATIVE, '--no-run'], low());
        await r('cargo', ['test', ...NATIVE], low());
      }],
      ['wasm', async (r) => {
        try {
          await together([
            ['wasm build', (r2) => r2('cargo', ['test', ...WASM_TEST, '--no-run'])],
            ['npm', async (r2) => {
              await ensureNodeModules(r2);
              await ensureBrowser(r2);
            }],
            ['wasm-bindgen-cli', (r2) => ensureWasmBindgen(r2)],
          ]);
          wasmBuilt(false);
        } catch (err) {
          wasmBuilt(true);
          throw err;
        }
        // The Node and browser tests compare with the native CLI.
        const err = await nativeBuild;
        if (err) throw new Error(`the native build failed: ${err.message}`);
        await chain('js', [
          ['wasm tests (node)', () => r('cargo', ['test', ...WASM_TEST])],
          ['build pkg/', () => build(r)],
          // Not beside the browser tests: the 8-hour sessions' four processes slowed a page's
          // timer loop below what browser.test.mjs's dispatched-events test needs (381 of 400
          // events).
          ['package tests (node)', () => r(process.execPath, ['--test', 'tests/node/'])],
          // Two at a time.
          ['browser tests without real-time feeds', () => r(process.execPath, ['--test', '--test-concurrency=2', ...browserFiles(false)])],
        ]);
      }],
    ]);
  }],
  // On an otherwise idle machine: real-time feeds resample unevenly on a busy one (57 steps
  // instead of 66 beside browser.test.mjs on 2 cores). The files side by side, each its own Node
  // process (the feeds' driver) and browser, the recorded walk's (live.test.mjs) first: where one
  // process drove both walks, the recorded one lost 6-8 of its 66 steps; so the others run at
  // niceness 10 (docs/PERFORMANCE.md).
  ['browser tests with real-time feeds (live.test.mjs beside the other live files)', () => together(browserFiles(true).map((f) => [
    path.basename(f, '.test.mjs'),
    (r) => r(process.execPath, ['--test', f], path.basename(f) === 'live.test.mjs' ? {} : { niceness: 10 }),
  ]))],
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
