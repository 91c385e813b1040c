// Beats of a team's own recording, for Dance: automatic tempo and first-beat
// detection from the audio samples (onset strength, autocorrelation over
// 60–180 beats per minute, then the phase that puts the most onsets on
// beats), a beat map that follows tempo changes through the whole recording
// (the tempo of each stretch, then beat tracking by dynamic programming as in
// Ellis, "Beat tracking by dynamic programming", 2007), tap tempo, and the
// song JSON the simulator reads (a tempo map with no notes: the browser plays
// the recording itself).

const MIN_BPM = 60;
const MAX_BPM = 180;

/// Onset strength per hop of `hop` samples: how much louder each slice is than the one before.
function onsets(samples, hop) {
  const frames = Math.floor(samples.length / hop);
  const out = new Float32Array(frames);
  let previous = 0;
  for (let f = 0; f < frames; f++) {
    let energy = 0;
    for (let i = f * hop; i < (f + 1) * hop; i++) energy += samples[i] * samples[i];
    const level = Math.log(1e-6 + energy);
    out[f] = Math.max(0, level - previous);
    previous = level;
  }
  return out;
}

/// 5 ms slices: fine enough to place a beat within a few ms.
function hopOf(sampleRate) {
  return Math.max(32, Math.round(sampleRate * 0.005));
}

/// The tempo (bpm, from `lowBpm` to `highBpm` in `step`s) whose beats best match the onsets `o[from..to)` of
/// `hopSecs` slices: onsets one, two, three and four beats apart (a comb sharpens the tempo), with a gentle
/// preference for tempos near 120 so half and double tempo do not win by a hair.
function bestTempo(o, from, to, hopSecs, lowBpm, highBpm, step) {
  const score = (lag) => {
    // Autocorrelation at a fractional lag, by linear interpolation.
    let s = 0;
    const whole = Math.floor(lag);
    const frac = lag - whole;
    for (let n = from; n + whole + 1 < to; n++) s += o[n] * (o[n + whole] * (1 - frac) + o[n + whole + 1] * frac);
    return s;
  };
  let best = { bpm: 120, value: -Infinity };
  for (let bpm = lowBpm; bpm <= highBpm + 1e-9; bpm += step) {
    const lag = 60 / bpm / hopSecs;
    const comb = score(lag) + score(2 * lag) / 2 + score(3 * lag) / 3 + score(4 * lag) / 4;
    const value = comb * (1 - 0.15 * Math.abs(Math.log2(bpm / 120)));
    if (value > best.value) best = { bpm, value };
  }
  return best.bpm;
}

/// `{ bpm, offset_ms }` of mono `samples` at `sampleRate`, one tempo for all (the first minute is enough).
export function detectBeats(samples, sampleRate) {
  const used = samples.length > sampleRate * 60 ? samples.subarray(0, sampleRate * 60) : samples;
  const hop = hopOf(sampleRate);
  const o = onsets(used, hop);
  const hopSecs = hop / sampleRate;
  const best = { bpm: bestTempo(o, 0, o.length, hopSecs, MIN_BPM, MAX_BPM, 0.1) };
  const period = 60 / best.bpm / hopSecs;
  let phase = { at: 0, value: -Infinity };
  for (let p = 0; p < period; p += 0.25) {
    let s = 0;
    for (let k = p; k < o.length; k += period) s += o[Math.round(k)] ?? 0;
    if (s > phase.value) phase = { at: p, value: s };
  }
  return { bpm: Math.round(best.bpm * 10) / 10, offset_ms: Math.round(phase.at * hopSecs * 1000) };
}

/// Seconds of recording the beat map looks at (a routine's stage time is 7 minutes at most).
const MAX_MAP_SECS = 8 * 60;
/// The stretch whose tempo is measured, and how far apart stretches start, in seconds.
const TEMPO_WINDOW_SECS = 8;
const TEMPO_STEP_SECS = 2;
/// How strongly beat tracking keeps beats one local period apart (Ellis' α).
const TIGHTNESS = 100;
/// A stretch whose beats are this much faster or slower than the stretch before starts a new tempo.
const TEMPO_CHANGE = 0.04;

/// The beat map of a whole recording, following its tempo changes:
/// `{ bpm, offset_ms, tempo: [{ beat, bpm }, …], beats: [secs, …] }` (`bpm` is the first tempo; beat 0 is the
/// first beat found, `offset_ms` after the start).
export function detectBeatMap(samples, sampleRate) {
  const used = samples.length > sampleRate * MAX_MAP_SECS ? samples.subarray(0, sampleRate * MAX_MAP_SECS) : samples;
  const hop = hopOf(sampleRate);
  const hopSecs = hop / sampleRate;
  const raw = onsets(used, hop);
  let mean = 0;
  for (const v of raw) mean += v;
  mean = mean / Math.max(1, raw.length) || 1;
  const o = raw.map((v) => v / mean);
  // Each stretch's tempo; a stretch whose best tempo is a third or more away from the stretch before takes the
  // half, double, 2/3 or 3/2 of it nearest that one (the same beats counted another way, not a tempo change).
  const windowFrames = Math.round(TEMPO_WINDOW_SECS / hopSecs);
  const stepFrames = Math.round(TEMPO_STEP_SECS / hopSecs);
  const local = [];
  for (let from = 0; from === 0 || from + windowFrames / 2 < o.length; from += stepFrames) {
    const to = Math.min(o.length, from + windowFrames);
    let bpm = bestTempo(o, from, to, hopSecs, MIN_BPM, MAX_BPM, 0.5);
    const previous = local[local.length - 1];
    if (previous && (bpm / previous < 0.67 || bpm / previous > 1.5)) {
      const ratios = [1, 0.5, 2, 2 / 3, 1.5];
      bpm = ratios.map((r) => bpm * r).reduce((a, b) => (Math.abs(Math.log(b / previous)) < Math.abs(Math.log(a / previous)) ? b : a));
    }
    local.push(bpm);
  }
  const periodAt = (frame) => {
    const i = Math.min(local.length - 1, Math.max(0, Math.round((frame - windowFrames / 2) / stepFrames)));
    return 60 / local[i] / hopSecs;
  };
  // Beat tracking: each frame's best chain of beats ending there, each beat about one local period after the last.
  const score = new Float64Array(o.length);
  const back = new Int32Array(o.length).fill(-1);
  for (let t = 0; t < o.length; t++) {
    const p = periodAt(t);
    let best = 0;
    for (let tau = Math.max(0, t - Math.round(2 * p)); tau <= t - Math.round(p / 2); tau++) {
      const gap = Math.log((t - tau) / p);
      const value = score[tau] - TIGHTNESS * gap * gap;
      if (value > best) {
        best = value;
        back[t] = tau;
      }
    }
    score[t] = o[t] + best;
  }
  let last = Math.max(0, o.length - Math.round(2 * periodAt(o.length - 1)));
  for (let t = last; t < o.length; t++) if (score[t] > score[last]) last = t;
  const frames = [];
  for (let t = last; t >= 0; t = back[t]) frames.push(t);
  // The chain carries on through silence before and after the music: keep the beats from the first to the last
  // that has a real onset on it.
  frames.reverse();
  const strengths = frames.map((f) => Math.max(o[f - 1] ?? 0, o[f], o[f + 1] ?? 0));
  const typical = [...strengths].sort((a, b) => a - b)[Math.floor(strengths.length / 2)] ?? 0;
  const heard = (k) => strengths[k] >= 0.2 * typical;
  let first = 0;
  let end = frames.length;
  while (first < end - 1 && !heard(first)) first++;
  while (end - 1 > first && !heard(end - 1)) end--;
  const beats = frames.slice(first, end).map((f) => f * hopSecs);
  return { ...tempoMap(beats), beats };
}

/// `{ bpm, offset_ms, tempo }` of beat times (seconds): stretches of steady tempo, each its average.
export function tempoMap(beats) {
  if (beats.length < 2) return { bpm: 120, offset_ms: Math.round((beats[0] ?? 0) * 1000), tempo: [{ beat: 0, bpm: 120 }] };
  const gaps = beats.slice(1).map((t, i) => t - beats[i]);
  const median = (list) => [...list].sort((a, b) => a - b)[Math.floor(list.length / 2)];
  const starts = [0];
  for (let i = 4; i + 4 <= gaps.length; i++) {
    const start = starts[starts.length - 1];
    if (i - start < 4) continue;
    const before = median(gaps.slice(start, i));
    const after = median(gaps.slice(i, i + 4));
    if (Math.abs(after / before - 1) > TEMPO_CHANGE) {
      // The new tempo starts at the first gap that is nearer it than the old one.
      let at = i;
      while (at < i + 3 && Math.abs(Math.log(gaps[at] / before)) < Math.abs(Math.log(gaps[at] / after))) at++;
      starts.push(at);
    }
  }
  const bpmOf = (from, to) => (60 * (to - from)) / (beats[to] - beats[from]);
  const tempo = starts.map((from, k) => ({ beat: from, bpm: bpmOf(from, starts[k + 1] ?? gaps.length) }));
  const round = (bpm) => Math.round(bpm * 100) / 100;
  // A stretch within a hair of the one before is the same tempo.
  const merged = [];
  for (const change of tempo) {
    const previous = merged[merged.length - 1];
    if (previous && Math.abs(change.bpm / previous.bpm - 1) < TEMPO_CHANGE / 2) continue;
    merged.push({ beat: change.beat, bpm: round(change.bpm) });
  }
  return { bpm: merged[0].bpm, offset_ms: Math.round(beats[0] * 1000), tempo: merged };
}

/// Seconds after beat 0 at which `beat` falls in a tempo map (`[{ beat, bpm }]`, in beat order).
export function secsAtBeat(tempo, beat) {
  let secs = 0;
  for (let i = 0; i < tempo.length; i++) {
    const end = tempo[i + 1]?.beat ?? Infinity;
    if (beat <= end) return secs + ((beat - tempo[i].beat) * 60) / tempo[i].bpm;
    secs += ((end - tempo[i].beat) * 60) / tempo[i].bpm;
  }
  return secs;
}

/// Tempo from tap times in ms (at least two taps): the median interval, so one stray tap does not spoil it.
export function tapTempo(times) {
  if (times.length < 2) return null;
  const gaps = times.slice(1).map((t, i) => t - times[i]).filter((g) => g > 250 && g < 1500).sort((a, b) => a - b);
  if (!gaps.length) return null;
  const median = gaps[Math.floor(gaps.length / 2)];
  return Math.round((60000 / median) * 4) / 4;
}

/// The song the simulator reads for a recording: its tempo map (one tempo, `[{ beat: 0, bpm }]`, unless a
/// detected map with tempo changes is given), first beat and length; no notes.
export function recordingSong(title, bpm, offsetMs, durationSecs, beatsPerBar = 4, tempo = null) {
  const map = tempo && tempo.length ? tempo : [{ beat: 0, bpm }];
  const music = durationSecs - offsetMs / 1000;
  let length = 1;
  while (secsAtBeat(map, length + 1) <= music) length++;
  const tempos = map.map((c) => c.bpm).join(' → ');
  return {
    name: 'my-music',
    title,
    description: `Your own recording: ${tempos} beats per minute, first beat at ${offsetMs} ms.`,
    beats_per_bar: beatsPerBar,
    offset_ms: offsetMs,
    tempo: map,
    length_beats: length,
    sections: [],
    tracks: [],
  };
}
