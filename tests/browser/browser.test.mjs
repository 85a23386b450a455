// Browser tests of the demo page (www/): replays, the method selector, bad files, the strict
// CSP and dispatched events. Set-up and helpers: harness.mjs; the live sensor path through the
// DevTools sensor emulation: live.test.mjs and live-sources.test.mjs.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import {
  useBrowser, env, cli, openPage, waitDone, foregroundPixels, assertSamePosition, WALK_FN,
  IPIN_LOG, HAVE_SHARED, CI, MM, WAIT_MS,
} from './harness.mjs';

useBrowser();

describe('demo page', { timeout: 180_000 }, () => {
  it('serves the page, the wasm with application/wasm and 404s', async () => {
    const wasm = await fetch(`${env.baseUrl}/pkg/inertial_nav_bg.wasm`);
    assert.equal(wasm.status, 200);
    assert.equal(wasm.headers.get('content-type'), 'application/wasm');
    const js = await fetch(`${env.baseUrl}/pkg/inertial_nav.js`);
    assert.match(js.headers.get('content-type'), /^text\/javascript/);
    const html = await fetch(`${env.baseUrl}/`);
    assert.match(html.headers.get('content-type'), /^text\/html/);
    assert.equal((await fetch(`${env.baseUrl}/nope.html`)).status, 404);
    assert.equal((await fetch(`${env.baseUrl}/pkg/%2e%2e/Cargo.toml`)).status, 404);
    assert.equal((await fetch(`${env.baseUrl}/%2e%2e/package.json`)).status, 404);
    const weights = await fetch(`${env.baseUrl}/models/dl-velocity.safetensors`);
    assert.equal(weights.status, 200);
    assert.equal(weights.headers.get('content-type'), 'application/octet-stream');
    assert.match((await fetch(`${env.baseUrl}/models/dl-velocity.json`)).headers.get('content-type'), /^application\/json/);
    assert.equal((await fetch(`${env.baseUrl}/models/nope.safetensors`)).status, 404);
    assert.equal((await fetch(`${env.baseUrl}/models/%2e%2e/Cargo.toml`)).status, 404);
  });

  it('replays the synthetic walk with the default method (fused-dl, the model fetched) like the native CLI', async () => {
    const ref = cli('replay', '--synthetic', '--json');
    const { page, errors, close } = await openPage();
    try {
      const final = await waitDone(page, 'synthetic');
      assertSamePosition(final, ref, 'synthetic');
      const px = await foregroundPixels(page);
      assert.ok(px.width > 0 && px.height > 0, 'canvas has no size');
      assert.ok(px.foreground > 200 && px.colours > 1, `canvas looks empty: ${JSON.stringify(px)}`);
      // The finished drawing has the whole path: clearly more ink than the
      // same replay drawn at its start time (landmarks and scale bar only).
      const atStart = await page.evaluate(() => {
        const c = document.getElementById('track');
        const c2 = document.createElement('canvas');
        c2.width = c.width;
        c2.height = c.height;
        const r = window.inavWasm.replaySynthetic();
        try {
          const s = r.summary();
          r.draw(c2, (s instanceof Map ? s.get('start_t_s') : s.start_t_s));
        } finally {
          r.free();
        }
        const px = new Uint32Array(c2.getContext('2d').getImageData(0, 0, c2.width, c2.height).data.buffer);
        const counts = new Map();
        for (const p of px) counts.set(p, (counts.get(p) || 0) + 1);
        return px.length - Math.max(...counts.values());
      });
      assert.ok(px.foreground > atStart + 500, `no path drawn: ${px.foreground} ink pixels at the end, ${atStart} at the start`);
      const shown = Number(await page.textContent('#steps'));
      assert.equal(shown, final.steps, '#steps does not show the final step count');
      assert.equal(await page.textContent('#distance'), `${final.distance_m.toFixed(1)} m`);
      assert.match(await page.textContent('#heading'), /\d/);
      const status = await page.textContent('#status');
      assert.doesNotMatch(status, /undefined|NaN/, `#status: ${status}`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('replays the synthetic walk with the learned velocity model selected in #method like the native CLI', async () => {
    const ref = cli('replay', '--synthetic', '--method', 'dl-velocity', '--json');
    const { page, errors, close } = await openPage();
    try {
      await waitDone(page, 'synthetic');
      assert.equal(await page.evaluate(() => window.inavMethod), 'fused-dl');
      await page.selectOption('#method', 'dl-velocity');
      await page.waitForFunction(
        () => (window.inavDone === true && window.inavSource === 'synthetic' && window.inavMethod === 'dl-velocity') || window.inavError,
        null,
        { timeout: WAIT_MS },
      );
      const { error, final } = await page.evaluate(() => ({ error: window.inavError, final: window.inavFinal }));
      assert.equal(error, null, `learned replay failed: ${error}`);
      assert.ok(final && typeof final === 'object', 'window.inavFinal is not set');
      // wasm and native tract kernels may differ in the last bits of a float.
      assert.ok(Math.abs(final.distance_m - ref.distance_m) <= MM,
        `distance_m browser ${final.distance_m} vs CLI ${ref.distance_m} (> 1 mm)`);
      assertSamePosition(final, ref, 'synthetic, dl-velocity');
      assert.ok(final.distance_m > 10, `the learned model walked only ${final.distance_m} m`);
      const status = await page.textContent('#status');
      assert.doesNotMatch(status, /undefined|NaN/, `#status: ${status}`);
      assert.ok(status.includes(`${final.distance_m.toFixed(1)} m`), `#status does not show the final distance: ${status}`);
      assert.equal(await page.evaluate(() => window.inavError), null);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('replays the synthetic walk with the fused filter selected in #method like the native CLI', async () => {
    const ref = cli('replay', '--synthetic', '--method', 'fused', '--json');
    const { page, errors, close } = await openPage();
    try {
      await waitDone(page, 'synthetic');
      await page.selectOption('#method', 'fused');
      await page.waitForFunction(
        () => (window.inavDone === true && window.inavSource === 'synthetic' && window.inavMethod === 'fused') || window.inavError,
        null,
        { timeout: WAIT_MS },
      );
      const { error, final } = await page.evaluate(() => ({ error: window.inavError, final: window.inavFinal }));
      assert.equal(error, null, `fused replay failed: ${error}`);
      assertSamePosition(final, ref, 'synthetic, fused');
      assert.ok(Math.abs(final.distance_m - ref.distance_m) <= MM, `distance_m browser ${final.distance_m} vs CLI ${ref.distance_m}`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('replays a real IPIN log selected in the file input like the native CLI', {
    skip: !HAVE_SHARED && !CI && `${IPIN_LOG} not found (fails instead when CI=true)`,
  }, async () => {
    assert.ok(HAVE_SHARED, `${IPIN_LOG} is missing`);
    const ref = cli('replay', IPIN_LOG, '--json');
    const { page, errors, close } = await openPage();
    try {
      await waitDone(page, 'synthetic');
      await page.setInputFiles('#log-file', IPIN_LOG);
      const final = await waitDone(page, path.basename(IPIN_LOG));
      assertSamePosition(final, ref, 'IPIN log');
      assert.ok(final.steps > 50, `only ${final.steps} steps in a 2-minute walk`);
      const px = await foregroundPixels(page);
      assert.ok(px.foreground > 200, `canvas looks empty: ${JSON.stringify(px)}`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('shows the line of a malformed log in #error without crashing', async () => {
    const lines = [
      '% LogFile created by the \'GetSensorData\' App for Android.',
      '% Accelerometer data: \t\'ACCE;AppTimestamp(s);SensorTimestamp(s);Acc_X(m/s^2);Acc_Y(m/s^2);Acc_Z(m/s^2);Accuracy(integer)\'',
      '% Gyroscope data:     \t\'GYRO;AppTimestamp(s);SensorTimestamp(s);Gyr_X(rad/s);Gyr_Y(rad/s);Gyr_Z(rad/s);Accuracy(integer)\'',
      '',
    ];
    for (let i = 0; lines.length < 11; i++) {
      const t = (0.02 * i).toFixed(4);
      const ts = (100 + 0.02 * i).toFixed(4);
      lines.push(i % 2 ? `GYRO;${t};${ts};0.01000;-0.02000;0.00300;3` : `ACCE;${t};${ts};0.10000;5.62000;8.04000;3`);
    }
    lines.push('ACCE;0.2200;100.2200;abc;5.62000;8.04000;3'); // line 12
    for (let i = 12; i < 20; i++) {
      const t = (0.02 * i).toFixed(4);
      lines.push(`ACCE;${t};${(100 + 0.02 * i).toFixed(4)};0.10000;5.62000;8.04000;3`);
    }
    const bad = path.join(env.tmp, 'malformed_log.txt');
    writeFileSync(bad, lines.join('\n') + '\n');

    const { page, errors, close } = await openPage();
    try {
      await waitDone(page, 'synthetic');
      await page.setInputFiles('#log-file', bad);
      await page.waitForFunction(() => window.inavError, null, { timeout: WAIT_MS });
      const text = await page.textContent('#error');
      assert.match(text, /line/i, `#error says: ${text}`);
      assert.match(text, /line 12\b/, `#error should name line 12: ${text}`);
      assert.equal(await page.isVisible('#error'), true, '#error is hidden');
      // The page still works: the demo replays again.
      await page.click('#replay-demo');
      await waitDone(page, 'synthetic');
      // Skipping malformed lines on purpose, as `inav replay --skip-bad-lines` does: the same
      // count, the same first error, and the samples of the other lines.
      const ref = cli('replay', bad, '--skip-bad-lines', '--json');
      await page.check('#skip-bad');
      await page.setInputFiles('#log-file', bad);
      const final = await waitDone(page, 'malformed_log.txt');
      assert.equal(final.bad_lines, 1);
      assert.match(final.first_bad_line, /line 12\b/);
      assert.equal(final.steps, ref.steps);
      assert.match(await page.textContent('#status'), /1 malformed line skipped/);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('replays a log that ends badly, with a warning that says where it stopped (as the CLI does)', async () => {
    const lines = ['% GetSensorData log cut off mid-write'];
    for (let i = 0; i < 400; i++) {
      const t = (0.02 * i).toFixed(4);
      const ts = (100 + 0.02 * i).toFixed(4);
      lines.push(i % 2 ? `GYRO;${t};${ts};0.01000;-0.02000;0.00300;3` : `ACCE;${t};${ts};0.10000;5.62000;8.04000;3`);
    }
    const cut = path.join(env.tmp, 'cut_log.txt');
    writeFileSync(cut, lines.join('\n') + '\nACCE;8.0000;108.0');
    const { page, errors, close } = await openPage();
    try {
      await waitDone(page, 'synthetic');
      await page.evaluate(() => { window.inavDone = false; });
      await page.setInputFiles('#log-file', cut);
      await page.waitForFunction(() => window.inavDone && window.inavSource === 'cut_log.txt', null, { timeout: WAIT_MS });
      const warning = await page.evaluate(() => window.inavWarning);
      assert.match(warning ?? '', /stops at line 402 \(incomplete last line/, `warning: ${warning}`);
      assert.match(await page.textContent('#status'), /warning: the file stops at line 402/);
      assert.equal(await page.evaluate(() => window.inavError ?? null), null);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('runs under the strict Content-Security-Policy with no securitypolicyviolation', async () => {
    const res = await fetch(`${env.baseUrl}/`);
    assert.equal(res.headers.get('content-security-policy'), "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'");
    const { page, errors, close } = await openPage('?anim_s=0', {
      init: () => {
        window.inavCsp = [];
        document.addEventListener('securitypolicyviolation', (e) => window.inavCsp.push(`${e.violatedDirective} ${e.blockedURI}`));
      },
    });
    try {
      await waitDone(page, 'synthetic');
      // A learned method too: the model is fetched from the package's own origin.
      await page.selectOption('#method', 'dl-velocity');
      await page.waitForFunction(
        () => (window.inavDone === true && window.inavMethod === 'dl-velocity') || window.inavError,
        null,
        { timeout: WAIT_MS },
      );
      assert.equal(await page.evaluate(() => window.inavError ?? null), null);
      assert.deepEqual(await page.evaluate(() => window.inavCsp), []);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('navigates live from dispatched devicemotion events', async () => {
    const { page, errors, close } = await openPage();
    try {
      await page.click('#start-live');
      await page.waitForFunction(() => window.inavLive && window.inavSource === 'live', null, { timeout: WAIT_MS });
      // 650 events, one every ~10 ms (~6.5 s of real time); the signal is a
      // function of the event's own time stamp, so timer jitter does not
      // matter. A loaded machine stretches the timer (CI once gave one event
      // per ~29 ms), so the walk runs until 650 events or 30 s, not for a
      // fixed 6.5 s.
      const sent = await page.evaluate(async (walkSrc) => {
        const walk = eval(walkSrc); // eslint-disable-line no-eval
        const t0 = performance.now();
        let n = 0;
        while (performance.now() - t0 < 30000 && n < 650) {
          const s = walk(performance.now() / 1000);
          const ev = new DeviceMotionEvent('devicemotion', {
            accelerationIncludingGravity: { x: s.x, y: s.y, z: s.z },
            rotationRate: { alpha: s.alpha, beta: s.beta, gamma: s.gamma },
            interval: 10,
          });
          window.dispatchEvent(ev);
          n += 1;
          await new Promise((r) => setTimeout(r, 10));
        }
        return n;
      }, WALK_FN);
      assert.ok(sent >= 400, `only ${sent} events dispatched`);
      // Let at least one animation frame draw the live track.
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const state = await page.evaluate(() => window.inavLive.state());
      assert.ok(state.steps > 0, `no steps detected from ${sent} events: ${JSON.stringify(state)}`);
      assert.ok(Math.hypot(state.x_m, state.y_m) > 0.5, `position did not move: ${JSON.stringify(state)}`);
      assert.equal(Number(await page.textContent('#steps')), state.steps);
      const px = await foregroundPixels(page);
      assert.ok(px.foreground > 50, `live canvas looks empty: ${JSON.stringify(px)}`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('Navigator.pushDeviceMotion with explicit time stamps: steps, distance, rejected samples', async () => {
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      const r = await page.evaluate((walkSrc) => {
        const walk = eval(walkSrc); // eslint-disable-line no-eval
        const nav = new window.inavWasm.Navigator();
        const events = [];
        nav.onStep((e) => events.push(e));
        try {
          let accepted = 0;
          const n = 2000; // 20 s at 100 Hz
          for (let i = 0; i < n; i++) {
            const t = i / 100;
            const s = walk(t);
            if (nav.pushDeviceMotion(1000 + t * 1000, s.x, s.y, s.z, s.alpha, s.beta, s.gamma)) accepted += 1;
          }
          const before = nav.state();
          // A sample whose sensors gave null, as the page passes it on.
          const okMissing = nav.pushDeviceMotion(1000 + 20000, undefined, undefined, undefined, undefined, undefined, undefined);
          const okNaN = nav.pushDeviceMotion(1000 + 20010, NaN, NaN, NaN, NaN, NaN, NaN);
          const afterBad = nav.state();
          const traj = nav.trajectory();
          const kind = (v) => Object.prototype.toString.call(v);
          const replay = window.inavWasm.replaySynthetic();
          let shapes;
          try {
            shapes = { state: kind(nav.state()), summary: kind(replay.summary()), stateAt: kind(replay.stateAt(1)) };
          } finally {
            replay.free();
          }
          return { shapes, n, accepted, before, afterBad, okMissing, okNaN, trajLen: traj.length, trajIsF64: traj instanceof Float64Array, events };
        } finally {
          nav.free();
        }
      }, WALK_FN);
      // The JS API hands out plain objects (not Maps): summary().final_x_m etc.
      assert.deepEqual(r.shapes, { state: '[object Object]', summary: '[object Object]', stateAt: '[object Object]' },
        'state()/summary()/stateAt() must return plain objects');
      const expected = 1.8 * 20;
      assert.equal(r.accepted, r.n, `clean samples were rejected: ${JSON.stringify(r)}`);
      // The generator's own count (an ideal gait at 1.8 steps/s for 20 s): within 2 steps, as
      // in Node (the old band, -30 % to +15 %, would have passed a detector missing 10 steps).
      assert.ok(Math.abs(r.before.steps - expected) <= 2,
        `expected ${expected} steps in 20 s at 1.8 Hz, got ${r.before.steps}`);
      // (The old distance check, 0.3-1.2 m per step, held by construction with the fixed 0.7 m
      // step; the step length is the options table's default:)
      assert.ok(Math.abs(r.before.distance_m - 0.7 * r.before.steps) < 1e-9, `${r.before.distance_m} m for ${r.before.steps} steps`);
      assert.ok(Math.abs(r.before.t_s - 19.99) < 1e-6 || Math.abs(r.before.t_s - (1 + 19.99)) < 1e-6,
        `state().t_s ${r.before.t_s} is not the last sample time`);
      assert.equal(r.okMissing, false, 'a sample of nulls was accepted');
      assert.equal(r.okNaN, false, 'a sample of NaNs was accepted');
      assert.ok(r.afterBad.rejected >= r.before.rejected + 2, `rejected samples not counted: ${JSON.stringify(r)}`);
      assert.ok(r.trajIsF64 && r.trajLen % 3 === 0 && r.trajLen >= 6, `trajectory(): ${r.trajLen} values`);
      // One onStep event per step, carrying what state() reports after it.
      assert.equal(r.events.length, r.before.steps, 'onStep events vs steps');
      const last = r.events[r.events.length - 1];
      assert.equal(last.index, r.before.steps);
      assert.ok(Math.abs(last.x_m - r.before.x_m) < 1e-12 && Math.abs(last.y_m - r.before.y_m) < 1e-12, 'last event position');
      assert.equal(last.length_m, r.before.last_step_length_m);
      assert.equal(r.before.motion_mode, 'handheld');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});
