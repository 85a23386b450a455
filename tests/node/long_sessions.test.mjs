// Issue 13 and 33: memory bounded whatever the duration, for every kind of session, each 8-hour
// session alone in a process of its own (tests/node/long_session.mjs), so that the WebAssembly
// memory measured is the session's and not what earlier tests in the same process grew. The
// four run side by side.
import { describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { execFile } from 'node:child_process';
import { promisify } from 'node:util';
import path from 'node:path';
import { repoRoot } from '../../scripts/util.mjs';

const run = promisify(execFile);

async function session(mode) {
  const { stdout } = await run(process.execPath, [path.join(repoRoot, 'tests', 'node', 'long_session.mjs'), mode], { cwd: repoRoot, maxBuffer: 1 << 20 });
  const r = JSON.parse(stdout.trim().split('\n').pop());
  console.log(`${mode}: ${r.hours} h (${r.samples} samples) in ${r.seconds.toFixed(1)} s: memory ${r.memory_after_first_minute_bytes} after a minute, ${r.memory_at_half_time_bytes} at 4 h, ${r.memory_at_end_bytes} bytes at 8 h, ` +
    `${r.points} points kept of ${r.steps} steps, ${r.distance_m.toFixed(0)} m${r.recorded_bytes ? `, ${(r.recorded_bytes / 1e6).toFixed(0)} MB recorded and drained` : ''}`);
  assert.equal(r.hours, 8);
  // The buffers fill up to their capacities in the first hours (the trajectory's 10,000 points:
  // 192-256 KB of WebAssembly memory here); by half time the trajectory has been decimated, and
  // from there on nothing grows.
  assert.ok(r.points_at_half_time < r.steps_at_half_time, `${mode}: the trajectory was not decimated by half time (${r.points_at_half_time} points, ${r.steps_at_half_time} steps)`);
  assert.equal(r.memory_at_end_bytes, r.memory_at_half_time_bytes, `${mode}: WebAssembly memory grew in the second half of the session`);
  assert.ok(r.memory_at_end_bytes - r.memory_after_first_minute_bytes <= 512 * 1024, `${mode}: memory grew by ${r.memory_at_end_bytes - r.memory_after_first_minute_bytes} bytes after the first minute`);
  // The trajectory keeps at most its capacity, decimating the older part, and keeps the start.
  assert.ok(r.points <= r.capacity && r.points >= r.capacity / 2, `${mode}: ${r.points} trajectory points kept`);
  assert.deepEqual(r.first_point, r.first_point_after_first_minute, `${mode}: the start was dropped`);
  assert.ok(r.steps > r.steps_after_first_minute && Number.isFinite(r.distance_m) && Number.isFinite(r.x_m) && Number.isFinite(r.y_m));
  assert.ok(Object.values(r.rejections).every((v) => v === 0), `${mode}: samples rejected ${JSON.stringify(r.rejections)}`);
  return r;
}

describe('8-hour sessions, each in its own process', { concurrency: true }, () => {
  const steps8h = 1.8 * 8 * 3600;
  for (const mode of ['pdr', 'fused']) {
    it(`${mode}: 8 h at 200 Hz, every step counted, the straight line still straight 36 km on`, async () => {
      const r = await session(mode);
      assert.ok(Math.abs(r.steps - steps8h) <= 2, `${r.steps} steps, truth ${steps8h}`);
      assert.ok(Math.abs(Math.hypot(r.x_m, r.y_m) - r.distance_m) < 1e-6 * r.distance_m, `${Math.hypot(r.x_m, r.y_m)} m from the start after ${r.distance_m} m walked`);
    });
  }
  it('foot-mounted: 8 h at 100 Hz, every stride counted', async () => {
    const r = await session('foot');
    const strides = Math.floor(8 * 3600 / 1.1);
    assert.ok(Math.abs(r.steps - strides) <= 2, `${r.steps} strides, truth ${strides}`);
  });
  it('a live recording: 8 h of devicemotion events at 60 Hz recorded and drained, nothing kept', async () => {
    const r = await session('recording');
    assert.ok(Math.abs(r.steps - steps8h) <= 2, `${r.steps} steps, truth ${steps8h}`);
    // Every event is in the drained chunks: at least a few bytes per event.
    assert.ok(r.recorded_bytes > 8 * 3600 * 60 * 10, `${r.recorded_bytes} bytes recorded`);
  });
});
