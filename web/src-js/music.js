// Dance music in the page: the loaded song's notes (placed in time by the
// simulator, so they match its beats) synthesised with WebAudio — oscillators
// for melody, bass and chords, shaped noise and sine sweeps for the drums —
// and scheduled a little ahead of the simulation clock, at the simulation's
// speed. Pausing, stepping, resetting or scrubbing stops what is scheduled;
// playing again picks up from the simulation's time.

const LOOKAHEAD_SECS = 0.3;
const VOICES = {
  melody: { type: 'triangle', gain: 0.18 },
  bass: { type: 'sine', gain: 0.25 },
  chords: { type: 'sine', gain: 0.08 },
};

const hz = (midi) => 440 * 2 ** ((midi - 69) / 12);

export class MusicPlayer {
  constructor() {
    this.song = null;
    this.ctx = null;
    this.enabled = true;
    this.next = 0;              // index of the next note not yet scheduled
    this.playing = false;
    this.sources = [];
    this.scheduledCount = 0;    // for tests: notes handed to WebAudio so far
  }

  /// The song of the loaded scenario (`handle.music()` parsed), or null.
  setSong(song) {
    this.stop();
    this.song = song;
  }

  /// A team's own recording (an AudioBuffer) to play instead of the song's notes, or null.
  setAudio(buffer) {
    this.stop();
    this.audio = buffer;
  }

  setEnabled(on) {
    this.enabled = on;
    if (!on) this.stop();
  }

  /// Call from a user gesture (Run): browsers only start audio after one.
  unlock() {
    if (!this.song) return;
    this.ctx ??= new AudioContext();
    if (this.ctx.state === 'suspended') this.ctx.resume();
    if (!this.noise) {
      const length = this.ctx.sampleRate;
      this.noise = this.ctx.createBuffer(1, length, this.ctx.sampleRate);
      const data = this.noise.getChannelData(0);
      // A fixed pseudo-random sequence: the same drum sound every time.
      let x = 12345;
      for (let i = 0; i < length; i++) { x = (x * 1103515245 + 12345) >>> 0; data[i] = x / 2 ** 31 - 1; }
    }
  }

  /// Follows the simulation: `simSecs` now, `speed` (sim seconds per real second), whether it plays.
  update(simSecs, speed, playing) {
    if (!this.song || !this.enabled || !this.ctx || speed <= 0 || speed > 4) {
      if (this.playing) this.stop();
      return;
    }
    if (!playing) {
      if (this.playing) this.stop();
      return;
    }
    const notes = this.song.notes;
    if (!this.playing || Math.abs(simSecs - this.lastSim) > 0.5 || speed !== this.speed) {
      // (Re)start from the simulation's time.
      this.stop();
      this.playing = true;
      this.next = notes.findIndex((n) => n.t_secs >= simSecs);
      if (this.next < 0) this.next = notes.length;
    }
    this.lastSim = simSecs;
    this.speed = speed;
    const now = this.ctx.currentTime;
    this.sources = this.sources.filter((s) => s.end > now);
    if (this.audio && this.song.name === 'my-music') {
      // The recording itself, from the simulation's time on, at its speed.
      if (!this.sources.length && simSecs < this.audio.duration) {
        const src = this.ctx.createBufferSource();
        src.buffer = this.audio;
        src.playbackRate.value = speed;
        src.connect(this.ctx.destination);
        src.start(now, simSecs);
        this.scheduledCount++;
        this.sources.push({ node: src, end: now + (this.audio.duration - simSecs) / speed });
      }
      return;
    }
    while (this.next < notes.length && notes[this.next].t_secs <= simSecs + LOOKAHEAD_SECS * speed) {
      const note = notes[this.next++];
      const at = now + Math.max(0, (note.t_secs - simSecs) / speed);
      this.play(note, at, note.secs / speed);
    }
  }

  play(note, at, secs) {
    const ctx = this.ctx;
    const out = ctx.createGain();
    out.connect(ctx.destination);
    this.scheduledCount++;
    if (note.pitch !== undefined) {
      const voice = VOICES[note.instrument] ?? VOICES.melody;
      const osc = ctx.createOscillator();
      osc.type = voice.type;
      osc.frequency.value = hz(note.pitch);
      out.gain.setValueAtTime(0, at);
      out.gain.linearRampToValueAtTime(voice.gain, at + 0.01);
      out.gain.exponentialRampToValueAtTime(0.001, at + Math.max(0.05, secs * 0.95));
      osc.connect(out);
      osc.start(at);
      osc.stop(at + secs + 0.05);
      this.sources.push({ node: osc, end: at + secs + 0.05 });
      return;
    }
    const drum = note.drum ?? 'hat';
    if (drum === 'kick' || drum === 'taiko') {
      const osc = ctx.createOscillator();
      const low = drum === 'taiko' ? 70 : 50;
      osc.frequency.setValueAtTime(drum === 'taiko' ? 160 : 140, at);
      osc.frequency.exponentialRampToValueAtTime(low, at + 0.15);
      out.gain.setValueAtTime(drum === 'taiko' ? 0.7 : 0.6, at);
      out.gain.exponentialRampToValueAtTime(0.001, at + (drum === 'taiko' ? 0.45 : 0.25));
      osc.connect(out);
      osc.start(at);
      osc.stop(at + 0.5);
      this.sources.push({ node: osc, end: at + 0.5 });
      return;
    }
    // Snare, hat, rim, clap: filtered noise, short.
    const src = ctx.createBufferSource();
    src.buffer = this.noise;
    const filter = ctx.createBiquadFilter();
    const shape = { snare: [1500, 'bandpass', 0.35, 0.18], hat: [7000, 'highpass', 0.12, 0.05], rim: [3000, 'bandpass', 0.3, 0.06], clap: [1200, 'bandpass', 0.3, 0.12] }[drum] ?? [5000, 'highpass', 0.15, 0.08];
    filter.type = shape[1];
    filter.frequency.value = shape[0];
    out.gain.setValueAtTime(shape[2], at);
    out.gain.exponentialRampToValueAtTime(0.001, at + shape[3]);
    src.connect(filter);
    filter.connect(out);
    src.start(at, (this.scheduledCount % 7) * 0.07);
    src.stop(at + shape[3] + 0.02);
    this.sources.push({ node: src, end: at + shape[3] + 0.02 });
  }

  stop() {
    for (const s of this.sources) { try { s.node.stop(); } catch { /* already stopped */ } }
    this.sources = [];
    this.playing = false;
  }
}
