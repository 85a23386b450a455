// Floor plans on the demo page: the demo walk on the synthetic plan the library generates, and a
// real mall walk replayed on its floor's plan, both files given to the page's file input.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, mkdirSync } from 'node:fs';
import path from 'node:path';
import { repoRoot } from '../../scripts/util.mjs';
import { useBrowser, openPage, waitDone, cli, CI, WALK_FN, WAIT_MS } from './harness.mjs';

useBrowser();

const FLOOR = path.resolve(repoRoot, '../shared/data/ms-indoor/site1/F1');
/** A report-floor walk (F1: nothing was tuned on it), 15 waypoints, 90 s. */
const MALL_LOG = path.join(FLOOR, '5dda0214c5b77e0006b17406.txt.gz');
const MALL_PLAN = path.join(FLOOR, 'geojson_map.json');
const HAVE_MALL = existsSync(MALL_LOG) && existsSync(MALL_PLAN);

const p75 = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.ceil(0.75 * s.length) - 1)];
};

describe('floor plans on the page', { timeout: 180_000 }, () => {
  it('the demo walk is drawn on the synthetic plan, the map-aided method beside the selected one', async () => {
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await waitDone(page, 'synthetic');
      const got = await page.evaluate(() => ({ plan: window.inavPlan, map: window.inavMap, cdf: window.inavCdf }));
      assert.equal(got.plan.synthetic, true);
      assert.ok(got.plan.diagnostics.obstacles > 10, JSON.stringify(got.plan));
      assert.ok(got.map.started && got.map.steps > 50, JSON.stringify(got.map));
      const onPlan = got.cdf['map + fused filter + learned speed'];
      assert.ok(onPlan.length >= 3 && onPlan.every((e) => e < 3), JSON.stringify(onPlan));
      // The plan is drawn: its walkable ground (white) and its rooms (the obstacle shade).
      const px = await page.evaluate(() => {
        const c = document.getElementById('track');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let white = 0, room = 0;
        for (let i = 0; i < d.length; i += 4) {
          if (d[i] === 255 && d[i + 1] === 255 && d[i + 2] === 255) white += 1;
          if (Math.abs(d[i] - 0xdc) + Math.abs(d[i + 1] - 0xd8) + Math.abs(d[i + 2] - 0xcf) < 6) room += 1;
        }
        return { white, room, all: d.length / 4 };
      });
      assert.ok(px.white > 0.02 * px.all && px.room > 0.05 * px.all, JSON.stringify(px));
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('a bad plan file is refused with the reader\'s reason, and the page goes on', async () => {
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await waitDone(page, 'synthetic');
      await page.setInputFiles('#log-file', { name: 'plan.geojson', mimeType: 'application/geo+json', buffer: Buffer.from('{"type":"FeatureCollection","features":[]}') });
      await page.waitForFunction(() => window.inavError, null, { timeout: 10_000 });
      assert.match(await page.evaluate(() => window.inavError), /no walkable area/);
      assert.equal(await page.textContent('#plan-name'), 'none (the demo walk is shown on its own)');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('live on a plan: the walk starts where the user taps, matched to the plan', async () => {
    // A 40 m × 30 m hall in metres, a room in one corner.
    const hall = JSON.stringify({ type: 'FeatureCollection', features: [
      { type: 'Feature', properties: { walkable: true }, geometry: { type: 'Polygon', coordinates: [[[0, 0], [40, 0], [40, 30], [0, 30], [0, 0]]] } },
      { type: 'Feature', properties: { name: 'room' }, geometry: { type: 'Polygon', coordinates: [[[30, 20], [40, 20], [40, 30], [30, 30], [30, 20]]] } },
    ] });
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await waitDone(page, 'synthetic');
      await page.setInputFiles('#log-file', { name: 'hall.geojson', mimeType: 'application/geo+json', buffer: Buffer.from(hall) });
      await page.waitForFunction(() => window.inavPlan && !window.inavPlan.synthetic, null, { timeout: WAIT_MS });
      await page.selectOption('#method', 'pdr');
      await page.check('#particles');
      await page.click('#start-live');
      await page.waitForFunction(() => window.inavLive && window.inavSource === 'live', null, { timeout: WAIT_MS });
      assert.match(await page.textContent('#status'), /tap where you stand/);
      // The plan alone is fitted whole: the canvas's centre is the hall's (20, 15) m.
      const box = await page.locator('#track').boundingBox();
      await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
      const at = await page.evaluate(() => window.inavPlanStart);
      assert.ok(Math.abs(at.x_m - 20) < 1 && Math.abs(at.y_m - 15) < 1 && at.snapped_m === 0, JSON.stringify(at));
      await page.evaluate(async (walkSrc) => {
        const walk = eval(walkSrc); // eslint-disable-line no-eval
        const t0 = performance.now();
        while (performance.now() - t0 < 5000) {
          const s = walk(performance.now() / 1000);
          window.dispatchEvent(new DeviceMotionEvent('devicemotion', { accelerationIncludingGravity: { x: s.x, y: s.y, z: s.z }, rotationRate: { alpha: s.alpha, beta: s.beta, gamma: s.gamma }, interval: 10 }));
          await new Promise((r) => setTimeout(r, 10));
        }
      }, WALK_FN);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const got = await page.evaluate(() => ({ map: window.inavMap, trail: window.inavTrailPoints, cloud: window.inavLive.particles().length / 3, state: window.inavLive.state() }));
      assert.ok(got.map.started && got.map.steps >= 4, JSON.stringify(got.map));
      assert.equal(got.cloud, 1000);
      assert.ok(got.trail >= 4, `${got.trail} trail points`);
      // The walk is on the plan's metres, near where it was put.
      assert.ok(Math.hypot(got.state.x_m - 20, got.state.y_m - 15) < 15, JSON.stringify(got.state));
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('replays a mall walk on its floor plan (plan and log given as files) and draws the matched walk', {
    skip: !HAVE_MALL && !CI && `${MALL_LOG} not found (fails instead when CI=true)`,
  }, async () => {
    assert.ok(HAVE_MALL, `${MALL_LOG} or its plan is missing`);
    // The native CLI's scores of the same walk under the same protocol (start at the first
    // waypoint, the magnetic heading less the site's declination), with the package's model.
    const ref = cli('eval', MALL_LOG, '--map', 'auto', '--map-model', path.join(repoRoot, 'models', 'dl-velocity.json'), '--protocol', 'start-position', '--declination', '-5.6', '--json').trials[0].errors_m;
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await waitDone(page, 'synthetic');
      // The site's declination (the World Magnetic Model's, as `inav eval --declination`).
      await page.fill('#declination', '-5.6');
      await page.check('#particles');
      await page.setInputFiles('#log-file', [MALL_PLAN, MALL_LOG]);
      const final = await waitDone(page, path.basename(MALL_LOG));
      const got = await page.evaluate(() => ({ plan: window.inavPlan, map: window.inavMap, cdf: window.inavCdf, name: document.getElementById('plan-name').textContent }));
      assert.equal(got.plan.synthetic, false);
      assert.match(got.name, /geojson_map\.json/);
      assert.ok(got.plan.diagnostics.obstacles > 100, JSON.stringify(got.plan.diagnostics));
      assert.ok(final.steps > 80, `${final.steps} steps`);
      assert.ok(got.map.started && got.map.steps > 80 && got.map.weight_resets === 0, JSON.stringify(got.map));
      // The plan switched the page's default method to the plan's default with the model, the
      // gyroscope's steps with the learned speed (`map-gyro-dl`). The page's walk on the plan is
      // the native method's (the same particles, seed and model in wasm), and on this walk it
      // beats the map-free default under the same protocol.
      assert.equal(await page.inputValue('#method'), 'gyro-dl');
      const onPlan = got.cdf['map + gyroscope heading + learned speed'];
      assert.ok(onPlan, Object.keys(got.cdf).join(', '));
      assert.equal(onPlan.length, ref['map-gyro-dl'].length);
      onPlan.forEach((e, i) => assert.ok(Math.abs(e - ref['map-gyro-dl'][i]) < 0.05, `waypoint ${i + 2}: page ${e.toFixed(3)} m, CLI ${ref['map-gyro-dl'][i].toFixed(3)} m`));
      console.log(`# on the plan: p75 ${p75(onPlan).toFixed(2)} m (map-gyro-dl; its model saw this floor), without it fused-dl ${p75(ref['fused-dl']).toFixed(2)} m`);
      assert.ok(p75(onPlan) < p75(ref['fused-dl']), `p75 on the plan ${p75(onPlan).toFixed(2)} m, without ${p75(ref['fused-dl']).toFixed(2)} m`);
      assert.ok(p75(onPlan) < 6, `p75 on the plan ${p75(onPlan).toFixed(2)} m`);
      // The estimate stands on walkable ground at most steps.
      assert.ok(got.map.estimate_off_plan_steps < 0.2 * got.map.steps, JSON.stringify(got.map));
      mkdirSync(path.join(repoRoot, 'out', 'browser'), { recursive: true });
      await page.locator('#track').screenshot({ path: path.join(repoRoot, 'out', 'browser', 'map-site1.png') });
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});
