// Full test suite, in order, stopping at the first failure:
//   1. at once: cargo test --release                native unit + integration tests
//      and cargo test --profile dist --target wasm32-unknown-unknown --test wasm   (the package
//                                                   profile: one tract build) wasm-bindgen-test in
//                                                   headless Node (runner set in .cargo/config.toml)
//   2. node scripts/build.mjs                       pkg/ for the browser
//   3. cargo build --release --bin inav             CLI used as the reference by the node and browser tests
//   4. node --test tests/node/                      the package in Node (initSync), against the CLI
//   5. node --test tests/browser/                   Playwright (harness.mjs) + the Chromium/Chrome that
//                                                   setup.mjs's findBrowser() finds
import { run, isMain } from './util.mjs';
import { build } from './build.mjs';

/** Runs `jobs` at once; resolves when all have, rejects with the first failure. */
async function together(jobs) {
  const results = await Promise.allSettled(jobs.map((j) => j()));
  const failed = results.find((r) => r.status === 'rejected');
  if (failed) throw failed.reason;
}

const steps = [
  // The native and the wasm builds at once: they lock different build directories
  // (target/release, target/wasm32-unknown-unknown/dist), and each leaves a core idle for long
  // stretches (tract-core alone is minutes of one rustc), so together they take far less than
  // one after the other on 2 cores.
  ['native tests + wasm tests (node)', () => together([
    () => run('cargo', ['test', '--release']),
    () => run('cargo', ['test', '--profile', 'dist', '--target', 'wasm32-unknown-unknown', '--test', 'wasm']),
  ])],
  ['build pkg/', () => build()],
  ['build CLI', () => run('cargo', ['build', '--release', '--bin', 'inav'])],
  ['package tests (node)', () => run(process.execPath, ['--test', 'tests/node/'])],
  // One file at a time: live.test.mjs feeds sensors in real time, and a busy machine would
  // resample them unevenly (measured: 57 steps instead of 66 beside browser.test.mjs on 2 cores).
  ['browser tests', () => run(process.execPath, ['--test', '--test-concurrency=1', 'tests/browser/'])],
];

export async function test() {
  for (const [i, [name, fn]] of steps.entries()) {
    const t0 = Date.now();
    console.log(`\n=== [${i + 1}/${steps.length}] ${name} ===`);
    await fn();
    console.log(`=== [${i + 1}/${steps.length}] ${name}: ok (${((Date.now() - t0) / 1000).toFixed(1)} s) ===`);
  }
  console.log('\nall tests passed');
}

if (isMain(import.meta.url)) {
  test().catch((err) => {
    console.error(`\nFAILED: ${err.message}`);
    process.exit(1);
  });
}
