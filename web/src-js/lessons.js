// Lessons in the page: the picker (by pack and by skill), the open lesson beside the editor (its text, the maths
// in it, hints one at a time, the report question), "Check my solution" (the grader in wasm, the same as
// `arena grade`: every check with a tick or a cross), progress kept in the browser, and the student's work and
// grade exported as a file that `arena grade` re-grades to the same result.
import { explainError } from './api.js';
import { download } from './download.js';
import { markdown, markdownInline } from './markdown.js';
import { findLesson, localised } from './packs.js';
import { guideElement } from './guide.js';

const PROGRESS_KEY = 'junior-arena:lesson-progress';
const HINTS_KEY = (id) => `junior-arena:lesson-hints:${id}`;
const STUDENT_KEY = 'junior-arena:student';
// The student's answers to a lesson's report questions, kept beside the program and handed in with it.
const REPORT_KEY = (id) => `junior-arena:lesson-report:${id}`;
export const SUBMISSION_FORMAT = 'junior-arena-submission';
const SKILLS = ['math', 'physics', 'programming', 'mechanics', 'electronics', 'science', 'communication', 'teamwork', 'personal'];

export class Lessons {
  /// `handle` is the wasm app and `packs` its lesson packs; `t` translates interface strings; `language()` is the
  /// interface language; `open(id)` loads a lesson into the page; `work()` is the student's `{ python, blocks }` now;
  /// `watch(replayJson, check)` shows the run behind a failed check in the simulator.
  /// `classroom` (the class session, when the page came from a classroom server) hands work in to the teacher.
  /// A lesson whose hand-in is a course: `course()` is the course editor's course (JSON text, or null),
  /// `buildCourse(starter)` opens the editor, `driveCourse(bot)` lets a built-in bot drive the course.
  /// `kit()`: the student's own kit on the lesson's robot (JSON text), in a lesson that takes own kits, or null.
  constructor({ handle, packs, packJson, t, language, open, close, work, watch, picker, panel, classroom, course, buildCourse, driveCourse, kit }) {
    Object.assign(this, { handle, packs, packJson, t, language, openLesson: open, closeLesson: close, work, watch, picker, panel, classroom, course, buildCourse, driveCourse, kit });
    this.current = null;
    this.filter = { pack: '', skill: '' };
    // Escape closes the picker, and the keyboard goes back to the button that opened it.
    document.addEventListener('keydown', (e) => {
      if (e.key === 'Escape' && !this.picker.hidden) {
        this.togglePicker(false);
        document.getElementById('open-lessons')?.focus();
      }
    });
    // So does a click anywhere else on the page (the toolbar, the arena), as for any menu.
    document.addEventListener('pointerdown', (e) => {
      const button = document.getElementById('open-lessons');
      if (!this.picker.hidden && !this.picker.contains(e.target) && !button?.contains(e.target)) this.togglePicker(false);
    });
  }

  /// Shows the teacher's guide in the lesson panel (a teacher is signed in on the dashboard) or not.
  setTeacher(teacher) {
    this.teacher = teacher;
    this.render();
  }

  /// `{ pack, lesson }` for `PACK#LESSON`, or null.
  find(id) {
    return findLesson(this.packs, id);
  }

  progress() {
    try { return JSON.parse(localStorage.getItem(PROGRESS_KEY)) ?? {}; } catch { return {}; }
  }

  /// Shows or hides the picker.
  /// It lies over the page just under the toolbar (however many lines the toolbar wraps to), so the arena and the
  /// editor keep their size and the student sees what they had open.
  togglePicker(show = this.picker.hidden) {
    this.picker.hidden = !show;
    document.getElementById('open-lessons')?.setAttribute('aria-expanded', String(show));
    if (show) {
      const toolbar = document.querySelector('.toolbar');
      this.picker.style.top = `${Math.round(toolbar?.getBoundingClientRect().bottom ?? 0)}px`;
      this.renderPicker();
      // The keyboard goes into the picker (it comes after the whole toolbar in the page's order).
      this.picker.querySelector('select, button')?.focus();
    }
  }

  renderPicker() {
    const { t } = this;
    const lang = this.language();
    const progress = this.progress();
    const packSelect = document.createElement('select');
    packSelect.id = 'lesson-pack-filter';
    packSelect.setAttribute('aria-label', t('lessons.pack'));
    packSelect.append(new Option(t('lessons.all_packs'), ''), ...this.packs.map((p) => new Option(localised(p.title, lang), p.id)));
    packSelect.value = this.filter.pack;
    const skillSelect = document.createElement('select');
    skillSelect.id = 'lesson-skill-filter';
    skillSelect.setAttribute('aria-label', t('lessons.skill'));
    skillSelect.append(new Option(t('lessons.all_skills'), ''), ...SKILLS.map((s) => new Option(t('skill.' + s), s)));
    skillSelect.value = this.filter.skill;
    const onFilter = () => {
      this.filter = { pack: packSelect.value, skill: skillSelect.value };
      this.renderPicker();
    };
    packSelect.addEventListener('change', onFilter);
    skillSelect.addEventListener('change', onFilter);
    const head = document.createElement('div');
    head.className = 'lesson-picker-head';
    const title = document.createElement('strong');
    title.textContent = t('lessons.title');
    const closeButton = document.createElement('button');
    closeButton.textContent = t('lessons.close_picker');
    closeButton.addEventListener('click', () => this.togglePicker(false));
    head.append(title, packSelect, skillSelect, closeButton);
    const list = document.createElement('div');
    list.className = 'lesson-list';
    for (const pack of this.packs) {
      if (this.filter.pack && pack.id !== this.filter.pack) continue;
      const lessons = pack.lessons.filter((l) => !this.filter.skill || l.skills.includes(this.filter.skill));
      if (!lessons.length) continue;
      const group = document.createElement('section');
      const h = document.createElement('h3');
      h.textContent = localised(pack.title, lang);
      const about = document.createElement('p');
      about.className = 'lesson-pack-about';
      about.innerHTML = markdownInline(localised(pack.description, lang));
      // How far the student is through the pack (lessons passed in this browser).
      const passed = pack.lessons.filter((l) => progress[`${pack.id}#${l.id}`]?.passed).length;
      const meter = Object.assign(document.createElement('progress'), { max: pack.lessons.length, value: passed });
      const through = document.createElement('p');
      through.className = 'lesson-pack-progress';
      through.append(meter, ' ', t('lessons.pack_progress', { passed, total: pack.lessons.length }));
      group.append(h, through, about);
      lessons.forEach((lesson) => {
        const id = `${pack.id}#${lesson.id}`;
        const card = document.createElement('button');
        card.className = 'lesson-card';
        card.dataset.lesson = id;
        const done = progress[id];
        const mark = done ? (done.passed ? '✓' : `${done.score}`) : '';
        card.innerHTML = '<span class="lesson-number"></span><span class="lesson-name"></span><span class="lesson-meta"></span><span class="lesson-mark"></span>';
        card.children[0].textContent = String(pack.lessons.indexOf(lesson) + 1);
        card.children[1].textContent = localised(lesson.title, lang);
        card.children[2].textContent = `${lesson.skills.map((s) => t('skill.' + s)).join(' · ')} · ${t('lessons.minutes', { minutes: lesson.minutes })}`;
        card.children[3].textContent = mark;
        if (done?.passed) card.classList.add('passed');
        card.addEventListener('click', () => {
          this.togglePicker(false);
          this.openLesson(id);
        });
        group.append(card);
      });
      list.append(group);
    }
    this.picker.replaceChildren(head, list);
  }

  /// Shows lesson `id` in the panel beside the editor (the page has loaded its scenario).
  show(id) {
    this.current = id;
    this.render();
  }

  hide() {
    this.current = null;
    this.panel.hidden = true;
    this.panel.replaceChildren();
  }

  render() {
    const found = this.current && this.find(this.current);
    if (!found) return this.hide();
    const { t } = this;
    const lang = this.language();
    const { pack, lesson } = found;
    const shownHints = Number(localStorage.getItem(HINTS_KEY(this.current)) ?? 0);
    this.panel.hidden = false;
    this.panel.innerHTML = `
      <div class="lesson-head"><span class="lesson-pack"></span><h2 id="lesson-title"></h2>
        <button id="lesson-close" class="lesson-close"></button></div>
      <div class="lesson-text"></div>
      <details class="lesson-maths"><summary></summary><div></div></details>
      <div class="lesson-hints"></div>
      <details class="lesson-report" hidden><summary></summary><div></div>
        <label class="lesson-report-label"><span></span>
          <textarea id="lesson-report-answer" rows="4" maxlength="10000"></textarea></label></details>
      <div class="lesson-actions"><button id="lesson-check" class="primary"></button><button id="lesson-hint"></button>
        <button id="lesson-export"></button></div>
      <ol id="lesson-results" class="lesson-results" aria-live="polite"></ol>`;
    const q = (selector) => this.panel.querySelector(selector);
    q('.lesson-pack').textContent = `${localised(pack.title, lang)} · ${pack.lessons.indexOf(lesson) + 1}/${pack.lessons.length}`;
    q('#lesson-title').textContent = localised(lesson.title, lang);
    q('#lesson-close').textContent = t('lessons.close');
    q('#lesson-close').addEventListener('click', () => this.closeLesson());
    q('.lesson-text').innerHTML = markdown(localised(lesson.text, lang));
    q('.lesson-maths summary').textContent = t('lessons.maths');
    q('.lesson-maths div').innerHTML = markdown(localised(lesson.maths, lang));
    if (lesson.report) {
      q('.lesson-report').hidden = false;
      q('.lesson-report summary').textContent = t('lessons.report');
      q('.lesson-report div').innerHTML = markdown(localised(lesson.report, lang));
      const answer = q('#lesson-report-answer');
      const saved = this.reportAnswer();
      q('.lesson-report-label span').textContent = t('lessons.report_answer');
      answer.placeholder = t('lessons.report_placeholder');
      answer.value = saved;
      // Open when there is an answer to see; saved as it is typed, like the program.
      q('.lesson-report').open = saved !== '';
      answer.addEventListener('input', () => localStorage.setItem(REPORT_KEY(this.current), answer.value));
    }
    if (this.teacher) {
      const details = document.createElement('details');
      details.className = 'lesson-guide';
      const summary = document.createElement('summary');
      summary.textContent = t('guide.title');
      details.append(summary, guideElement(pack, lesson, lang, t, this.packs));
      q('.lesson-actions').before(details);
    }
    const hints = q('.lesson-hints');
    lesson.hints.slice(0, shownHints).forEach((hint, i) => {
      const p = document.createElement('div');
      p.className = 'lesson-hint';
      p.innerHTML = `<strong></strong> ${markdown(localised(hint, lang))}`;
      p.firstChild.textContent = t('lessons.hint_n', { n: i + 1 });
      hints.append(p);
    });
    const hintButton = q('#lesson-hint');
    hintButton.textContent = shownHints < lesson.hints.length
      ? t('lessons.show_hint', { left: lesson.hints.length - shownHints })
      : t('lessons.no_more_hints');
    hintButton.disabled = shownHints >= lesson.hints.length;
    hintButton.addEventListener('click', () => {
      localStorage.setItem(HINTS_KEY(this.current), String(shownHints + 1));
      this.render();
    });
    const courseLesson = lesson.hand_in === 'course';
    q('#lesson-check').textContent = t(courseLesson ? 'lessons.check_course' : 'lessons.check');
    if (courseLesson) this.addCourseButtons(lesson, q('.lesson-actions'));
    q('#lesson-check').addEventListener('click', () => this.check());
    q('#lesson-export').textContent = t('lessons.export');
    q('#lesson-export').addEventListener('click', () => this.export());
    if ((this.classroom?.available || this.classroom?.offline) && this.classroom.session()) {
      const handIn = document.createElement('button');
      handIn.id = 'lesson-hand-in';
      handIn.textContent = t('lessons.hand_in');
      handIn.addEventListener('click', () => this.handIn());
      q('.lesson-actions').append(handIn);
    }
    if (this.checking === this.current) this.showChecking();
    else if (this.lastGrade?.lesson === this.current && this.lastGrade.language === lang) this.showGrade(this.lastGrade);
  }

  /// A course lesson's buttons: open the course editor, and watch each robot its check names drive the course.
  addCourseButtons(lesson, actions) {
    const build = document.createElement('button');
    build.id = 'lesson-build-course';
    build.textContent = this.t('lessons.build_course');
    build.addEventListener('click', () => this.buildCourse?.(lesson.starter.course));
    actions.prepend(build);
    const robots = [...new Set(lesson.checks.filter((c) => c.kind === 'breaks_robot').flatMap((c) => [c.weak, c.strong]))];
    for (const bot of robots) {
      const drive = document.createElement('button');
      drive.className = 'lesson-drive-course';
      drive.dataset.bot = bot;
      drive.textContent = this.t('lessons.drive_course', { robot: bot.replace(/^bot:/, '') });
      drive.addEventListener('click', () => {
        const note = this.note('lesson-driving');
        try {
          this.driveCourse?.(bot);
          note.textContent = this.t('lessons.driving_course', { robot: bot.replace(/^bot:/, '') });
        } catch (err) {
          note.textContent = String(err.message ?? err);
        }
      });
      actions.append(drive);
    }
  }

  /// What the student hands in for the open lesson: `{ python, blocks }`, or in a course lesson `{ python: '',
  /// course }` (the course as an object; none when the editor has none yet, which the grader explains).
  submission() {
    const lesson = this.find(this.current)?.lesson;
    if (lesson?.hand_in !== 'course') {
      const kit = lesson?.own_kit ? this.kit?.() : null;
      return kit ? { ...this.work(), kit: JSON.parse(kit) } : this.work();
    }
    const text = this.course?.();
    return { python: '', blocks: null, course: text ? JSON.parse(text) : null };
  }

  /// Grades the student's program with the grader in wasm and shows every check. The page stays usable
  /// meanwhile (hints, the editor, the simulator); the result goes to the lesson it was asked for.
  async check() {
    const lesson = this.current;
    const { python, blocks, course, kit } = this.submission();
    this.checking = lesson;
    this.showChecking();
    let grade;
    let replays;
    try {
      ({ grade, replays } = JSON.parse(await this.grade({ lesson, python, blocks, course, kit, language: this.language() })));
    } catch (err) {
      this.checking = null;
      this.render();
      const results = this.panel.querySelector('#lesson-results');
      results?.replaceChildren(Object.assign(document.createElement('li'), { textContent: String(err.message ?? err), className: 'failed' }));
      return null;
    }
    this.checking = null;
    this.lastGrade = grade;
    this.lastReplays = new Map(replays.map(({ check, replay }) => [check, replay]));
    const progress = this.progress();
    const before = progress[lesson];
    // Progress keeps the best grade.
    if (!before || grade.score >= before.score) progress[lesson] = { score: grade.score, passed: grade.passed };
    localStorage.setItem(PROGRESS_KEY, JSON.stringify(progress));
    if (this.current === lesson) this.render();
    return grade;
  }

  showChecking() {
    const results = this.panel.querySelector('#lesson-results');
    if (!results) return;
    results.replaceChildren(Object.assign(document.createElement('li'), { textContent: this.t('lessons.checking'), className: 'checking' }));
    this.panel.querySelector('#lesson-check').disabled = true;
  }

  showGrade(grade) {
    const results = this.panel.querySelector('#lesson-results');
    const head = document.createElement('li');
    head.className = grade.passed ? 'grade passed' : 'grade';
    head.textContent = this.t(grade.passed ? 'lessons.passed' : 'lessons.not_yet', { score: grade.score });
    // A required check failed and held the grade down: say so, so 50 does not read as "half done".
    if (grade.capped_at !== undefined && grade.capped_at !== null) {
      head.append(document.createElement('br'), this.t('grade.capped', { cap: grade.capped_at }));
    }
    const items = grade.checks.map((check, index) => {
      const li = document.createElement('li');
      li.className = (check.passed ? 'passed' : 'failed') + (check.required ? ' required' : '');
      li.innerHTML = '<span class="mark" aria-hidden="true"></span><span class="goal"></span><span class="result"></span>';
      li.children[0].textContent = check.passed ? '✓' : '✗';
      li.children[1].textContent = check.goal;
      li.children[2].textContent = check.result + (check.line ? ` (${this.t('lessons.line', { line: check.line })})` : '');
      li.setAttribute('aria-label', `${check.passed ? this.t('lessons.check_passed') : this.t('lessons.check_failed')}: ${check.goal} ${check.result}`);
      // The run a failed check looked at, one click away (checks that share a run show it under the first).
      const replay = this.lastReplays?.get(index);
      if (replay && this.watch) {
        const button = document.createElement('button');
        button.className = 'lesson-watch';
        button.textContent = check.kind === 'soccer' && check.seed !== undefined
          ? this.t('lessons.watch_match', { seed: check.seed })
          : this.t('lessons.watch_run');
        button.addEventListener('click', () => this.watchRun(replay));
        li.append(button);
      }
      return li;
    });
    results.replaceChildren(head, ...items);
  }

  /// Shows a graded run in the simulator, with a note under the results saying what the student sees.
  watchRun(replay) {
    const note = this.note('lesson-watching');
    try {
      this.watch(JSON.stringify(replay));
      note.textContent = this.t('lessons.watching');
    } catch (err) {
      note.textContent = String(err.message ?? err);
    }
  }

  /// `{ grade, replays }` as JSON for `{ lesson, python, blocks, language }` (the wasm `gradeLesson`: the grade
  /// and a replay of each run a failed check looked at), worked out in a Web Worker so the page stays
  /// responsive (several soccer matches take a few seconds); on this thread when workers are not available.
  grade(job) {
    if (!this.worker && typeof Worker !== 'undefined') {
      try {
        this.worker = new Worker('grader.js', { type: 'module' });
        this.pending = new Map();
        this.worker.onmessage = ({ data }) => {
          const { resolve, reject } = this.pending.get(data.id) ?? {};
          this.pending.delete(data.id);
          if (data.error) reject?.(new Error(data.error)); else resolve?.(data.result);
        };
        this.worker.onerror = () => { this.worker = null; };
      } catch {
        this.worker = null;
      }
    }
    // A lesson of a pack the class was given (not built in) is graded with that pack.
    const pack = this.packJson?.(job.lesson);
    if (!this.worker) {
      const { python, blocks, course, kit } = job;
      return Promise.resolve(this.handle.gradeLesson(job.lesson, JSON.stringify({ python, blocks, course, kit }), job.language, pack));
    }
    const id = (this.nextJob = (this.nextJob ?? 0) + 1);
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.worker.postMessage({ id, ...job, pack });
    });
  }

  /// The student's answers to the open lesson's report questions ('' when none).
  reportAnswer() {
    return localStorage.getItem(REPORT_KEY(this.current)) ?? '';
  }

  /// Hands the work in to the teacher through the classroom server and shows the grade its workers give.
  async handIn() {
    const lesson = this.current;
    const { python, blocks, course, kit } = this.submission();
    const note = this.note('lesson-handed-in');
    const button = this.panel.querySelector('#lesson-hand-in');
    button.disabled = true;
    try {
      const body = { lesson, python, language: this.language() };
      if (blocks) body.blocks = blocks;
      if (course) body.course = course;
      if (kit) body.kit = kit;
      const report = this.reportAnswer().trim();
      if (report) body.report = report;
      const submission = await this.classroom.handIn(body, (text) => { note.textContent = text; });
      note.textContent = submission.status === 'graded'
        ? this.t('lessons.handed_in_graded', { score: submission.grade.score })
        : this.t('lessons.hand_in_failed', { error: explainError({ code: submission.error_code, params: submission.error_params, message: submission.error ?? '' }, this.t) });
    } catch (err) {
      note.textContent = explainError(err, this.t);
    } finally {
      button.disabled = false;
    }
  }

  /// The note with class `name` under the results (made when missing).
  note(name) {
    let note = this.panel.querySelector(`.${name}`);
    if (!note) {
      note = document.createElement('p');
      note.className = `${name} lesson-note`;
      note.setAttribute('role', 'status');
      this.panel.querySelector('#lesson-results').after(note);
    }
    return note;
  }

  /// Saves the student's work and its grade as a `.submission.json` file the teacher can re-grade.
  async export() {
    const grade = this.lastGrade?.lesson === this.current ? this.lastGrade : await this.check();
    const student = window.prompt(this.t('lessons.student_prompt'), localStorage.getItem(STUDENT_KEY) ?? '');
    if (student === null) return;
    localStorage.setItem(STUDENT_KEY, student);
    const { python, blocks, course, kit } = this.submission();
    const file = { format: SUBMISSION_FORMAT, lesson: this.current, python };
    if (student.trim()) file.student = student.trim();
    if (blocks) file.blocks = blocks;
    if (course) file.course = course;
    if (kit) file.kit = kit;
    if (grade) file.grade = grade;
    const report = this.reportAnswer().trim();
    if (report) file.report = report;
    const safe = (text) => text.replace(/[^\p{L}\p{N}_-]+/gu, '_');
    download(`${safe(student.trim() || 'me')}-${safe(this.current)}.submission.json`, JSON.stringify(file, null, 2), 'application/json');
  }
}
