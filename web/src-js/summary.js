// The simulation in words, for screen readers: the clock, the status, the score and the student's robot's sensor
// readings at the moment on screen (as the readout beside the arena shows them), in a polite live region (read when
// the reader is idle, never interrupting). Paused, stepped or finished, it follows at once; while the simulation
// plays it speaks at most every SPEAK_EVERY_MS, so a running match is not a flood of words.
const SPEAK_EVERY_MS = 5000;

export class SimSummary {
  /// `element` is the live region; `t` translates; `readings()` gives `[{slot, call, text}]` at the shown tick;
  /// `slot()` is the robot the student programs.
  constructor({ element, t, readings, slot }) {
    Object.assign(this, { element, t, readings, slot });
    this.spokenAt = 0;
  }

  /// Called with the page's state (`handle.state()`), the status line's text and the score line's text.
  update(state, status, score) {
    const now = performance.now();
    if (state.playing && !state.finished && now - this.spokenAt < SPEAK_EVERY_MS) return;
    const text = this.describe(state, status, score);
    if (text === this.element.textContent) return;
    this.element.textContent = text;
    this.spokenAt = now;
  }

  describe(state, status, score) {
    const { t } = this;
    const slot = this.slot();
    const readings = JSON.parse(this.readings()).filter((r) => r.slot === slot).map((r) => `${r.call} ${r.text}`);
    const parts = [t('a11y.summary_time', { secs: (state.shown_tick / 100).toFixed(1) }), status, score];
    if (readings.length) parts.push(`${slot}: ${readings.join(', ')}`);
    // One sentence each, however the status line ends ("Paused." or "Paused").
    return parts.filter(Boolean).map((part) => part.replace(/[.。]\s*$/, '')).join('. ');
  }
}
