// Idempotent setup for a fresh machine (Node builtins only):
//  - rustup target wasm32-unknown-unknown
//  - wasm-bindgen-cli at exactly the version of the wasm-bindgen crate
//    (read from Cargo.lock, else the `=X` pin in Cargo.toml)
//  - npm dependencies (playwright-core; it never downloads a browser)
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { repoRoot, run, capture, findTool, isMain, toolEnv } from './util.mjs';

const TARGET = 'wasm32-unknown-unknown';

/** Version of the wasm-bindgen crate the project builds with. */
export function wasmBindgenVersion() {
  const lock = path.join(repoRoot, 'Cargo.lock');
  if (existsSync(lock)) {
    const m = readFileSync(lock, 'utf8').match(/\[\[package\]\]\s*\nname = "wasm-bindgen"\s*\nversion = "([^"]+)"/);
    if (m) return m[1];
  }
  const toml = path.join(repoRoot, 'Cargo.toml');
  if (existsSync(toml)) {
    const text = readFileSync(toml, 'utf8');
    // wasm-bindgen = "=0.2.x"   or   wasm-bindgen = { version = "=0.2.x", ... }
    const m = text.match(/^\s*wasm-bindgen\s*=\s*"=?\s*([0-9][^"]*)"/m)
      || text.match(/^\s*wasm-bindgen\s*=\s*\{[^}]*version\s*=\s*"=?\s*([0-9][^"]*)"/m);
    if (m) return m[1].trim();
  }
  return null;
}

export async function setup() {
  // 1. wasm target
  const installed = capture('rustup', ['target', 'list', '--installed']);
  if (installed === null) {
    console.log('setup: rustup not found; assuming the wasm32 target is provided by the toolchain');
  } else if (installed.split(/\s+/).includes(TARGET)) {
    console.log(`setup: rust target ${TARGET} already installed`);
  } else {
    console.log(`setup: installing rust target ${TARGET}`);
    await run('rustup', ['target', 'add', TARGET]);
  }

  // 2. wasm-bindgen-cli, same version as the crate
  const want = wasmBindgenVersion();
  if (!want) throw new Error('cannot find the wasm-bindgen version in Cargo.lock or Cargo.toml');
  const bin = findTool('wasm-bindgen');
  const have = bin ? capture(bin, ['--version']) : null; // "wasm-bindgen 0.2.130"
  const runner = findTool('wasm-bindgen-test-runner');
  if (have && have.split(/\s+/).includes(want) && runner) {
    console.log(`setup: ${have} already installed`);
  } else {
    console.log(`setup: installing wasm-bindgen-cli ${want} (found: ${have ?? 'none'})`);
    await run('cargo', ['install', 'wasm-bindgen-cli', '--version', want, '--force']);
  }

  // 3. npm dependencies
  if (existsSync(path.join(repoRoot, 'node_modules', 'playwright-core', 'package.json'))) {
    console.log('setup: node_modules/playwright-core already installed');
  } else {
    const npm = process.platform === 'win32' ? 'npm.cmd' : 'npm';
    const env = toolEnv({ PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD: '1' });
    const hasLock = existsSync(path.join(repoRoot, 'package-lock.json'));
    try {
      if (!hasLock) throw new Error('no package-lock.json');
      console.log('setup: npm ci');
      await run(npm, ['ci'], { env });
    } catch (err) {
      console.log(`setup: npm install (${err.message})`);
      await run(npm, ['install'], { env });
    }
  }

  if (!existsSync(process.env.CHROMIUM_PATH || '/usr/bin/chromium')) {
    console.log('setup: note: /usr/bin/chromium is missing; the browser tests need it (apt-get install -y chromium)');
  }
  console.log('setup: done');
}

if (isMain(import.meta.url)) {
  setup().catch((err) => {
    console.error(`\nsetup failed: ${err.message}`);
    process.exit(1);
  });
}
