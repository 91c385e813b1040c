// The block editor: Blockly with one block per robot-API function (docs/robot-api.md)
// plus Blockly's own logic, loops, maths, text, variables and functions, generating
// readable Python that runs exactly like typed Python.
import * as Blockly from 'blockly';
import { pythonGenerator, Order } from 'blockly/python';
import * as BlocklyEn from 'blockly/msg/en';
import * as BlocklyJa from 'blockly/msg/ja';

const MOTION = 230;
const SENSING = 160;
const SHOW = 290;
const DANCE = 330;
const LED_COLOURS = ['red', 'green', 'blue', 'yellow', 'white', 'purple', 'cyan', 'orange', 'pink', 'off'];
const FLOOR_COLOURS = ['black', 'white', 'green', 'silver', 'red', 'blue', 'yellow', 'other'];

const num = (name, check = 'Number') => ({ type: 'input_value', name, check });
const index = { type: 'field_number', name: 'I', value: 0, min: 0, max: 9, precision: 1 };

const BLOCKS = [
  { type: 'robot_forever', message0: '%{BKY_ROBOT_FOREVER} %1 %2', args0: [{ type: 'input_dummy' }, { type: 'input_statement', name: 'DO' }], previousStatement: null, colour: MOTION, tooltip: '%{BKY_ROBOT_FOREVER_TIP}' },
  { type: 'robot_motors', message0: '%{BKY_ROBOT_MOTORS}', args0: [num('LEFT'), num('RIGHT')], inputsInline: true, previousStatement: null, nextStatement: null, colour: MOTION, tooltip: 'motors(left, right)' },
  { type: 'robot_drive', message0: '%{BKY_ROBOT_DRIVE}', args0: [num('DIRECTION'), num('SPEED'), num('TURN')], inputsInline: true, previousStatement: null, nextStatement: null, colour: MOTION, tooltip: 'drive(direction_deg, speed, turn)' },
  { type: 'robot_stop', message0: '%{BKY_ROBOT_STOP}', previousStatement: null, nextStatement: null, colour: MOTION, tooltip: 'stop()' },
  { type: 'robot_wait', message0: '%{BKY_ROBOT_WAIT}', args0: [num('MS')], inputsInline: true, previousStatement: null, nextStatement: null, colour: MOTION, tooltip: 'wait(ms)' },
  { type: 'robot_kick', message0: '%{BKY_ROBOT_KICK}', previousStatement: null, nextStatement: null, colour: MOTION, tooltip: 'kick()' },
  { type: 'robot_time', message0: '%{BKY_ROBOT_TIME}', output: 'Number', colour: SENSING, tooltip: 'time()' },
  { type: 'robot_light', message0: '%{BKY_ROBOT_LIGHT}', args0: [index], output: 'Number', colour: SENSING, tooltip: 'light(i)' },
  { type: 'robot_color', message0: '%{BKY_ROBOT_COLOR}', args0: [index], output: 'String', colour: SENSING, tooltip: 'color(i)' },
  { type: 'robot_color_is', message0: '%{BKY_ROBOT_COLOR_IS}', args0: [index, { type: 'field_dropdown', name: 'COLOR', options: FLOOR_COLOURS.map((c) => [c, c]) }], output: 'Boolean', colour: SENSING, tooltip: 'color(i) == ...' },
  { type: 'robot_distance', message0: '%{BKY_ROBOT_DISTANCE}', args0: [index], output: 'Number', colour: SENSING, tooltip: 'distance(i)' },
  { type: 'robot_heading', message0: '%{BKY_ROBOT_HEADING}', output: 'Number', colour: SENSING, tooltip: 'heading()' },
  { type: 'robot_position', message0: '%{BKY_ROBOT_POSITION}', args0: [{ type: 'field_dropdown', name: 'PART', options: [['x', '0'], ['y', '1']] }], output: 'Number', colour: SENSING, tooltip: 'position()' },
  { type: 'robot_gyro', message0: '%{BKY_ROBOT_GYRO}', output: 'Number', colour: SENSING, tooltip: 'gyro()' },
  { type: 'robot_touch', message0: '%{BKY_ROBOT_TOUCH}', args0: [index], output: 'Boolean', colour: SENSING, tooltip: 'touch(i)' },
  { type: 'robot_encoder', message0: '%{BKY_ROBOT_ENCODER}', args0: [index], output: 'Number', colour: SENSING, tooltip: 'encoder(i)' },
  { type: 'robot_ball_seen', message0: '%{BKY_ROBOT_BALL_SEEN}', output: 'Boolean', colour: SENSING, tooltip: 'ball() is not None' },
  { type: 'robot_ball_direction', message0: '%{BKY_ROBOT_BALL_DIRECTION}', output: 'Number', colour: SENSING, tooltip: 'ball()[0]' },
  { type: 'robot_ball_strength', message0: '%{BKY_ROBOT_BALL_STRENGTH}', output: 'Number', colour: SENSING, tooltip: 'ball()[1]' },
  { type: 'robot_ball_pulses', message0: '%{BKY_ROBOT_BALL_PULSES}', output: 'Number', colour: SENSING, tooltip: 'ball_pulses()' },
  { type: 'robot_camera_ball_seen', message0: '%{BKY_ROBOT_CAMERA_BALL_SEEN}', output: 'Boolean', colour: SENSING, tooltip: 'camera_ball() is not None' },
  { type: 'robot_camera_ball', message0: '%{BKY_ROBOT_CAMERA_BALL}', args0: [{ type: 'field_dropdown', name: 'PART', options: [['angle', '0'], ['distance', '1']] }], output: 'Number', colour: SENSING, tooltip: 'camera_ball()' },
  { type: 'robot_beacon_seen', message0: '%{BKY_ROBOT_BEACON_SEEN}', args0: [{ type: 'field_dropdown', name: 'GOAL', options: [['yellow', 'yellow'], ['blue', 'blue']] }], output: 'Boolean', colour: SENSING, tooltip: 'beacon(color) is not None' },
  { type: 'robot_beacon', message0: '%{BKY_ROBOT_BEACON}', args0: [{ type: 'field_dropdown', name: 'GOAL', options: [['yellow', 'yellow'], ['blue', 'blue']] }, { type: 'field_dropdown', name: 'PART', options: [['direction', '0'], ['strength', '1']] }], output: 'Number', colour: SENSING, tooltip: 'beacon(color)' },
  { type: 'robot_camera_goal_seen', message0: '%{BKY_ROBOT_CAMERA_GOAL_SEEN}', args0: [{ type: 'field_dropdown', name: 'GOAL', options: [['yellow', 'yellow'], ['blue', 'blue']] }], output: 'Boolean', colour: SENSING, tooltip: 'camera_goal(color) is not None' },
  { type: 'robot_camera_goal', message0: '%{BKY_ROBOT_CAMERA_GOAL}', args0: [{ type: 'field_dropdown', name: 'GOAL', options: [['yellow', 'yellow'], ['blue', 'blue']] }, { type: 'field_dropdown', name: 'PART', options: [['angle', '0'], ['distance', '1']] }], output: 'Number', colour: SENSING, tooltip: 'camera_goal(color)' },
  { type: 'robot_tilt', message0: '%{BKY_ROBOT_TILT}', output: 'Number', colour: SENSING, tooltip: 'tilt()' },
  { type: 'robot_camera_victim_seen', message0: '%{BKY_ROBOT_CAMERA_VICTIM_SEEN}', output: 'Boolean', colour: SENSING, tooltip: 'camera_victim() is not None' },
  { type: 'robot_camera_victim', message0: '%{BKY_ROBOT_CAMERA_VICTIM}', args0: [{ type: 'field_dropdown', name: 'PART', options: [['angle', '0'], ['distance', '1']] }], output: 'Number', colour: SENSING, tooltip: 'camera_victim()' },
  { type: 'robot_camera_corner', message0: '%{BKY_ROBOT_CAMERA_CORNER}', args0: [{ type: 'field_dropdown', name: 'CORNER', options: [['green', 'green'], ['red', 'red']] }, { type: 'field_dropdown', name: 'PART', options: [['angle', '0'], ['distance', '1']] }], output: 'Number', colour: SENSING, tooltip: 'camera_corner(color)' },
  { type: 'robot_grab', message0: '%{BKY_ROBOT_GRAB}', previousStatement: null, nextStatement: null, colour: MOTION, tooltip: 'grab()' },
  { type: 'robot_release', message0: '%{BKY_ROBOT_RELEASE}', previousStatement: null, nextStatement: null, colour: MOTION, tooltip: 'release()' },
  { type: 'robot_holding', message0: '%{BKY_ROBOT_HOLDING}', output: 'Boolean', colour: SENSING, tooltip: 'holding() is not None' },
  { type: 'robot_led', message0: '%{BKY_ROBOT_LED}', args0: [{ type: 'field_dropdown', name: 'COLOR', options: LED_COLOURS.map((c) => [c, c]) }], previousStatement: null, nextStatement: null, colour: SHOW, tooltip: 'led(color)' },
  { type: 'robot_sound', message0: '%{BKY_ROBOT_SOUND}', args0: [num('FREQ'), num('MS')], inputsInline: true, previousStatement: null, nextStatement: null, colour: SHOW, tooltip: 'sound(freq_hz, ms)' },
  { type: 'robot_send', message0: '%{BKY_ROBOT_SEND}', args0: [{ type: 'input_value', name: 'MESSAGE' }], inputsInline: true, previousStatement: null, nextStatement: null, colour: SHOW, tooltip: 'send(message)' },
  { type: 'robot_receive', message0: '%{BKY_ROBOT_RECEIVE}', output: null, colour: SHOW, tooltip: 'receive()' },
  { type: 'robot_wait_beats', message0: '%{BKY_ROBOT_WAIT_BEATS}', args0: [num('N')], inputsInline: true, previousStatement: null, nextStatement: null, colour: DANCE, tooltip: 'wait_beats(n)' },
  { type: 'robot_wait_until_beat', message0: '%{BKY_ROBOT_WAIT_UNTIL_BEAT}', args0: [num('N')], inputsInline: true, previousStatement: null, nextStatement: null, colour: DANCE, tooltip: 'wait_until_beat(n)' },
  { type: 'robot_beat', message0: '%{BKY_ROBOT_BEAT}', output: 'Number', colour: DANCE, tooltip: 'beat()' },
  { type: 'robot_bar', message0: '%{BKY_ROBOT_BAR}', output: 'Number', colour: DANCE, tooltip: 'bar()' },
  { type: 'robot_bpm', message0: '%{BKY_ROBOT_BPM}', output: 'Number', colour: DANCE, tooltip: 'bpm()' },
  { type: 'robot_spin', message0: '%{BKY_ROBOT_SPIN}', args0: [num('BEATS'), num('SPEED')], inputsInline: true, previousStatement: null, nextStatement: null, colour: DANCE, tooltip: 'spin(beats, speed): motors(-speed, speed), wait_beats(beats), stop()' },
  { type: 'robot_arc', message0: '%{BKY_ROBOT_ARC}', args0: [num('BEATS'), num('SPEED'), num('TURN')], inputsInline: true, previousStatement: null, nextStatement: null, colour: DANCE, tooltip: 'arc(beats, speed, turn): motors(speed - turn, speed + turn), wait_beats(beats), stop()' },
  { type: 'robot_shake', message0: '%{BKY_ROBOT_SHAKE}', args0: [num('BEATS')], inputsInline: true, previousStatement: null, nextStatement: null, colour: DANCE, tooltip: 'shake(beats): wiggle left and right every quarter beat' },
];

const value = (block, name, fallback = '0') => pythonGenerator.valueToCode(block, name, Order.NONE) || fallback;
const call = (code) => [code, Order.FUNCTION_CALL];
const GENERATORS = {
  robot_forever: (block) => `while True:\n${pythonGenerator.statementToCode(block, 'DO') || pythonGenerator.INDENT + 'wait(10)\n'}`,
  robot_motors: (block) => `motors(${value(block, 'LEFT')}, ${value(block, 'RIGHT')})\n`,
  robot_drive: (block) => `drive(${value(block, 'DIRECTION')}, ${value(block, 'SPEED')}, ${value(block, 'TURN')})\n`,
  robot_stop: () => 'stop()\n',
  robot_wait: (block) => `wait(${value(block, 'MS', '10')})\n`,
  robot_kick: () => 'kick()\n',
  robot_time: () => call('time()'),
  robot_light: (block) => call(`light(${block.getFieldValue('I')})`),
  robot_color: (block) => call(`color(${block.getFieldValue('I')})`),
  robot_color_is: (block) => [`color(${block.getFieldValue('I')}) == "${block.getFieldValue('COLOR')}"`, Order.RELATIONAL],
  robot_distance: (block) => call(`distance(${block.getFieldValue('I')})`),
  robot_heading: () => call('heading()'),
  robot_position: (block) => [`position()[${block.getFieldValue('PART')}]`, Order.MEMBER],
  robot_gyro: () => call('gyro()'),
  robot_touch: (block) => call(`touch(${block.getFieldValue('I')})`),
  robot_encoder: (block) => call(`encoder(${block.getFieldValue('I')})`),
  robot_ball_seen: () => ['ball() is not None', Order.RELATIONAL],
  robot_ball_pulses: () => call('ball_pulses()'),
  robot_ball_direction: () => ['(ball() or (0, 0))[0]', Order.MEMBER],
  robot_ball_strength: () => ['(ball() or (0, 0))[1]', Order.MEMBER],
  robot_camera_ball_seen: () => ['camera_ball() is not None', Order.RELATIONAL],
  robot_camera_ball: (block) => [`(camera_ball() or (0, 0))[${block.getFieldValue('PART')}]`, Order.MEMBER],
  robot_beacon_seen: (block) => [`beacon("${block.getFieldValue('GOAL')}") is not None`, Order.RELATIONAL],
  robot_beacon: (block) => [`(beacon("${block.getFieldValue('GOAL')}") or (0, 0))[${block.getFieldValue('PART')}]`, Order.MEMBER],
  robot_camera_goal_seen: (block) => [`camera_goal("${block.getFieldValue('GOAL')}") is not None`, Order.RELATIONAL],
  robot_camera_goal: (block) => [`(camera_goal("${block.getFieldValue('GOAL')}") or (0, 0))[${block.getFieldValue('PART')}]`, Order.MEMBER],
  robot_tilt: () => call('tilt()'),
  robot_camera_victim_seen: () => ['camera_victim() is not None', Order.RELATIONAL],
  robot_camera_victim: (block) => [`(camera_victim() or (0, 0, ""))[${block.getFieldValue('PART')}]`, Order.MEMBER],
  robot_camera_corner: (block) => [`(camera_corner("${block.getFieldValue('CORNER')}") or (0, 0))[${block.getFieldValue('PART')}]`, Order.MEMBER],
  robot_grab: () => 'grab()\n',
  robot_release: () => 'release()\n',
  robot_holding: () => ['holding() is not None', Order.RELATIONAL],
  robot_led: (block) => `led("${block.getFieldValue('COLOR')}")\n`,
  robot_sound: (block) => `sound(${value(block, 'FREQ', '440')}, ${value(block, 'MS', '200')})\n`,
  robot_send: (block) => `send(${value(block, 'MESSAGE')})\n`,
  robot_receive: () => call('receive()'),
  robot_wait_beats: (block) => `wait_beats(${value(block, 'N', '1')})\n`,
  robot_wait_until_beat: (block) => `wait_until_beat(${value(block, 'N', '1')})\n`,
  robot_beat: () => call('beat()'),
  robot_bar: () => call('bar()'),
  robot_bpm: () => call('bpm()'),
  robot_spin: (block) => `spin(${value(block, 'BEATS', '2')}, ${value(block, 'SPEED', '50')})\n`,
  robot_arc: (block) => `arc(${value(block, 'BEATS', '2')}, ${value(block, 'SPEED', '40')}, ${value(block, 'TURN', '20')})\n`,
  robot_shake: (block) => `shake(${value(block, 'BEATS', '1')})\n`,
  // Blockly's "change x by" writes `from numbers import Number`, and the robot has no imports but math and
  // random: the same test, with the built-in types (lessons/src/blocks.rs writes the same).
  math_change: (block) => {
    const name = pythonGenerator.getVariableName(block.getFieldValue('VAR'));
    const delta = pythonGenerator.valueToCode(block, 'DELTA', Order.ADDITIVE) || '0';
    return `${name} = (${name} if isinstance(${name}, (int, float)) else 0) + ${delta}\n`;
  },
};

const shadowNumber = (n) => ({ shadow: { type: 'math_number', fields: { NUM: n } } });
const TOOLBOX = (t) => ({
  kind: 'categoryToolbox',
  contents: [
    { kind: 'category', name: t('blocks.category.motion'), colour: MOTION, contents: [
      { kind: 'block', type: 'robot_forever' },
      { kind: 'block', type: 'robot_motors', inputs: { LEFT: shadowNumber(30), RIGHT: shadowNumber(30) } },
      { kind: 'block', type: 'robot_drive', inputs: { DIRECTION: shadowNumber(0), SPEED: shadowNumber(50), TURN: shadowNumber(0) } },
      { kind: 'block', type: 'robot_stop' },
      { kind: 'block', type: 'robot_wait', inputs: { MS: shadowNumber(10) } },
      { kind: 'block', type: 'robot_kick' },
      { kind: 'block', type: 'robot_grab' },
      { kind: 'block', type: 'robot_release' },
    ] },
    { kind: 'category', name: t('blocks.category.sensing'), colour: SENSING, contents: [
      'robot_light', 'robot_color_is', 'robot_color', 'robot_distance', 'robot_touch', 'robot_heading', 'robot_gyro',
      'robot_position', 'robot_encoder', 'robot_ball_seen', 'robot_ball_direction', 'robot_ball_strength', 'robot_ball_pulses',
      'robot_beacon_seen', 'robot_beacon', 'robot_camera_ball_seen', 'robot_camera_ball', 'robot_camera_goal_seen', 'robot_camera_goal', 'robot_tilt',
      'robot_camera_victim_seen', 'robot_camera_victim', 'robot_camera_corner', 'robot_holding', 'robot_time',
    ].map((type) => ({ kind: 'block', type })) },
    { kind: 'category', name: t('blocks.category.show'), colour: SHOW, contents: [
      { kind: 'block', type: 'robot_led' },
      { kind: 'block', type: 'robot_sound', inputs: { FREQ: shadowNumber(440), MS: shadowNumber(200) } },
      { kind: 'block', type: 'robot_send', inputs: { MESSAGE: shadowNumber(1) } },
      { kind: 'block', type: 'robot_receive' },
      { kind: 'block', type: 'text_print', inputs: { TEXT: { shadow: { type: 'text', fields: { TEXT: 'hello' } } } } },
    ] },
    { kind: 'category', name: t('blocks.category.dance'), colour: DANCE, contents: [
      { kind: 'block', type: 'robot_wait_until_beat', inputs: { N: shadowNumber(4) } },
      { kind: 'block', type: 'robot_wait_beats', inputs: { N: shadowNumber(1) } },
      { kind: 'block', type: 'robot_spin', inputs: { BEATS: shadowNumber(2), SPEED: shadowNumber(50) } },
      { kind: 'block', type: 'robot_arc', inputs: { BEATS: shadowNumber(2), SPEED: shadowNumber(40), TURN: shadowNumber(20) } },
      { kind: 'block', type: 'robot_shake', inputs: { BEATS: shadowNumber(1) } },
      { kind: 'block', type: 'robot_beat' },
      { kind: 'block', type: 'robot_bar' },
      { kind: 'block', type: 'robot_bpm' },
    ] },
    { kind: 'sep' },
    { kind: 'category', name: t('blocks.category.logic'), categorystyle: 'logic_category', contents: [
      'controls_if', 'logic_compare', 'logic_operation', 'logic_negate', 'logic_boolean'].map((type) => ({ kind: 'block', type })) },
    { kind: 'category', name: t('blocks.category.loops'), categorystyle: 'loop_category', contents: [
      { kind: 'block', type: 'controls_repeat_ext', inputs: { TIMES: shadowNumber(10) } },
      { kind: 'block', type: 'controls_whileUntil' },
      { kind: 'block', type: 'controls_for' },
      { kind: 'block', type: 'controls_flow_statements' },
    ] },
    { kind: 'category', name: t('blocks.category.math'), categorystyle: 'math_category', contents: [
      'math_number', 'math_arithmetic', 'math_single', 'math_round', 'math_modulo', 'math_constrain', 'math_random_int'].map((type) => ({ kind: 'block', type })) },
    { kind: 'category', name: t('blocks.category.text'), categorystyle: 'text_category', contents: [
      'text', 'text_join', 'text_length'].map((type) => ({ kind: 'block', type })) },
    { kind: 'category', name: t('blocks.category.variables'), categorystyle: 'variable_category', custom: 'VARIABLE' },
    { kind: 'category', name: t('blocks.category.functions'), categorystyle: 'procedure_category', custom: 'PROCEDURE' },
  ],
});

/** The robot-API function each robot block calls (from its tooltip), by block type. */
const FUNCTION_OF = Object.fromEntries(BLOCKS.map((b) => [b.type, /^(\w+)\(/.exec(b.tooltip)?.[1]]).filter(([, f]) => f));

/** Names of the robot-API functions the blocks call (from their tooltips), for the coverage test. */
export const BLOCK_FUNCTIONS = [...new Set(Object.values(FUNCTION_OF))];

/** The toolbox with only the robot blocks whose function is in `allowed` (all when `allowed` is null): an early
 * lesson shows a few blocks. Categories left empty are dropped. */
function limitedToolbox(t, allowed) {
  const toolbox = TOOLBOX(t);
  if (!allowed) return toolbox;
  const keep = (item) => {
    const type = typeof item === 'string' ? item : item.type;
    return !FUNCTION_OF[type] || allowed.includes(FUNCTION_OF[type]);
  };
  toolbox.contents = toolbox.contents
    .map((category) => (category.contents ? { ...category, contents: category.contents.filter(keep) } : category))
    .filter((category) => !category.contents || category.contents.length);
  return toolbox;
}

Blockly.common.defineBlocksWithJsonArray(BLOCKS);
Object.assign(pythonGenerator.forBlock, GENERATORS);

/** Sets Blockly's messages (its own and ours) for `language`; `t` translates our keys. */
export function setMessages(language, t) {
  Blockly.setLocale(language === 'ja' ? BlocklyJa : BlocklyEn);
  // One word for "repeat" in every Japanese text of the app (lessons, blocks, grader): くり返す, as children write it.
  if (language === 'ja') {
    for (const key of Object.keys(Blockly.Msg)) {
      if (typeof Blockly.Msg[key] === 'string') Blockly.Msg[key] = Blockly.Msg[key].replaceAll('繰り返', 'くり返');
    }
  }
  for (const key of Object.keys(BLOCK_MESSAGE_KEYS)) Blockly.Msg[key] = t(BLOCK_MESSAGE_KEYS[key]);
}

const BLOCK_MESSAGE_KEYS = {
  ROBOT_FOREVER: 'blocks.forever', ROBOT_FOREVER_TIP: 'blocks.forever_tip', ROBOT_MOTORS: 'blocks.motors',
  ROBOT_DRIVE: 'blocks.drive', ROBOT_STOP: 'blocks.stop', ROBOT_WAIT: 'blocks.wait', ROBOT_KICK: 'blocks.kick',
  ROBOT_TIME: 'blocks.time', ROBOT_LIGHT: 'blocks.light', ROBOT_COLOR: 'blocks.color', ROBOT_COLOR_IS: 'blocks.color_is',
  ROBOT_DISTANCE: 'blocks.distance', ROBOT_HEADING: 'blocks.heading', ROBOT_POSITION: 'blocks.position', ROBOT_GYRO: 'blocks.gyro', ROBOT_TOUCH: 'blocks.touch',
  ROBOT_ENCODER: 'blocks.encoder', ROBOT_BALL_SEEN: 'blocks.ball_seen', ROBOT_BALL_DIRECTION: 'blocks.ball_direction',
  ROBOT_BALL_STRENGTH: 'blocks.ball_strength', ROBOT_LED: 'blocks.led', ROBOT_SOUND: 'blocks.sound',
  ROBOT_SEND: 'blocks.send', ROBOT_RECEIVE: 'blocks.receive',
  ROBOT_BALL_PULSES: 'blocks.ball_pulses', ROBOT_CAMERA_BALL_SEEN: 'blocks.camera_ball_seen', ROBOT_CAMERA_BALL: 'blocks.camera_ball',
  ROBOT_BEACON_SEEN: 'blocks.beacon_seen', ROBOT_BEACON: 'blocks.beacon', ROBOT_CAMERA_GOAL_SEEN: 'blocks.camera_goal_seen', ROBOT_CAMERA_GOAL: 'blocks.camera_goal',
  ROBOT_TILT: 'blocks.tilt', ROBOT_CAMERA_VICTIM_SEEN: 'blocks.camera_victim_seen', ROBOT_CAMERA_VICTIM: 'blocks.camera_victim',
  ROBOT_CAMERA_CORNER: 'blocks.camera_corner', ROBOT_GRAB: 'blocks.grab', ROBOT_RELEASE: 'blocks.release',
  ROBOT_HOLDING: 'blocks.holding', ROBOT_WAIT_BEATS: 'blocks.wait_beats', ROBOT_WAIT_UNTIL_BEAT: 'blocks.wait_until_beat',
  ROBOT_BEAT: 'blocks.beat', ROBOT_BAR: 'blocks.bar', ROBOT_BPM: 'blocks.bpm', ROBOT_SPIN: 'blocks.spin', ROBOT_ARC: 'blocks.arc',
  ROBOT_SHAKE: 'blocks.shake',
};

/** The block editor in `container`; `onChange(python)` runs after every edit. */
/** The Python that blocks saved as `state` (Blockly's JSON) generate, without a page: what the editor would show.
 * Throws when `state` is not a block workspace. */
export function pythonOfBlocks(state) {
  const workspace = new Blockly.Workspace();
  try {
    Blockly.serialization.workspaces.load(state, workspace);
    return pythonGenerator.workspaceToCode(workspace);
  } finally {
    workspace.dispose();
  }
}

export class BlocksEditor {
  constructor(container, { language, t, onChange }) {
    this.container = container;
    this.onChange = onChange;
    this.t = t;
    this.inject(language, null);
  }

  inject(language, state) {
    setMessages(language, this.t);
    this.workspace?.dispose();
    this.workspace = Blockly.inject(this.container, {
      toolbox: limitedToolbox(this.t, this.allowed ?? null),
      trashcan: true,
      zoom: { controls: true, wheel: true, startScale: 0.9 },
      grid: { spacing: 24, length: 2, colour: '#e3e6ea', snap: true },
      renderer: 'zelos',
      // Served with the page (no CDN): the site must work offline.
      media: 'blockly-media/',
    });
    if (state) this.load(state);
    this.workspace.addChangeListener((event) => {
      if (event.isUiEvent) return;
      this.onChange(this.python());
    });
  }

  /** Shows only the robot blocks for the functions in `allowed` (every block when null). */
  setAllowed(allowed) {
    this.allowed = allowed;
    this.workspace.updateToolbox(limitedToolbox(this.t, allowed));
  }

  /** What the toolbox shows now: `[{ name, blocks: [type, …] }]` per category (a dynamic one, like Variables, lists
   * no blocks). */
  toolboxContents() {
    return this.workspace.getToolbox().getToolboxItems()
      .filter((item) => item.getName && item.getContents)
      .map((item) => {
        const contents = item.getContents();
        return { name: item.getName(), blocks: Array.isArray(contents) ? contents.map((c) => c.type).filter(Boolean) : [] };
      });
  }

  /** Re-creates the workspace in another language, keeping the blocks. */
  setLanguage(language) {
    this.inject(language, this.save());
  }

  /** The generated Python. */
  python() {
    return pythonGenerator.workspaceToCode(this.workspace);
  }

  /** The blocks as JSON-able state. */
  save() {
    return Blockly.serialization.workspaces.save(this.workspace);
  }

  /** Replaces the blocks; returns false if `state` is not a block workspace. */
  load(state) {
    try {
      Blockly.serialization.workspaces.load(state ?? {}, this.workspace);
      return true;
    } catch (e) {
      console.warn('could not load blocks', e);
      return false;
    }
  }

  /** Adds blocks from Blockly's JSON serialisation of one top block (for tests and lessons). */
  appendBlock(json) {
    return Blockly.serialization.blocks.append(json, this.workspace);
  }

  /** Lays the blocks out again after the container was resized or shown. */
  resize() {
    Blockly.svgResize(this.workspace);
  }
}
