// Beat detection and tap tempo for a team's own music (web/src-js/beats.js), on synthesised audio:
// no browser needed.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { detectBeats, tapTempo, recordingSong } from '../src-js/beats.js';

/// `secs` of mono audio at `rate` with a drum hit every beat at `bpm`, the first at `offsetSecs`, over quiet noise.
function clicks(bpm, offsetSecs, secs, rate = 22050) {
  const samples = new Float32Array(secs * rate);
  let x = 7;
  const noise = () => { x = (x * 1103515245 + 12345) >>> 0; return x / 2 ** 31 - 1; };
  for (let i = 0; i < samples.length; i++) samples[i] = 0.01 * noise();
  for (let t = offsetSecs; t < secs; t += 60 / bpm) {
    const start = Math.round(t * rate);
    for (let i = 0; i < rate * 0.03 && start + i < samples.length; i++) {
      samples[start + i] += 0.8 * noise() * Math.exp(-i / (rate * 0.006));
    }
  }
  return { samples, rate };
}

for (const [bpm, offset] of [[100, 0.3], [128, 0.05], [75, 0.6]]) {
  test(`a recording at ${bpm} bpm with its first beat at ${offset * 1000} ms is detected`, () => {
    const { samples, rate } = clicks(bpm, offset, 30);
    const found = detectBeats(samples, rate);
    assert.ok(Math.abs(found.bpm - bpm) <= 1, `found ${found.bpm} bpm`);
    // The first beat may be found one beat later; what matters is that the grid lines up.
    const period = 60000 / bpm;
    const phase = (((found.offset_ms - offset * 1000) % period) + period) % period;
    assert.ok(Math.min(phase, period - phase) <= 25, `beats at ${found.offset_ms} ms + k × ${period.toFixed(0)} ms`);
  });
}

test('tap tempo takes the median gap and ignores a stray tap', () => {
  assert.equal(tapTempo([0, 500, 1000, 1500, 1700, 2200]), 120);
  assert.equal(tapTempo([0]), null);
});

test('a recording becomes a song with a tempo map and no notes', () => {
  const song = recordingSong('my.mp3', 120, 500, 90.5);
  assert.equal(song.length_beats, 180);
  assert.deepEqual(song.tempo, [{ beat: 0, bpm: 120 }]);
  assert.deepEqual(song.tracks, []);
});
