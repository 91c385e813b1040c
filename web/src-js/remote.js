// Drive it yourself (remote control): the keyboard, gamepads (the Gamepad API) and on-screen buttons for touch
// screens become what each player holds — forward, sideways, turn, kick — sent to the simulator whenever it
// changes. The simulator keeps every change in the robot's program, so the replay drives it the same way.

// Player 1 drives with W A S D (Q/E sideways, F kicks), player 2 with the arrow keys (, and . sideways, Enter
// kicks). Alone, player 1 has both sets.
const KEYS = [
  { forward: 'KeyW', back: 'KeyS', left: 'KeyA', right: 'KeyD', strafeLeft: 'KeyQ', strafeRight: 'KeyE', kick: 'KeyF' },
  { forward: 'ArrowUp', back: 'ArrowDown', left: 'ArrowLeft', right: 'ArrowRight', strafeLeft: 'Comma', strafeRight: 'Period', kick: 'Enter' },
];
// Turning at full power spins a robot too fast to steer: keys and the stick turn at this share of the power.
const TURN_SHARE = 0.6;
// A stick's rest position reads a little off centre; and small moves are sent in steps of 5 %, not every jitter.
const DEAD_ZONE = 0.15;
const STEP = 5;

const quantise = (value) => Math.max(-100, Math.min(100, Math.round(value / STEP) * STEP));
const editable = (target) => target instanceof Element
  && (target.closest('.cm-editor, .injectionDiv') || ['INPUT', 'SELECT', 'TEXTAREA'].includes(target.tagName));

export class RemoteControl {
  // `send(slot, hold)` gives the simulator a player's hold; `t` translates; `pads` is where the on-screen buttons go.
  constructor({ pads, t, send }) {
    this.pads = pads;
    this.t = t;
    this.send = send;
    this.players = [];
    this.keys = new Set();
    this.touch = [new Set(), new Set()];
    this.last = [];
    this.power = 60;
    this.frame = null;
    window.addEventListener('keydown', (e) => this.key(e, true), true);
    window.addEventListener('keyup', (e) => this.key(e, false), true);
    // Keys let go while the window was away would keep the robot driving.
    window.addEventListener('blur', () => { this.keys.clear(); this.touch.forEach((s) => s.clear()); });
  }

  get active() {
    return this.players.length > 0;
  }

  // Drives `players`: `[{slot, omni, kicker}]`, one or two.
  start(players) {
    this.players = players;
    this.last = players.map(() => null);
    this.keys.clear();
    this.touch.forEach((s) => s.clear());
    this.renderPads();
    if (this.frame === null) this.loop();
  }

  stop() {
    this.players = [];
    this.pads.replaceChildren();
    if (this.frame !== null) cancelAnimationFrame(this.frame);
    this.frame = null;
  }

  // A new run starts with nothing sent yet (the simulator's new world has no inputs).
  restart() {
    this.last = this.players.map(() => null);
  }

  setPower(power) {
    this.power = Math.max(10, Math.min(100, Number(power) || 60));
  }

  key(e, down) {
    if (!this.active || e.ctrlKey || e.metaKey || e.altKey || editable(e.target)) return;
    const sets = this.players.length === 1 ? KEYS : KEYS.slice(0, this.players.length);
    if (!sets.some((set) => Object.values(set).includes(e.code))) return;
    // The driving keys are the robot's while it is driven: the page does not scroll, → does not step.
    e.preventDefault();
    e.stopPropagation();
    if (down) this.keys.add(e.code); else this.keys.delete(e.code);
    this.tick();
  }

  // What player `i` holds now, from the keys, the on-screen buttons and their gamepad.
  hold(i) {
    const sets = this.players.length === 1 ? KEYS : [KEYS[i]];
    const on = (action) => this.touch[i].has(action) || sets.some((set) => this.keys.has(set[action]));
    const axis = (plus, minus) => (on(plus) ? 1 : 0) - (on(minus) ? 1 : 0);
    let forward = axis('forward', 'back');
    let strafe = axis('strafeLeft', 'strafeRight');
    let turn = axis('left', 'right') * TURN_SHARE;
    let kick = on('kick');
    const pad = navigator.getGamepads?.()[i];
    if (pad?.connected) {
      const stick = (n) => (Math.abs(pad.axes[n] ?? 0) > DEAD_ZONE ? pad.axes[n] : 0);
      // The left stick drives and turns, the right stick moves sideways; button A (or any trigger) kicks.
      if (!forward) forward = -stick(1);
      if (!turn) turn = -stick(0) * TURN_SHARE;
      if (!strafe) strafe = -stick(2);
      kick ||= [0, 6, 7].some((b) => pad.buttons[b]?.pressed);
    }
    const player = this.players[i];
    return {
      forward: quantise(forward * this.power),
      strafe: player.omni ? quantise(strafe * this.power) : 0,
      turn: quantise(turn * this.power),
      kick: Boolean(kick && player.kicker),
    };
  }

  // Sends each player's hold when it changed.
  tick() {
    this.players.forEach((player, i) => {
      const hold = this.hold(i);
      const text = JSON.stringify(hold);
      if (text === this.last[i]) return;
      this.last[i] = text;
      this.send(player.slot, hold);
    });
  }

  loop() {
    this.frame = requestAnimationFrame(() => { this.tick(); this.loop(); });
  }

  // On-screen buttons, one pad per player: hold a button down to drive.
  renderPads() {
    const { t } = this;
    this.pads.replaceChildren(...this.players.map((player, i) => {
      const pad = document.createElement('div');
      pad.className = 'drive-pad';
      pad.setAttribute('role', 'group');
      pad.setAttribute('aria-label', t('drive.pad', { slot: player.slot }));
      const name = document.createElement('span');
      name.className = 'drive-pad-name';
      name.textContent = player.slot;
      pad.append(name);
      const buttons = [['forward', '▲'], ['left', '↺'], ['right', '↻'], ['back', '▼']];
      if (player.omni) buttons.push(['strafeLeft', '◀'], ['strafeRight', '▶']);
      if (player.kicker) buttons.push(['kick', t('drive.kick')]);
      for (const [action, symbol] of buttons) {
        const button = document.createElement('button');
        button.type = 'button';
        button.className = `drive-button drive-${action}`;
        button.textContent = symbol;
        button.dataset.action = action;
        button.setAttribute('aria-label', t(`drive.${action}`));
        // The pad is for touch screens and mice; the keyboard has the driving keys.
        button.tabIndex = -1;
        const release = () => { this.touch[i].delete(action); this.tick(); };
        button.addEventListener('pointerdown', (e) => {
          e.preventDefault();
          button.setPointerCapture?.(e.pointerId);
          this.touch[i].add(action);
          this.tick();
        });
        for (const type of ['pointerup', 'pointercancel', 'lostpointercapture']) button.addEventListener(type, release);
        button.addEventListener('contextmenu', (e) => e.preventDefault());
        pad.append(button);
      }
      return pad;
    }));
  }
}

// Who player 2 drives beside `first`: the other team's first robot in soccer (yellow ↔ blue), else the next robot.
export function secondDriver(slots, first) {
  const team = ['yellow', 'blue'].find((colour) => first.startsWith(colour));
  if (team) return slots.find((slot) => /^(yellow|blue)/.test(slot) && !slot.startsWith(team)) ?? null;
  return slots.find((slot) => slot !== first) ?? null;
}

