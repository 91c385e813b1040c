// The kit builder: start from a kit, change its size, mass, wheels, motors and sensors, drag each sensor where
// it sits on a top view (or move it with the arrow keys), and see every soccer league's inspection pass or fail
// as you go — checked by the simulator itself (`checkKit`). Save writes the kit JSON that `arena kits FILE`,
// `arena run --kit SLOT=FILE` and lessons read; "Use in this run" puts it on the editor's robot. Work is kept in
// the browser as it changes.

import { download } from './download.js';
import { el } from './dom.js';

const STORAGE_KEY = 'junior-arena:kit-builder';
const SVG = 'http://www.w3.org/2000/svg';
/// A sensor's settings besides where it sits, with the values a new one gets.
const SENSOR_KINDS = {
  floor: { spot_radius_cm: 0.6 },
  distance: { angle_deg: 0, range_cm: 200 },
  touch: { angle_deg: 0, reach_cm: 0.8 },
  ir_seeker: { range_cm: 300 },
  light_seeker: { range_cm: 300 },
  camera: { angle_deg: 0, fov_deg: 60, range_cm: 250 },
  compass: {},
  gyro: {},
  tilt: {},
  gps: {},
};
/// Sensors that sit somewhere (the others are inside the robot, at its centre).
const PLACED = new Set(['floor', 'distance', 'touch', 'ir_seeker', 'light_seeker', 'camera']);
const SENSOR_COLOURS = { floor: '#8250df', distance: '#0969da', touch: '#bc4c00', ir_seeker: '#cf222e', light_seeker: '#9a6700', camera: '#1a7f37' };
/// Arrow keys move a sensor this far (with Shift, five times as far), in cm.
const KEY_STEP_CM = 0.5;

const round1 = (value) => Math.round(value * 10) / 10;
const clamp = (value, low, high) => Math.min(high, Math.max(low, value));

/// How far the chassis reaches forward (for placing new sensors at the front).
const frontOf = (body) => (body.shape === 'circle' ? body.diameter_cm / 2 : body.length_cm / 2);

export class KitBuilder {
  /// `root`: the builder's element; `handle`: the wasm WebHandle; `t`: translate; `slot()`: the editor's robot;
  /// `onUse(kitText)`: put the kit on that robot (returns an error message or null); `onBack()`: give it the
  /// scenario's kit again; `onClose()`.
  constructor(root, { handle, t, slot, onUse, onBack, onClose }) {
    Object.assign(this, { root, handle, t, slot, onUse, onBack, onClose });
    this.builtins = JSON.parse(handle.builtinKits());
    this.undoStack = [];
    this.kit = this.readSaved() ?? structuredClone(this.builtins.find((k) => k.name === 'omni-soccer') ?? this.builtins[0]);
    this.report = null;
    this.build();
    this.refresh();
  }

  readSaved() {
    try {
      const kit = JSON.parse(localStorage.getItem(STORAGE_KEY));
      return kit && typeof kit === 'object' && kit.body && kit.drive ? kit : null;
    } catch {
      return null;
    }
  }

  /// The kit as JSON text (what Save writes and the simulator reads).
  text() {
    return JSON.stringify(this.kit, null, 2);
  }

  remember() {
    this.undoStack.push(JSON.stringify(this.kit));
    if (this.undoStack.length > 100) this.undoStack.shift();
  }

  undo() {
    const last = this.undoStack.pop();
    if (!last) return;
    this.kit = JSON.parse(last);
    this.changed();
  }

  /// A change was made: keep it in the browser, check it and draw it again.
  changed() {
    localStorage.setItem(STORAGE_KEY, JSON.stringify(this.kit));
    this.refresh();
  }

  /// Starts over from another kit, keeping the old one for undo.
  open(kit) {
    this.remember();
    this.kit = structuredClone(kit);
    this.changed();
  }

  /// Opens a kit file; one whose shape is wrong is not opened (the kit being built stays) and the message says why.
  openText(text) {
    let kit;
    try {
      kit = JSON.parse(text);
    } catch (err) {
      this.say(this.t('kit.not_json', { error: err.message }), 'bad');
      return;
    }
    const report = JSON.parse(this.handle.checkKit(text));
    if (!report.parsed || !kit || typeof kit !== 'object') {
      this.say(this.t('kit.not_a_kit', { error: report.problems.map((p) => `${p.path}: ${p.message}`).join('; ') }), 'bad');
      return;
    }
    this.open(kit);
  }

  say(message, kind = '') {
    this.status.textContent = message;
    this.status.className = `kit-status ${kind}`;
  }

  // ----- the page -----

  build() {
    const t = this.t;
    const button = (key, onclick, extra = {}) => el('button', { type: 'button', 'data-i18n': key, onclick, ...extra }, t(key));
    const start = el('select', { id: 'kit-start', 'aria-label': t('kit.start_from') }, new Option(t('kit.start_from'), ''));
    start.append(new Option(t('kit.this_robot'), ':robot'));
    for (const kit of this.builtins) start.append(new Option(kit.name, kit.name));
    start.addEventListener('change', () => {
      const choice = start.value;
      start.value = '';
      if (choice === ':robot') this.open(JSON.parse(this.handle.kitOf(this.slot())));
      else if (choice) this.open(this.builtins.find((k) => k.name === choice));
    });
    const fileInput = el('input', { type: 'file', id: 'kit-file', accept: '.json,application/json' });
    fileInput.addEventListener('change', async () => {
      const file = fileInput.files[0];
      fileInput.value = '';
      if (file) this.openText(await file.text());
    });
    const bar = el('div', { class: 'course-bar kit-bar' },
      start,
      el('label', { class: 'file-button' }, el('span', { 'data-i18n': 'kit.open' }, t('kit.open')), fileInput),
      button('kit.save', () => this.save(), { id: 'kit-save' }),
      button('kit.undo', () => this.undo(), { id: 'kit-undo', title: 'Ctrl+Z' }),
      el('span', { class: 'spacer' }),
      button('kit.back', () => { this.onBack(); this.say(this.t('kit.back_done', { slot: this.slot() }), 'fine'); }, { id: 'kit-back' }),
      button('kit.use', () => this.use(), { id: 'kit-use', class: 'primary' }),
      button('kit.close', () => this.onClose(), { id: 'kit-close' }),
    );
    this.view = document.createElementNS(SVG, 'svg');
    this.view.setAttribute('class', 'kit-view');
    this.view.setAttribute('role', 'group');
    this.view.setAttribute('aria-label', t('kit.top_view'));
    this.form = el('div', { class: 'kit-form' });
    this.status = el('p', { class: 'kit-status', id: 'kit-status', role: 'status', 'aria-live': 'polite' });
    this.inspection = el('div', { class: 'kit-inspection', id: 'kit-inspection' });
    this.problemList = el('ul', { class: 'kit-problems', id: 'kit-problems' });
    this.root.replaceChildren(bar, el('div', { class: 'kit-body' },
      el('div', { class: 'kit-main' }, el('p', { class: 'course-hint', 'data-i18n': 'kit.hint' }, t('kit.hint')), this.view),
      this.form,
      el('div', { class: 'kit-report' },
        el('h3', { 'data-i18n': 'kit.inspection' }, t('kit.inspection')), this.status, this.inspection, this.problemList)));
    this.root.addEventListener('keydown', (event) => {
      if ((event.ctrlKey || event.metaKey) && event.key === 'z' && !event.target.matches('input, select')) {
        event.preventDefault();
        this.undo();
      } else if (event.key === 'Escape') {
        this.onClose();
      }
    });
  }

  save() {
    download(`${(this.kit.name || 'my-kit').replace(/[^\w.-]+/g, '-')}.json`, this.text() + '\n', 'application/json');
    this.say(this.t('kit.saved'), 'fine');
  }

  use() {
    if (this.report?.problems.length) {
      this.say(this.t('kit.fix_first', { count: this.report.problems.length }), 'bad');
      return;
    }
    const error = this.onUse(this.text());
    if (error) this.say(this.t('kit.refused', { error }), 'bad');
    else this.say(this.t('kit.in_use', { slot: this.slot() }), 'fine');
  }

  /// Checks the kit with the simulator and draws everything again.
  refresh() {
    this.report = JSON.parse(this.handle.checkKit(JSON.stringify(this.kit)));
    this.renderForm();
    this.renderView();
    this.renderReport();
  }

  // ----- the form -----

  /// A number field bound to `object[key]`; a field that is not a number is marked and changes nothing.
  number(object, key, { label, min, max, step = 0.1, id }) {
    const input = el('input', { type: 'number', min, max, step, id, value: object[key] ?? '' });
    input.addEventListener('change', () => {
      const value = Number(input.value);
      if (input.value.trim() === '' || !Number.isFinite(value)) {
        input.setAttribute('aria-invalid', 'true');
        this.say(this.t('kit.not_a_number', { field: label }), 'bad');
        return;
      }
      this.remember();
      object[key] = value;
      this.changed();
    });
    return el('label', {}, el('span', {}, label), input);
  }

  text_field(object, key, label, id) {
    const input = el('input', { id, value: object[key] ?? '', size: 24 });
    input.addEventListener('change', () => { this.remember(); object[key] = input.value; this.changed(); });
    return el('label', { class: 'wide' }, el('span', {}, label), input);
  }

  choice(value, options, label, id, onchange) {
    const select = el('select', { id });
    for (const [key, text] of options) select.append(new Option(text, key));
    select.value = value;
    select.addEventListener('change', () => { this.remember(); onchange(select.value); this.changed(); });
    return el('label', {}, el('span', {}, label), select);
  }

  check(on, label, id, onchange) {
    const input = el('input', { type: 'checkbox', id });
    input.checked = on;
    input.addEventListener('change', () => { this.remember(); onchange(input.checked); this.changed(); });
    return el('label', { class: 'check' }, input, ` ${label}`);
  }

  renderForm() {
    const t = this.t;
    const kit = this.kit;
    const focused = document.activeElement?.id;
    const fieldset = (key, ...rows) => el('fieldset', {}, el('legend', {}, t(key)), ...rows);
    const body = kit.body;
    const bodyRows = body.shape === 'circle'
      ? [this.number(body, 'diameter_cm', { label: t('kit.diameter'), min: 2, max: 100, id: 'kit-diameter' })]
      : [this.number(body, 'length_cm', { label: t('kit.length'), min: 2, max: 100, id: 'kit-length' }),
        this.number(body, 'width_cm', { label: t('kit.width'), min: 2, max: 100, id: 'kit-width' })];
    const drive = kit.drive;
    const driveRows = drive.kind === 'omni'
      ? [this.wheelCount(drive),
        this.number(drive, 'base_radius_cm', { label: t('kit.base_radius'), min: 1, max: 50, id: 'kit-base-radius' })]
      : [this.number(drive, 'track_width_cm', { label: t('kit.track_width'), min: 1, max: 100, id: 'kit-track' })];
    const sensors = kit.sensors ?? (kit.sensors = []);
    const sensorRows = sensors.map((sensor, i) => this.sensorRow(sensor, i));
    const add = el('select', { id: 'kit-add-sensor', 'aria-label': t('kit.add_sensor') }, new Option(t('kit.add_sensor'), ''));
    for (const kind of Object.keys(SENSOR_KINDS)) add.append(new Option(t(`kit.sensor.${kind}`), kind));
    add.addEventListener('change', () => {
      if (!add.value) return;
      this.remember();
      const placed = PLACED.has(add.value) ? { x_cm: round1(frontOf(kit.body) * 0.8), y_cm: 0 } : {};
      sensors.push({ kind: add.value, ...placed, ...SENSOR_KINDS[add.value] });
      this.changed();
    });
    this.form.replaceChildren(
      fieldset('kit.about', this.text_field(kit, 'name', t('kit.name'), 'kit-name'), this.text_field(kit, 'description', t('kit.description'), 'kit-description')),
      fieldset('kit.body',
        this.choice(body.shape, [['circle', t('kit.shape.circle')], ['box', t('kit.shape.box')]], t('kit.shape'), 'kit-shape', (shape) => {
          const size = body.shape === 'circle' ? body.diameter_cm : Math.max(body.length_cm, body.width_cm);
          kit.body = shape === 'circle' ? { shape, diameter_cm: size } : { shape, length_cm: size, width_cm: size };
        }),
        ...bodyRows,
        this.number(kit, 'mass_g', { label: t('kit.mass'), min: 10, max: 20000, step: 10, id: 'kit-mass' }),
        this.number(kit, 'traction', { label: t('kit.traction'), min: 0.05, max: 2, step: 0.05, id: 'kit-traction' })),
      fieldset('kit.drive',
        this.choice(drive.kind, [['differential', t('kit.drive.differential')], ['omni', t('kit.drive.omni')]], t('kit.drive_kind'), 'kit-drive', (kind) => {
          const motor = { max_wheel_speed_cm_per_s: drive.max_wheel_speed_cm_per_s, max_wheel_accel_cm_per_s2: drive.max_wheel_accel_cm_per_s2 };
          const reach = frontOf(kit.body) * 0.8;
          kit.drive = kind === 'omni'
            ? { kind, wheel_angles_deg: [45, 135, 225, 315], base_radius_cm: round1(reach), wheel_diameter_cm: drive.wheel_diameter_cm, ...motor }
            : { kind, track_width_cm: round1(reach * 2), wheel_diameter_cm: drive.wheel_diameter_cm, ...motor };
        }),
        ...driveRows,
        this.number(drive, 'wheel_diameter_cm', { label: t('kit.wheel_diameter'), min: 0.5, max: 30, id: 'kit-wheel-diameter' }),
        this.number(drive, 'max_wheel_speed_cm_per_s', { label: t('kit.top_speed'), min: 1, max: 1000, step: 1, id: 'kit-speed' }),
        this.number(drive, 'max_wheel_accel_cm_per_s2', { label: t('kit.acceleration'), min: 1, max: 20000, step: 10, id: 'kit-accel' })),
      fieldset('kit.kicker',
        this.check(Boolean(kit.kicker), t('kit.has_kicker'), 'kit-has-kicker', (on) => {
          kit.kicker = on ? { ball_speed_cm_per_s: 250, reach_cm: 2, reload_ms: 1000 } : null;
        }),
        ...(kit.kicker ? [
          this.number(kit.kicker, 'ball_speed_cm_per_s', { label: t('kit.kick_speed'), min: 1, max: 1000, step: 10, id: 'kit-kick-speed' }),
          this.number(kit.kicker, 'reach_cm', { label: t('kit.reach'), min: 0, max: 20, id: 'kit-kick-reach' }),
        ] : [])),
      fieldset('kit.sensors', ...sensorRows, add),
    );
    if (focused) document.getElementById(focused)?.focus();
  }

  /// How many omni wheels: evenly round, the first at the front left (as the built-in omni kits have them).
  wheelCount(drive) {
    const input = el('input', { type: 'number', min: 3, max: 8, step: 1, id: 'kit-wheels', value: drive.wheel_angles_deg?.length ?? 4 });
    input.addEventListener('change', () => {
      const n = Number(input.value);
      if (!Number.isInteger(n) || n < 3 || n > 8) {
        input.setAttribute('aria-invalid', 'true');
        this.say(this.t('kit.wheel_count'), 'bad');
        return;
      }
      this.remember();
      drive.wheel_angles_deg = Array.from({ length: n }, (_, i) => round1(180 / n + (360 * i) / n));
      this.changed();
    });
    return el('label', {}, el('span', {}, this.t('kit.wheels')), input);
  }

  sensorRow(sensor, i) {
    const t = this.t;
    const id = (what) => `kit-sensor-${i}-${what}`;
    const fields = [];
    if (PLACED.has(sensor.kind)) {
      fields.push(this.number(sensor, 'x_cm', { label: t('kit.forward'), min: -60, max: 60, id: id('x') }),
        this.number(sensor, 'y_cm', { label: t('kit.left'), min: -60, max: 60, id: id('y') }));
    }
    for (const key of Object.keys(SENSOR_KINDS[sensor.kind] ?? {})) {
      fields.push(this.number(sensor, key, { label: t(`kit.field.${key}`), min: key === 'angle_deg' ? -360 : 0, max: key === 'angle_deg' ? 360 : 2000, step: key === 'angle_deg' ? 5 : 0.1, id: id(key) }));
    }
    const remove = el('button', { type: 'button', class: 'kit-remove', id: id('remove'), 'aria-label': t('kit.remove', { sensor: this.sensorName(i) }), onclick: () => {
      this.remember();
      this.kit.sensors.splice(i, 1);
      this.changed();
    } }, '✕');
    return el('div', { class: 'kit-sensor' }, el('strong', {}, this.sensorName(i)), ...fields, remove);
  }

  /// "floor sensor 1": the kind, numbered per kind as the robot API numbers them (`light(1)`).
  sensorName(i) {
    const kind = this.kit.sensors[i].kind;
    const number = this.kit.sensors.slice(0, i).filter((s) => s.kind === kind).length;
    return `${this.t(`kit.sensor.${kind}`)} ${number}`;
  }

  // ----- the top view -----

  renderView() {
    const kit = this.kit;
    const svg = this.view;
    const footprint = this.report?.footprint;
    const reach = Math.max(14, (footprint?.diameter_cm ?? 20) / 2 + Math.hypot(...(footprint?.centre_cm ?? [0, 0])) + 3);
    // Robot frame → picture: forward is up, left is left.
    svg.setAttribute('viewBox', `${-reach} ${-reach} ${2 * reach} ${2 * reach}`);
    const node = (tag, attrs) => {
      const n = document.createElementNS(SVG, tag);
      for (const [k, v] of Object.entries(attrs)) n.setAttribute(k, v);
      return n;
    };
    const children = [];
    for (let cm = -Math.floor(reach); cm <= reach; cm += 1) {
      const major = cm % 5 === 0;
      const attrs = { class: major ? 'grid major' : 'grid', 'stroke-width': major ? 0.06 : 0.03 };
      children.push(node('line', { ...attrs, x1: cm, y1: -reach, x2: cm, y2: reach }), node('line', { ...attrs, x1: -reach, y1: cm, x2: reach, y2: cm }));
    }
    const body = kit.body;
    children.push(body.shape === 'circle'
      ? node('circle', { class: 'chassis', cx: 0, cy: 0, r: body.diameter_cm / 2 })
      : node('rect', { class: 'chassis', x: -body.width_cm / 2, y: -body.length_cm / 2, width: body.width_cm, height: body.length_cm, rx: 0.5 }));
    for (const wheel of this.wheels()) children.push(wheel(node));
    if (kit.kicker) {
      const front = frontOf(body);
      children.push(node('rect', { class: 'kicker', x: -3, y: -front - Math.max(0.4, kit.kicker.reach_cm), width: 6, height: Math.max(0.4, kit.kicker.reach_cm) }));
    }
    children.push(node('path', { class: 'front-arrow', d: 'M 0 -3 L 1.2 -0.8 L -1.2 -0.8 Z' }));
    // The footprint and the chosen league's cylinder, on the same centre.
    if (footprint) {
      const [fx, fy] = footprint.centre_cm;
      children.push(node('circle', { class: 'footprint', cx: -fy, cy: -fx, r: footprint.diameter_cm / 2 }));
      const league = this.report.leagues.find((l) => l.rules === this.shownLeague()) ?? this.report.leagues[0];
      const size = league?.checks.find((c) => c.measure === 'diameter');
      if (size) {
        children.push(node('circle', { class: size.passes ? 'limit pass' : 'limit fail', cx: -fy, cy: -fx, r: size.limit / 2 }));
      }
    }
    (kit.sensors ?? []).forEach((sensor, i) => { if (PLACED.has(sensor.kind)) children.push(this.sensorMarker(node, sensor, i)); });
    svg.replaceChildren(...children);
  }

  shownLeague() {
    return localStorage.getItem(`${STORAGE_KEY}:league`) ?? 'lightweight-2v2';
  }

  /// Each wheel as a function drawing it (a dark rounded bar along the way it rolls).
  wheels() {
    const drive = this.kit.drive;
    const d = drive.wheel_diameter_cm ?? 4;
    const bar = (cx, cy, angleDeg) => (node) => node('rect', {
      class: 'wheel', x: cx - 0.8, y: cy - d / 2, width: 1.6, height: d, rx: 0.4,
      transform: `rotate(${angleDeg} ${cx} ${cy})`,
    });
    if (drive.kind === 'omni') {
      return (drive.wheel_angles_deg ?? []).map((angle) => {
        const a = (angle * Math.PI) / 180;
        const [x, y] = [drive.base_radius_cm * Math.cos(a), drive.base_radius_cm * Math.sin(a)];
        // The wheel rolls along the tangent: turned by the wheel's angle from the forward direction.
        return bar(-y, -x, -(angle + 90));
      });
    }
    const half = (drive.track_width_cm ?? 10) / 2;
    return [bar(-half, 0, 0), bar(half, 0, 0)];
  }

  sensorMarker(node, sensor, i) {
    const colour = SENSOR_COLOURS[sensor.kind] ?? '#57606a';
    const group = node('g', {
      class: 'sensor', tabindex: 0, role: 'button', 'data-sensor': i,
      'aria-label': this.t('kit.sensor_at', { sensor: this.sensorName(i), x: sensor.x_cm ?? 0, y: sensor.y_cm ?? 0 }),
    });
    const place = () => {
      group.setAttribute('transform', `translate(${-(sensor.y_cm ?? 0)} ${-(sensor.x_cm ?? 0)})`);
    };
    place();
    if ('angle_deg' in sensor) {
      const a = ((sensor.angle_deg ?? 0) * Math.PI) / 180;
      group.append(node('line', { class: 'aim', x1: 0, y1: 0, x2: -3 * Math.sin(a), y2: -3 * Math.cos(a), stroke: colour }));
    }
    group.append(node('circle', { r: 0.9, fill: colour, class: 'dot' }));
    const title = node('title', {});
    title.textContent = this.sensorName(i);
    group.append(title);
    // Drag with a pointer: the marker moves as the pointer does; the kit is checked when it is let go.
    group.addEventListener('pointerdown', (event) => {
      event.preventDefault();
      group.setPointerCapture(event.pointerId);
      this.remember();
      const move = (e) => {
        const point = this.view.createSVGPoint();
        point.x = e.clientX;
        point.y = e.clientY;
        const at = point.matrixTransform(this.view.getScreenCTM().inverse());
        sensor.x_cm = clamp(round1(-at.y), -60, 60);
        sensor.y_cm = clamp(round1(-at.x), -60, 60);
        place();
      };
      const up = () => {
        group.removeEventListener('pointermove', move);
        group.removeEventListener('pointerup', up);
        group.removeEventListener('pointercancel', up);
        this.changed();
        this.view.querySelector(`[data-sensor="${i}"]`)?.focus();
      };
      group.addEventListener('pointermove', move);
      group.addEventListener('pointerup', up);
      group.addEventListener('pointercancel', up);
    });
    group.addEventListener('keydown', (event) => {
      const step = event.shiftKey ? KEY_STEP_CM * 5 : KEY_STEP_CM;
      const moves = { ArrowUp: [step, 0], ArrowDown: [-step, 0], ArrowLeft: [0, step], ArrowRight: [0, -step] };
      const move = moves[event.key];
      if (!move) return;
      event.preventDefault();
      this.remember();
      sensor.x_cm = clamp(round1((sensor.x_cm ?? 0) + move[0]), -60, 60);
      sensor.y_cm = clamp(round1((sensor.y_cm ?? 0) + move[1]), -60, 60);
      this.changed();
      this.view.querySelector(`[data-sensor="${i}"]`)?.focus();
    });
    return group;
  }

  // ----- the inspection -----

  renderReport() {
    const t = this.t;
    const report = this.report;
    this.problemList.replaceChildren(...report.problems.map((p) => el('li', {}, el('code', {}, p.path), ` ${p.message}`)));
    if (report.problems.length) {
      this.say(t('kit.problems', { count: report.problems.length }), 'bad');
      this.inspection.replaceChildren();
      return;
    }
    const fmt = (check) => (check.measure === 'diameter' ? `${check.measured.toFixed(1)} / ${check.limit} cm` : `${Math.round(check.measured)} / ${check.limit} g`);
    const shown = this.shownLeague();
    const rows = report.leagues.map((league) => {
      const size = league.checks.find((c) => c.measure === 'diameter');
      const mass = league.checks.find((c) => c.measure === 'mass');
      const cell = (check) => el('td', { class: check ? (check.passes ? 'pass' : 'fail') : '' }, check ? `${check.passes ? '✓' : '✗'} ${fmt(check)}` : t('kit.no_limit'));
      const verdict = league.passes ? t('kit.passes') : t('kit.fails');
      const row = el('tr', { class: league.rules === shown ? 'shown' : '', 'data-rules': league.rules },
        el('th', { scope: 'row' }, el('button', { type: 'button', class: 'link', 'aria-pressed': String(league.rules === shown), onclick: () => {
          localStorage.setItem(`${STORAGE_KEY}:league`, league.rules);
          this.renderView();
          this.renderReport();
        } }, t(`kit.league.${league.rules}`))),
        cell(size), cell(mass),
        el('td', { class: `verdict ${league.passes ? 'pass' : 'fail'}` }, verdict));
      return row;
    });
    this.inspection.replaceChildren(
      el('p', { class: 'kit-footprint' }, t('kit.footprint', { cm: report.footprint.diameter_cm.toFixed(1), g: this.kit.mass_g })),
      el('table', {},
        el('thead', {}, el('tr', {}, el('th', {}, t('kit.league')), el('th', {}, t('kit.size')), el('th', {}, t('kit.weight')), el('th', {}, t('kit.verdict')))),
        el('tbody', {}, ...rows)));
    if (report.here) this.say(t('kit.here_refused', { error: report.here }), 'bad');
    else this.say(t('kit.fine'), 'fine');
  }
}
