// Lessons that start in the block editor: the Python a pack gives next to its blocks is exactly what those
// blocks generate (the grader runs the Python, the student sees the blocks), and every robot block a lesson's
// programs use is one the lesson offers. Blockly runs headless here: no browser needed.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import { pythonOfBlocks, setMessages, BLOCK_FUNCTIONS } from '../src-js/blocks.js';

const root = new URL('../../', import.meta.url);
const en = JSON.parse(readFileSync(new URL('assets/i18n/en.json', root)));
setMessages('en', (key) => en[key]);

const packsDir = new URL('lessons/packs/', root);
const programs = readdirSync(packsDir)
  .filter((file) => file.endsWith('.json'))
  .flatMap((file) => {
    const pack = JSON.parse(readFileSync(new URL(file, packsDir)));
    return pack.lessons.flatMap((lesson) => ['starter', 'solution']
      .filter((part) => lesson[part].blocks)
      .map((part) => ({ id: `${pack.id}#${lesson.id} ${part}`, lesson, program: lesson[part] })));
  });

test('some lessons start in the block editor', () => {
  assert.ok(programs.length >= 4, `only ${programs.length} block programs in the packs`);
});

/// The robot-API functions the generated Python calls, among those blocks call.
const robotCalls = (python) => BLOCK_FUNCTIONS.filter((name) => new RegExp(`\\b${name}\\(`).test(python));

for (const { id, lesson, program } of programs) {
  test(`${id}: the blocks generate the pack's Python and use only the blocks the lesson offers`, () => {
    const python = pythonOfBlocks(program.blocks);
    assert.equal(python, program.python);
    if (lesson.allowed) {
      for (const name of robotCalls(python)) assert.ok(lesson.allowed.includes(name), `${name} is not offered`);
    }
  });
}

// The grader makes the Python again from a blocks hand-in (lessons/src/blocks.rs) and refuses one whose Python is
// not what its blocks make: its generator must agree with Blockly's on every block program of the packs and on
// random programs built from every block of the toolbox.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const arena = process.env.ARENA_BIN ?? new URL('../../target/release/arena', import.meta.url).pathname;

/// A small seeded random generator (mulberry32), so a failure can be replayed.
const random = (seed) => () => {
  seed |= 0; seed = (seed + 0x6d2b79f5) | 0;
  let t = Math.imul(seed ^ (seed >>> 15), 1 | seed);
  t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
  return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
};

/// A random workspace of the toolbox's blocks: statements in stacks, values nested a few deep, a variable and a
/// function with a parameter.
function randomWorkspace(seed) {
  const next = random(seed);
  const pick = (items) => items[Math.floor(next() * items.length)];
  let id = 0;
  const fresh = () => `b${seed}-${id++}`;
  const variables = [{ name: 'speed', id: 'v-speed' }, { name: 'count', id: 'v-count' }, { name: '速さ', id: 'v-jp' }];
  const number = () => ({ shadow: { type: 'math_number', id: fresh(), fields: { NUM: pick([0, 1, 4, 30, -50, 2.5, 1000]) } } });
  const numberValue = (depth) => {
    if (depth > 2 || next() < 0.4) return number();
    const kind = pick(['math_arithmetic', 'math_single', 'math_round', 'math_modulo', 'math_constrain', 'math_random_int',
      'robot_light', 'robot_distance', 'robot_heading', 'robot_time', 'robot_ball_direction', 'robot_camera_goal', 'robot_receive', 'variables_get', 'text_length']);
    const block = { type: kind, id: fresh() };
    if (kind === 'math_arithmetic') Object.assign(block, { fields: { OP: pick(['ADD', 'MINUS', 'MULTIPLY', 'DIVIDE', 'POWER']) }, inputs: { A: numberValue(depth + 1), B: numberValue(depth + 1) } });
    if (kind === 'math_single') Object.assign(block, { fields: { OP: pick(['ROOT', 'ABS', 'NEG', 'LN', 'LOG10', 'EXP', 'POW10']) }, inputs: { NUM: numberValue(depth + 1) } });
    if (kind === 'math_round') Object.assign(block, { fields: { OP: pick(['ROUND', 'ROUNDUP', 'ROUNDDOWN']) }, inputs: { NUM: numberValue(depth + 1) } });
    if (kind === 'math_modulo') Object.assign(block, { inputs: { DIVIDEND: numberValue(depth + 1), DIVISOR: numberValue(depth + 1) } });
    if (kind === 'math_constrain') Object.assign(block, { inputs: { VALUE: numberValue(depth + 1), LOW: number(), HIGH: number() } });
    if (kind === 'math_random_int') Object.assign(block, { inputs: { FROM: number(), TO: number() } });
    if (kind === 'robot_light' || kind === 'robot_distance') Object.assign(block, { fields: { I: pick([0, 1, 2]) } });
    if (kind === 'robot_camera_goal') Object.assign(block, { fields: { GOAL: pick(['yellow', 'blue']), PART: pick(['0', '1']) } });
    if (kind === 'variables_get') Object.assign(block, { fields: { VAR: { id: pick(variables).id } } });
    if (kind === 'text_length') Object.assign(block, { inputs: { VALUE: { shadow: { type: 'text', id: fresh(), fields: { TEXT: pick(['hi', "it's", 'a "b"', '']) } } } } });
    return { block };
  };
  const condition = (depth) => {
    const kind = pick(['logic_compare', 'logic_operation', 'logic_negate', 'logic_boolean', 'robot_ball_seen', 'robot_touch', 'robot_color_is']);
    const block = { type: kind, id: fresh() };
    if (kind === 'logic_compare') Object.assign(block, { fields: { OP: pick(['EQ', 'NEQ', 'LT', 'LTE', 'GT', 'GTE']) }, inputs: { A: numberValue(depth + 1), B: numberValue(depth + 1) } });
    if (kind === 'logic_operation') Object.assign(block, { fields: { OP: pick(['AND', 'OR']) }, inputs: depth > 2 ? {} : { A: { block: condition(depth + 1) }, B: { block: condition(depth + 1) } } });
    if (kind === 'logic_negate') Object.assign(block, { inputs: depth > 2 ? {} : { BOOL: { block: condition(depth + 1) } } });
    if (kind === 'logic_boolean') Object.assign(block, { fields: { BOOL: pick(['TRUE', 'FALSE']) } });
    if (kind === 'robot_touch') Object.assign(block, { fields: { I: 0 } });
    if (kind === 'robot_color_is') Object.assign(block, { fields: { I: pick([0, 1]), COLOR: pick(['black', 'green', 'silver']) } });
    return block;
  };
  const statement = (depth) => {
    const kinds = ['robot_motors', 'robot_drive', 'robot_stop', 'robot_wait', 'robot_led', 'robot_sound', 'text_print', 'variables_set',
      'math_change', 'robot_wait_until_beat', 'robot_spin', 'robot_arc', 'robot_shake', 'robot_kick', 'robot_send', 'procedures_callnoreturn'];
    if (depth < 3) kinds.push('controls_if', 'controls_repeat_ext', 'controls_whileUntil', 'controls_for', 'robot_forever');
    const kind = pick(kinds);
    const block = { type: kind, id: fresh() };
    if (kind === 'robot_motors') block.inputs = { LEFT: numberValue(0), RIGHT: numberValue(0) };
    if (kind === 'robot_drive') block.inputs = { DIRECTION: numberValue(0), SPEED: number(), TURN: number() };
    if (kind === 'robot_wait') block.inputs = { MS: numberValue(0) };
    if (kind === 'robot_led') block.fields = { COLOR: pick(['red', 'green', 'off']) };
    if (kind === 'robot_sound') block.inputs = { FREQ: number(), MS: number() };
    if (kind === 'robot_send') block.inputs = next() < 0.3 ? {} : { MESSAGE: numberValue(0) };
    if (kind === 'text_print') {
      const itemCount = pick([0, 1, 2, 3]);
      const items = [{ block: { type: 'text', id: fresh(), fields: { TEXT: 'x=' } } }, numberValue(1), numberValue(1)];
      const inputs = Object.fromEntries(items.slice(0, itemCount).map((item, i) => [`ADD${i}`, item]));
      block.inputs = { TEXT: next() < 0.5 ? numberValue(0) : { block: { type: 'text_join', id: fresh(), extraState: { itemCount }, inputs } } };
    }
    if (kind === 'variables_set') Object.assign(block, { fields: { VAR: { id: pick(variables).id } }, inputs: { VALUE: numberValue(0) } });
    if (kind === 'math_change') Object.assign(block, { fields: { VAR: { id: pick(variables).id } }, inputs: { DELTA: number() } });
    if (kind === 'robot_wait_until_beat') block.inputs = { N: numberValue(0) };
    if (kind === 'robot_spin') block.inputs = { BEATS: number(), SPEED: number() };
    if (kind === 'robot_arc') block.inputs = { BEATS: number(), SPEED: number(), TURN: number() };
    if (kind === 'robot_shake') block.inputs = { BEATS: number() };
    if (kind === 'procedures_callnoreturn') Object.assign(block, { extraState: { name: 'turn', params: ['angle'] }, inputs: { ARG0: numberValue(0) } });
    if (kind === 'controls_if') {
      const elseIfCount = pick([0, 0, 1, 2]);
      const hasElse = next() < 0.5;
      block.extraState = { elseIfCount, hasElse };
      block.inputs = { IF0: { block: condition(0) }, DO0: { block: stack(depth + 1) } };
      for (let i = 1; i <= elseIfCount; i++) Object.assign(block.inputs, { [`IF${i}`]: { block: condition(0) }, [`DO${i}`]: { block: stack(depth + 1) } });
      if (hasElse) block.inputs.ELSE = { block: stack(depth + 1) };
    }
    if (kind === 'controls_repeat_ext') block.inputs = { TIMES: number(), DO: { block: stack(depth + 1) } };
    if (kind === 'controls_whileUntil') Object.assign(block, { fields: { MODE: pick(['WHILE', 'UNTIL']) }, inputs: { BOOL: { block: condition(0) }, DO: { block: stack(depth + 1) } } });
    if (kind === 'controls_for') Object.assign(block, { fields: { VAR: { id: 'v-count' } }, inputs: { FROM: number(), TO: number(), BY: { shadow: { type: 'math_number', id: fresh(), fields: { NUM: pick([1, 2]) } } }, DO: { block: stack(depth + 1) } } });
    if (kind === 'robot_forever') block.inputs = next() < 0.2 ? {} : { DO: { block: stack(depth + 1) } };
    return block;
  };
  function stack(depth) {
    const length = 1 + Math.floor(next() * 3);
    let top = null;
    for (let i = 0; i < length; i++) {
      const block = statement(depth);
      if (top === null) top = block;
      else { let last = top; while (last.next) last = last.next.block; if (last.type === 'robot_forever') break; last.next = { block }; }
      if (block.type === 'robot_forever') break;
    }
    return top;
  }
  const procedure = { type: 'procedures_defnoreturn', id: fresh(), x: 300, y: 10, fields: { NAME: 'turn' },
    extraState: { params: [{ name: 'angle', id: 'v-angle' }] }, inputs: { STACK: { block: stack(1) } } };
  variables.push({ name: 'angle', id: 'v-angle' });
  return { blocks: { languageVersion: 0, blocks: [{ ...stack(0), x: 10, y: 40 }, procedure] }, variables };
}

test('the grader makes the same Python as Blockly from every block program of the packs and 200 random ones', () => {
  const pairs = [];
  for (const file of readdirSync(packsDir).filter((f) => f.endsWith('.json'))) {
    const pack = JSON.parse(readFileSync(new URL(file, packsDir)));
    for (const lesson of pack.lessons) {
      for (const program of [lesson.starter, lesson.solution, ...(lesson.adversarial ?? []), ...(lesson.alternatives ?? [])]) {
        if (program.blocks) pairs.push({ id: `${pack.id}#${lesson.id}`, blocks: program.blocks, python: pythonOfBlocks(program.blocks) });
      }
    }
  }
  for (let seed = 1; seed <= 200; seed++) {
    const blocks = randomWorkspace(seed);
    pairs.push({ id: `random workspace ${seed}`, blocks, python: pythonOfBlocks(blocks) });
  }
  const dir = mkdtempSync(join(tmpdir(), 'blocks-'));
  const file = join(dir, 'pairs.json');
  writeFileSync(file, JSON.stringify(pairs.map(({ blocks, python }) => ({ blocks, python }))));
  let output;
  try {
    output = execFileSync(arena, ['lessons', 'blocks', file], { encoding: 'utf8' });
  } catch (error) {
    output = error.stdout;
  }
  const results = JSON.parse(output);
  const all = results.map((r, i) => ({ ...r, id: pairs[i].id, blockly: pairs[i].python }));
  // The same program is what the grader checks (the same statements once parsed); here it is letter for letter.
  assert.deepEqual(all.filter((r) => !r.same).slice(0, 3), [], 'the grader would refuse honest blocks');
  assert.deepEqual(all.filter((r) => !r.exact).slice(0, 3), [], 'the grader\'s Python differs from Blockly\'s');
  // And back to blocks (the Blocks tab after the Python tab): every program of the packs; the random ones as far
  // as the converter reaches (the rest are refused with a line, never changed).
  const stuck = all.filter((r) => !r.back_to_blocks);
  assert.deepEqual(stuck.filter((r) => !r.id.startsWith('random')).slice(0, 3), [], 'a pack\'s block program does not come back from its Python');
  for (const r of stuck) assert.ok(r.no_block.line >= 1 && r.no_block.code, `${r.id}: no line named`);
  const random = all.filter((r) => r.id.startsWith('random'));
  console.log(`back to blocks: ${random.length - stuck.length} of ${random.length} random block programs`);
  assert.ok(stuck.length <= random.length / 4, `only ${random.length - stuck.length} of ${random.length} random block programs come back:\n${stuck.slice(0, 3).map((r) => `${r.id} line ${r.no_block.line}: ${r.no_block.code}`).join('\n')}`);
});
