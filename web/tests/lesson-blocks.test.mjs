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
