// Idempotent setup for a fresh machine (Node builtins only):
//  - rustup target wasm32-unknown-unknown
//  - wasm-bindgen-cli at exactly the version of the wasm-bindgen crate
//    (read from Cargo.lock, else the `=X` pin in Cargo.toml)
//  - npm dependencies (playwright-core, which never downloads a browser; typescript and
//    vite for the package tests)
//  - with --browser (npm test): a Chromium or Chrome for the browser tests,
//    found by findBrowser() (the tests use the same lookup); where none is
//    found, Debian's chromium is installed when we are root on Debian, else
//    setup fails with the command to run. npm start needs no browser.
import { spawnSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import { homedir } from 'node:os';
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

// Explicit browser choices, first set wins. A set but unusable one is an
// error rather than silently replaced by another browser.
const BROWSER_ENV = ['CHROMIUM_PATH', 'CHROME_PATH', 'PUPPETEER_EXECUTABLE_PATH'];

/** Where to look for a browser when no environment variable names one.
 * INAV_BROWSER_SEARCH_PATHS (path-delimiter separated; empty: none) replaces
 * the list, so the not-found branch can be exercised on a machine that has one. */
export function browserSearchPaths() {
  const hook = process.env.INAV_BROWSER_SEARCH_PATHS;
  if (hook !== undefined) return hook.split(path.delimiter).filter(Boolean);
  let list;
  if (process.platform === 'darwin') {
    const apps = ['Google Chrome.app/Contents/MacOS/Google Chrome', 'Chromium.app/Contents/MacOS/Chromium'];
    list = [...apps.map((a) => `/Applications/${a}`), ...apps.map((a) => path.join(homedir(), 'Applications', a))];
  } else if (process.platform === 'win32') {
    const roots = [process.env.PROGRAMFILES, process.env['PROGRAMFILES(X86)'], process.env.LOCALAPPDATA].filter(Boolean);
    list = roots.map((r) => path.join(r, 'Google', 'Chrome', 'Application', 'chrome.exe'));
  } else {
    // Debian's chromium first; chromium-browser is a snap stub on Ubuntu
    // (it only passes the --version check when the snap is installed).
    list = ['/usr/bin/chromium', '/usr/bin/chromium-browser', '/usr/bin/google-chrome', '/usr/bin/google-chrome-stable',
      '/opt/google/chrome/chrome', '/snap/bin/chromium'];
  }
  // Then PATH (Nix, Homebrew, /usr/local/bin, ...).
  for (const name of ['chromium', 'chromium-browser', 'google-chrome', 'google-chrome-stable']) {
    const p = findTool(name);
    if (p) list.push(p);
  }
  return [...new Set(list)];
}

/** `exe --version` as { version } or { error }; a candidate counts only if it
 * runs and prints a version (stubs, broken installs and hangs do not). */
export function browserVersion(exe) {
  if (!existsSync(exe)) return { error: 'does not exist' };
  // chrome.exe --version prints nothing on Windows: existence has to do.
  if (process.platform === 'win32') return { version: 'version unknown (Windows)' };
  const r = spawnSync(exe, ['--version'], {
    encoding: 'utf8', timeout: 20_000, killSignal: 'SIGKILL', stdio: ['ignore', 'pipe', 'pipe'],
  });
  if (r.error) return { error: r.error.code === 'ETIMEDOUT' ? '--version timed out' : r.error.message };
  const line = r.status === 0 && r.stdout.match(/^.*\d+\.\d+\.\d+.*$/m);
  if (line) return { version: line[0].trim() };
  const said = `${r.stdout}${r.stderr}`.trim().split('\n')[0];
  return { error: `--version ${r.signal ? `killed by ${r.signal}` : `exit ${r.status}`}${said ? `: ${said}` : ''}` };
}

/** The browser the browser tests drive: { path, version, from } or null.
 * Environment variables first (throws if the one set is unusable), then
 * browserSearchPaths(). Unusable candidates are appended to `rejected`. */
export function findBrowser(rejected = []) {
  for (const name of BROWSER_ENV) {
    const exe = process.env[name];
    if (!exe) continue;
    const r = browserVersion(exe);
    if (r.version) return { path: exe, version: r.version, from: name };
    throw new Error(`${name}=${exe} is not a usable Chromium or Chrome (${r.error}); fix or unset it`);
  }
  for (const exe of browserSearchPaths()) {
    if (!existsSync(exe)) continue;
    const r = browserVersion(exe);
    if (r.version) return { path: exe, version: r.version, from: 'search' };
    rejected.push(`${exe} (${r.error})`);
  }
  return null;
}

/** Facts browserInstallPlan() decides on (a parameter, so each branch can be checked). */
export function hostFacts() {
  const os = {};
  for (const f of ['/etc/os-release', '/usr/lib/os-release']) {
    if (!existsSync(f)) continue;
    for (const m of readFileSync(f, 'utf8').matchAll(/^([A-Z_]+)=("?)(.*)\2$/gm)) os[m[1]] = m[3];
    break;
  }
  return { platform: process.platform, arch: process.arch, uid: process.getuid?.(), os, hasApt: !!findTool('apt-get') };
}

/** What to do when no browser is found: { install: true } (root on Debian:
 * setup runs apt-get) or { install: false, commands } for the user to run.
 * Ubuntu and its derivatives are excluded: their apt `chromium` is a snap stub. */
export function browserInstallPlan(h = hostFacts()) {
  const ids = `${h.os.ID ?? ''} ${h.os.ID_LIKE ?? ''}`.toLowerCase().split(/\s+/).filter(Boolean);
  const has = (...names) => names.some((n) => ids.includes(n));
  const commands = [];
  if (h.platform === 'linux' && has('debian') && !has('ubuntu') && h.hasApt) {
    if (h.uid === 0) return { install: true };
    commands.push('sudo apt-get install -y chromium');
  } else if (h.platform === 'linux' && has('ubuntu')) {
    commands.push('sudo snap install chromium');
    if (h.arch === 'x64') {
      commands.push('curl -fLO https://dl.google.com/linux/direct/google-chrome-stable_current_amd64.deb'
        + ' && sudo apt-get install -y ./google-chrome-stable_current_amd64.deb');
    }
  } else if (h.platform === 'linux' && has('fedora', 'rhel')) {
    commands.push('sudo dnf install -y chromium');
  } else if (h.platform === 'linux' && has('arch')) {
    commands.push('sudo pacman -S --needed chromium');
  } else if (h.platform === 'darwin') {
    commands.push('brew install --cask chromium');
  }
  commands.push(h.platform === 'win32' ? 'set CHROMIUM_PATH=C:\\path\\to\\chrome.exe' : 'export CHROMIUM_PATH=/path/to/chromium-or-chrome');
  return { install: false, commands };
}

/** The error text for a missing browser (setup and the browser tests). */
export function missingBrowserMessage(rejected = [], plan = browserInstallPlan()) {
  const cmds = plan.install ? ['node scripts/setup.mjs --browser   # installs Debian chromium (npm test runs it)'] : plan.commands;
  return [
    'no usable Chromium or Chrome for the browser tests'
      + (rejected.length ? `; rejected: ${rejected.join(', ')}` : ''),
    'run one of:',
    ...cmds.map((c) => `  ${c}`),
  ].join('\n');
}

/** findBrowser(), installing Debian's chromium first where we can. */
export async function ensureBrowser(run_ = run) {
  let rejected = [];
  let found = findBrowser(rejected);
  if (!found) {
    const plan = browserInstallPlan();
    if (!plan.install) throw new Error(missingBrowserMessage(rejected, plan));
    console.log('setup: no Chromium or Chrome found; installing Debian chromium (root on Debian)');
    const env = toolEnv({ DEBIAN_FRONTEND: 'noninteractive' });
    await run_('apt-get', ['update'], { env });
    await run_('apt-get', ['install', '-y', '--no-install-recommends', 'chromium'], { env });
    rejected = [];
    found = findBrowser(rejected);
    if (!found) throw new Error(`apt-get installed chromium but it is not usable: ${rejected.join(', ') || 'not found'}`);
  }
  console.log(`setup: browser ${found.path} (${found.version}${found.from === 'search' ? '' : `, from ${found.from}`})`);
  return found;
}

/** 1. The wasm target. `run`: how to run a command (util.mjs's `run`, or a prefixed one). */
export async function ensureTarget(run_ = run) {
  const installed = capture('rustup', ['target', 'list', '--installed']);
  if (installed === null) {
    console.log('setup: rustup not found; assuming the wasm32 target is provided by the toolchain');
  } else if (installed.split(/\s+/).includes(TARGET)) {
    console.log(`setup: rust target ${TARGET} already installed`);
  } else {
    console.log(`setup: installing rust target ${TARGET}`);
    await run_('rustup', ['target', 'add', TARGET]);
  }
}

/** 2. wasm-bindgen-cli, same version as the crate. */
export async function ensureWasmBindgen(run_ = run) {
  const want = wasmBindgenVersion();
  if (!want) throw new Error('cannot find the wasm-bindgen version in Cargo.lock or Cargo.toml');
  const bin = findTool('wasm-bindgen');
  const have = bin ? capture(bin, ['--version']) : null; // "wasm-bindgen 0.2.130"
  const runner = findTool('wasm-bindgen-test-runner');
  if (have && have.split(/\s+/).includes(want) && runner) {
    console.log(`setup: ${have} already installed`);
    return;
  }
  console.log(`setup: installing wasm-bindgen-cli ${want} (found: ${have ?? 'none'})`);
  // Without the default `rustls-tls` feature: TLS only serves the test runner's WebDriver
  // downloads, which the Node runner never makes, and its C crate (aws-lc-sys) was a
  // quarter of the build (8.1 → 6.1 CPU minutes here).
  // At opt-level 0: the tool runs once per build on one module, and it compiles in 52 s
  // instead of 137 s at opt-level 1 (152 s at 3) here, while it runs in 3.3 s instead of 1.0 s
  // on the package's 8.3 MB module, writing the same bytes (docs/PERFORMANCE.md).
  // Only the two tools the scripts run (not wasm2es6js).
  const env = { ...toolEnv(), CARGO_PROFILE_RELEASE_OPT_LEVEL: '0' };
  await run_('cargo', ['install', 'wasm-bindgen-cli', '--version', want, '--no-default-features', '--force',
    '--bin', 'wasm-bindgen', '--bin', 'wasm-bindgen-test-runner'], { env });
}

/** 3. npm dependencies (every devDependency: playwright-core, typescript, vite). */
export async function ensureNodeModules(run_ = run) {
  const devDeps = Object.keys(JSON.parse(readFileSync(path.join(repoRoot, 'package.json'), 'utf8')).devDependencies ?? {});
  const missing = devDeps.filter((d) => !existsSync(path.join(repoRoot, 'node_modules', d, 'package.json')));
  if (missing.length === 0) {
    console.log(`setup: node_modules has ${devDeps.join(', ')}`);
    return;
  }
  const npm = process.platform === 'win32' ? 'npm.cmd' : 'npm';
  const env = toolEnv({ PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD: '1' });
  const hasLock = existsSync(path.join(repoRoot, 'package-lock.json'));
  try {
    if (!hasLock) throw new Error('no package-lock.json');
    console.log('setup: npm ci');
    await run_(npm, ['ci'], { env });
  } catch (err) {
    console.log(`setup: npm install (${err.message})`);
    await run_(npm, ['install'], { env });
  }
}

/** Everything, in order; `browser` (4.) for the browser tests only. `npm test` runs these
 * pieces itself, beside its builds (scripts/test.mjs). */
export async function setup({ browser = false } = {}) {
  await ensureTarget();
  await ensureWasmBindgen();
  await ensureNodeModules();
  if (browser) await ensureBrowser();
  console.log('setup: done');
}

if (isMain(import.meta.url)) {
  setup({ browser: process.argv.includes('--browser') }).catch((err) => {
    console.error(`\nsetup failed: ${err.message}`);
    process.exit(1);
  });
}
