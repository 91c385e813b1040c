// The student's side of the classroom server: join a class with its code and a nickname (or come back with the
// PIN), get the lesson packs the teacher published to the class, and hand in a lesson's work to the teacher; the grade comes back from the server's workers. The session
// is kept in this browser (localStorage); the teacher has the PIN for another computer.
import { api, classroomServer, explainError } from './api.js';

const SESSION_KEY = 'junior-arena:class-session';
const PACKS_KEY = 'junior-arena:class-packs';

/// The lesson packs the class had when the page last asked (so a class lesson opens at once after a reload).
export function cachedClassPacks() {
  try { return JSON.parse(localStorage.getItem(PACKS_KEY)) ?? []; } catch { return []; }
}

export class Classroom {
  /// `t` translates; `panel` is the class box; `button` opens it.
  constructor({ t, panel, button }) {
    Object.assign(this, { t, panel, button });
    this.available = false;
  }

  session() {
    try { return JSON.parse(localStorage.getItem(SESSION_KEY)); } catch { return null; }
  }

  /// Shows the Class button when the page comes from a classroom server.
  async init() {
    this.available = await classroomServer();
    this.showAvailability();
    this.button.addEventListener('click', () => this.toggle());
    window.addEventListener('online', () => this.recheck());
    // Escape closes the box, and the keyboard goes back to the Class button.
    document.addEventListener('keydown', (e) => {
      if (e.key === 'Escape' && !this.panel.hidden) {
        this.toggle(false);
        this.button.focus();
      }
    });
    return this.available;
  }

  /// Joined before, but the server does not answer now: the network or the server is down. The Class button stays,
  /// saying so; the work stays in this browser until it can be handed in.
  get offline() {
    return !this.available && Boolean(this.session());
  }

  showAvailability() {
    this.button.hidden = !this.available && !this.offline;
    this.button.classList.toggle('offline', this.offline);
    this.button.title = this.offline ? this.t('class.offline_title') : '';
  }

  /// Asks the server again (when the network comes back, or the student asks).
  async recheck() {
    const was = this.available;
    this.available = await classroomServer();
    this.showAvailability();
    if (!this.panel.hidden) this.render();
    if (was !== this.available) this.onChange?.();
  }

  /// Shows or hides the class box. It lies over the right of the page just under the toolbar (however many lines
  /// the toolbar wraps to), so the lesson, the editor and the arena keep their size and place; the student can go
  /// on working with it open (the PIN stays in view while they write it down).
  toggle(show = this.panel.hidden) {
    this.panel.hidden = !show;
    this.button.setAttribute('aria-expanded', String(show));
    if (show) {
      const toolbar = document.querySelector('.toolbar');
      this.panel.style.top = `${Math.round(toolbar?.getBoundingClientRect().bottom ?? 0)}px`;
      this.render();
      // The keyboard goes into the box: to the class code to type, else to its Close button (never to "Leave").
      (this.panel.querySelector('input') ?? this.panel.querySelector('.class-close'))?.focus();
    }
  }

  /// The box's heading with its Close button.
  heading(text) {
    const head = document.createElement('div');
    head.className = 'class-panel-head';
    const title = document.createElement('h2');
    title.textContent = text;
    const close = document.createElement('button');
    close.className = 'class-close';
    close.textContent = this.t('lessons.close_picker');
    close.addEventListener('click', () => {
      this.toggle(false);
      this.button.focus();
    });
    head.append(title, close);
    return head;
  }

  render() {
    const { t } = this;
    const session = this.session();
    this.panel.replaceChildren();
    const message = document.createElement('p');
    message.className = 'class-message';
    message.setAttribute('role', 'status');
    if (this.offline) {
      this.panel.append(this.heading(t('class.offline_title')));
      const text = document.createElement('p');
      text.textContent = t('class.offline', { nickname: session.nickname, class: session.className });
      const retry = document.createElement('button');
      retry.textContent = t('class.retry');
      retry.addEventListener('click', () => this.recheck());
      this.panel.append(text, retry, message);
      return;
    }
    if (!session) {
      this.panel.append(this.heading(t('class.join_title')));
      const form = document.createElement('form');
      form.className = 'class-form';
      form.innerHTML = `<label><span></span><input name="code" autocomplete="off" maxlength="12" required></label>
        <label><span></span><input name="nickname" autocomplete="nickname" maxlength="30" required></label>
        <label><span></span><input name="pin" inputmode="numeric" maxlength="6"></label>
        <button class="primary" type="submit"></button>`;
      const [code, nickname, pin] = form.querySelectorAll('label span');
      code.textContent = t('class.code');
      nickname.textContent = t('class.nickname');
      pin.textContent = t('class.pin_optional');
      form.querySelector('button').textContent = t('class.join');
      form.addEventListener('submit', async (e) => {
        e.preventDefault();
        const data = Object.fromEntries(new FormData(form));
        const classCode = data.code.trim().toUpperCase();
        try {
          const joined = data.pin.trim()
            ? await api('POST', `/api/classes/${encodeURIComponent(classCode)}/login`, { body: { nickname: data.nickname, pin: data.pin } })
            : await api('POST', `/api/classes/${encodeURIComponent(classCode)}/join`, { body: { nickname: data.nickname } });
          localStorage.setItem(SESSION_KEY, JSON.stringify({
            token: joined.token, code: joined.class.code, className: joined.class.name, nickname: joined.student.nickname, pin: joined.pin,
          }));
          this.render();
          this.onChange?.();
        } catch (err) {
          message.textContent = explainError(err, t);
        }
      });
      const teacher = document.createElement('p');
      teacher.innerHTML = '<a href="teacher.html"></a>';
      teacher.firstChild.textContent = t('class.teacher_link');
      this.panel.append(form, message, teacher);
      return;
    }
    const head = this.heading(t('class.joined_title', { class: session.className, nickname: session.nickname }));
    const pin = document.createElement('p');
    pin.textContent = t('class.your_pin', { pin: session.pin, code: session.code });
    const list = document.createElement('ol');
    list.className = 'class-submissions';
    const leave = document.createElement('button');
    leave.textContent = t('class.leave');
    leave.addEventListener('click', () => {
      localStorage.removeItem(SESSION_KEY);
      this.render();
      this.onChange?.();
    });
    this.panel.append(head, pin, list, message, leave);
    api('GET', '/api/submissions', { token: session.token }).then(({ submissions }) => {
      if (!submissions.length) list.replaceWith(Object.assign(document.createElement('p'), { textContent: t('class.none_yet') }));
      for (const s of submissions) {
        const li = document.createElement('li');
        li.textContent = `${s.lesson} — ${s.status === 'graded' ? t('class.graded', { score: s.grade.score }) : t('class.status_' + s.status)}`;
        list.append(li);
      }
    }).catch((err) => { message.textContent = explainError(err, t); });
  }

  /// The lesson packs the teacher published to the class (none without a class); remembered for the next visit.
  async classPacks() {
    const session = this.session();
    let packs = [];
    if (session && this.available) {
      try {
        ({ packs } = await api('GET', `/api/classes/${encodeURIComponent(session.code)}/packs`, { token: session.token }));
      } catch {
        return cachedClassPacks();
      }
    }
    localStorage.setItem(PACKS_KEY, JSON.stringify(packs));
    return packs;
  }

  /// Hands in `{ lesson, python, blocks, report, language }`; calls `progress(text)` while waiting; the graded submission
  /// (the class box, when open, lists it).
  async handIn(work, progress) {
    const session = this.session();
    if (!session) throw new Error(this.t('class.join_first'));
    let id;
    try {
      ({ id } = await api('POST', '/api/submissions', { token: session.token, body: work }));
    } catch (err) {
      // fetch() itself failed: no answer at all, so the network or the server is down (a refusal has a status).
      if (err instanceof TypeError) throw new Error(this.t('class.offline_hand_in'));
      throw err;
    }
    progress(this.t('class.handed_in'));
    const streamed = await this.awaitStreamed(id, session, progress);
    const submission = streamed ?? (await this.poll(id, session));
    if (!this.panel.hidden) this.render();
    return submission;
  }

  /// Waits for submission `id`'s grade on the server's event stream (one connection, however long the queue);
  /// tells `progress` how many hand-ins are ahead. `null` when the stream is not there or breaks off (then the
  /// page asks instead).
  awaitStreamed(id, session, progress) {
    if (typeof EventSource === 'undefined') return Promise.resolve(null);
    return new Promise((resolve) => {
      const url = `/api/submissions/${id}/events?access_token=${encodeURIComponent(session.token)}`;
      const stream = new EventSource(url);
      const finish = (value) => {
        stream.close();
        resolve(value);
      };
      stream.addEventListener('queued', (event) => {
        const { ahead } = JSON.parse(event.data);
        progress(ahead > 0 ? this.t('class.ahead', { ahead }) : this.t('class.handed_in'));
      });
      stream.addEventListener('done', (event) => finish(JSON.parse(event.data)));
      // A refusal, a restart or the stream's ten minutes: ask instead (the EventSource would retry by itself).
      stream.onerror = () => finish(null);
    });
  }

  /// Asks for submission `id` until it is graded: after 0.5 s, then less and less often (a class of 30 behind one
  /// school address shares the server's rate limit); a "too many" or "busy" answer only makes the page wait
  /// longer, it is not an error.
  async poll(id, session) {
    let delay = 500;
    for (;;) {
      await new Promise((resolve) => setTimeout(resolve, delay));
      let submission;
      try {
        submission = await api('GET', `/api/submissions/${id}`, { token: session.token });
      } catch (err) {
        if (err.status !== 429 && err.status !== 503) throw err;
        delay = Math.min(delay * 2, 10000);
        continue;
      }
      if (submission.status !== 'queued') return submission;
      delay = Math.min(Math.round(delay * 1.3), 4000);
    }
  }
}
