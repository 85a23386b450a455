// The live path of the demo page as a phone drives it, on a recorded walk: 60 s of an IPIN log
// fed in real time as the browser's own sensors (through the DevTools sensor emulation,
// live-feed.mjs), against the CLI's replay of the same log; beside it, a page hidden for a while.
// The other real-time tests are in live-sources.test.mjs, which npm test runs beside this file
// (each file its own Node process and browser: with one driver process for both walks, the
// recorded walk lost steps, docs/PERFORMANCE.md).
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import path from 'node:path';
import { repoRoot } from '../../scripts/util.mjs';
import { useBrowser, openPage, IPIN_LOG, HAVE_SHARED, CI, MM, WAIT_MS, cli } from './harness.mjs';
import { T0, emulate, feedWalk, feedSegment, ipinSegment, startLive, stopLive, liveTrajectory, replayText, replayTextWasm, assertSameTrajectory } from './live-feed.mjs';

useBrowser();

/** How long the hidden-page test keeps the page hidden, ms: many times the navigator's gap
 * threshold (`gap_s`, 1 s), and shorter than the recorded walk beside it. */
const HIDDEN_MS = 12_000;

/** The end of the IPIN segment fed, s into the log (from `T0`). */
const T1 = 115;

describe('live sensors through the DevTools sensor emulation', { concurrency: true, timeout: 240_000 }, () => {

  it(`a recorded IPIN walk (${T1 - T0} s) fed as the browser's own sensors: the recording replays to the live path, which follows inav replay of the log`, {
    skip: !HAVE_SHARED && !CI && `${IPIN_LOG} not found (fails instead when CI=true)`,
  }, async () => {
    assert.ok(HAVE_SHARED, `${IPIN_LOG} is missing`);
    const seg = ipinSegment(IPIN_LOG, T0, T1);
    assert.ok(seg.length > 1000, `${seg.length} records between ${T0} and ${T1} s`);
    const { page, errors, close } = await openPage('?anim_s=0&record');
    try {
      const { reading } = await emulate(page);
      const state = { accel: seg.find((r) => r.kind === 'accel').v, gyro: seg.find((r) => r.kind === 'gyro').v, q: seg.find((r) => r.kind === 'q').v };
      // Held still (the first readings, no rotation) for a second and a half after the start,
      // so that the page has settled (its first frames, the first events) before the log's
      // clock runs: a stall there would drop log time the page never sees.
      await reading({ ...state, gyro: [0, 0, 0] });
      await startLive(page);
      await page.waitForTimeout(1500);
      await feedSegment(reading, seg, state, T0);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const text = await stopLive(page);
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const live = await liveTrajectory(page);
      mkdirSync(path.join(repoRoot, 'out', 'browser'), { recursive: true });
      await page.locator('#track').screenshot({ path: path.join(repoRoot, 'out', 'browser', 'live-ipin.png') });

      // What the browser delivered: all three streams, at Chromium's ~60 Hz, absolute orientation.
      assert.ok(caps.accelerometer && caps.gyroscope && caps.orientation === 'absolute', JSON.stringify(caps));
      assert.ok(caps.accel_hz > 50 && caps.accel_hz < 70, `accelerometer at ${caps.accel_hz} Hz`);
      assert.equal(caps.record_dropped, 0);
      assert.match(text, /^inertial-nav-session 1\n\{/);

      // 1. The recording, replayed by the CLI, is the live path (the same conversion, in order).
      const rec = replayText(text, 'live-ipin-session.txt');
      const wasmGap = assertSameTrajectory(live, await replayTextWasm(text, 'live-ipin-session.txt'), 'recording (wasm) vs live', 0);
      const cliGap = assertSameTrajectory(live, rec.trajectory, 'recording (CLI) vs live');
      console.log(`# the recording replayed: ${wasmGap} m from the live path in wasm, ${cliGap} m in the native CLI`);

      // 2. The live path against the CLI on the original log as a browser delivers it
      // (--sensors browser: 60 Hz, rounded, no magnetometer, the AHRS records as the heading
      // reference). The page saw the same walk on its own event clock, whose phase and jitter
      // the CLI cannot know. How much the phase alone moves a path was measured on all 40 IPIN
      // walks' 55-115 s (cargo run --release -p inertial-nav-research --bin browser_view, docs/browser.md): steps
      // and distance p95 3.6 %, max 8.3 %; end p95 3.9 %, max 14.1 % of the distance. The
      // driver's own ticks add jitter on top: quiet runs of this test here gave 65 to 69 steps
      // for 66 (up to +4.5 %). Bounds: the phase's worst case over the 40 walks, steps within
      // 8 % (+1) and distance within 8 %, the end within 15 % (its worst case, 14.1 %; twice its
      // p95, 8 %, failed a CI run here at 8.2 %: 3.80 m with 66 steps for 66, the reference
      // unchanged to 1e-15).
      const ref = cli('replay', IPIN_LOG, '--from', String(T0), '--to', String(T1), '--sensors', 'browser', '--method', 'pdr', '--json');
      const last = live[live.length - 1];
      const liveSteps = live.length - 1;
      const liveDist = live.slice(1).reduce((d, p, k) => d + Math.hypot(p[1] - live[k][1], p[2] - live[k][2]), 0);
      const endErr = Math.hypot(last[1] - ref.final_x_m, last[2] - ref.final_y_m);
      const mt = text.split('\n').filter((l) => l.startsWith('m,')).map((l) => Number(l.split(',')[1]));
      const maxGap = Math.max(...mt.slice(1).map((t, k) => t - mt[k]));
      console.log(`# live IPIN segment: ${liveSteps} steps (log ${ref.steps}), ${liveDist.toFixed(2)} m (log ${ref.distance_m.toFixed(2)}), end ${endErr.toFixed(2)} m from the log's; rates ${caps.accel_hz.toFixed(1)}/${caps.gyro_hz.toFixed(1)}/${caps.orientation_hz?.toFixed(1)} Hz, longest pause between motion events ${maxGap.toFixed(0)} ms`);
      assert.ok(ref.steps > 40, `reference: ${ref.steps} steps`);
      assert.ok(Math.abs(liveSteps - ref.steps) <= 0.08 * ref.steps + 1, `steps: live ${liveSteps} vs log ${ref.steps}`);
      assert.ok(Math.abs(liveDist - ref.distance_m) <= 0.08 * ref.distance_m, `distance: live ${liveDist} vs log ${ref.distance_m}`);
      assert.ok(endErr <= 0.15 * ref.distance_m, `end: live (${last[1]}, ${last[2]}) vs log (${ref.final_x_m}, ${ref.final_y_m}): ${endErr} m`);
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  it(`a page hidden for ${HIDDEN_MS / 1000} s: no events used, no jump in the path, the pause counted as a gap`, async () => {
    // Headless Chromium keeps every page visible (Page.setWebLifecycleState, a minimised window
    // and a second tab in front all leave visibilityState "visible"), so the test hides the
    // page the way the browser reports it: document.hidden and visibilityState turn, and a
    // visibilitychange event fires. The sensors go on as they would on a phone in a pocket.
    const { page, errors, close } = await openPage('?anim_s=0&record');
    try {
      const { reading } = await emulate(page, ['accelerometer', 'linear-acceleration', 'gyroscope']);
      const feed = (ms) => feedWalk(reading, ms);
      await reading({ accel: [0, 5.6, 8.0], gyro: [0, 0, 0] });
      await startLive(page);
      await feed(6000);
      const setHidden = (hidden) => page.evaluate((h) => {
        Object.defineProperty(document, 'hidden', { configurable: true, get: () => h });
        Object.defineProperty(document, 'visibilityState', { configurable: true, get: () => (h ? 'hidden' : 'visible') });
        document.dispatchEvent(new Event('visibilitychange'));
      }, hidden);
      await setHidden(true);
      const before = await page.evaluate(() => window.inavLive.state());
      await feed(HIDDEN_MS);
      const during = await page.evaluate(() => window.inavLive.state());
      await setHidden(false);
      await feed(6000);
      const text = await stopLive(page);
      const after = await page.evaluate(() => window.inavLive.state());
      const caps = await page.evaluate(() => window.inavLive.capabilities());
      const live = await liveTrajectory(page);

      assert.ok(before.steps >= 5, `only ${before.steps} steps before hiding`);
      assert.equal(during.steps, before.steps, 'steps were counted while hidden');
      assert.ok(after.steps >= before.steps + 5, `walking did not resume: ${before.steps} → ${after.steps}`);
      assert.equal(caps.gaps, 1, JSON.stringify(caps));
      // The pause is marked in the trajectory, where the walk stopped being integrated.
      const gaps = await page.evaluate(() => Array.from(window.inavLive.gaps()));
      assert.equal(gaps.length, 4, `gaps ${gaps}`);
      assert.ok(gaps[1] - gaps[0] > HIDDEN_MS / 1000 - 1 && gaps[1] - gaps[0] < HIDDEN_MS / 1000 + 3, `a gap of ${gaps[1] - gaps[0]} s`);
      assert.ok(Math.hypot(gaps[2] - before.x_m, gaps[3] - before.y_m) <= 1.0, `gap at ${gaps.slice(2)}, walk stopped at ${before.x_m}, ${before.y_m}`);
      // No jump: every segment of the path is one step (≤ 1 m at the default 0.7 m step), and
      // the step that spans the pause starts where the path stopped.
      let longest = 0;
      for (let i = 1; i < live.length; i++) longest = Math.max(longest, Math.hypot(live[i][1] - live[i - 1][1], live[i][2] - live[i - 1][2]));
      assert.ok(longest <= 1.0, `a path segment of ${longest} m`);
      assert.ok(!live.some(([t]) => t > before.t_s + 1 && t < before.t_s + HIDDEN_MS / 1000 - 1), 'trajectory points inside the pause');
      // The recording marks the pause and replays to the same path, in the CLI and in the page.
      assert.match(text, /\nv,[0-9.]+,1\n/);
      assert.match(text, /\nv,[0-9.]+,0\n/);
      const replayed = replayText(text, 'hidden-session.txt');
      // The package's wasm replays it to the bit; the native CLI within 1 cm: its libm differs
      // from wasm's in the last bit, which a threshold can turn into a millimetre (seen once in
      // a CI run here: 1.38 mm; usually 0).
      const wasmGap = assertSameTrajectory(live, await replayTextWasm(text, 'hidden-session.txt'), 'recording (wasm) vs live (hidden)', 0);
      const cliGap = assertSameTrajectory(live, replayed.trajectory, 'recording (CLI) vs live (hidden)', 0.01);
      console.log(`# the hidden page's recording replayed: ${wasmGap} m from the live path in wasm, ${cliGap} m in the native CLI`);
      assert.equal(replayed.gaps.length, 1, `the replay's gaps: ${JSON.stringify(replayed.gaps)}`);
      assert.ok(Math.abs(replayed.gaps[0].from_t_s - gaps[0]) < 1e-9 && Math.abs(replayed.gaps[0].x_m - gaps[2]) <= 0.01);
      await page.uncheck('#compare');
      await page.setInputFiles('#log-file', { name: 'hidden-session.txt', mimeType: 'text/plain', buffer: Buffer.from(text) });
      await page.waitForFunction(() => window.inavDone === true && window.inavSource === 'hidden-session.txt', null, { timeout: WAIT_MS });
      const read = await page.evaluate(() => ({ final: window.inavFinal }));
      const last = live[live.length - 1];
      assert.equal(read.final.steps, live.length - 1, 'the page read back a different number of steps');
      assert.equal(read.final.gaps.length, 1, 'the page read back no gap');
      assert.ok(Math.abs(read.final.final_x_m - last[1]) <= MM && Math.abs(read.final.final_y_m - last[2]) <= MM, 'the page read back another end');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });


});
