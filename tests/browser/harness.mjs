// Shared set-up of the browser tests (tests/browser/*.test.mjs): the demo page (www/) with
// the wasm build (pkg/), driven by playwright-core in an installed Chromium or Chrome (never a
// downloaded browser). Each test file calls useBrowser() once, which starts a server and a
// browser for that file (node --test runs the files in parallel processes).
//
// Run with `node --test tests/browser/` after `node scripts/build.mjs` and
// `cargo build --release --bin inav` (scripts/test.mjs does all of it; this
// file also builds what is missing). The browser is the one `node
// scripts/setup.mjs --browser` found or installed: the same findBrowser()
// (CHROMIUM_PATH, CHROME_PATH or PUPPETEER_EXECUTABLE_PATH, else the usual
// install paths). Env: INAV_BIN the CLI path; CI=true turns a missing
// ../shared/data into a failure.
import { after, before } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, toolEnv } from '../../scripts/util.mjs';
import { startServer } from '../../scripts/serve.mjs';
import { build } from '../../scripts/build.mjs';
import { findBrowser, missingBrowserMessage } from '../../scripts/setup.mjs';

export const INAV = process.env.INAV_BIN || path.join(repoRoot, 'target', 'release', process.platform === 'win32' ? 'inav.exe' : 'inav');
export const IPIN_LOG = path.resolve(repoRoot, '../shared/data/ipin2023/IPIN2023_T3_TrainingTrial01_repetition01.txt.gz');
export const HAVE_SHARED = existsSync(IPIN_LOG);
export const CI = process.env.CI === 'true';
export const MM = 1e-3;
export const WAIT_MS = 60_000;

/** Run the native CLI and parse its one JSON object. */
export function cli(...args) {
  const out = execFileSync(INAV, args, { cwd: repoRoot, encoding: 'utf8', maxBuffer: 64 << 20 });
  try {
    return JSON.parse(out.trim());
  } catch (err) {
    throw new Error(`inav ${args.join(' ')} printed no JSON object: ${err.message}\n${out.slice(0, 2000)}`);
  }
}

let server;
let browser;
let tmp;
/** The server's URL ("localhost": a secure context) and the same server under a host name that
 * is not one (insecure.test, mapped to 127.0.0.1 by the browser's resolver). */
export const env = { baseUrl: null, insecureUrl: null, tmp: null, browser: null };

/** Registers the file's before/after hooks: build what is missing, start the server and the
 * browser. */
export function useBrowser() {
  before(async () => {
    // The browser first: no point building for minutes without one.
    const rejected = [];
    const found = findBrowser(rejected);
    assert.ok(found, missingBrowserMessage(rejected));
    if (!existsSync(path.join(repoRoot, 'pkg', 'inertial_nav.js'))) await build();
    if (!existsSync(INAV)) {
      execFileSync('cargo', ['build', '--release', '--bin', 'inav'], { cwd: repoRoot, env: toolEnv(), stdio: 'inherit' });
    }

    server = startServer(0, '127.0.0.1');
    await new Promise((resolve, reject) => {
      if (server.listening) return resolve();
      server.once('listening', resolve);
      server.once('error', reject);
    });
    // "localhost" is a secure context, as devicemotion needs.
    env.baseUrl = `http://localhost:${server.address().port}`;
    env.insecureUrl = `http://insecure.test:${server.address().port}`;

    tmp = mkdtempSync(path.join(tmpdir(), 'inav-browser-'));
    env.tmp = tmp;
    browser = await chromium.launch({
      executablePath: found.path,
      headless: true,
      args: [
        '--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
        '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic',
        '--host-resolver-rules=MAP insecure.test 127.0.0.1',
      ],
    });
    env.browser = browser;
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await new Promise((resolve) => server.close(resolve));
    if (tmp) rmSync(tmp, { recursive: true, force: true });
  });
}

/** New page on the demo; collects uncaught page errors and console errors. */
/** Opens the demo page; `init`, when given, runs in the page before any of its scripts. */
export async function openPage(query = '?anim_s=1', { init, userAgent, base } = {}) {
  const context = await env.browser.newContext({ viewport: { width: 900, height: 900 }, ...(userAgent ? { userAgent } : {}) });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (err) => errors.push(`pageerror: ${err.message}`));
  page.on('console', (msg) => {
    if (msg.type() === 'error') errors.push(`console.error: ${msg.text()}`);
  });
  if (init) await page.addInitScript(init);
  await page.goto(`${base ?? env.baseUrl}/${query}`);
  await page.waitForFunction(() => window.inavReady === true || window.inavError, null, { timeout: WAIT_MS });
  const initError = await page.evaluate(() => window.inavError);
  assert.equal(initError, null, `page failed to start: ${initError}`);
  return { page, context, errors, close: () => context.close() };
}

/** Wait until the replay of `source` has finished animating; returns inavFinal. */
export async function waitDone(page, source) {
  await page.waitForFunction(
    (src) => (window.inavDone === true && window.inavSource === src) || window.inavError,
    source,
    { timeout: WAIT_MS },
  );
  const { error, final } = await page.evaluate(() => ({ error: window.inavError, final: window.inavFinal }));
  assert.equal(error, null, `replay of ${source} failed: ${error}`);
  assert.ok(final && typeof final === 'object', 'window.inavFinal is not set');
  return final;
}

/** Pixels of #track that differ from its most common colour (the background). */
export async function foregroundPixels(page) {
  return page.evaluate(() => {
    const c = document.getElementById('track');
    const copy = document.createElement('canvas');
    copy.width = c.width;
    copy.height = c.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(c, 0, 0);
    const px = new Uint32Array(ctx.getImageData(0, 0, copy.width, copy.height).data.buffer);
    const counts = new Map();
    for (const p of px) counts.set(p, (counts.get(p) || 0) + 1);
    let bgCount = 0;
    for (const n of counts.values()) bgCount = Math.max(bgCount, n);
    return { total: px.length, foreground: px.length - bgCount, colours: counts.size, width: c.width, height: c.height };
  });
}

export function assertSamePosition(final, ref, what) {
  for (const k of ['final_x_m', 'final_y_m']) {
    assert.equal(typeof final[k], 'number', `${what}: inavFinal.${k} missing`);
    assert.ok(Number.isFinite(ref[k]), `${what}: CLI ${k} missing`);
    assert.ok(Math.abs(final[k] - ref[k]) <= MM, `${what}: ${k} browser ${final[k]} vs CLI ${ref[k]} (> 1 mm)`);
  }
  assert.equal(final.steps, ref.steps, `${what}: steps browser ${final.steps} vs CLI ${ref.steps}`);
}

/** Device-frame accelerationIncludingGravity (m/s^2) and rotation rate
 * (deg/s) of a phone held in front of the body (pitched 35 deg, screen up),
 * carried by a walker at 1.8 steps/s: vertical bounce of +-2.5 m/s^2 and a
 * little lateral sway at half the step rate. Same function in the page. */
export const WALK_FN = `(t) => {
  const g = 9.81, pitch = 35 * Math.PI / 180, f = 1.8;
  const v = g + 2.5 * Math.sin(2 * Math.PI * f * t);
  const sway = 0.6 * Math.sin(Math.PI * f * t);
  return {
    x: sway,
    y: v * Math.sin(pitch) + 0.4 * Math.cos(2 * Math.PI * f * t),
    z: v * Math.cos(pitch),
    alpha: 2 * Math.sin(Math.PI * f * t),
    beta: 1.5 * Math.cos(2 * Math.PI * f * t),
    gamma: 0.5 * Math.sin(Math.PI * f * t),
  };
}`;

