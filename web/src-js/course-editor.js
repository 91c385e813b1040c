// The Rescue Line course editor: a palette of the official tile pictures, a
// grid to lay them on (click to place, click again or right-click to turn),
// markers for the start, checkpoints, obstacles, speed bumps, ramps and the
// evacuation zone, a live check by the simulator itself (problems marked on
// their tiles, the path order numbered), saving and opening JSON, and "Try it"
// to drive the course in the simulator. Work is kept in the browser as it changes.

import { download } from './download.js';
import { el } from './dom.js';

const STORAGE_KEY = 'junior-arena:course-editor';
const MIN_COLUMNS = 3;
const MIN_ROWS = 3;
const MAX_CELLS = 20;
/// The evacuation zone the zone tool lays: 4 × 3 tiles (120 × 90 cm).
const ZONE = { columns: 4, rows: 3 };
const GROUPS = ['straight', 'curve', 'two_lines', 'gap', 'intersection', 'seesaw', 'exit', 'zone'];
/// Marker tools: what a click on a tile does besides placing one.
const TOOLS = ['rotate', 'erase', 'start', 'checkpoint', 'obstacle', 'speed_bump', 'ramp', 'zone', 'after_zone', 'green_point', 'red_point'];

const blankCourse = () => ({
  name: 'my-course',
  description: 'A Rescue Line course made in the course editor.',
  time_limit_secs: 480,
  start: [0, 0],
  tiles: [],
});

/// `course` as JSON text, as "Save" writes it and the simulator and the grader read it.
const courseText = (course) => {
  const copy = structuredClone(course);
  copy.tiles.sort((a, b) => a.at[1] - b.at[1] || a.at[0] - b.at[0]);
  if (!copy.tiles.some((tile) => tile.tile.startsWith('ev'))) {
    delete copy.victims;
    delete copy.after_zone;
  }
  return JSON.stringify(copy, null, 2);
};

/// The course the editor keeps in the browser, as JSON text, or null when it has none with a tile yet (the editor
/// need not be open: a course lesson hands it in).
export const savedCourseText = () => {
  try {
    const course = JSON.parse(localStorage.getItem(STORAGE_KEY))?.course;
    return course?.tiles?.length ? courseText(course) : null;
  } catch {
    return null;
  }
};


export class CourseEditor {
  /// `root`: the editor's element; `handle`: the wasm WebHandle; `t`: translate; `onTry(courseText)`: run it.
  constructor(root, { handle, t, onTry, onClose }) {
    Object.assign(this, { root, handle, t, onTry, onClose });
    this.palette = JSON.parse(handle.tilePalette());
    this.brush = { kind: 'tile', tile: 'tile-0', turns: 0 };
    this.undoStack = [];
    this.report = { problems: [], path: [], checkpoints: 0 };
    const saved = this.readSaved();
    this.course = saved?.course ?? blankCourse();
    this.size = saved?.size ?? { columns: 6, rows: 5 };
    this.fitSize();
    this.build();
    this.refresh();
  }

  readSaved() {
    try {
      return JSON.parse(localStorage.getItem(STORAGE_KEY));
    } catch {
      return null;
    }
  }

  /// The course as JSON text (what "Save" writes and the simulator reads).
  text() {
    return courseText(this.course);
  }

  /// Replaces the course (from a file or a built-in one), keeping the old one for undo.
  open(text) {
    const course = JSON.parse(text);
    this.remember();
    this.course = { ...blankCourse(), ...course };
    delete this.course.random;
    this.size = { columns: 0, rows: 0 };
    this.fitSize();
    this.changed();
  }

  fitSize() {
    for (const tile of this.course.tiles) {
      this.size.columns = Math.max(this.size.columns, tile.at[0] + 1);
      this.size.rows = Math.max(this.size.rows, tile.at[1] + 1);
    }
    this.size.columns = Math.min(MAX_CELLS, Math.max(MIN_COLUMNS, this.size.columns));
    this.size.rows = Math.min(MAX_CELLS, Math.max(MIN_ROWS, this.size.rows));
  }

  remember() {
    this.undoStack.push(JSON.stringify({ course: this.course, size: this.size }));
    if (this.undoStack.length > 100) this.undoStack.shift();
  }

  undo() {
    const last = this.undoStack.pop();
    if (!last) return;
    ({ course: this.course, size: this.size } = JSON.parse(last));
    this.changed(false);
  }

  changed(save = true) {
    if (save) localStorage.setItem(STORAGE_KEY, JSON.stringify({ course: this.course, size: this.size }));
    this.refresh();
  }

  tileAt(column, row) {
    return this.course.tiles.find((tile) => tile.at[0] === column && tile.at[1] === row);
  }

  removeTile(column, row) {
    this.course.tiles = this.course.tiles.filter((tile) => !(tile.at[0] === column && tile.at[1] === row));
  }

  /// What a click (or a drag over) a cell does with the chosen brush.
  apply(column, row, { dragging = false } = {}) {
    const tile = this.tileAt(column, row);
    const brush = this.brush;
    if (dragging && !(brush.kind === 'tile' || brush.tool === 'erase')) return;
    this.remember();
    if (brush.kind === 'tile') {
      if (tile && tile.tile === brush.tile && !dragging) tile.turns = ((tile.turns ?? 0) + 1) % 4;
      else if (!tile || tile.tile !== brush.tile) {
        this.removeTile(column, row);
        this.course.tiles.push(Object.assign({ at: [column, row], tile: brush.tile }, brush.turns ? { turns: brush.turns } : {}));
      }
    } else {
      this.applyTool(brush.tool, column, row, tile);
    }
    this.changed();
  }

  applyTool(tool, column, row, tile) {
    const toggle = (key) => { if (tile) { if (tile[key]) delete tile[key]; else tile[key] = true; } };
    const cycle = (key) => { if (tile) { const n = ((tile[key] ?? 0) + 1) % 3; if (n) tile[key] = n; else delete tile[key]; } };
    switch (tool) {
      case 'rotate': if (tile) tile.turns = ((tile.turns ?? 0) + 1) % 4; break;
      case 'erase': this.removeTile(column, row); break;
      case 'start': this.course.start = [column, row]; break;
      case 'checkpoint': toggle('checkpoint'); break;
      case 'ramp': // none → up → down → none
        if (!tile) break;
        if (!tile.ramp) tile.ramp = true;
        else if (!tile.ramp_down) tile.ramp_down = true;
        else { delete tile.ramp; delete tile.ramp_down; delete tile.ramp_slope_deg; }
        break;
      case 'obstacle': cycle('obstacles'); break;
      case 'speed_bump': cycle('speed_bumps'); break;
      case 'after_zone': this.course.after_zone = [column, row]; break;
      case 'green_point': case 'red_point': {
        if (!tile) break;
        const point = tool === 'green_point' ? 'green' : 'red';
        for (const other of this.course.tiles) if (other.evacuation_point === point) delete other.evacuation_point;
        tile.evacuation_point = point;
        break;
      }
      case 'zone': this.layZone(column, row); break;
      default: break;
    }
  }

  /// Lays a walled 4 × 3 evacuation zone with its top-left corner at the cell.
  layZone(column, row) {
    const { columns, rows } = ZONE;
    this.size.columns = Math.min(MAX_CELLS, Math.max(this.size.columns, column + columns));
    this.size.rows = Math.min(MAX_CELLS, Math.max(this.size.rows, row + rows));
    for (let dy = 0; dy < rows; dy++) {
      for (let dx = 0; dx < columns; dx++) {
        const [top, bottom, left, right] = [dy === 0, dy === rows - 1, dx === 0, dx === columns - 1];
        // ev3 (unturned) is the top-right corner, ev2 (unturned) the top edge; turns go clockwise.
        let tile = 'ev1';
        let turns = 0;
        if ((top || bottom) && (left || right)) {
          tile = 'ev3';
          turns = top ? (right ? 0 : 3) : (right ? 1 : 2);
        } else if (top || bottom || left || right) {
          tile = 'ev2';
          turns = top ? 0 : right ? 1 : bottom ? 2 : 3;
        }
        this.removeTile(column + dx, row + dy);
        this.course.tiles.push(Object.assign({ at: [column + dx, row + dy], tile }, turns ? { turns } : {}));
      }
    }
    this.course.victims ??= { live: 2, dead: 1 };
  }

  resize(dColumns, dRows) {
    const columns = Math.min(MAX_CELLS, Math.max(MIN_COLUMNS, this.size.columns + dColumns));
    const rows = Math.min(MAX_CELLS, Math.max(MIN_ROWS, this.size.rows + dRows));
    if (this.course.tiles.some((tile) => tile.at[0] >= columns || tile.at[1] >= rows)) {
      this.status.textContent = this.t('course_editor.resize_blocked');
      return;
    }
    this.remember();
    this.size = { columns, rows };
    this.changed();
  }

  // ----- the page -----

  build() {
    const t = this.t;
    const button = (key, onclick, extra = {}) => el('button', { type: 'button', 'data-i18n': key, onclick, ...extra }, t(key));
    const builtins = el('select', { id: 'course-builtin', 'aria-label': t('course_editor.open_builtin') },
      new Option(t('course_editor.open_builtin'), ''));
    for (const name of this.handle.builtinCourseNames()) {
      builtins.append(new Option(name, name));
    }
    builtins.addEventListener('change', () => {
      if (builtins.value) this.open(this.handle.builtinCourse(builtins.value));
      builtins.value = '';
    });
    const fileInput = el('input', { type: 'file', id: 'course-file', accept: '.json,application/json' });
    fileInput.addEventListener('change', async () => {
      const file = fileInput.files[0];
      fileInput.value = '';
      if (!file) return;
      try {
        this.open(this.handle.importCourse(file.name, await file.text()));
      } catch (err) {
        this.status.textContent = String(err.message ?? err);
      }
    });
    this.nameInput = el('input', { id: 'course-name', size: 18, 'aria-label': t('course_editor.name') });
    this.nameInput.addEventListener('change', () => { this.remember(); this.course.name = this.nameInput.value.trim() || 'my-course'; this.changed(); });
    this.timeInput = el('input', { id: 'course-time', type: 'number', min: 30, max: 3600, step: 30, 'aria-label': t('course_editor.time_limit') });
    this.timeInput.addEventListener('change', () => { this.remember(); this.course.time_limit_secs = Number(this.timeInput.value) || 480; this.changed(); });
    const bar = el('div', { class: 'course-bar' },
      el('label', {}, el('span', { 'data-i18n': 'course_editor.name' }, t('course_editor.name')), this.nameInput),
      el('label', {}, el('span', { 'data-i18n': 'course_editor.time_limit' }, t('course_editor.time_limit')), this.timeInput),
      button('course_editor.new', () => { this.remember(); this.course = blankCourse(); this.size = { columns: 6, rows: 5 }; this.changed(); }, { id: 'course-new' }),
      builtins,
      el('label', { class: 'file-button' }, el('span', { 'data-i18n': 'course_editor.open' }, t('course_editor.open')), fileInput),
      button('course_editor.save', () => this.save(), { id: 'course-save' }),
      button('course_editor.undo', () => this.undo(), { id: 'course-undo', title: 'Ctrl+Z' }),
      el('span', { class: 'spacer' }),
      button('course_editor.try', () => this.tryIt(), { id: 'course-try', class: 'primary' }),
      button('course_editor.close', () => this.onClose(), { id: 'course-close' }),
    );
    this.paletteBox = el('div', { class: 'course-palette', role: 'group', 'aria-label': t('course_editor.palette') });
    this.buildPalette();
    this.grid = el('div', { class: 'course-grid', id: 'course-grid', role: 'grid' });
    this.grid.addEventListener('contextmenu', (e) => e.preventDefault());
    const sizeButtons = el('div', { class: 'course-size' },
      el('span', { 'data-i18n': 'course_editor.size' }, t('course_editor.size')),
      button('course_editor.add_column', () => this.resize(1, 0), { id: 'course-add-column' }),
      button('course_editor.remove_column', () => this.resize(-1, 0)),
      button('course_editor.add_row', () => this.resize(0, 1), { id: 'course-add-row' }),
      button('course_editor.remove_row', () => this.resize(0, -1)));
    this.status = el('p', { class: 'course-status', id: 'course-status', role: 'status', 'aria-live': 'polite' });
    this.problemList = el('ul', { class: 'course-problems', id: 'course-problems' });
    this.victimsBox = el('div', { class: 'course-victims' });
    this.root.replaceChildren(
      bar,
      el('div', { class: 'course-body' },
        this.paletteBox,
        el('div', { class: 'course-main' },
          el('p', { class: 'course-hint', 'data-i18n': 'course_editor.hint' }, t('course_editor.hint')),
          this.grid, sizeButtons, this.victimsBox),
        el('div', { class: 'course-report' },
          el('strong', { 'data-i18n': 'course_editor.check' }, t('course_editor.check')), this.status, this.problemList)),
    );
    this.root.addEventListener('keydown', (e) => {
      if ((e.ctrlKey || e.metaKey) && e.key === 'z') { e.preventDefault(); this.undo(); }
      else if ((e.key === 'r' || e.key === 'R') && e.target.tagName !== 'INPUT') { this.turnBrush(); }
    });
    window.addEventListener('mouseup', () => { this.painting = false; });
  }

  buildPalette() {
    const t = this.t;
    const box = this.paletteBox;
    box.replaceChildren();
    const tools = el('div', { class: 'palette-tools' });
    for (const tool of TOOLS) {
      tools.append(el('button', {
        type: 'button', class: 'tool', 'data-tool': tool, 'data-i18n': `course_editor.tool.${tool}`,
        title: t(`course_editor.tool_help.${tool}`), onclick: () => this.choose({ kind: 'tool', tool }),
      }, t(`course_editor.tool.${tool}`)));
    }
    box.append(el('h3', { 'data-i18n': 'course_editor.tools' }, t('course_editor.tools')), tools);
    this.brushTurn = el('button', { type: 'button', id: 'course-turn-brush', title: 'R', onclick: () => this.turnBrush() }, '');
    box.append(el('h3', { 'data-i18n': 'course_editor.tiles' }, t('course_editor.tiles')), this.brushTurn);
    for (const group of GROUPS) {
      const tiles = this.palette.filter((p) => p.group === group && !(group === 'zone' && p.tile !== 'ev1'));
      if (!tiles.length) continue;
      const row = el('div', { class: 'palette-tiles' });
      for (const p of tiles) {
        const img = el('img', { src: `tiles/${p.tile}.png`, alt: p.tile, draggable: 'false' });
        row.append(el('button', {
          type: 'button', class: 'palette-tile', 'data-tile': p.tile, title: p.tile, 'aria-pressed': 'false',
          onclick: () => this.choose({ kind: 'tile', tile: p.tile, turns: this.brush.turns ?? 0 }),
        }, img));
      }
      box.append(el('h4', { 'data-i18n': `course_editor.group.${group}` }, t(`course_editor.group.${group}`)), row);
    }
  }

  choose(brush) {
    this.brush = { turns: 0, ...brush };
    this.refreshPalette();
  }

  turnBrush() {
    if (this.brush.kind !== 'tile') return;
    this.brush.turns = ((this.brush.turns ?? 0) + 1) % 4;
    this.refreshPalette();
  }

  refreshPalette() {
    for (const b of this.paletteBox.querySelectorAll('.palette-tile')) {
      const on = this.brush.kind === 'tile' && b.dataset.tile === this.brush.tile;
      b.setAttribute('aria-pressed', String(on));
      b.firstChild.style.transform = on ? `rotate(${90 * this.brush.turns}deg)` : '';
    }
    for (const b of this.paletteBox.querySelectorAll('.tool')) {
      b.setAttribute('aria-pressed', String(this.brush.kind === 'tool' && b.dataset.tool === this.brush.tool));
    }
    this.brushTurn.textContent = this.t('course_editor.turn_brush', { degrees: 90 * (this.brush.turns ?? 0) });
    this.brushTurn.disabled = this.brush.kind !== 'tile';
  }

  /// Redraws the grid and asks the simulator to check the course.
  refresh() {
    this.report = JSON.parse(this.handle.checkCourse(this.text()));
    this.nameInput.value = this.course.name;
    this.timeInput.value = this.course.time_limit_secs ?? 480;
    this.drawGrid();
    this.drawReport();
    this.drawVictims();
    this.refreshPalette();
  }

  drawGrid() {
    const { columns, rows } = this.size;
    this.grid.style.gridTemplateColumns = `repeat(${columns}, var(--cell))`;
    const order = new Map();
    this.report.path.forEach(([c, r], i) => {
      const key = `${c},${r}`;
      order.set(key, [...(order.get(key) ?? []), i + 1]);
    });
    const bad = new Set(this.report.problems.filter((p) => p.at).map((p) => `${p.at[0]},${p.at[1]}`));
    const gridRows = [];
    for (let row = 0; row < rows; row++) {
      const cells = [];
      for (let column = 0; column < columns; column++) {
        const tile = this.tileAt(column, row);
        const key = `${column},${row}`;
        const cell = el('div', {
          class: 'course-cell' + (bad.has(key) ? ' bad' : '') + (tile ? '' : ' empty'),
          role: 'gridcell', 'data-at': key, tabindex: '-1',
        });
        if (tile) {
          cell.append(el('img', { src: `tiles/${tile.tile}.png`, alt: '', draggable: 'false', style: `transform: rotate(${90 * (tile.turns ?? 0)}deg)` }));
        }
        const marks = [];
        if (this.course.start[0] === column && this.course.start[1] === row) marks.push(['start', this.t('course_editor.mark.start')]);
        if (tile?.checkpoint) marks.push(['checkpoint', '⚑']);
        if (tile?.obstacles) marks.push(['obstacle', `▇${tile.obstacles > 1 ? '×' + tile.obstacles : ''}`]);
        if (tile?.speed_bumps) marks.push(['bump', `≋${tile.speed_bumps > 1 ? '×' + tile.speed_bumps : ''}`]);
        if (tile?.ramp) marks.push(['ramp', tile.ramp_down ? '↘' : '↗']);
        if (tile?.evacuation_point) marks.push([tile.evacuation_point, '◣']);
        if (this.course.after_zone && this.course.after_zone[0] === column && this.course.after_zone[1] === row) marks.push(['after', '↪']);
        if (marks.length) cell.append(el('div', { class: 'marks' }, ...marks.map(([cls, text]) => el('span', { class: 'mark ' + cls }, text))));
        if (order.has(key)) cell.append(el('span', { class: 'order' }, order.get(key).join(',')));
        // What a screen reader says: where, which tile, and every mark drawn on it (the visible text included).
        const said = [`(${column}, ${row})`, tile ? tile.tile : this.t('course_editor.empty'), ...marks.map(([, text]) => text)];
        if (order.has(key)) said.push(order.get(key).join(','));
        if (bad.has(key)) said.push(this.t('course_editor.problem_here'));
        cell.setAttribute('aria-label', said.join(' '));
        cell.addEventListener('mousedown', (e) => {
          e.preventDefault();
          if (e.button === 2) {
            if (tile) { this.remember(); tile.turns = ((tile.turns ?? 0) + 1) % 4; this.changed(); }
            return;
          }
          this.painting = true;
          this.apply(column, row);
        });
        cell.addEventListener('mouseenter', () => { if (this.painting) this.apply(column, row, { dragging: true }); });
        cells.push(cell);
      }
      gridRows.push(el('div', { class: 'course-row', role: 'row' }, ...cells));
    }
    this.grid.replaceChildren(...gridRows);
  }

  drawReport() {
    const { problems, path, checkpoints } = this.report;
    this.problemList.replaceChildren();
    if (!this.course.tiles.length) {
      this.status.textContent = this.t('course_editor.empty_course');
      this.status.className = 'course-status';
      return;
    }
    if (!problems.length) {
      this.status.textContent = this.t('course_editor.fine', { tiles: path.length, checkpoints });
      this.status.className = 'course-status fine';
      return;
    }
    this.status.textContent = this.t('course_editor.problems', { count: problems.length });
    this.status.className = 'course-status bad';
    for (const problem of problems) {
      const where = problem.at ? `(${problem.at[0]}, ${problem.at[1]}) ` : '';
      const item = el('li', {}, el('strong', {}, where), problem.message);
      if (problem.at) {
        item.addEventListener('mouseenter', () => this.grid.querySelector(`[data-at="${problem.at[0]},${problem.at[1]}"]`)?.classList.add('flash'));
        item.addEventListener('mouseleave', () => this.grid.querySelector('.flash')?.classList.remove('flash'));
      }
      this.problemList.append(item);
    }
  }

  drawVictims() {
    const hasZone = this.course.tiles.some((tile) => tile.tile.startsWith('ev'));
    this.victimsBox.replaceChildren();
    if (!hasZone) return;
    const victims = this.course.victims ?? { live: 2, dead: 1 };
    const input = (key) => {
      const box = el('input', { type: 'number', min: 0, max: 6, value: victims[key], id: `course-victims-${key}` });
      box.addEventListener('change', () => {
        this.remember();
        this.course.victims = { ...victims, [key]: Math.max(0, Math.min(6, Number(box.value) || 0)) };
        this.changed();
      });
      return el('label', {}, el('span', {}, this.t(`course_editor.victims_${key}`)), box);
    };
    this.victimsBox.append(input('live'), input('dead'));
  }

  save() {
    download(`${this.course.name || 'my-course'}.json`, this.text(), 'application/json');
  }

  tryIt() {
    if (this.report.problems.length) {
      this.status.textContent = this.t('course_editor.fix_first', { count: this.report.problems.length });
      return;
    }
    this.onTry(this.text());
  }

  /// For tests and automation: the course as an object.
  get value() {
    return JSON.parse(this.text());
  }
}
