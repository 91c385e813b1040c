// The teacher's dashboard (teacher.html) on the classroom server: log in, make classes and show their codes, see
// every student's progress per lesson with their PINs, download the grades as CSV, start competitions from the
// class's hand-ins and show their standings live on the projector, every match one click from its replay.
import { api, explainError } from './api.js';
import { findLesson, localised } from './packs.js';
import { guideElement } from './guide.js';
import { markdown } from './markdown.js';
import { download } from './download.js';
import en from '../../assets/i18n/en.json';
import ja from '../../assets/i18n/ja.json';

const LANGUAGES = { en, ja };
const SESSION_KEY = 'junior-arena:teacher-session';
const $ = (id) => document.getElementById(id);
let language = localStorage.getItem('junior-arena:language') || (navigator.language.startsWith('ja') ? 'ja' : 'en');
const t = (key, vars = {}) => (LANGUAGES[language][key] ?? en[key] ?? key).replace(/\{(\w+)\}/g, (_, k) => vars[k] ?? '');
const el = (tag, props = {}, ...children) => {
  const node = Object.assign(document.createElement(tag), props);
  node.append(...children);
  return node;
};
const token = () => localStorage.getItem(SESSION_KEY);
const call = (method, path, body) => api(method, path, { token: token(), body });
let lessonTitles = {};
let lessonChallenges = {};
let allPacks = [];
let stream = null;
let view = () => showClasses();

function applyLanguage() {
  document.documentElement.lang = language;
  for (const node of document.querySelectorAll('[data-i18n]')) node.textContent = t(node.dataset.i18n);
  for (const node of document.querySelectorAll('[data-i18n-label]')) node.setAttribute('aria-label', t(node.dataset.i18nLabel));
  $('language').value = language;
  document.title = `${t('app.title')} — ${t('teacher.title')}`;
}

function failure(err) {
  if (err.status === 401) {
    localStorage.removeItem(SESSION_KEY);
    return showLogin(t('teacher.session_ended'));
  }
  $('dashboard').prepend(el('p', { className: 'class-message', textContent: String(err.message ?? err) }));
}

function show(...nodes) {
  stream?.close();
  stream = null;
  $('logout').hidden = !token();
  $('dashboard').replaceChildren(...nodes);
}

function showLogin(message = '') {
  view = () => showLogin();
  const form = el('form', { className: 'class-form' },
    el('label', {}, el('span', { textContent: t('teacher.name') }), el('input', { name: 'name', autocomplete: 'username', required: true })),
    el('label', {}, el('span', { textContent: t('teacher.password') }), el('input', { name: 'password', type: 'password', autocomplete: 'current-password', required: true })),
    el('button', { className: 'primary', type: 'submit', textContent: t('teacher.login') }));
  const note = el('p', { className: 'class-message', role: 'status', textContent: message });
  form.addEventListener('submit', async (e) => {
    e.preventDefault();
    try {
      const login = await api('POST', '/api/teachers/login', { body: Object.fromEntries(new FormData(form)) });
      localStorage.setItem(SESSION_KEY, login.token);
      showClasses();
    } catch (err) {
      note.textContent = err.message;
    }
  });
  show(el('h2', { textContent: t('teacher.login_title') }), form, note, el('p', { className: 'muted', textContent: t('teacher.first_start') }));
}

async function showClasses() {
  view = () => showClasses();
  const { classes } = await call('GET', '/api/classes');
  const form = el('form', { className: 'class-form' },
    el('label', {}, el('span', { textContent: t('teacher.class_name') }), el('input', { name: 'name', required: true, maxLength: 60 })),
    el('button', { className: 'primary', type: 'submit', textContent: t('teacher.new_class') }));
  form.addEventListener('submit', async (e) => {
    e.preventDefault();
    const made = await call('POST', '/api/classes', Object.fromEntries(new FormData(form))).catch(failure);
    if (made) showClass(made.code);
  });
  const list = el('ul', { className: 'class-list' }, ...classes.map((c) => {
    const open = el('button', { className: 'link', textContent: `${c.name} (${c.code})` });
    open.dataset.code = c.code;
    open.addEventListener('click', () => showClass(c.code));
    return el('li', {}, open);
  }));
  show(el('h2', { textContent: t('teacher.classes') }), classes.length ? list : el('p', { textContent: t('teacher.no_classes') }), form,
    plansButton(null));
}

async function showClass(code) {
  view = () => showClass(code);
  const [{ class: klass, students, problems }, { competitions }, { packs }] = await Promise.all([
    call('GET', `/api/classes/${code}`), call('GET', `/api/classes/${code}/competitions`), call('GET', `/api/classes/${code}/packs`)]);
  for (const pack of packs) {
    for (const l of pack.lessons) {
      lessonTitles[`${pack.id}#${l.id}`] = localised(l.title, language);
      lessonChallenges[`${pack.id}#${l.id}`] = l.challenge;
    }
  }
  const lessons = [...new Set(students.flatMap((s) => Object.keys(s.lessons)))].sort();
  const head = el('tr', {}, el('th', { textContent: t('teacher.student') }), el('th', { textContent: 'PIN' }),
    ...lessons.map((id) => el('th', { textContent: lessonTitles[id] ?? id, title: id })), el('th', { textContent: t('teacher.waiting') }));
  const rows = students.map((s) => {
    const pin = el('td', {}, el('code', { textContent: s.pin }), ' ');
    const renew = el('button', { className: 'small', textContent: t('teacher.new_pin') });
    renew.addEventListener('click', async () => {
      const fresh = await call('POST', `/api/classes/${code}/students/${s.id}/pin`).catch(failure);
      if (fresh) pin.firstChild.textContent = fresh.pin;
    });
    pin.append(renew);
    return el('tr', {}, el('td', { textContent: s.nickname }), pin,
      ...lessons.map((id) => {
        const result = s.lessons[id];
        const cell = el('td', { className: result?.passed ? 'passed' : '' });
        cell.textContent = result ? `${result.passed ? '✓ ' : ''}${result.best} (${result.submissions}×)${result.report ? ' ✎' : ''}` : '—';
        return cell;
      }),
      el('td', { textContent: String(s.waiting) }));
  });
  const csv = el('button', { textContent: t('teacher.download_csv') });
  csv.addEventListener('click', async () => {
    const response = await fetch(`/api/classes/${code}/grades.csv`, { headers: { Authorization: `Bearer ${token()}` } });
    download(`${code}-grades.csv`, await response.text(), 'text/csv');
  });
  const back = el('button', { className: 'link', textContent: `← ${t('teacher.classes')}` });
  back.addEventListener('click', () => showClasses());
  // The students' answers to the report questions, the newest of each student for each lesson.
  const written = students.flatMap((s) => Object.entries(s.lessons).filter(([, r]) => r.report).map(([id, r]) => [s, id, r]));
  // A few are read at a glance; a whole term's are opened one by one.
  const answers = written.map(([s, id, r]) => el('details', { className: 'report-answer', open: written.length <= 12 },
      el('summary', { textContent: `${s.nickname} — ${lessonTitles[id] ?? id}` }),
      el('p', { className: 'report-text', textContent: r.report })));
  const reports = answers.length
    ? [el('h3', { textContent: t('teacher.reports') }), el('div', { className: 'report-answers' }, ...answers)]
    : [];
  const join = el('p', { className: 'join-code' }, t('teacher.join_here', { url: location.origin + '/' }), ' ', el('strong', { textContent: klass.code }));
  const cup = competitionForm(code, lessons);
  const cups = el('ul', {}, ...competitions.map((c) => {
    const open = el('button', { className: 'link', textContent: `${c.name} — ${c.format === 'trial' ? c.kind : t(`teacher.format_${c.format}`)}, ${c.progress.played}/${c.progress.total}` });
    open.addEventListener('click', () => showCompetition(c.id, code));
    return el('li', {}, open);
  }));
  show(back, el('h2', { textContent: klass.name }), join, plansButton(code),
    students.length ? el('table', { className: 'progress-table' }, el('thead', {}, head), el('tbody', {}, ...rows)) : el('p', { textContent: t('teacher.no_students') }),
    csv, ...reports, problemList(problems), packSection(code, packs), el('h3', { textContent: t('teacher.competitions') }), cups, cup);
}

/// The button that opens the course plans and the teacher's guides (for `code`'s class, or none).
function plansButton(code) {
  const open = el('button', { className: 'plans-open', textContent: t('teacher.plans') });
  open.addEventListener('click', () => showPlans(code));
  return el('p', {}, open);
}

/// A lesson's title from its `PACK#LESSON` id, in the page's language now.
function titleOf(id) {
  const found = findLesson(allPacks, id);
  return found ? localised(found.lesson.title, language) : lessonTitles[id] ?? id;
}

/// The suggested ten-week courses: pick one, read it week by week with every lesson's teacher's guide, print it,
/// and (from a class) start its final tournament with the students' hand-ins.
async function showPlans(code, planId = null) {
  view = () => showPlans(code, planId);
  const plans = await api('GET', '/api/plans');
  const plan = plans.find((p) => p.id === planId) ?? plans[0];
  const back = el('button', { className: 'link', textContent: `← ${code ? t('teacher.back_to_class') : t('teacher.classes')}` });
  back.addEventListener('click', () => (code ? showClass(code) : showClasses()));
  const picker = el('select', { id: 'plan-picker', ariaLabel: t('teacher.plans') },
    ...plans.map((p) => el('option', { value: p.id, textContent: localised(p.title, language), selected: p.id === plan.id })));
  picker.addEventListener('change', () => showPlans(code, picker.value));
  const print = el('button', { textContent: t('teacher.print') });
  print.addEventListener('click', () => {
    for (const d of document.querySelectorAll('.plan details')) d.open = true;
    window.print();
  });
  const weeks = plan.weeks.map((week, i) => {
    const found = week.lessons.map((id) => findLesson(allPacks, id)).filter(Boolean);
    const minutes = found.reduce((sum, { lesson }) => sum + lesson.minutes, 0);
    const items = found.map(({ pack, lesson }) => el('details', { className: 'plan-lesson' },
      el('summary', { textContent: t('teacher.plan_lesson', { title: localised(lesson.title, language), minutes: lesson.minutes }) }),
      guideElement(pack, lesson, language, t, allPacks)));
    const notes = el('div', { className: 'plan-notes' });
    notes.innerHTML = markdown(localised(week.notes, language));
    return el('section', { className: 'plan-week' },
      el('h3', { textContent: t('teacher.plan_week', { n: i + 1, title: localised(week.title, language), minutes }) }),
      notes, ...items);
  });
  const final = plan.final_tournament;
  const finalNotes = el('div');
  finalNotes.innerHTML = markdown(localised(final.notes, language));
  const finalBox = el('section', { className: 'plan-final' }, el('h3', { textContent: t('teacher.plan_final') }),
    el('p', { textContent: titleOf(final.lesson) }), finalNotes);
  if (code) {
    const start = el('button', { className: 'primary', id: 'start-final', textContent: t('teacher.start_final') });
    start.addEventListener('click', async () => {
      const body = { class: code, name: localised(plan.title, language), lesson: final.lesson, seeds: final.seeds, duration_secs: final.minutes * 60 };
      if (final.format) body.format = final.format;
      const made = await call('POST', '/api/competitions', body).catch(failure);
      if (made) showCompetition(made.id, code);
    });
    finalBox.append(start);
  } else {
    finalBox.append(el('p', { className: 'muted', textContent: t('teacher.final_from_class') }));
  }
  const about = el('div', { className: 'plan-about' });
  about.innerHTML = markdown(localised(plan.description, language));
  show(back, el('div', { className: 'plan-tools' }, picker, print),
    el('article', { className: 'plan' }, el('h2', { textContent: localised(plan.title, language) }), about, ...weeks, finalBox));
}

/// The lesson packs published to the class: each with a button to take it off, and a file picker to publish one
/// (the server checks it and names every problem).
function packSection(code, packs) {
  const list = el('ul', { className: 'pack-list' }, ...packs.map((pack) => {
    const off = el('button', { className: 'small', textContent: t('teacher.unpublish') });
    off.addEventListener('click', async () => {
      if (await call('DELETE', `/api/classes/${code}/packs/${encodeURIComponent(pack.id)}`).catch(failure)) showClass(code);
    });
    const what = t('teacher.pack_line', { title: localised(pack.title, language), id: pack.id, lessons: pack.lessons.length });
    return el('li', {}, what, ' ', off);
  }));
  const file = el('input', { type: 'file', name: 'pack', accept: '.json,application/json' });
  file.addEventListener('change', async () => {
    const chosen = file.files[0];
    if (!chosen) return;
    let pack;
    try {
      pack = JSON.parse(await chosen.text());
    } catch (err) {
      return failure(new Error(t('teacher.pack_not_json', { file: chosen.name, error: err.message })));
    }
    if (await call('PUT', `/api/classes/${code}/packs`, pack).catch(failure)) showClass(code);
  });
  return el('section', { className: 'packs' }, el('h3', { textContent: t('teacher.packs') }),
    packs.length ? list : el('p', { className: 'muted', textContent: t('teacher.no_packs') }),
    el('label', { className: 'publish-pack' }, el('span', { textContent: t('teacher.publish_pack') }), file));
}

/// Where the class is stuck: per lesson, the checks most of its latest hand-ins fail.
function problemList(problems) {
  const lessons = Object.entries(problems ?? {});
  if (!lessons.length) return el('span');
  return el('section', { className: 'problems' }, el('h3', { textContent: t('teacher.problems') }),
    ...lessons.map(([lesson, checks]) => el('div', {}, el('strong', { textContent: lessonTitles[lesson] ?? lesson }),
      el('ul', {}, ...checks.slice(0, 3).map((c) => el('li', { textContent: t('teacher.problem', { goal: c.goal, failed: c.failed, of: c.of }) }))))));
}

function competitionForm(code, lessons) {
  const lesson = el('select', { name: 'lesson', required: true }, ...lessons.map((id) => el('option', { value: id, textContent: lessonTitles[id] ?? id })));
  const format = el('select', { name: 'format' },
    ...['round-robin', 'knockout', 'friendship'].map((f) => el('option', { value: f, textContent: t(`teacher.format_${f}`) })));
  const formatLabel = el('label', {}, el('span', { textContent: t('teacher.format') }), format);
  const seedsLabel = el('span', { textContent: t('teacher.seeds') });
  const form = el('form', { className: 'class-form' },
    el('label', {}, el('span', { textContent: t('teacher.competition_name') }), el('input', { name: 'name', required: true, maxLength: 60 })),
    el('label', {}, el('span', { textContent: t('teacher.competition_lesson') }), lesson),
    formatLabel,
    el('label', {}, seedsLabel, el('input', { name: 'seeds', type: 'number', min: 1, max: 5, value: 1 })),
    el('label', {}, el('span', { textContent: t('teacher.minutes') }), el('input', { name: 'minutes', type: 'number', min: 1, max: 20, value: 2 })),
    el('button', { className: 'primary', type: 'submit', textContent: t('teacher.start_competition'), disabled: !lessons.length }));
  // What the chosen format means, on a line of its own below the fields.
  const about = el('p', { className: 'muted format-about' });
  form.append(about);
  // Formats are for soccer; in friendship games "seeds" are rounds.
  const update = () => {
    const soccer = (lessonChallenges[lesson.value] ?? 'soccer') === 'soccer';
    formatLabel.hidden = !soccer;
    about.hidden = !soccer;
    about.textContent = t(`teacher.format_about_${format.value}`);
    seedsLabel.textContent = t(soccer && format.value === 'friendship' ? 'teacher.rounds' : 'teacher.seeds');
  };
  lesson.addEventListener('change', update);
  format.addEventListener('change', update);
  update();
  form.addEventListener('submit', async (e) => {
    e.preventDefault();
    const data = Object.fromEntries(new FormData(form));
    const body = { class: code, name: data.name, lesson: data.lesson, seeds: Number(data.seeds), duration_secs: Number(data.minutes) * 60 };
    if (!formatLabel.hidden) body.format = data.format;
    const made = await call('POST', '/api/competitions', body).catch(failure);
    if (made) showCompetition(made.id, code);
  });
  return form;
}

/// A knockout round's name in the page's language: final, semi-final, quarter-final, round of N.
function roundName(name) {
  const of = name.match(/^round of (\d+)$/);
  if (of) return t('teacher.round_of', { n: of[1] });
  return t(`teacher.round_${name.replace('-', '_')}`);
}

/// A match's stage in the page's language (the server names stages in English: round-robin, final, round 2, …).
function stageName(stage) {
  const round = stage.match(/^round (\d+)$/);
  if (round) return t('teacher.stage_round', { n: round[1] });
  const named = { 'round-robin': 'teacher.format_round-robin', 'time trial': 'teacher.stage_time_trial', showcase: 'teacher.stage_showcase' }[stage];
  if (named) return t(named);
  const knockout = roundName(stage);
  return knockout.startsWith('teacher.') ? stage : knockout;
}

/// A knockout bracket: a column per round, a box per tie with the aggregate goals and who went through.
function bracketView(c) {
  const rounds = c.bracket.map((round) => el('div', { className: 'bracket-round' },
    el('h4', { textContent: roundName(round.name) }),
    ...round.ties.map((tie) => {
      const line = (team, goals) => el('div', { className: team && team === tie.winner ? 'winner' : '' },
        el('span', { textContent: team ?? t('teacher.bye') }), el('b', { textContent: tie.away != null && tie.matches.length ? String(goals) : '' }));
      const how = tie.decided_by === 'goals' || tie.decided_by === 'bye' ? '' : t(`teacher.decided_${tie.decided_by.replace(' ', '_')}`);
      return el('div', { className: `bracket-tie ${tie.decided_by === 'playing' ? 'playing' : ''}` },
        line(tie.home, tie.home_goals), line(tie.away, tie.away_goals), el('small', { textContent: how }));
    })));
  const champion = c.champion ? el('p', { className: 'champion', textContent: t('teacher.champion', { team: c.champion }) }) : el('span');
  return el('div', {}, el('div', { className: 'bracket' }, ...rounds), champion);
}

/// The standings for the projector, updated live as matches finish.
async function showCompetition(id, code) {
  view = () => showCompetition(id, code);
  const back = el('button', { className: 'link', textContent: `← ${t('teacher.back_to_class')}` });
  back.addEventListener('click', () => showClass(code));
  const board = el('section', { className: 'standings' });
  show(back, board);
  const draw = (c) => {
    const soccer = c.kind === 'soccer';
    const head = soccer
      ? ['#', t('teacher.team'), 'P', 'W', 'D', 'L', 'GF', 'GA', 'GD', 'Pts']
      : ['#', t('teacher.team'), t('teacher.points'), t('teacher.seconds')];
    const rows = c.standings.map((r) => soccer
      ? [r.rank, r.team, r.played, r.won, r.drawn, r.lost, r.goals_for, r.goals_against, r.goal_difference, r.points]
      : [r.rank, r.team, r.points, r.secs.toFixed(1)]);
    const table = c.format === 'knockout' ? bracketView(c) : el('table', { className: 'standings-table' },
      el('thead', {}, el('tr', {}, ...head.map((h) => el('th', { textContent: h })))),
      el('tbody', {}, ...rows.map((r) => el('tr', {}, ...r.map((v) => el('td', { textContent: String(v) }))))));
    const bar = el('progress', { max: c.progress.total, value: c.progress.played });
    const matches = el('ol', { className: 'match-list' }, ...c.matches.map((m) => {
      const what = soccer ? `${m.yellow} ${m.yellow_score ?? '–'} : ${m.blue_score ?? '–'} ${m.blue}` : `${m.yellow}: ${m.yellow_score ?? '…'}`;
      const item = el('li', { textContent: `${what} (${stageName(m.stage)}, ${t('teacher.match_seed', { seed: m.seed })}) ` });
      if (m.replay) item.append(el('a', { href: `./#replay=${encodeURIComponent(m.replay)}`, target: '_blank', textContent: t('teacher.watch') }));
      if (m.error) {
        const why = explainError({ code: m.error_code, params: m.error_params, message: m.error }, t);
        item.append(el('span', { className: 'muted', textContent: why, title: why }));
      }
      return item;
    }));
    board.replaceChildren(el('h2', { textContent: c.name }),
      el('p', { className: 'progress-line' }, bar, ' ', t(c.finished ? 'teacher.finished' : 'teacher.playing', { played: c.progress.played, total: c.progress.total })),
      table, el('h3', { textContent: t('teacher.matches') }), matches);
  };
  draw(await call('GET', `/api/competitions/${id}`));
  stream = new EventSource(`/api/competitions/${id}/events?access_token=${encodeURIComponent(token())}`);
  stream.addEventListener('standings', (e) => draw(JSON.parse(e.data)));
  stream.onerror = () => { if (stream?.readyState === EventSource.CLOSED) stream = null; };
}

async function main() {
  applyLanguage();
  $('language').addEventListener('change', (e) => {
    language = e.target.value;
    localStorage.setItem('junior-arena:language', language);
    applyLanguage();
    view();
  });
  $('logout').addEventListener('click', async () => {
    await call('POST', '/api/logout').catch(() => {});
    localStorage.removeItem(SESSION_KEY);
    showLogin();
  });
  try {
    const packs = await api('GET', '/api/lessons');
    allPacks = packs;
    for (const pack of packs) {
      for (const l of pack.lessons) {
        lessonTitles[`${pack.id}#${l.id}`] = localised(l.title, language);
        lessonChallenges[`${pack.id}#${l.id}`] = l.challenge;
      }
    }
  } catch { lessonTitles = {}; }
  if (!token()) return showLogin();
  try { await showClasses(); } catch (err) { failure(err); }
}

main().then(() => { document.body.dataset.ready = 'true'; });
