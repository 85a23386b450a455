// The canvas renderer (wasm::Renderer, geometry in src/view.rs) in a real browser: HiDPI backing
// store, the legend of overlaid methods, drag to pan, wheel and pinch to zoom, double-click to fit,
// and the landmark error CDF of a replay. Pixel checks on #track and #cdf.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { useBrowser, env, openPage, waitDone } from './harness.mjs';

useBrowser();

/** Pixels of `colour` ('#rrggbb') in the rectangle (CSS px) of #track, and their centroid (device px). */
function colourPixels(page, colour, rect = null) {
  return page.evaluate(({ colour, rect }) => {
    const c = document.getElementById('track');
    const dpr = c.width / c.clientWidth;
    const [x0, y0, w, h] = rect ? rect.map((v) => Math.round(v * dpr)) : [0, 0, c.width, c.height];
    const d = c.getContext('2d').getImageData(x0, y0, w, h).data;
    const want = [1, 3, 5].map((i) => parseInt(colour.slice(i, i + 2), 16));
    let n = 0, sx = 0, sy = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - want[0]) + Math.abs(d[i + 1] - want[1]) + Math.abs(d[i + 2] - want[2]) < 12) {
        const p = i / 4;
        n += 1;
        sx += x0 + (p % w);
        sy += y0 + Math.floor(p / w);
      }
    }
    return { n, cx: sx / n, cy: sy / n };
  }, { colour, rect });
}

const BLUE = '#1565c0';
const ORANGE = '#e65100';

describe('the canvas renderer', { timeout: 120_000 }, () => {
  it('HiDPI: the backing store is the CSS size × devicePixelRatio, lines scaled with it', async () => {
    for (const scale of [1, 2]) {
      const context = await env.browser.newContext({ viewport: { width: 800, height: 900 }, deviceScaleFactor: scale });
      try {
        const page = await context.newPage();
        await page.goto(`${env.baseUrl}/?anim_s=0`);
        await page.waitForFunction(() => window.inavDone === true, null, { timeout: 60_000 });
        const v = await page.evaluate(() => ({ view: window.inavRenderer.view(), w: document.getElementById('track').width, cw: document.getElementById('track').clientWidth }));
        assert.equal(v.w, Math.round(v.cw * scale), JSON.stringify(v));
        assert.equal(v.view.device_pixel_ratio, scale);
        // The path is 2.5 CSS px wide at every ratio: its pixel count grows with the square of it.
        const blue = await colourPixels(page, BLUE);
        assert.ok(blue.n > 300 * scale * scale, `${blue.n} path pixels at ${scale}×`);
      } finally {
        await context.close();
      }
    }
  });

  it('overlaid methods in distinct colours with a legend; drag pans, wheel and pinch zoom about their point, double-click fits', async () => {
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await waitDone(page, 'synthetic');
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(r)));
      // Legend: the swatches of both methods in its box (top left), both tracks on the map.
      const legend = [10, 10, 120, 44];
      for (const c of [BLUE, ORANGE]) {
        assert.ok((await colourPixels(page, c, legend)).n > 40, `no ${c} swatch in the legend`);
        assert.ok((await colourPixels(page, c)).n > 500, `no ${c} track`);
      }
      const box = await page.locator('#track').boundingBox();
      const view = () => page.evaluate(() => window.inavRenderer.view());
      const v0 = await view();
      assert.equal(v0.mode, 'fit');

      // Drag by (+120, +60) CSS px: the drawing moves with the pointer. Zoomed out first (the
      // renderer's own API) so that no part leaves the canvas; the legend (fixed) is left out.
      const cw = await page.evaluate(() => document.getElementById('track').clientWidth);
      const ch = await page.evaluate(() => document.getElementById('track').clientHeight);
      await page.evaluate(([x, y]) => { window.inavRenderer.zoomAt(0.4, x, y); window.inavRenderer.draw(); }, [cw / 2, ch / 2]);
      const map = [0, 70, cw, ch - 70];
      const vz = await view();
      const before = await colourPixels(page, BLUE, map);
      await page.mouse.move(box.x + 300, box.y + 300);
      await page.mouse.down();
      await page.mouse.move(box.x + 360, box.y + 330, { steps: 4 });
      await page.mouse.move(box.x + 420, box.y + 360, { steps: 4 });
      await page.mouse.up();
      const v1 = await view();
      assert.equal(v1.mode, 'manual');
      const dpr = v1.device_pixel_ratio;
      assert.ok(Math.abs((vz.center_x_m - v1.center_x_m) * v1.px_per_m - 120 * dpr) < 1e-6, `x moved ${(vz.center_x_m - v1.center_x_m) * v1.px_per_m}`);
      assert.ok(Math.abs((v1.center_y_m - vz.center_y_m) * v1.px_per_m - 60 * dpr) < 1e-6);
      const after = await colourPixels(page, BLUE, map);
      assert.ok(Math.abs(after.cx - before.cx - 120 * dpr) < 6 && Math.abs(after.cy - before.cy - 60 * dpr) < 6,
        `path centroid moved (${after.cx - before.cx}, ${after.cy - before.cy}) px`);

      // Wheel up at a point: zoom in about it (the metre under the pointer stays put).
      const at = { x: 250, y: 200 };
      const toM = (v, x, y) => [v.center_x_m + (x * v.device_pixel_ratio - v.width_px / 2) / v.px_per_m, v.center_y_m - (y * v.device_pixel_ratio - v.height_px / 2) / v.px_per_m];
      const m1 = toM(v1, at.x, at.y);
      await page.mouse.move(box.x + at.x, box.y + at.y);
      await page.mouse.wheel(0, -200);
      await page.waitForFunction((s) => window.inavRenderer.view().px_per_m > s * 1.1, v1.px_per_m);
      const v2 = await view();
      const m2 = toM(v2, at.x, at.y);
      assert.ok(Math.hypot(m2[0] - m1[0], m2[1] - m1[1]) < 1e-6, `the point under the wheel moved ${m2} vs ${m1}`);

      // Pinch: two pointers from 100 px apart to 200 px apart about (400, 300): zoom × 2 there.
      await page.evaluate(() => {
        const c = document.getElementById('track');
        const r = c.getBoundingClientRect();
        const fire = (type, id, x, y) => c.dispatchEvent(new PointerEvent(type, { pointerId: id, clientX: r.left + x, clientY: r.top + y, bubbles: true, isPrimary: id === 1, pointerType: 'touch' }));
        fire('pointerdown', 1, 350, 300);
        fire('pointerdown', 2, 450, 300);
        fire('pointermove', 1, 300, 300);
        fire('pointermove', 2, 500, 300);
        fire('pointerup', 1, 300, 300);
        fire('pointerup', 2, 500, 300);
      });
      const v3 = await view();
      assert.ok(Math.abs(v3.px_per_m / v2.px_per_m - 2) < 1e-9, `pinch zoomed × ${v3.px_per_m / v2.px_per_m}`);
      const mid2 = toM(v2, 400, 300), mid3 = toM(v3, 400, 300);
      assert.ok(Math.hypot(mid3[0] - mid2[0], mid3[1] - mid2[1]) < 1e-6, 'the pinch midpoint moved');

      // Double-click: fit everything again.
      await page.mouse.dblclick(box.x + 300, box.y + 300);
      const v4 = await view();
      assert.equal(v4.mode, 'fit');
      assert.ok(Math.abs(v4.px_per_m - v0.px_per_m) < 1e-9);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('drawIfChanged paints only a frame that differs from the last: new data, a moved pose, another view or canvas size', async () => {
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await waitDone(page, 'synthetic');
      const seen = await page.evaluate(async () => {
        const r = window.inavRenderer;
        const c = document.getElementById('track');
        const out = {};
        // The view held (a pan: no refit to the data, so only the marker moves below).
        r.panBy(1, 0);
        r.draw();
        out.same = r.drawIfChanged();
        // A pose, then the same pose again, then one moved by a tenth of a pixel and by 1 m.
        r.setPose(0, 0, 0.5);
        out.pose = r.drawIfChanged();
        r.setPose(0, 0, 0.5);
        out.samePose = r.drawIfChanged();
        const pxPerM = r.view().px_per_m;
        r.setPose(0.02 / pxPerM, 0, 0.5);
        out.subPixel = r.drawIfChanged();
        r.setPose(1, 0, 0.5);
        out.moved = r.drawIfChanged();
        r.setPose(1, 0, 0.6);
        out.turned = r.drawIfChanged();
        // A track handed over again unchanged (as a live page does every frame), then changed.
        r.setTrack('probe', new Float64Array([0, 0, 0, 1, 2, 2]));
        out.track = r.drawIfChanged();
        r.setTrack('probe', new Float64Array([0, 0, 0, 1, 2, 2]));
        out.sameTrack = r.drawIfChanged();
        r.setTrack('probe', new Float64Array([0, 0, 0, 1, 2, 2.5]));
        out.trackMoved = r.drawIfChanged();
        // The view: a pan, and the canvas resized.
        r.panBy(5, 0);
        out.panned = r.drawIfChanged();
        c.style.width = `${c.clientWidth - 40}px`;
        out.resized = r.drawIfChanged();
        out.after = r.drawIfChanged();
        return out;
      });
      assert.deepEqual(seen, { same: false, pose: true, samePose: false, subPixel: false, moved: true, turned: true, track: true, sameTrack: false, trackMoved: true, panned: true, resized: true, after: false });
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('a replay with landmarks draws their error CDF, one curve per method', async () => {
    // The synthetic walk carries landmarks with exact truth.
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await waitDone(page, 'synthetic');
      const cdf = await page.evaluate(() => ({ hidden: document.getElementById('cdf').hidden, errors: window.inavCdf }));
      assert.equal(cdf.hidden, false);
      // The selected method (the default, fused-dl), the map-aided method on the demo's plan
      // and the two compared beside them.
      assert.deepEqual(Object.keys(cdf.errors), ['fused filter + learned speed', 'map + fused filter + learned speed', 'PDR', 'fused filter']);
      assert.ok(cdf.errors.PDR.length >= 3 && cdf.errors.PDR.every((e) => e >= 0 && e < 20), JSON.stringify(cdf.errors));
      const px = await page.evaluate(() => {
        const c = document.getElementById('cdf');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let blue = 0, orange = 0;
        for (let i = 0; i < d.length; i += 4) {
          if (Math.abs(d[i] - 0x15) + Math.abs(d[i + 1] - 0x65) + Math.abs(d[i + 2] - 0xc0) < 12) blue += 1;
          if (Math.abs(d[i] - 0xe6) + Math.abs(d[i + 1] - 0x51) + Math.abs(d[i + 2] - 0x00) < 12) orange += 1;
        }
        return { blue, orange };
      });
      assert.ok(px.blue > 100 && px.orange > 100, JSON.stringify(px));
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});
