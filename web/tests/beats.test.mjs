// Beat detection and tap tempo for a team's own music (web/src-js/beats.js), on synthesised audio:
// no browser needed.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { detectBeats, detectBeatMap, secsAtBeat, tapTempo, recordingSong } from '../src-js/beats.js';

/// `secs` of mono audio at `rate` with a drum hit on every beat in `times` (seconds), over quiet noise.
function hits(times, secs, rate = 22050) {
  const samples = new Float32Array(secs * rate);
  let x = 7;
  const noise = () => { x = (x * 1103515245 + 12345) >>> 0; return x / 2 ** 31 - 1; };
  for (let i = 0; i < samples.length; i++) samples[i] = 0.01 * noise();
  for (const t of times) {
    const start = Math.round(t * rate);
    for (let i = 0; i < rate * 0.03 && start + i < samples.length; i++) {
      samples[start + i] += 0.8 * noise() * Math.exp(-i / (rate * 0.006));
    }
  }
  return { samples, rate };
}

/// `secs` of audio with a drum hit every beat at `bpm`, the first at `offsetSecs`.
function clicks(bpm, offsetSecs, secs, rate = 22050) {
  const times = [];
  for (let t = offsetSecs; t < secs; t += 60 / bpm) times.push(t);
  return hits(times, secs, rate);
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

for (const [from, to, beatsBefore, hats] of [[100, 130, 32, false], [132, 92, 40, true]]) {
  test(`a recording that goes from ${from} to ${to} bpm${hats ? ' (with off-beat hi-hats)' : ''} gets a tempo map that follows it`, () => {
    const times = [];
    for (let k = 0; k < beatsBefore; k++) times.push(0.4 + (k * 60) / from);
    const change = 0.4 + (beatsBefore * 60) / from;
    for (let k = 0; k < 40; k++) times.push(change + (k * 60) / to);
    const secs = Math.ceil(times[times.length - 1] + 2);
    const { samples, rate } = hits(times, secs);
    if (hats) {
      const offBeats = hits(times.slice(1).map((t, k) => (t + times[k]) / 2), secs);
      offBeats.samples.forEach((v, i) => { samples[i] += 0.4 * v; });
    }
    const found = detectBeatMap(samples, rate);
    assert.equal(found.tempo.length, 2, `tempo map ${JSON.stringify(found.tempo)}`);
    assert.ok(Math.abs(found.tempo[0].bpm - from) <= 1, `starts at ${found.tempo[0].bpm} bpm`);
    assert.ok(Math.abs(found.tempo[1].bpm - to) <= 1.5, `then ${JSON.stringify(found.tempo)}`);
    // Every drum hit falls on a beat of the map, within 30 ms: the grader's beats are the music's beats.
    const first = Math.round((found.offset_ms / 1000 - 0.4) / (60 / from));
    const song = recordingSong('changing.ogg', found.bpm, found.offset_ms, secs, 4, found.tempo);
    times.forEach((t, k) => {
      const beat = k - first;
      if (beat < 0 || beat > song.length_beats) return;
      const predicted = found.offset_ms / 1000 + secsAtBeat(song.tempo, beat);
      assert.ok(Math.abs(predicted - t) <= 0.03, `hit ${k} at ${t.toFixed(3)} s, the map puts beat ${beat} at ${predicted.toFixed(3)} s`);
    });
  });
}

test('a steady recording gets a tempo map with one tempo', () => {
  const { samples, rate } = clicks(120, 0.25, 30);
  const found = detectBeatMap(samples, rate);
  assert.equal(found.tempo.length, 1, JSON.stringify(found.tempo));
  assert.ok(Math.abs(found.tempo[0].bpm - 120) <= 0.5, JSON.stringify(found.tempo));
});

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
