// The score as short lines in the interface language: `score.<name>` texts from
// assets/i18n name each value, and the key's suffix gives its unit
// (`on_line_pct` → "on line 99.5 %"). Nested objects (one per robot or team) get
// their key as a prefix. The same shape as `describe_score` in sim-core (the CLI's).
const UNITS = [['_pct', ' %'], ['_cm', ' cm'], ['_secs', ' s']];

export function describeScore(score, t, has) {
  // Soccer: "Yellow 2 – 1 Blue".
  const keys = score && typeof score === 'object' ? Object.keys(score).sort().join(',') : '';
  if (keys === 'blue,yellow') return `${t('score.yellow')} ${score.yellow} – ${score.blue} ${t('score.blue')}`;
  // Rescue Line: "Score 105 · tiles 8/9 · lack of progress 0 · exit reached".
  if (score && typeof score === 'object' && Array.isArray(score.breakdown)) {
    const parts = [
      `${t('score.rescue_total')} ${score.total}`,
      `${t('score.tiles')} ${score.tiles_reached}/${score.path_tiles - 1}`,
      `${t('score.lack_of_progress')} ${score.lack_of_progress}`,
    ];
    if (score.exit) parts.push(t('score.exit'));
    return parts.join(' · ');
  }
  // Dance: "Automatic feedback 66 · on the beat 100 % · stage covered 14 % · …" (the judges give the real score).
  if (score && typeof score === 'object' && score.metrics && 'beat_sync' in score.metrics) {
    const m = score.metrics;
    const pct = (x) => `${Math.round(100 * x)} %`;
    const parts = [
      m.duration_secs < 90 ? t('score.too_short') : `${t('score.automatic_total')} ${score.automatic_total}`,
      `${t('score.duration')} ${m.duration_secs.toFixed(0)} s`,
      `${t('score.beat_sync')} ${pct(m.beat_sync)}`,
      `${t('score.bars_danced')} ${pct(m.bars_danced ?? 0)}`,
      `${t('score.on_stage_fraction')} ${pct(m.on_stage_fraction)}`,
      `${t('score.coverage')} ${pct(m.coverage)}`,
      `${t('score.variety')} ${pct(m.variety)}`,
    ];
    if (m.coordination !== null) parts.push(`${t('score.coordination')} ${pct(m.coordination)}`);
    parts.push(`${t('score.reactions')} ${m.reactions}`);
    return parts.join(' · ');
  }
  const lines = [];
  const name = (key) => {
    const [suffix, unit] = UNITS.find(([s]) => key.endsWith(s)) ?? ['', ''];
    const bare = suffix ? key.slice(0, -suffix.length) : key;
    return [has('score.' + bare) ? t('score.' + bare) : bare.replace(/_/g, ' '), unit];
  };
  const walk = (prefix, value) => {
    if (value === null || typeof value !== 'object') {
      lines.push(prefix + String(value));
      return;
    }
    const leaves = Object.entries(value).filter(([, v]) => v === null || typeof v !== 'object')
      .map(([key, v]) => { const [label, unit] = name(key); return `${label} ${v}${unit}`; });
    if (leaves.length) lines.push(prefix + leaves.join(', '));
    for (const [key, v] of Object.entries(value)) {
      if (v !== null && typeof v === 'object') walk(`${has('score.' + key) ? t('score.' + key) : key}: `, v);
    }
  };
  walk('', score);
  return lines.join('\n');
}
