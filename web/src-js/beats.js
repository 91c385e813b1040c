// Beats of a team's own recording, for Dance: automatic tempo and first-beat
// detection from the audio samples (onset strength, autocorrelation over
// 60–180 beats per minute, then the phase that puts the most onsets on
// beats), tap tempo, and the song JSON the simulator reads (a tempo map with
// no notes: the browser plays the recording itself).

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

/// `{ bpm, offset_ms }` of mono `samples` at `sampleRate` (the first minute is enough).
export function detectBeats(samples, sampleRate) {
  const used = samples.length > sampleRate * 60 ? samples.subarray(0, sampleRate * 60) : samples;
  // 5 ms slices: fine enough to place a beat within a few ms.
  const hop = Math.max(32, Math.round(sampleRate * 0.005));
  const o = onsets(used, hop);
  const hopSecs = hop / sampleRate;
  const score = (lag) => {
    // Autocorrelation at a fractional lag, by linear interpolation.
    let s = 0;
    const whole = Math.floor(lag);
    const frac = lag - whole;
    for (let n = 0; n + whole + 1 < o.length; n++) s += o[n] * (o[n + whole] * (1 - frac) + o[n + whole + 1] * frac);
    return s;
  };
  let best = { bpm: 120, value: -Infinity };
  for (let bpm = MIN_BPM; bpm <= MAX_BPM; bpm += 0.1) {
    const lag = 60 / bpm / hopSecs;
    // Onsets one, two, three and four beats apart (a comb sharpens the tempo); a gentle preference for tempos near
    // 120 keeps half and double tempo from winning by a hair.
    const comb = score(lag) + score(2 * lag) / 2 + score(3 * lag) / 3 + score(4 * lag) / 4;
    const value = comb * (1 - 0.15 * Math.abs(Math.log2(bpm / 120)));
    if (value > best.value) best = { bpm, value };
  }
  const period = 60 / best.bpm / hopSecs;
  let phase = { at: 0, value: -Infinity };
  for (let p = 0; p < period; p += 0.25) {
    let s = 0;
    for (let k = p; k < o.length; k += period) s += o[Math.round(k)] ?? 0;
    if (s > phase.value) phase = { at: p, value: s };
  }
  return { bpm: Math.round(best.bpm * 10) / 10, offset_ms: Math.round(phase.at * hopSecs * 1000) };
}

/// Tempo from tap times in ms (at least two taps): the median interval, so one stray tap does not spoil it.
export function tapTempo(times) {
  if (times.length < 2) return null;
  const gaps = times.slice(1).map((t, i) => t - times[i]).filter((g) => g > 250 && g < 1500).sort((a, b) => a - b);
  if (!gaps.length) return null;
  const median = gaps[Math.floor(gaps.length / 2)];
  return Math.round((60000 / median) * 4) / 4;
}

/// The song the simulator reads for a recording: its tempo, first beat and length; no notes.
export function recordingSong(title, bpm, offsetMs, durationSecs, beatsPerBar = 4) {
  return {
    name: 'my-music',
    title,
    description: `Your own recording: ${bpm} beats per minute, first beat at ${offsetMs} ms.`,
    beats_per_bar: beatsPerBar,
    offset_ms: offsetMs,
    tempo: [{ beat: 0, bpm }],
    length_beats: Math.max(1, Math.floor(((durationSecs - offsetMs / 1000) * bpm) / 60)),
    sections: [],
    tracks: [],
  };
}
