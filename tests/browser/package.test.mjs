// The npm package as web developers use it, in a real browser: a plain <script type="module">
// (by path, and by the package name through an import map), and a Vite production build of an
// app that installed the packed package (`npm pack`), as a new user would. Each page replays the
// synthetic walk and runs the shipped learned model, and must agree with the native CLI.
import { before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { repoRoot } from '../../scripts/util.mjs';
import { useBrowser, env, cli, WAIT_MS } from './harness.mjs';

useBrowser();

const APP_JS = `import init, { Navigator, replaySynthetic, defaultNavigator } from 'inertial-nav';
import weightsUrl from 'inertial-nav/models/dl-velocity.safetensors?url';
import metadataUrl from 'inertial-nav/models/dl-velocity.json?url';

// No top-level await: Vite 5's default build target does not allow it in an app's own code.
(async () => {
try {
  await init();
  const pdr = replaySynthetic({ method: 'pdr' }).summary();
  const weights = new Uint8Array(await (await fetch(weightsUrl)).arrayBuffer());
  const metadata = await (await fetch(metadataUrl)).text();
  const learned = replaySynthetic(undefined, weights, metadata).summary();
  const nav = Navigator.withOptions({ step_length_m: 0.65 });
  // The default method in one line (the model read from the package, beside its module).
  const { method, fallback } = await defaultNavigator();
  window.result = { pdr, learned, state: nav.state(), method, fallback };
} catch (err) {
  window.result = { error: String(err && err.stack || err) };
}
})();
`;

/** Opens `url` and waits for the page's window.result. */
async function result(url) {
  const context = await env.browser.newContext();
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  try {
    await page.goto(url);
    await page.waitForFunction(() => window.result, null, { timeout: WAIT_MS });
    const r = await page.evaluate(() => window.result);
    assert.equal(r.error, undefined, r.error);
    assert.deepEqual(errors, []);
    return r;
  } finally {
    await context.close();
  }
}

describe('the npm package in a browser', { timeout: 180_000 }, () => {
  let ref;
  let refLearned;
  before(() => {
    ref = cli('replay', '--synthetic', '--method', 'pdr', '--json');
    refLearned = cli('replay', '--synthetic', '--json', '--method', 'dl-velocity');
  });

  function assertLikeCli(r, what) {
    assert.equal(r.pdr.steps, ref.steps, `${what}: pdr steps`);
    assert.ok(Math.abs(r.pdr.final_x_m - ref.final_x_m) < 1e-3 && Math.abs(r.pdr.final_y_m - ref.final_y_m) < 1e-3, `${what}: pdr end`);
    assert.ok(Math.abs(r.learned.distance_m - refLearned.distance_m) < 1e-3, `${what}: dl-velocity ${r.learned.distance_m} vs CLI ${refLearned.distance_m}`);
    assert.equal(r.state.steps, 0);
    assert.equal(r.method, 'fused-dl', `${what}: defaultNavigator() ran ${r.method} (${r.fallback})`);
  }

  it('a plain <script type="module">, by path and by the package name through an import map', async () => {
    // Pages on the demo server's origin (which serves /pkg/ and /models/), written by the test.
    const page = (imports, specifier) => `<!doctype html><meta charset="utf-8">
${imports ? `<script type="importmap">${JSON.stringify({ imports })}</script>` : ''}
<script type="module">
${APP_JS.replace("from 'inertial-nav';", `from '${specifier}';`)
    .replace("import weightsUrl from 'inertial-nav/models/dl-velocity.safetensors?url';", "const weightsUrl = '/models/dl-velocity.safetensors';")
    .replace("import metadataUrl from 'inertial-nav/models/dl-velocity.json?url';", "const metadataUrl = '/models/dl-velocity.json';")}
</script>`;
    const context = await env.browser.newContext();
    try {
      for (const [name, html] of [
        ['by-path.html', page(null, '/pkg/index.js')],
        ['import-map.html', page({ 'inertial-nav': '/pkg/index.js' }, 'inertial-nav')],
      ]) {
        const p = await context.newPage();
        const errors = [];
        p.on('pageerror', (e) => errors.push(e.message));
        await p.route(`${env.baseUrl}/${name}`, (route) => route.fulfill({ contentType: 'text/html', body: html }));
        await p.goto(`${env.baseUrl}/${name}`);
        await p.waitForFunction(() => window.result, null, { timeout: WAIT_MS });
        const r = await p.evaluate(() => window.result);
        assert.equal(r.error, undefined, `${name}: ${r.error}`);
        assert.deepEqual(errors, [], name);
        assertLikeCli(r, name);
      }
    } finally {
      await context.close();
    }
  });

  it('a Vite production build of an app that installed the packed package', async () => {
    const work = path.join(env.tmp, 'vite');
    const app = path.join(work, 'app');
    mkdirSync(app, { recursive: true });
    // npm pack: exactly the files a user's npm install gets.
    const packed = JSON.parse(execFileSync('npm', ['pack', '--json', '--pack-destination', work], { cwd: repoRoot, encoding: 'utf8' }))[0];
    const tarball = path.join(work, packed.filename);
    writeFileSync(path.join(app, 'package.json'), JSON.stringify({ name: 'inav-vite-app', private: true, type: 'module' }));
    execFileSync('npm', ['install', '--offline', '--no-audit', '--no-fund', '--ignore-scripts', tarball], { cwd: app, encoding: 'utf8', stdio: 'pipe' });
    writeFileSync(path.join(app, 'index.html'), '<!doctype html><meta charset="utf-8"><script type="module" src="/main.js"></script>\n');
    writeFileSync(path.join(app, 'main.js'), APP_JS);
    const vite = await import('vite');
    await vite.build({ root: app, logLevel: 'warn', configFile: false, build: { outDir: path.join(app, 'dist'), emptyOutDir: true } });
    const built = readFileSync(path.join(app, 'dist', 'index.html'), 'utf8');
    assert.match(built, /<script type="module"/);
    const server = await vite.preview({ root: app, configFile: false, logLevel: 'warn', preview: { port: 0, host: '127.0.0.1', strictPort: false }, build: { outDir: path.join(app, 'dist') } });
    try {
      const url = server.resolvedUrls.local[0];
      assertLikeCli(await result(url), 'vite build');
    } finally {
      await new Promise((r) => server.httpServer.close(r));
    }
  });
});

