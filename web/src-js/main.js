// The page around the wasm app: DOM controls, the CodeMirror Python editor,
// the console, saving work in the browser, translations and window.juniorArena.
import { EditorView, basicSetup } from 'codemirror';
import { python } from '@codemirror/lang-python';
import { autocompletion } from '@codemirror/autocomplete';
import { hoverTooltip, keymap } from '@codemirror/view';
import { setDiagnostics } from '@codemirror/lint';
import init, { WebHandle } from '../dist/pkg/arena_web.js';
import { BLOCK_FUNCTIONS, BlocksEditor } from './blocks.js';
import { describeScore } from './score.js';
import { CourseEditor, savedCourseText } from './course-editor.js';
import { KitBuilder } from './kit-builder.js';
import { api as serverApi } from './api.js';
import { Lessons } from './lessons.js';
import { findLesson, localised } from './packs.js';
import { Classroom, cachedClassPacks } from './classroom.js';
import { SimSummary } from './summary.js';
import { RemoteControl, secondDriver } from './remote.js';
import { download } from './download.js';
import { MusicPlayer } from './music.js';
import { detectBeatMap, recordingSong, tapTempo } from './beats.js';
import en from '../../assets/i18n/en.json';
import ja from '../../assets/i18n/ja.json';

const LANGUAGES = { en, ja };
const STARTER = '# Your robot program. Press Run (Ctrl+Enter).\nmotors(30, 30)\nwait(2000)\nstop()\nprint("done at", time(), "ms")\n';
const $ = (id) => document.getElementById(id);

let language = localStorage.getItem('junior-arena:language') || (navigator.language.startsWith('ja') ? 'ja' : 'en');
const has = (key) => key in LANGUAGES[language] || key in en;
const t = (key, vars = {}) => (LANGUAGES[language][key] ?? en[key] ?? key).replace(/\{(\w+)\}/g, (_, k) => vars[k] ?? '');

function applyLanguage() {
  document.documentElement.lang = language;
  for (const el of document.querySelectorAll('[data-i18n]')) el.textContent = t(el.dataset.i18n);
  for (const el of document.querySelectorAll('[data-i18n-label]')) el.setAttribute('aria-label', t(el.dataset.i18nLabel));
  for (const el of document.querySelectorAll('[data-i18n-title]')) el.title = t(el.dataset.i18nTitle);
  $('language').value = language;
  document.title = t('app.title');
}

function setStatus(key) {
  const status = $('status');
  status.dataset.i18n = key;
  status.textContent = t(key);
}

async function main() {
  applyLanguage();
  await init({ module_or_path: 'pkg/arena_web_bg.wasm' });
  const handle = new WebHandle();
  const api = JSON.parse(handle.apiFunctions());
  const scenarios = JSON.parse(handle.scenarios());
  // A course from the course editor runs as the scenario `my-course`; its text is kept in the browser.
  const CUSTOM = 'my-course';
  const customEntry = (text) => {
    const course = JSON.parse(text);
    const entry = { name: CUSTOM, description: `${course.name}: ${course.description}`, slots: ['robot'], custom: true };
    const at = scenarios.findIndex((s) => s.name === CUSTOM);
    if (at >= 0) scenarios[at] = entry; else scenarios.push(entry);
  };
  if (localStorage.getItem('junior-arena:my-course')) {
    try { customEntry(localStorage.getItem('junior-arena:my-course')); } catch { localStorage.removeItem('junior-arena:my-course'); }
  }
  // An open lesson runs as the scenario `lesson:PACK#LESSON`, with its own saved work per lesson.
  const LESSON = 'lesson:';
  const lessonPacks = JSON.parse(handle.lessonPacks());
  // Beside the built-in packs, those the teacher published to the student's class (the wasm gets their JSON).
  const builtinPacks = new Set(lessonPacks.map((p) => p.id));
  const setClassPacks = (packs) => {
    lessonPacks.splice(0, lessonPacks.length, ...lessonPacks.filter((p) => builtinPacks.has(p.id)), ...packs.filter((p) => !builtinPacks.has(p.id)));
  };
  const packJson = (id) => {
    const packId = id.split('#')[0];
    if (builtinPacks.has(packId)) return undefined;
    const pack = lessonPacks.find((p) => p.id === packId);
    return pack ? JSON.stringify(pack) : undefined;
  };
  // A lesson with conditions is graded in each of its setups (a shot from the left, tired motors): the Setup list
  // opens the lesson in any of them, remembered per lesson (0 is the lesson's own).
  const setupKey = (id) => `junior-arena:setup:${id}`;
  const setupOf = (id) => {
    const count = findLesson(lessonPacks, id)?.lesson.conditions?.length ?? 0;
    const picked = Number(localStorage.getItem(setupKey(id)) ?? 0);
    return Number.isInteger(picked) && picked >= 0 && picked <= count ? picked : 0;
  };
  const loadLesson = (id) => handle.loadLesson(id, packJson(id), setupOf(id));
  const showSetups = (lesson, id) => {
    const conditions = lesson?.conditions ?? [];
    $('setup-box').hidden = conditions.length === 0;
    if (!conditions.length) return;
    $('setup').replaceChildren(
      new Option(t('toolbar.setup_lesson'), '0'),
      ...conditions.map((c, i) => new Option(localised(c.name, language), String(i + 1))),
    );
    $('setup').value = String(setupOf(id));
  };
  setClassPacks(cachedClassPacks());
  const lessonOf = (name) => (name?.startsWith(LESSON) ? findLesson(lessonPacks, name.slice(LESSON.length))?.lesson ?? null : null);
  const lessonEntry = (name, slot) => {
    const lesson = lessonOf(name);
    const entry = { name, description: localised(lesson.title, language), slots: [slot], lesson: true };
    const at = scenarios.findIndex((s) => s.name === name);
    if (at >= 0) scenarios[at] = entry; else scenarios.push(entry);
  };
  let scenario = localStorage.getItem('junior-arena:scenario') || 'line-oval';
  if (lessonOf(scenario)) {
    try { lessonEntry(scenario, loadLesson(scenario.slice(LESSON.length))); } catch { scenario = 'line-oval'; }
  }
  if (!scenarios.some((s) => s.name === scenario)) scenario = scenarios[0].name;
  // The robot the editors program: the scenario's first slot unless another was picked (a duet's robot2, say).
  const slotsOf = () => scenarios.find((s) => s.name === scenario).slots;
  const slotOf = () => {
    const picked = localStorage.getItem(`junior-arena:slot:${scenario}`);
    return slotsOf().includes(picked) ? picked : slotsOf()[0];
  };
  const storageKey = (slot = slotOf()) => `junior-arena:work:${scenario}:${slot}`;
  // A robot's work: `mode` says which editor holds the truth; blocks and Python are both kept.
  // A lesson starts from its starter program (in blocks when it has blocks).
  const freshWork = () => {
    const lesson = lessonOf(scenario);
    if (!lesson) return { mode: 'blocks', blocks: null, python: '' };
    // A course lesson has no program: the editor says where the work is instead.
    if (lesson.hand_in === 'course') return { mode: 'python', blocks: null, python: `# ${t('lessons.course_no_program')}\n` };
    const { python: starter = '', blocks: starterBlocks = null } = lesson.starter;
    return { mode: starterBlocks ? 'blocks' : 'python', blocks: starterBlocks, python: starter };
  };
  const readWork = (slot = slotOf()) => {
    try {
      return JSON.parse(localStorage.getItem(storageKey(slot))) ?? freshWork();
    } catch {
      return freshWork();
    }
  };
  let work = readWork();
  // Whether the simulator shows a run the grader looked at (from its replay) instead of the lesson.
  let watchingGradedRun = false;
  const saveWork = () => localStorage.setItem(storageKey(), JSON.stringify(work));

  // The Python editor, with robot-API completion and hover docs.
  const completions = api.map((f) => ({ label: f.name, type: 'function', detail: f.signature, info: f.doc, apply: f.name + '(' }));
  const hover = hoverTooltip((view, pos) => {
    const word = view.state.wordAt(pos);
    if (!word) return null;
    const fn = api.find((f) => f.name === view.state.sliceDoc(word.from, word.to));
    if (!fn) return null;
    return { pos: word.from, end: word.to, create: () => {
      const dom = document.createElement('div');
      dom.className = 'api-doc';
      dom.innerHTML = '<code></code><div></div>';
      dom.firstChild.textContent = fn.signature + ' → ' + fn.returns;
      dom.lastChild.textContent = fn.doc;
      return { dom };
    } };
  });
  let saveTimer = null;
  let applyingGenerated = false;
  const editor = new EditorView({
    parent: $('editor'),
    doc: work.python || STARTER,
    extensions: [
      basicSetup, python(), hover, EditorView.lineWrapping,
      autocompletion({ override: [(ctx) => {
        const word = ctx.matchBefore(/\w+/);
        return word && (word.from !== word.to || ctx.explicit) ? { from: word.from, options: completions } : null;
      }] }),
      keymap.of([{ key: 'Mod-Enter', run: () => { run(); return true; } }]),
      EditorView.updateListener.of((u) => {
        if (!u.docChanged || applyingGenerated) return;
        work.mode = 'python';
        work.python = editor.state.doc.toString();
        clearTimeout(saveTimer);
        saveTimer = setTimeout(saveWork, 300);
      }),
      EditorView.contentAttributes.of({ 'aria-label': t('a11y.python_editor') }),
    ],
  });
  const code = () => (work.mode === 'blocks' ? blocks.python() : editor.state.doc.toString());
  const setEditorText = (text) => {
    applyingGenerated = true;
    editor.dispatch({ changes: { from: 0, to: editor.state.doc.length, insert: text } });
    applyingGenerated = false;
  };

  // The block editor; its Python is shown live under it and in the Python tab.
  const blocks = new BlocksEditor($('blocks'), {
    language,
    t,
    onChange: (python) => {
      if (work.mode !== 'blocks') return;
      work.blocks = blocks.save();
      work.python = python;
      $('blocks-python').textContent = python || t('editor.blocks_hint');
      setEditorText(python);
      saveWork();
    },
  });

  function showTab(tab) {
    if (tab === 'blocks' && work.mode === 'python' && work.python.trim() !== blocks.python().trim()) {
      // The typed Python as blocks, when every line has one (checked: the blocks make the same program again);
      // else the student chooses between staying in Python and the blocks they had.
      const made = JSON.parse(handle.blocksFromPython(work.python));
      if (made.blocks && blocks.load(made.blocks)) {
        localStorage.setItem(storageKey() + ':python-backup', work.python);
        $('status').textContent = t(work.python.includes('#') ? 'editor.made_blocks_comments' : 'editor.made_blocks');
      } else {
        const why = made.no_block?.syntax
          ? t('editor.no_block_syntax', { line: made.no_block.line, message: made.no_block.code })
          : t('editor.no_block', { line: made.no_block?.line ?? 1, code: made.no_block?.code ?? '' });
        if (!window.confirm(`${why}\n\n${t('editor.confirm_back_to_blocks')}`)) return;
        localStorage.setItem(storageKey() + ':python-backup', work.python);
      }
    }
    if (tab === 'blocks') {
      work.mode = 'blocks';
      work.python = blocks.python();
      setEditorText(work.python);
      $('blocks-python').textContent = work.python || t('editor.blocks_hint');
      saveWork();
    }
    $('tab-blocks').setAttribute('aria-selected', String(tab === 'blocks'));
    $('tab-python').setAttribute('aria-selected', String(tab === 'python'));
    $('blocks-pane').hidden = tab !== 'blocks';
    $('editor').hidden = tab !== 'python';
    if (tab === 'blocks') blocks.resize();
  }

  function showWork() {
    work = readWork();
    blocks.load(work.blocks);
    setEditorText(work.mode === 'blocks' ? blocks.python() : work.python || STARTER);
    if (work.mode === 'python' && !work.python) work.python = STARTER;
    $('blocks-python').textContent = blocks.python() || t('editor.blocks_hint');
    showTab(work.mode);
  }

  function loadScenario(name) {
    watchingGradedRun = false;
    saveWork();
    scenario = name;
    localStorage.setItem('junior-arena:scenario', name);
    if (name === CUSTOM) handle.loadCourse(localStorage.getItem('junior-arena:my-course'));
    else if (lessonOf(name)) lessonEntry(name, loadLesson(name.slice(LESSON.length)));
    else handle.load(name);
    const lesson = lessonOf(name);
    blocks.setAllowed(lesson?.allowed ?? null);
    if (lesson) { fillScenarios(); lessons.show(name.slice(LESSON.length)); } else lessons.hide();
    showSetups(lesson, name.slice(LESSON.length));
    const song = localStorage.getItem(`junior-arena:song:${name}`);
    if (song && JSON.parse(handle.music())) {
      try {
        if (song === 'my-music') handle.setSongJson(localStorage.getItem(`junior-arena:my-music:${name}`));
        else handle.setMusic(song);
      } catch { localStorage.removeItem(`junior-arena:song:${name}`); }
    }
    showWork();
    $('slot').replaceChildren(...slotsOf().map((slot) => new Option(slot, slot)));
    $('slot').value = slotOf();
    handle.setStudentSlot(slotOf());
    applySavedKit();
    // A remote-control scenario starts with the drive pad on; any other starts with programs.
    const drivenByDefault = scenarios.find((s) => s.name === name).driven ?? [];
    setDriving(drivenByDefault.includes(slotOf()));
    showMusicControls();
    // An open lesson says what it is about in its own panel.
    $('scenario-description').textContent = lesson ? '' : scenarios.find((s) => s.name === name).description;
    $('scenario-description').hidden = Boolean(lesson);
    const state = JSON.parse(handle.state());
    // The Seed box where a seed makes another course: the random Rescue courses.
    $('seed').value = String(state.seed);
    $('seed-box').hidden = !state.random_course;
    showConsole(state.outcome);
    showScore(state.outcome.score, state);
    setStatus('status.ready');
  }

  // A program error in the interface language: a translated explanation for its code,
  // followed by the simulator's own (English) message when the language is not English.
  function explain(error) {
    if (language === 'en') return error.message;
    const line = error.line ? t('console.error_on_line', { line: error.line }) + ': ' : '';
    return `${line}${t('error.' + error.code)}  (${error.message})`;
  }

  // A referee's call in the interface language: English has the referee's own sentence.
  function refereeText(call) {
    if (language === 'en') return call.explanation;
    // Rescue Line calls name a tile and the points earned.
    if (Array.isArray(call.tile)) {
      return t('rescue.' + call.kind, { tile: `(${call.tile[0]}, ${call.tile[1]})`, points: call.points });
    }
    const team = call.team ? t('score.' + call.team) : '';
    // A call that may or may not name a robot (a ball out nobody touched) has a `_nobody` sentence.
    const nobody = `referee.${call.kind}_nobody`;
    const key = !call.slot && nobody in en ? nobody : 'referee.' + call.kind;
    return t(key, { slot: call.slot ?? '', team });
  }

  function showConsole(outcome) {
    const out = $('console');
    out.textContent = '';
    // Printed lines and referee calls, in time order.
    const calls = outcome.events.filter((e) => typeof e.explanation === 'string');
    const lines = [
      ...outcome.console.map((line) => ({ t: line.t_secs, text: line.text, cls: '' })),
      ...calls.map((call) => ({ t: call.t_secs, text: '⚑ ' + refereeText(call), cls: 'ref' })),
    ].sort((a, b) => a.t - b.t);
    for (const line of lines) {
      const row = document.createElement('div');
      if (line.cls) row.className = line.cls;
      const time = document.createElement('span');
      time.className = 't';
      time.textContent = `${line.t.toFixed(3)} s  `;
      row.append(time, line.text);
      out.append(row);
    }
    const diagnostics = [];
    for (const error of outcome.errors) {
      const row = document.createElement('div');
      row.className = 'err';
      // In a match, say whose program it was; only the editor's own robot gets the marker in the editor.
      const own = error.slot === slotOf();
      const who = scenarios.find((s) => s.name === scenario).slots.length > 1 ? `${error.slot}: ` : '';
      row.textContent = `${error.t_secs.toFixed(3)} s  ${who}${explain(error)}`;
      out.append(row);
      if (own && error.line && error.line <= editor.state.doc.lines) {
        const line = editor.state.doc.line(error.line);
        diagnostics.push({ from: line.from, to: line.to, severity: 'error', message: explain(error) });
      }
    }
    // Dance: once the routine is over, the feedback with a tip for each metric.
    if (Array.isArray(outcome.score?.feedback) && outcome.events.some((e) => e.kind === 'routine_end')) {
      const head = document.createElement('div');
      head.className = 'feedback-head';
      head.textContent = t('dance.feedback_title');
      out.append(head);
      for (const item of outcome.score.feedback) {
        const row = document.createElement('div');
        row.className = 'feedback';
        const label = item.metric === 'duration_secs' ? 'score.duration' : 'score.' + item.metric;
        const name = document.createElement('strong');
        name.textContent = `${has(label) ? t(label) : item.metric} ${item.value}: `;
        const tip = document.createElement('em');
        // English has the judge's own sentences; other languages the translated ones, by metric and tip.
        const tipText = language !== 'en' && has('dance.tip.' + item.tip_key) ? t('dance.tip.' + item.tip_key) : item.tip;
        const explanation = language !== 'en' && has('dance.explain.' + item.metric) ? t('dance.explain.' + item.metric) : item.explanation;
        tip.textContent = ` ${t('dance.tip')} ${tipText}`;
        row.append(name, explanation, tip);
        out.append(row);
      }
    }
    if (!lines.length && !outcome.errors.length && !out.childElementCount) out.textContent = t('console.empty');
    editor.dispatch(setDiagnostics(editor.state, diagnostics));
    out.scrollTop = out.scrollHeight;
  }

  let lastScore = null;
  let lastClock = '';
  // The score, and for soccer the half and the match clock (mm:ss) as the referee keeps it.
  function showScore(score, state) {
    if (score !== undefined) lastScore = score;
    if (state && 'yellow' in (state.outcome?.score ?? {})) {
      const secs = state.shown_tick / 100;
      // When scrubbing back, the score then: the goals called up to that moment.
      const goals = (team) => state.outcome.events.filter((e) => e.kind === 'goal' && e.team === team && e.t_secs <= secs).length;
      lastScore = { yellow: goals('yellow'), blue: goals('blue') };
      const second = state.outcome.events.some((e) => e.kind === 'half_time' && e.t_secs <= secs);
      const clock = `${String(Math.floor(secs / 60)).padStart(2, '0')}:${String(Math.floor(secs % 60)).padStart(2, '0')}`;
      lastClock = ` · ${t(second ? 'score.second_half' : 'score.first_half')} ${clock}`;
    } else if (state) {
      lastClock = '';
    }
    $('score').textContent = lastScore ? describeScore(lastScore, t, has) + lastClock : '';
  }

  // Every robot someone wrote a program for in this scenario runs it (a duet's two robots, say); the editor's
  // robot runs what the editor shows.
  function setPrograms() {
    // A course lesson's robot is the bot the page put there to drive the student's course: no program of theirs.
    if (lessonOf(scenario)?.hand_in === 'course') return;
    // Driven by hand: the driven robots get the drive pad instead of a program (the others keep theirs).
    if (driving) {
      const driven = drivenSlots();
      for (const slot of slotsOf()) {
        if (driven.includes(slot)) continue;
        const other = slot === slotOf() ? { python: code() } : readWork(slot);
        if (other.python && other.python.trim()) handle.setProgram(slot, other.python);
      }
      for (const slot of driven) handle.setRemote(slot);
      startDriving();
      return;
    }
    for (const slot of slotsOf()) {
      if (slot === slotOf()) continue;
      const other = readWork(slot);
      if (other.python && other.python.trim()) handle.setProgram(slot, other.python);
    }
    handle.setProgram(slotOf(), code());
    // A team lesson runs the student's program on the whole team (its also_in: both robots, as RCJ teams do).
    for (const slot of lessonOf(scenario)?.also_in ?? []) handle.setProgram(slot, code());
  }

  // Drive it yourself: the robot in the editor's slot (and with 2 players, the other team's first robot) is driven
  // with the keyboard, a gamepad or the on-screen pad instead of a program.
  let driving = false;
  const remote = new RemoteControl({
    pads: $('drive-pads'),
    t,
    send: (slot, hold) => {
      try { handle.remote(slot, hold.forward, hold.strafe, hold.turn, hold.kick); } catch (e) { $('console').textContent = String(e.message ?? e); }
    },
  });
  const drivenSlots = () => {
    const first = slotOf();
    const second = $('drive-players').value === '2' ? secondDriver(slotsOf(), first) : null;
    return second ? [first, second] : [first];
  };
  function startDriving() {
    const kits = JSON.parse(handle.drivers());
    remote.start(drivenSlots().map((slot) => kits.find((k) => k.slot === slot) ?? { slot, omni: false, kicker: false }));
    showDriveHint();
  }
  function showDriveHint() {
    const players = remote.active ? remote.players : drivenSlots().map((slot) => ({ slot, omni: false, kicker: false }));
    const extras = (player, n) => (player.omni ? t(`drive.strafe_${n}`) : '') + (player.kicker ? t(`drive.kick_${n}`) : '');
    $('drive-hint').textContent = players.length === 2
      ? t('drive.hint_two', { slot1: players[0].slot, extra1: extras(players[0], 1), slot2: players[1].slot, extra2: extras(players[1], 2) })
      : t('drive.hint_one', { slot: players[0].slot, extra: extras(players[0], 1) });
  }
  function setDriving(on) {
    // The robots driven until now get their scenario's own programs back (player 2's robot its bot, say).
    for (const player of remote.players) handle.clearProgram(player.slot);
    driving = on;
    $('drive').setAttribute('aria-pressed', String(on));
    $('drive-bar').hidden = !on;
    // Two players need a second robot to drive: the other team's, or another robot of the scenario.
    $('drive-players-box').hidden = !secondDriver(slotsOf(), slotOf());
    if (!secondDriver(slotsOf(), slotOf())) $('drive-players').value = '1';
    if (on) {
      for (const slot of drivenSlots()) handle.setRemote(slot);
      startDriving();
    } else {
      remote.stop();
      // Back to programs: the robot stands until Run gives it the editor's program.
      if (slotsOf().length) handle.reset();
    }
    setStatus('status.ready');
  }

  function run() {
    // After watching a graded run, Run tries the student's program in the lesson again.
    if (watchingGradedRun) loadScenario(scenario);
    saveWork();
    music.unlock();
    try {
      setPrograms();
    } catch (e) {
      $('console').textContent = String(e.message ?? e);
      return;
    }
    handle.play();
    setStatus('status.running');
  }

  // Console, status and the spoken summary follow the simulation.
  const summary = new SimSummary({ element: $('sim-summary'), t, readings: () => handle.readings(), slot: () => slotOf() });
  let lastTick = -1;
  let lastShown = -1;
  let lastPlaying = false;
  setInterval(() => {
    const state = JSON.parse(handle.state());
    if (state.tick === lastTick && state.shown_tick === lastShown && state.playing === lastPlaying) return;
    lastTick = state.tick;
    lastShown = state.shown_tick;
    lastPlaying = state.playing;
    showConsole(state.outcome);
    showScore(state.outcome.score, state);
    if (state.outcome.errors.length) setStatus('status.error');
    else if (state.playing && state.shown_tick < state.tick) setStatus('status.replaying');
    else if (state.finished) setStatus('status.finished');
    else if (state.playing) setStatus('status.running');
    // Not started yet: it stays "Ready. Press Run".
    else if (state.tick > 0) setStatus('status.paused');
    summary.update(state, $('status').textContent, $('score').textContent);
  }, 250);

  // Dance: the song picker, the music switch and the player that follows the simulation clock.
  const music = new MusicPlayer();
  const songs = JSON.parse(handle.songs());
  // The last choice opens a team's own recording.
  const ownMusicOption = () => { const o = new Option(t('toolbar.own_music'), '__own'); o.dataset.i18n = 'toolbar.own_music'; return o; };
  $('song').replaceChildren(...songs.map((song) => new Option(song.title, song.name)), ownMusicOption());
  function showMusicControls() {
    const song = JSON.parse(handle.music());
    music.setSong(song);
    $('song-box').hidden = !song;
    $('music-box').hidden = !song;
    if (song && song.name === 'my-music' && ![...$('song').options].some((o) => o.value === 'my-music')) {
      $('song').insertBefore(new Option(song.title, 'my-music'), $('song').lastElementChild);
    }
    $('judges-sheets').hidden = !song;
    if (song) $('song').value = song.name;
  }
  $('song').addEventListener('change', (e) => {
    if (e.target.value === '__own') {
      $('own-music-file').click();
      e.target.value = JSON.parse(handle.music()).name;
      return;
    }
    if (e.target.value === 'my-music') handle.setSongJson(localStorage.getItem(`junior-arena:my-music:${scenario}`));
    else handle.setMusic(e.target.value);
    localStorage.setItem(`junior-arena:song:${scenario}`, e.target.value);
    showMusicControls();
    setStatus('status.ready');
  });
  $('music-on').addEventListener('change', (e) => music.setEnabled(e.target.checked));
  // A team's own recording: its beats found automatically (or tapped), kept with the scenario so every run —
  // and a replay, and the grader — uses the same beats. The audio itself is not stored: open it again after a reload.
  let ownAudio = null;
  // A detected tempo map with tempo changes; dropped when the tempo is typed or tapped by hand.
  let ownTempo = null;
  let taps = [];
  const tempoList = (tempo) => tempo.map((c) => t('own_music.tempo_from', { bpm: Math.round(c.bpm * 10) / 10, beat: c.beat })).join(', ');
  $('own-music-bpm').addEventListener('input', () => { ownTempo = null; });
  $('own-music-file').addEventListener('change', async (e) => {
    const file = e.target.files[0];
    e.target.value = '';
    if (!file) return;
    $('own-music').hidden = false;
    $('own-music-name').textContent = file.name;
    $('own-music-status').textContent = t('own_music.detecting');
    try {
      music.ctx ??= new AudioContext();
      ownAudio = await music.ctx.decodeAudioData(await file.arrayBuffer());
      const mono = ownAudio.getChannelData(0);
      const found = detectBeatMap(mono, ownAudio.sampleRate);
      $('own-music-bpm').value = found.bpm;
      $('own-music-offset').value = found.offset_ms;
      ownTempo = found.tempo.length > 1 ? found.tempo : null;
      $('own-music-status').textContent = ownTempo
        ? t('own_music.detected_changes', { tempos: tempoList(ownTempo) })
        : t('own_music.detected', { bpm: found.bpm });
      ownAudio.title = file.name;
    } catch (err) {
      $('own-music-status').textContent = t('own_music.unreadable', { file: file.name });
    }
  });
  $('own-music-tap').addEventListener('click', () => {
    const now = performance.now();
    taps = taps.filter((x) => now - x < 4000).concat(now);
    const bpm = tapTempo(taps);
    if (bpm) {
      $('own-music-bpm').value = bpm;
      ownTempo = null;
    }
    $('own-music-status').textContent = bpm ? t('own_music.tapped', { bpm }) : t('own_music.tap_more');
  });
  $('own-music-apply').addEventListener('click', () => {
    if (!ownAudio) return;
    const song = recordingSong(ownAudio.title, Number($('own-music-bpm').value), Number($('own-music-offset').value), ownAudio.duration, 4, ownTempo);
    try {
      handle.setSongJson(JSON.stringify(song));
    } catch (err) {
      $('own-music-status').textContent = String(err.message ?? err);
      return;
    }
    localStorage.setItem(`junior-arena:song:${scenario}`, 'my-music');
    localStorage.setItem(`junior-arena:my-music:${scenario}`, JSON.stringify(song));
    showMusicControls();
    music.setAudio(ownAudio);
    $('own-music-status').textContent = t('own_music.applied', { bpm: song.tempo.map((c) => Math.round(c.bpm * 10) / 10).join(' → ') });
  });
  // The judges' sheets: the routine run to the end, its feedback, and a sheet per judge to fill in or print.
  $('judges-sheets').addEventListener('click', () => {
    const team = window.prompt(t('dance.team_prompt'), localStorage.getItem('junior-arena:team') || '');
    if (team === null) return;
    localStorage.setItem('junior-arena:team', team);
    saveWork();
    try {
      setPrograms();
      const html = handle.judgesSheets(team || 'Team', 3);
      window.open(URL.createObjectURL(new Blob([html], { type: 'text/html' })), '_blank');
    } catch (err) {
      $('status').textContent = String(err.message ?? err);
    }
  });
  setInterval(() => {
    if (!music.song) return;
    const state = JSON.parse(handle.state());
    music.update(state.shown_tick / 100, Number($('speed').value), state.playing && !state.finished);
  }, 60);
  $('slot').addEventListener('change', (e) => {
    saveWork();
    localStorage.setItem(`junior-arena:slot:${scenario}`, e.target.value);
    showWork();
    handle.setStudentSlot(slotOf());
    // Driving another robot: the scenario again (the robot driven before gets its own program back), then drive.
    if (driving) { loadScenario(scenario); setDriving(true); }
  });

  const fillScenarios = () => {
    const label = (s) => (s.custom ? t('course_editor.scenario_label') : s.lesson ? t('lessons.scenario_label', { title: s.description }) : s.name);
    $('scenario').replaceChildren(...scenarios.map((s) => new Option(label(s), s.name)));
    $('scenario').value = scenario;
  };
  fillScenarios();

  // The kit builder replaces the main screen while it is open. A kit put on the editor's robot stays on it in
  // that scenario (kept in the browser) until "Back to the scenario's robot".
  const kitKey = (name = scenario) => `junior-arena:kit:${name}`;
  // A lesson without `own_kit` gives everyone the same robot.
  const kitIsFixed = () => Boolean(lessonOf(scenario) && !lessonOf(scenario).own_kit);
  function applySavedKit() {
    const text = localStorage.getItem(kitKey());
    if (!text) return;
    try {
      if (kitIsFixed()) throw new Error(t('kit.fixed_in_lesson'));
      handle.setKit(slotOf(), text);
    } catch (err) {
      localStorage.removeItem(kitKey());
      $('console').textContent = t('kit.refused', { error: String(err.message ?? err) });
    }
  }
  let kitBuilder = null;
  const showKitBuilder = (open) => {
    if (open && !$('course-editor').hidden) showCourseEditor(false);
    if (open && !kitBuilder) {
      kitBuilder = new KitBuilder($('kit-builder'), {
        handle, t,
        slot: () => slotOf(),
        onUse: (text) => {
          if (kitIsFixed()) return t('kit.fixed_in_lesson');
          try {
            handle.setKit(slotOf(), text);
          } catch (err) {
            return String(err.message ?? err);
          }
          localStorage.setItem(kitKey(), text);
          return null;
        },
        onBack: () => {
          localStorage.removeItem(kitKey());
          loadScenario(scenario);
        },
        onClose: () => showKitBuilder(false),
      });
    }
    $('kit-builder').hidden = !open;
    document.querySelector('main.layout').hidden = open;
    $('open-kit-builder').setAttribute('aria-expanded', String(open));
    if (open) { kitBuilder.refresh(); $('kit-builder').focus(); } else $('open-kit-builder').focus();
  };
  $('open-kit-builder').addEventListener('click', () => showKitBuilder($('kit-builder').hidden));

  // The course editor replaces the main screen while it is open.
  let courseEditor = null;
  const showCourseEditor = (open) => {
    if (open && kitBuilder && !$('kit-builder').hidden) showKitBuilder(false);
    if (open && !courseEditor) {
      courseEditor = new CourseEditor($('course-editor'), {
        handle, t,
        onTry: (text) => {
          localStorage.setItem('junior-arena:my-course', text);
          customEntry(text);
          showCourseEditor(false);
          fillScenarios();
          $('scenario').value = CUSTOM;
          loadScenario(CUSTOM);
        },
        onClose: () => showCourseEditor(false),
      });
    }
    $('course-editor').hidden = !open;
    document.querySelector('main.layout').hidden = open;
    $('open-course-editor').setAttribute('aria-expanded', String(open));
    if (open) { courseEditor.refresh(); $('course-editor').focus(); }
  };
  $('open-course-editor').addEventListener('click', () => showCourseEditor($('course-editor').hidden));
  // The classroom server, when the page came from one: join a class, hand in lessons.
  const classroom = new Classroom({ t, panel: $('class-panel'), button: $('open-class') });
  // Lessons: the picker, and the open lesson above the editor.
  const lessons = new Lessons({
    classroom,
    handle, t,
    packs: lessonPacks,
    packJson,
    language: () => language,
    picker: $('lesson-picker'),
    panel: $('lesson-panel'),
    work: () => ({ python: code(), blocks: work.mode === 'blocks' ? blocks.save() : null }),
    // A course lesson: the course editor's course (JSON text, or null when it has none yet), the editor opened on
    // it (on the lesson's starter course when there is none yet), and a robot driving it beside the lesson.
    course: () => (courseEditor ? courseEditor.text() : savedCourseText()),
    // A lesson that takes own kits: the kit the student put on the lesson's robot with the kit builder.
    kit: () => localStorage.getItem(kitKey()),
    buildCourse: (starter) => {
      showCourseEditor(true);
      if (!courseEditor.course.tiles.length && starter) courseEditor.open(JSON.stringify(starter));
    },
    driveCourse: (bot) => {
      const text = courseEditor ? courseEditor.text() : savedCourseText();
      if (!text) throw new Error(t('lessons.no_course'));
      handle.loadCourse(text);
      handle.setBot(slotsOf()[0], bot.replace(/^bot:/, ''));
      handle.play();
      setStatus('status.running');
    },
    // The run behind a failed check, in the simulator: re-simulated from its replay, then played from the start.
    watch: (replay) => {
      handle.loadReplay('graded-run.replay.json', replay);
      watchingGradedRun = true;
      const state = JSON.parse(handle.state());
      showConsole(state.outcome);
      showScore(state.outcome.score, state);
      handle.play();
    },
    open: (id) => {
      $('open-lessons').setAttribute('aria-expanded', 'false');
      loadScenario(LESSON + id);
    },
    close: () => {
      const back = localStorage.getItem('junior-arena:scenario-before-lesson') || 'line-oval';
      loadScenario(scenarios.some((s) => s.name === back && !s.lesson) ? back : 'line-oval');
    },
  });
  const refreshClassPacks = async () => {
    setClassPacks(await classroom.classPacks());
    if (!$('lesson-picker').hidden) lessons.renderPicker();
  };
  classroom.onChange = () => { lessons.render(); refreshClassPacks(); };
  // Before the page says it is ready: the Class button appears (or not) without moving the toolbar later, and the
  // class's own lesson packs are in the picker.
  if (await classroom.init()) {
    await refreshClassPacks();
    // A teacher signed in on the dashboard sees each lesson's teacher's guide in the lesson panel too.
    const teacherToken = localStorage.getItem('junior-arena:teacher-session');
    if (teacherToken) {
      try {
        const me = await serverApi('GET', '/api/me', { token: teacherToken });
        lessons.setTeacher(me.role === 'teacher');
      } catch { lessons.setTeacher(false); }
    }
  }
  $('open-lessons').addEventListener('click', () => {
    if (!lessonOf(scenario)) localStorage.setItem('junior-arena:scenario-before-lesson', scenario);
    lessons.togglePicker();
  });
  $('scenario').addEventListener('change', (e) => loadScenario(e.target.value));
  $('run').addEventListener('click', run);
  $('drive').addEventListener('click', () => setDriving(!driving));
  $('drive-players').addEventListener('change', () => { if (driving) setDriving(true); });
  $('drive-power').addEventListener('input', (e) => { remote.setPower(e.target.value); $('drive-power-value').textContent = `${e.target.value} %`; });
  $('pause').addEventListener('click', () => { handle.pause(); setStatus('status.paused'); });
  $('step').addEventListener('click', () => handle.step());
  $('reset').addEventListener('click', () => { handle.reset(); remote.restart(); setStatus('status.ready'); });
  $('speed').addEventListener('change', (e) => handle.setSpeed(Number(e.target.value)));
  const overlays = () => handle.setOverlays($('show-sensors').checked, $('show-trail').checked);
  $('show-sensors').addEventListener('change', overlays);
  $('show-trail').addEventListener('change', overlays);
  $('language').addEventListener('change', (e) => {
    language = e.target.value;
    localStorage.setItem('junior-arena:language', language);
    applyLanguage();
    fillScenarios();
    showSetups(lessonOf(scenario), scenario.slice(LESSON.length));
    courseEditor?.refresh();
    lessons.render();
    if (!$('lesson-picker').hidden) lessons.renderPicker();
    blocks.setLanguage(language);
    classroom.showAvailability();
    if (!$('class-panel').hidden) classroom.render();
    showScore();
    if (driving) { showDriveHint(); remote.renderPads(); }
    // The referee's calls of the run so far, and the spoken summary, in the new language.
    const state = JSON.parse(handle.state());
    showConsole(state.outcome);
    summary.update(state, $('status').textContent, $('score').textContent);
  });
  $('tab-blocks').addEventListener('click', () => showTab('blocks'));
  // Another seed: another random Rescue course, other sensor noise, another kick-off draw — from the start.
  $('seed').addEventListener('change', (e) => {
    const seed = Math.max(0, Math.floor(Number(e.target.value) || 0));
    e.target.value = String(seed);
    try {
      handle.setSeed(seed);
      const state = JSON.parse(handle.state());
      showConsole(state.outcome);
      showScore(state.outcome.score, state);
      setStatus('status.ready');
    } catch (err) { setStatus('status.error', { error: String(err.message ?? err) }); }
  });
  $('setup').addEventListener('change', (e) => {
    localStorage.setItem(setupKey(scenario.slice(LESSON.length)), e.target.value);
    loadScenario(scenario);
  });
  $('tab-python').addEventListener('click', () => showTab('python'));
  $('help').addEventListener('click', () => {
    const help = $('help-text');
    help.hidden = !help.hidden;
    $('help').setAttribute('aria-expanded', String(!help.hidden));
  });
  $('export').addEventListener('click', () => download(`${scenario}-${slotOf()}.py`, code(), 'text/x-python'));
  $('export-blocks').addEventListener('click', () => download(`${scenario}-${slotOf()}.blocks.json`, JSON.stringify(blocks.save(), null, 2), 'application/json'));
  $('import').addEventListener('change', async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    const text = await file.text();
    e.target.value = '';
    if (file.name.endsWith('.json')) {
      if (blocks.load(JSON.parse(text))) showTab('blocks');
      return;
    }
    showTab('python');
    editor.dispatch({ changes: { from: 0, to: editor.state.doc.length, insert: text } });
  });
  $('save-replay').addEventListener('click', () => download(`${scenario}.replay.json`, handle.replay(), 'application/json'));
  $('load-replay').addEventListener('change', async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    e.target.value = '';
    try {
      const matched = handle.loadReplay(file.name, await file.text());
      const state = JSON.parse(handle.state());
      scenario = state.scenario;
      $('scenario').value = scenario;
      showConsole(state.outcome);
      $('status').textContent = t(matched ? 'replay.loaded' : 'replay.mismatch', { file: file.name });
    } catch (err) {
      $('status').textContent = String(err.message ?? err);
    }
  });
  document.addEventListener('keydown', (e) => {
    if (e.ctrlKey && e.key === 'Enter') { e.preventDefault(); run(); return; }
    if (!$('course-editor').hidden) return;
    if (e.target.closest('.cm-editor') || ['INPUT', 'SELECT', 'TEXTAREA'].includes(e.target.tagName)) return;
    // Space on a focused button presses that button (the keyboard user's click); Blockly has keys of its own.
    if (e.target.closest('button, a, summary, .injectionDiv')) return;
    if (e.key === ' ') { e.preventDefault(); JSON.parse(handle.state()).playing ? handle.pause() : handle.play(); }
    else if (e.key === 'ArrowRight') handle.step();
    else if (e.key === 'r' || e.key === 'R') { handle.reset(); remote.restart(); }
  });

  // Tab always leaves the simulator view (egui would keep it for its own widgets: a keyboard trap); its controls
  // have keys of their own (Space, →, R) and its readings are in the spoken summary.
  $('arena-canvas').parentElement.addEventListener('keydown', (e) => {
    if (e.key === 'Tab' && e.target !== e.currentTarget) e.stopPropagation();
  }, true);
  await handle.start($('arena-canvas'));
  // egui's hidden text input beside the canvas (it takes the keys typed into the view): named for screen readers.
  // It is invisible, so Tab passes it by (egui still focuses it itself when it wants typing).
  for (const input of $('arena-canvas').parentElement.querySelectorAll('input')) {
    input.tabIndex = -1;
    input.dataset.i18nLabel = 'a11y.canvas_keys';
    input.setAttribute('aria-label', t('a11y.canvas_keys'));
  }
  loadScenario(scenario);
  // A competition match from the classroom server's standings (`#replay=/api/competitions/…`): fetched with this
  // browser's teacher or class session, then shown like an opened replay file.
  const replayLink = new URLSearchParams(location.hash.slice(1)).get('replay');
  if (replayLink?.startsWith('/api/')) {
    let session = localStorage.getItem('junior-arena:teacher-session');
    try { session ??= JSON.parse(localStorage.getItem('junior-arena:class-session'))?.token; } catch { /* no class session */ }
    fetch(replayLink, { headers: session ? { Authorization: `Bearer ${session}` } : {} })
      .then(async (response) => {
        const text = await response.text();
        if (!response.ok) throw new Error(JSON.parse(text).error ?? response.statusText);
        handle.loadReplay(replayLink, text);
        showConsole(JSON.parse(handle.state()).outcome);
        handle.play();
        $('status').textContent = t('replay.from_server', { file: replayLink.split('/').pop() });
      })
      .catch((err) => { $('status').textContent = String(err.message ?? err); });
  }

  // The JS API, for automation and tests.
  window.juniorArena = {
    scenarios: () => JSON.parse(handle.scenarios()),
    apiFunctions: () => api.map((f) => f.name),
    load: (name) => { $('scenario').value = name; loadScenario(name); },
    setProgram: (slot, source) => {
      if (slot === slotOf()) {
        showTab('python');
        editor.dispatch({ changes: { from: 0, to: editor.state.doc.length, insert: source } });
      }
      handle.setProgram(slot, source);
    },
    blocks: {
      add: (json) => { showTab('blocks'); blocks.appendBlock(json); },
      python: () => blocks.python(),
      clear: () => { showTab('blocks'); blocks.load({}); },
      load: (state) => { showTab('blocks'); blocks.load(state); },
      toolbox: () => blocks.toolboxContents(),
      save: () => blocks.save(),
      tab: () => (work.mode === 'blocks' && !$('blocks-pane').hidden ? 'blocks' : 'python'),
      functions: () => BLOCK_FUNCTIONS,
    },
    runFromEditor: () => run(),
    music: { scheduled: () => music.scheduledCount, song: () => music.song?.name ?? null, setSong: (name) => { $('song').value = name; $('song').dispatchEvent(new Event('change')); } },
    slot: (name) => { $('slot').value = name; $('slot').dispatchEvent(new Event('change')); },
    lessons: {
      open: (id) => { localStorage.setItem('junior-arena:scenario-before-lesson', scenario); loadScenario(LESSON + id); },
      check: () => lessons.check(),
      picker: () => { lessons.togglePicker(true); },
    },
    courseEditor: {
      open: () => showCourseEditor(true),
      close: () => showCourseEditor(false),
      course: () => courseEditor?.value,
    },
    run: ({ seed, duration } = {}) => JSON.parse(handle.runHeadless(seed ?? undefined, duration ?? undefined)),
    state: () => JSON.parse(handle.state()),
    play: () => handle.play(),
    handle,
  };
  // Offline: the page says so while the network is down, and keeps working from the offline cache (web/sw.js).
  // navigator.onLine alone misses a network that is up while the page's server is not, and some browsers keep it
  // true after the connection drops: a request that cannot reach the page's server at all also counts as offline
  // (any answer, even a 404 from a plain web server, counts as reachable).
  const offlineNote = $('offline-note');
  let serverUnreachable = false;
  const showNetwork = () => { offlineNote.hidden = navigator.onLine && !serverUnreachable; };
  const probeServer = () => fetch('/api/health', { cache: 'no-store' })
    .then(() => { serverUnreachable = false; }, () => { serverUnreachable = true; })
    .then(showNetwork);
  window.addEventListener('online', () => { showNetwork(); probeServer(); });
  window.addEventListener('offline', showNetwork);
  showNetwork();
  probeServer();
  // Service workers need a secure page (https, or this computer itself): on a plain-http school address the page
  // works as before, only not offline.
  if ('serviceWorker' in navigator && window.isSecureContext) {
    navigator.serviceWorker.register('sw.js')
      .then(() => navigator.serviceWorker.ready)
      .then((registration) => registration.active?.postMessage('fill'))
      .catch((err) => console.warn(`offline cache not installed: ${err.message}`));
  }
  // egui takes the focus in its first frames; the keyboard starts at the top of the page instead, as on any page.
  await new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve)));
  if ($('arena-canvas').parentElement.contains(document.activeElement)) {
    // Focusing the page itself (not blurring) also moves where the next Tab starts from.
    document.body.tabIndex = -1;
    document.body.focus({ preventScroll: true });
    document.body.removeAttribute('tabindex');
  }
  document.body.dataset.ready = 'true';
}

main().catch((e) => {
  console.error(e);
  $('status').textContent = 'Junior Arena could not start: ' + (e.message ?? e);
});
