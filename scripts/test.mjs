// Full test suite, in order, stopping at the first failure:
//   1. cargo test --profile ci                      native unit + integration tests (Cargo.toml's
//                                                   `ci` profile: release with tract-core unoptimised)
//   2. cargo test --profile dist --target wasm32-unknown-unknown --test wasm   (the package profile: one tract build)
//                                                   wasm-bindgen-test in headless Node
//                                                   (runner set in .cargo/config.toml)
//   3. node scripts/build.mjs                       pkg/ for the browser
//   4. cargo build --profile ci --bin inav          CLI used as the reference by the node and browser
//                                                   tests (INAV_BIN=target/ci/inav)
//   5. node --test tests/node/                      the package in Node (initSync), against the CLI
//   6. node --test tests/browser/                   Playwright (harness.mjs) + the Chromium/Chrome that
//                                                   setup.mjs's findBrowser() finds
import path from 'node:path';
import { existsSync, readFileSync, rmSync } from 'node:fs';
import { run, isMain, repoRoot } from './util.mjs';
import { build } from './build.mjs';

const steps = [
  // One after the other: run at once (each build locks its own directory) they took 882 s on
  // this 2-core machine against 403 + 312 s in turn.
  ['native tests', () => run('cargo', ['test', '--profile', 'ci'])],
  ['wasm tests (node)', () => run('cargo', ['test', '--profile', 'dist', '--target', 'wasm32-unknown-unknown', '--test', 'wasm'])],
  ['build pkg/', () => build()],
  ['build CLI', () => run('cargo', ['build', '--profile', 'ci', '--bin', 'inav'])],
  ['package tests (node)', () => run(process.execPath, ['--test', 'tests/node/'])],
  // One file at a time: live.test.mjs feeds sensors in real time, and a busy machine would
  // resample them unevenly (measured: 57 steps instead of 66 beside browser.test.mjs on 2 cores).
  ['browser tests', () => run(process.execPath, ['--test', '--test-concurrency=1', 'tests/browser/'])],
];

export async function test() {
  // The Node and browser tests compare with the CLI of the native build above.
  process.env.INAV_BIN ??= path.join(repoRoot, 'target', 'ci', process.platform === 'win32' ? 'inav.exe' : 'inav');
  // The native data tests list themselves here when they skip (tests/common/shared.rs).
  const skipped = path.join(repoRoot, 'target', 'tmp', 'skipped-data-tests.txt');
  rmSync(skipped, { force: true });
  for (const [i, [name, fn]] of steps.entries()) {
    const t0 = Date.now();
    console.log(`\n=== [${i + 1}/${steps.length}] ${name} ===`);
    await fn();
    console.log(`=== [${i + 1}/${steps.length}] ${name}: ok (${((Date.now() - t0) / 1000).toFixed(1)} s) ===`);
  }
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
