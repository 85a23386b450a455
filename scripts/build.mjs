// Build the wasm library and generate the JS bindings into pkg/.
//   cargo build --profile dist --target wasm32-unknown-unknown --lib   (release + fat LTO, for size)
//   wasm-bindgen --target web --out-dir pkg target/wasm32-unknown-unknown/dist/inertial_nav.wasm
import path from 'node:path';
import { existsSync } from 'node:fs';
import { repoRoot, run, findTool, isMain } from './util.mjs';

export async function build() {
  await run('cargo', ['build', '--profile', 'dist', '--target', 'wasm32-unknown-unknown', '--lib']);
  const wasm = path.join('target', 'wasm32-unknown-unknown', 'dist', 'inertial_nav.wasm');
  if (!existsSync(path.join(repoRoot, wasm))) throw new Error(`${wasm} was not produced`);
  const wasmBindgen = findTool('wasm-bindgen');
  if (!wasmBindgen) throw new Error('wasm-bindgen not found: run `node scripts/setup.mjs` first');
  await run(wasmBindgen, ['--target', 'web', '--out-dir', 'pkg', wasm]);
  console.log('\nbuilt pkg/ (inertial_nav.js, inertial_nav_bg.wasm, inertial_nav.d.ts)');
}

if (isMain(import.meta.url)) {
  build().catch((err) => {
    console.error(`\nbuild failed: ${err.message}`);
    process.exit(1);
  });
}
