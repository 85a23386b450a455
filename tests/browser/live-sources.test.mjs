// The demo page's live start-up and its other sources, through the browser's own sensors
// (the DevTools sensor emulation, live-feed.mjs): a missing gyroscope, a denied permission, an
// insecure page, 90° turns about each axis, the default method live on a recorded walk, WebKit's
// inverted acceleration, the Generic Sensor API. npm test runs this file beside live.test.mjs
// (the 60 s recorded walk), each in its own Node process and browser.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import path from 'node:path';
import { repoRoot } from '../../scripts/util.mjs';
import { useBrowser, env, openPage, WALK_FN, IPIN_LOG, HAVE_SHARED, CI, WAIT_MS } from './harness.mjs';
import { G, T0, conj, mul, emulate, feedWalk, feedSegment, ipinSegment, startLive, stopLive, liveTrajectory, replayText, assertSameTrajectory } from './live-feed.mjs';

useBrowser();

/** How long the default method's test feeds from T0, s: model windows and the trail's redraws
 * begin within it (the IPIN walk's first steps are at 56 s). */
const FUSED_S = 20;

describe('live start-up', { concurrency: true, timeout: 120_000 }, () => {
  it('a devicemotion event with a null rotationRate: steps on the accelerometer alone, the gyroscope reported missing', async () => {
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      await startLive(page);
      await page.evaluate(async (walkSrc) => {
        const walk = eval(walkSrc); // eslint-disable-line no-eval
        const t0 = performance.now();
        while (performance.now() - t0 < 6000) {
          const s = walk(performance.now() / 1000);
          window.dispatchEvent(new DeviceMotionEvent('devicemotion', { accelerationIncludingGravity: { x: s.x, y: s.y, z: s.z }, rotationRate: null, interval: 10 }));
          await new Promise((r) => setTimeout(r, 10));
        }
      }, WALK_FN);
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const state = await page.evaluate(() => window.inavLive.state());
      assert.ok(caps.accelerometer && !caps.gyroscope, JSON.stringify(caps));
      assert.ok(state.steps >= 6, `${state.steps} steps in 6 s at 1.8 steps/s`);
      assert.equal(state.rejected, 0);
      await page.waitForFunction(() => /gyroscope none/.test(document.getElementById('status').textContent), null, { timeout: 5000 });
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('permission denied (iOS): a clear message, nothing started', async () => {
    const init = () => {
      const deny = async () => 'denied';
      window.DeviceMotionEvent.requestPermission = deny;
      window.DeviceOrientationEvent.requestPermission = async () => 'granted';
    };
    const { page, errors, close } = await openPage('?anim_s=0', { init });
    try {
      await page.click('#start-live');
      await page.waitForFunction(() => window.inavError, null, { timeout: WAIT_MS });
      assert.match(await page.evaluate(() => window.inavError), /permission: denied/);
      assert.equal(await page.evaluate(() => window.inavSource), 'synthetic');
      assert.equal(await page.textContent('#start-live'), 'Start live navigation');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('an insecure context (http on a host name): the page says why and starts nothing', async () => {
    const { page, errors, close } = await openPage('?anim_s=0', { base: env.insecureUrl });
    try {
      assert.equal(await page.evaluate(() => window.isSecureContext), false);
      await page.click('#start-live');
      await page.waitForFunction(() => window.inavError, null, { timeout: WAIT_MS });
      assert.match(await page.evaluate(() => window.inavError), /secure page/);
      assert.equal(await page.evaluate(() => window.inavLive), null);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});

// One at a time: a turn is timed by the driver against the browser's clock.
describe('rotations through the DevTools sensor emulation', { timeout: 120_000 }, () => {
  for (const [axis, k] of [['x', 0], ['y', 1], ['z', 2]]) {
    it(`a 90° turn about the device's ${axis} axis, fed as the gyroscope, turns the attitude 90° about ${axis}`, async () => {
      // No orientation override here: the heading reference would otherwise explain the turn.
      const { page, errors, close } = await openPage('?anim_s=0&record');
      try {
        const { reading } = await emulate(page, ['accelerometer', 'linear-acceleration', 'gyroscope']);
        // Flat, face up; gravity's reaction in the device frame as the device turns by θ.
        const up = (th) => [[0, Math.sin(th), Math.cos(th)], [-Math.sin(th), 0, Math.cos(th)], [0, 0, 1]][k].map((c) => c * G);
        const rate = Math.PI / 2; // rad/s, for 1 s
        await reading({ accel: up(0), gyro: [0, 0, 0] });
        await startLive(page);
        await page.waitForTimeout(1500);
        const q0 = await page.evaluate(() => window.inavLive.attitude());
        assert.ok(q0, 'no attitude after 1.5 s of events');
        const gyro = [0, 0, 0];
        gyro[k] = rate;
        const w0 = performance.now();
        for (let el = 0; el < 1; el = (performance.now() - w0) / 1000) {
          await reading({ accel: up(rate * el), gyro });
          await new Promise((r) => setTimeout(r, 4));
        }
        await reading({ accel: up(Math.PI / 2), gyro: [0, 0, 0] });
        await page.waitForTimeout(600);
        const text = await stopLive(page);
        const q1 = await page.evaluate(() => window.inavLive.attitude());
        // The turn as the page received it: Σ rate · dt over its devicemotion events (deg/s),
        // each event's rate over the interval since the previous one, as the filter integrates.
        let expected = 0;
        let prevT = null;
        for (const line of text.split('\n')) {
          const f = line.split(',');
          if (f[0] !== 'm') continue;
          const t = Number(f[1]);
          if (prevT !== null) expected += Number(f[5 + k]) * (t - prevT) / 1000;
          prevT = t;
        }
        // Relative rotation in the device frame: Δ = q0⁻¹ · q1.
        const d = mul(conj([q0.w, q0.x, q0.y, q0.z]), [q1.w, q1.x, q1.y, q1.z]);
        const s = Math.hypot(d[1], d[2], d[3]);
        const angle = (2 * Math.atan2(s, Math.abs(d[0])) * 180) / Math.PI;
        const ax = [d[1], d[2], d[3]].map((c) => (c / s) * Math.sign(d[0] || 1));
        const offAxis = (Math.acos(Math.min(1, Math.abs(ax[k]))) * 180) / Math.PI;
        // Bounds: the received turn is 90° give or take the driver's timing (two event intervals
        // at 90°/s: 3°); the attitude turns by what it received, pulled toward the accelerometer,
        // which shows the 90° turn exactly (and alone for the 600 ms held still after it): so
        // between the received turn and 90°, within the quantisation (2°), about the same axis
        // within 3°. (With the driver's ticks uneven, 92.6° received gave 89.9°, and 97.2° 92.0°.)
        // Swapped axes give an off-axis angle of 90°, a missing deg→rad factor 57 times the turn.
        assert.ok(Math.abs(expected - 90) < 8, `the page received a ${expected.toFixed(1)}° turn`);
        assert.ok(angle > Math.min(expected, 90) - 2 && angle < Math.max(expected, 90) + 2, `attitude turned ${angle.toFixed(2)}° for ${expected.toFixed(2)}° received (the accelerometer's 90°)`);
        assert.ok(ax[k] > 0 && offAxis < 3, `turn axis ${ax.map((c) => c.toFixed(3))} is ${offAxis.toFixed(1)}° off device ${axis}`);
        assert.deepEqual(errors, []);
      } finally {
        await close();
      }
    });
  }

});

describe('other live sources and platforms', { concurrency: true, timeout: 120_000 }, () => {
  // Not in the recorded walk's process (live.test.mjs): fed from one Node process, the two
  // real-time feeds cost the pdr walk steps (58-60 of 66 in four of seven runs, against 64-66
  // alone); from two processes, each with its own browser, they do not (docs/PERFORMANCE.md).
  it(`the default method (fused-dl) live on the IPIN walk (${FUSED_S} s) as the browser's own sensors: the page draws the trail, the dot's 1σ ellipse and whether north is fixed`, {
    skip: !HAVE_SHARED && !CI && `${IPIN_LOG} not found (fails instead when CI=true)`,
  }, async () => {
    assert.ok(HAVE_SHARED, `${IPIN_LOG} is missing`);
    const seg = ipinSegment(IPIN_LOG, T0, T0 + FUSED_S);
    const { page, errors, close } = await openPage('?anim_s=0');
    try {
      const { reading } = await emulate(page);
      const state = { accel: seg.find((r) => r.kind === 'accel').v, gyro: seg.find((r) => r.kind === 'gyro').v, q: seg.find((r) => r.kind === 'q').v };
      await reading({ ...state, gyro: [0, 0, 0] });
      await startLive(page, 'fused-dl');
      await page.waitForTimeout(1500);
      await feedSegment(reading, seg, state, T0);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const shown = await page.evaluate(() => ({
        north: document.getElementById('north').textContent,
        sigma: document.getElementById('uncertainty').textContent,
        floor: document.getElementById('floor').textContent,
        trailPoints: window.inavTrailPoints,
      }));
      mkdirSync(path.join(repoRoot, 'out', 'browser'), { recursive: true });
      await page.locator('#track').screenshot({ path: path.join(repoRoot, 'out', 'browser', 'live-fused-trail.png') });
      await page.click('#start-live');
      // Stopped: nothing reaches the navigator any more, so what follows reads one state.
      const got = await page.evaluate(() => {
        const nav = window.inavLive;
        const diag = nav.fusedDiagnostics();
        return {
          trail: Array.from(nav.trail()),
          smoothed: Array.from(nav.smoothedTrajectory()),
          trajectory: Array.from(nav.trajectory()),
          diag: diag instanceof Map ? Object.fromEntries(diag) : diag,
          cov: nav.covariance(),
        };
      });
      const steps = got.trajectory.length / 3 - 1;
      let moved = 0;
      for (let k = 0; k < got.trail.length; k += 3) {
        moved = Math.max(moved, Math.hypot(got.trail[k + 1] - got.trajectory[k + 1], got.trail[k + 2] - got.trajectory[k + 2]));
      }
      console.log(`# fused live: ${steps} steps, trail ${got.trail.length / 3} points (${shown.trailPoints} drawn in the last frame), at most ${moved.toFixed(2)} m from the path; north ${shown.north}, 1σ ${shown.sigma}; heading sd ${got.diag.heading_sd_deg.toFixed(1)}°`);
      // A walk was shown (the log has 15 steps in these 20 s as a browser delivers them, `inav
      // replay --from 55 --to 75 --sensors browser`, the walker setting off at 61 s; the page's
      // clock and start-up cost a few). The step count itself is the event-path test's business.
      assert.ok(steps >= 8, `${steps} steps`);
      // The trail is the walk as everything so far tells it: the smoothed walk, a point per step.
      assert.equal(got.trail.length, got.trajectory.length);
      assert.equal(got.trail.length, got.smoothed.length);
      assert.ok(got.trail.every((v, k) => Math.abs(v - got.smoothed[k]) <= 1e-9), 'the trail is the smoothed walk');
      assert.ok(moved > 0.05, `the trail is not the path redrawn (${moved} m at most apart)`);
      assert.ok(shown.trailPoints >= steps - 5, `${shown.trailPoints} trail points drawn for ${steps} steps`);
      // The floor shown: the start floor (a walk on one floor, no barometer in a browser).
      assert.equal(shown.floor, '0');
      // How sure it is: the absolute orientation fixed north; the 1σ shown is the ellipse's.
      assert.equal(got.diag.heading_fixed, true);
      assert.equal(shown.north, 'fixed');
      const sigma = Math.sqrt((got.cov.ee_m2 + got.cov.nn_m2) / 2 + Math.hypot((got.cov.ee_m2 - got.cov.nn_m2) / 2, got.cov.en_m2));
      const shownSigma = Number(shown.sigma.replace(' m', ''));
      assert.ok(Number.isFinite(shownSigma) && shownSigma > 0 && Math.abs(shownSigma - sigma) <= 0.1 + 0.05 * sigma, `1σ shown ${shown.sigma}, filter ${sigma.toFixed(2)} m`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it('WebKit: the inverted accelerationIncludingGravity of iOS is flipped back (the attitude stands upright)', async () => {
    const IPHONE = 'Mozilla/5.0 (iPhone; CPU iPhone OS 17_5 like Mac OS X) AppleWebKit/605.1.15 (KHTML, like Gecko) Version/17.5 Mobile/15E148 Safari/604.1';
    const run = async (userAgent, sign) => {
      const { page, errors, close } = await openPage('?anim_s=0&record', { userAgent });
      try {
        const { reading } = await emulate(page, ['accelerometer', 'linear-acceleration', 'gyroscope']);
        await reading({ accel: [0, 5.6 * sign, 8.0 * sign], gyro: [0, 0, 0] });
        await startLive(page);
        await feedWalk(reading, 8000, { sign });
        const text = await stopLive(page);
        const caps = await page.evaluate(() => window.inavLive.capabilities());
        const state = await page.evaluate(() => window.inavLive.state());
        const q = await page.evaluate(() => window.inavLive.attitude());
        assert.deepEqual(errors, []);
        return { caps, state, q, text };
      } finally {
        await close();
      }
    };
    // WebKit as iOS delivers it: negated; the page recognises the platform from its user agent.
    const ios = await run(IPHONE, -1);
    assert.equal(ios.caps.accel_sign, 'inverted');
    assert.equal(ios.caps.accel_sign_suggested, 'inverted');
    assert.match(ios.text, /"accel_sign":"inverted"/);
    // The phone is pitched up 35° with its screen up: the attitude's up axis in the device
    // frame (the third row of device → ENU) has a positive z and y, as under the specification.
    const { w, x, y, z } = ios.q;
    const upInDevice = [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)];
    assert.ok(upInDevice[2] > 0.6 && upInDevice[1] > 0.3, `device up ${upInDevice.map((c) => c.toFixed(2))}: the sign was not flipped`);
    assert.ok(ios.state.steps >= 8, `${ios.state.steps} steps in 8 s`);
    const chrome = await run(undefined, 1);
    assert.equal(chrome.caps.accel_sign, 'spec');
    // Steps come from the acceleration's norm, which the sign does not change: both walks count.
    assert.ok(chrome.state.steps >= 8, `${chrome.state.steps} steps in 8 s`);
    // The recording keeps the sign: replayed, it is the live path.
    assert.ok(replayText(ios.text, 'ios-session.txt').steps === ios.state.steps);
  });
});

describe('the Generic Sensor API', { timeout: 120_000 }, () => {
  // Alone: beside the fused-dl IPIN feed and the WebKit test, Chromium delivered its readings
  // too slowly for the steps (7 steps in 8 s in one of three fresh-machine runs, against 14).
  it('the Generic Sensor API (Accelerometer, Gyroscope, AbsoluteOrientationSensor) as the source: steps, absolute orientation, recorded', async () => {
    const { page, errors, close } = await openPage('?anim_s=0&record');
    try {
      const { reading } = await emulate(page);
      const q = [Math.cos(Math.PI / 8), 0, 0, Math.sin(Math.PI / 8)]; // 45° about up
      await reading({ accel: [0, 5.6, 8.0], gyro: [0, 0, 0], q });
      await page.selectOption('#source', 'generic');
      await startLive(page);
      await feedWalk(reading, 8000, { q });
      const text = await stopLive(page);
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const state = await page.evaluate(() => window.inavLive.state());
      assert.ok(caps.accelerometer && caps.gyroscope && caps.orientation === 'absolute', JSON.stringify(caps));
      // The overrides declare 60 Hz (without that metadata Chromium delivered about 10 Hz).
      // Measured: 60 Hz here alone, 34.7 Hz on a CI machine running the WebKit test beside
      // it; the bound only tells the declared rate from the default one.
      assert.ok(caps.accel_hz > 20, `accelerometer at ${caps.accel_hz} Hz`);
      assert.ok(state.steps >= 8, `${state.steps} steps in 8 s`);
      assert.match(text, /\na,[0-9.]+,/);
      assert.match(text, /\ng,[0-9.]+,/);
      assert.match(text, /\nq,[0-9.]+,/);
      assert.ok(!/\nm,/.test(text), 'devicemotion events were used as well');
      assertSameTrajectory(await liveTrajectory(page), replayText(text, 'generic-session.txt').trajectory, 'recording vs live (Generic Sensor API)');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});
