// Browser tests: the real page in headless Chromium (playwright-core, Debian's /usr/bin/chromium).
// `cargo xtask test` builds the site, serves it and sets ARENA_URL; run alone with
// ARENA_URL=http://127.0.0.1:8080/ node --test web/tests/ while `cargo xtask serve` runs.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFile, mkdtemp } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { once } from 'node:events';
import { existsSync } from 'node:fs';
import { spawn, spawnSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { launchChromium, openPage as openPageIn, seriousViolations, url } from './page.mjs';

const repo = fileURLToPath(new URL('../../', import.meta.url));
const golden = JSON.parse(await readFile(repo + 'tests/wasm/golden.json', 'utf8'));
const follower = await readFile(repo + 'examples/line_follower.py', 'utf8');
// The `arena` binary `cargo xtask test` built (it says where: CARGO_TARGET_DIR may move it).
const arenaBin = process.env.ARENA_BIN ?? repo + 'target/release/arena';
let browser;

before(async () => { browser = await launchChromium(); });
after(async () => browser?.close());

const openPage = () => openPageIn(browser);

/// The line follower on line-oval for 20 s in the page (seed 1), checked against the native golden state hash.
async function runGoldenFollower(page) {
  const outcome = await page.evaluate((src) => {
    window.juniorArena.load('line-oval');
    window.juniorArena.setProgram('robot', src);
    return window.juniorArena.run({ seed: 1, duration: 20 });
  }, follower);
  assert.equal(outcome.state_hash, golden.cases['line-oval-python'].state_hash);
  return outcome;
}

/// Plays the loaded run at `speed` until it passes tick `tick`, pauses there and keeps a screenshot `shot` (for docs/).
async function watchUntil(page, { speed, tick, shot }) {
  await page.evaluate((s) => { window.juniorArena.handle.setSpeed(s); window.juniorArena.play(); }, speed);
  await page.waitForFunction((t) => window.juniorArena.state().tick > t, tick, { timeout: 60_000 });
  await page.evaluate(() => window.juniorArena.handle.pause());
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/' + shot });
}

test('the page loads on the WebGL2 path without console errors', async () => {
  const { page, problems, log } = await openPage();
  await page.waitForTimeout(500);
  assert.deepEqual(problems, []);
  assert.ok(log.some((l) => l.includes('backend: Gl')), 'expected the WebGL2 (GL) backend, log: ' + log.join(' | '));
  const scenarios = await page.evaluate(() => window.juniorArena.scenarios().map((s) => s.name));
  assert.ok(scenarios.includes('line-oval') && scenarios.includes('sandbox'));
  await page.close();
});

test('run() in the page gives the same state hash as the native simulator', async () => {
  const { page } = await openPage();
  const outcome = await runGoldenFollower(page);
  for (const field of ['scenario', 'seed', 'sim_secs', 'ticks', 'score', 'events', 'robots', 'console', 'errors']) {
    assert.ok(field in outcome, 'missing ' + field);
  }
  await page.close();
});

test('a soccer match in the page gives the native hash, a team score and referee calls', async () => {
  const { page } = await openPage();
  const golden_case = golden.cases['soccer-2v2-python'];
  const programs = {};
  for (const [slot, file] of Object.entries(golden_case.programs)) programs[slot] = await readFile(repo + file, 'utf8');
  const outcome = await page.evaluate(({ programs, seed, duration }) => {
    window.juniorArena.load('soccer-2v2');
    for (const [slot, source] of Object.entries(programs)) window.juniorArena.setProgram(slot, source);
    return window.juniorArena.run({ seed, duration });
  }, { programs, seed: golden_case.seed, duration: golden_case.duration_secs });
  assert.equal(outcome.state_hash, golden_case.state_hash);
  assert.deepEqual(Object.keys(outcome.score).sort(), ['blue', 'yellow']);
  const kinds = new Set(outcome.events.map((e) => e.kind));
  assert.ok(kinds.has('kickoff'), [...kinds].join(', '));
  // The console shows the referee's calls as they happen.
  await page.evaluate(() => { window.juniorArena.handle.setSpeed(0); window.juniorArena.play(); });
  await page.waitForSelector('#console .ref', { timeout: 30_000 });
  assert.match(await page.textContent('#score'), /Yellow \d+ – \d+ Blue/);
  await page.close();
});

test('the Soccer Simulation league plays in the page with its referee, as natively', async () => {
  const { page, problems } = await openPage();
  const golden_case = golden.cases['soccer-sim-python'];
  const striker = await readFile(repo + golden_case.programs.yellow1, 'utf8');
  const outcome = await page.evaluate(({ src, seed, duration }) => {
    window.juniorArena.load('soccer-sim');
    window.juniorArena.setProgram('yellow1', src);
    return window.juniorArena.run({ seed, duration });
  }, { src: striker, seed: golden_case.seed, duration: golden_case.duration_secs });
  assert.equal(outcome.state_hash, golden_case.state_hash);
  // Its referee draws who kicks off first and never calls out of bounds.
  const kinds = new Set(outcome.events.map((e) => e.kind));
  assert.ok(kinds.has('kickoff') && !kinds.has('out_of_bounds'), [...kinds].join(', '));
  await page.evaluate((src) => {
    window.juniorArena.load('soccer-sim');
    window.juniorArena.setProgram('yellow1', src);
    window.juniorArena.handle.setSpeed(0);
    window.juniorArena.play();
  }, striker);
  await page.waitForFunction(() => window.juniorArena.state().tick > 300, null, { timeout: 30_000 });
  assert.match(await page.textContent('#score'), /Yellow \d+ – \d+ Blue/);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/soccer-sim.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

test('the blocks cover every robot-API function', async () => {
  const { page } = await openPage();
  const [api, covered] = await page.evaluate(() => [window.juniorArena.apiFunctions(), window.juniorArena.blocks.functions()]);
  // print() is Blockly's own text_print block.
  const missing = api.filter((name) => !covered.includes(name) && name !== 'print');
  assert.deepEqual(missing, [], 'robot functions without a block');
  await page.close();
});

test('a Python error is marked on the line the interpreter reports', async () => {
  const { page } = await openPage();
  await page.evaluate(() => window.juniorArena.setProgram('robot', 'motors(20, 20)\nwait(50)\nmoters(1, 2)\n'));
  await page.click('#run');
  await page.waitForSelector('.cm-lintRange-error', { timeout: 20_000 });
  const marked = await page.evaluate(() => {
    const mark = document.querySelector('.cm-lintRange-error');
    return mark.closest('.cm-line').textContent;
  });
  assert.equal(marked, 'moters(1, 2)');
  const consoleText = await page.textContent('#console');
  assert.match(consoleText, /Line 3: 'moters'.*Did you mean motors\(\)\?/);
  await page.close();
});

test('the language switch changes the interface', async () => {
  const { page } = await openPage();
  await page.evaluate(() => window.juniorArena.load('line-oval'));
  await page.selectOption('#language', 'ja');
  assert.equal(await page.textContent('#run'), '実行');
  assert.equal(await page.getAttribute('html', 'lang'), 'ja');
  assert.match(await page.textContent('#score'), /走行距離 0 cm/, 'the score is translated too');
  assert.equal(await page.getAttribute('#arena-canvas', 'aria-label'), 'シミュレーター画面：フィールド、ロボット、センサー');
  await page.selectOption('#language', 'en');
  assert.equal(await page.textContent('#run'), 'Run');
  assert.match(await page.textContent('#score'), /distance travelled 0 cm/);
  await page.close();
});

test('work survives a reload', async () => {
  const { page } = await openPage();
  await page.click('#tab-python');
  await page.click('.cm-content');
  await page.keyboard.press('Control+End');
  await page.keyboard.type('\n# my note');
  await page.waitForTimeout(600);
  await page.reload();
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  assert.match(await page.textContent('.cm-content'), /# my note/);
  await page.close();
});

test('a Rescue Line course draws its tiles, scores like the native simulator and explains each point', async () => {
  const { page, problems } = await openPage();
  const golden_case = golden.cases['rescue-first-line-python'];
  const outcome = await page.evaluate((src) => {
    window.juniorArena.load('rescue-first-line');
    window.juniorArena.setProgram('robot', src);
    return window.juniorArena.run({ seed: 1, duration: 60 });
  }, follower);
  assert.equal(outcome.state_hash, golden_case.state_hash);
  assert.equal(outcome.score.total, 105);
  assert.ok(outcome.events.some((e) => e.kind === 'checkpoint' && e.points === 20));
  // Live: the score bar counts tiles and the console explains each call, in Japanese too.
  await page.evaluate((src) => { window.juniorArena.load('rescue-first-line'); window.juniorArena.setProgram('robot', src); }, follower);
  await page.evaluate(() => { window.juniorArena.handle.setSpeed(0); window.juniorArena.play(); });
  await page.waitForFunction(() => /exit reached/.test(document.querySelector('#score').textContent), null, { timeout: 30_000 });
  assert.match(await page.textContent('#score'), /Score 105 · tiles 8\/8/);
  assert.match(await page.textContent('#console'), /Checkpoint \[3, 1\]: 4 tiles × 5 points = 20/);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/rescue.png' });
  // Switching language re-tells the calls already made.
  await page.selectOption('#language', 'ja');
  await page.waitForFunction(() => document.querySelector('#console').textContent.includes('チェックポイント'));
  await page.selectOption('#language', 'en');
  assert.deepEqual(problems, []);
  await page.close();
});

test('the championship course with its evacuation zone runs in the browser as natively, victims and all', async () => {
  const { page, problems } = await openPage();
  const golden_case = golden.cases['rescue-championship-pro'];
  // The scenario's own robot program is bot:line-pro, the same as the golden case.
  const outcome = await page.evaluate((secs) => {
    window.juniorArena.load('rescue-championship');
    return window.juniorArena.run({ seed: 1, duration: secs });
  }, golden_case.duration_secs);
  assert.equal(outcome.state_hash, golden_case.state_hash);
  assert.equal(outcome.score.victims.rescued, 3);
  assert.ok(outcome.events.some((e) => e.kind === 'victim_rescued'));
  // Live, to the zone: victims, evacuation points, bricks and slopes are drawn.
  await page.evaluate(() => { window.juniorArena.load('rescue-championship'); window.juniorArena.handle.setSpeed(0); window.juniorArena.play(); });
  await page.waitForFunction(() => /evacuation point/.test(document.querySelector('#console').textContent), null, { timeout: 90_000 });
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/rescue-zone.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

test('a teacher builds a course in the course editor, sees it checked, and drives it in the simulator', async () => {
  const { page, problems } = await openPage();
  await page.click('#open-course-editor');
  await page.click('#course-new');
  const cell = (c, r) => `#course-grid [data-at="${c},${r}"]`;
  // Three straight tiles: the line runs out at the third, and the check says where.
  await page.click('.palette-tile[data-tile="tile-0"]');
  for (const c of [0, 1, 2]) await page.click(cell(c, 0));
  await page.waitForSelector('#course-status.bad');
  assert.ok(await page.$(cell(2, 0) + '.bad'), 'the tile where the line ends is marked');
  assert.match(await page.textContent('#course-problems'), /\(2, 0\)/);
  // The exit tile, turned once by clicking it again, closes the course.
  await page.click('.palette-tile[data-tile="exit"]');
  await page.click(cell(3, 0));
  await page.click(cell(3, 0));
  await page.waitForSelector('#course-status.fine');
  assert.deepEqual(await page.$$eval('#course-grid .order', (els) => els.map((e) => e.textContent)), ['1', '2', '3', '4']);
  await page.click('.tool[data-tool="checkpoint"]');
  await page.click(cell(2, 0));
  await page.click('.tool[data-tool="obstacle"]');
  await page.click(cell(1, 0));
  const course = await page.evaluate(() => window.juniorArena.courseEditor.course());
  assert.deepEqual(course.tiles.map((t) => [t.at, t.tile, t.turns ?? 0]), [[[0, 0], 'tile-0', 0], [[1, 0], 'tile-0', 0], [[2, 0], 'tile-0', 0], [[3, 0], 'exit', 1]]);
  assert.equal(course.tiles[2].checkpoint, true);
  assert.equal(course.tiles[1].obstacles, 1);
  await page.waitForSelector('#course-status.fine');
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/course-editor.png' });
  // Try it: the simulator loads it with the line-pro bot and drives to the exit, round the brick.
  await page.click('#course-try');
  assert.equal(await page.isHidden('#course-editor'), true);
  assert.equal(await page.inputValue('#scenario'), 'my-course');
  const outcome = await page.evaluate(() => window.juniorArena.run({}));
  const kinds = outcome.events.map((e) => e.kind);
  assert.ok(kinds.includes('exit'), kinds.join(', '));
  assert.ok(kinds.includes('obstacle') && kinds.includes('checkpoint'), kinds.join(', '));
  // Nothing is lost on a reload: the course and the scenario are still there.
  await page.reload();
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  assert.equal(await page.inputValue('#scenario'), 'my-course');
  await page.click('#open-course-editor');
  assert.equal((await page.evaluate(() => window.juniorArena.courseEditor.course())).tiles.length, 4);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the course editor lays an evacuation zone and opens built-in courses', async () => {
  const { page, problems } = await openPage();
  await page.click('#open-course-editor');
  // Every built-in course is offered (the list comes from the app, not a copy in the page).
  const offered = await page.$$eval('#course-builtin option', (els) => els.map((o) => o.value).filter(Boolean));
  for (const name of ['rescue-first-line', 'rescue-sharp-corners', 'rescue-zone', 'rescue-championship']) {
    assert.ok(offered.includes(name), `${name} in ${offered}`);
  }
  await page.selectOption('#course-builtin', 'rescue-zone');
  await page.waitForSelector('#course-status.fine');
  assert.equal(await page.$$eval('#course-grid img', (els) => els.length), 19);
  await page.click('#course-new');
  await page.click('.tool[data-tool="zone"]');
  await page.click('#course-grid [data-at="1,1"]');
  const course = await page.evaluate(() => window.juniorArena.courseEditor.course());
  const zone = course.tiles.filter((t) => t.tile.startsWith('ev'));
  assert.equal(zone.length, 12);
  assert.deepEqual(zone.filter((t) => t.tile === 'ev3').map((t) => [t.at, t.turns ?? 0]), [[[1, 1], 3], [[4, 1], 0], [[1, 3], 2], [[4, 3], 1]]);
  assert.deepEqual(course.victims, { live: 2, dead: 1 });
  // A zone alone is not a course: the check says what is missing.
  assert.match(await page.textContent('#course-problems'), /after_zone|no way out|start/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('line sumo runs in the page as natively and the judge\'s calls are explained', async () => {
  const { page, problems } = await openPage();
  const golden_case = golden.cases['line-sumo-python'];
  const programs = {};
  for (const [slot, file] of Object.entries(golden_case.programs)) programs[slot] = await readFile(repo + file, 'utf8');
  const outcome = await page.evaluate(({ programs, seed, duration }) => {
    window.juniorArena.load('line-sumo');
    for (const [slot, source] of Object.entries(programs)) window.juniorArena.setProgram(slot, source);
    return window.juniorArena.run({ seed, duration });
  }, { programs, seed: golden_case.seed, duration: golden_case.duration_secs });
  assert.equal(outcome.state_hash, golden_case.state_hash);
  assert.ok(outcome.score.left.held_secs > 10, JSON.stringify(outcome.score));
  await page.evaluate(() => { window.juniorArena.handle.setSpeed(0); window.juniorArena.play(); });
  await page.waitForFunction(() => /holds the circle/.test(document.querySelector('#console').textContent), null, { timeout: 60_000 });
  assert.match(await page.textContent('#score'), /held the circle/);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/line-sumo.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

test('a duet to a built-in song: both robots programmed in the page, the music scheduled, feedback shown', async () => {
  const { page, problems } = await openPage();
  const left = await readFile(repo + 'examples/dance/duet_left.py', 'utf8');
  const right = await readFile(repo + 'examples/dance/duet_right.py', 'utf8');
  await page.evaluate(() => window.juniorArena.load('line-oval'));
  assert.equal(await page.isVisible('#song'), false, 'no song picker without music');
  await page.evaluate(() => window.juniorArena.load('dance-stage'));
  assert.equal(await page.isVisible('#song'), true, 'a dance scenario shows the song picker');
  await page.evaluate(() => window.juniorArena.music.setSong('waltz'));
  // Program robot2, then robot1, through the slot picker, as a student would.
  await page.evaluate((src) => { window.juniorArena.slot('robot2'); window.juniorArena.setProgram('robot2', src); }, right);
  await page.evaluate((src) => { window.juniorArena.slot('robot1'); window.juniorArena.setProgram('robot1', src); }, left);
  await page.click('#run');
  await page.waitForFunction(() => window.juniorArena.state().tick > 300, null, { timeout: 30_000 });
  const state = await page.evaluate(() => window.juniorArena.state());
  assert.equal(state.outcome.robots.length, 2, 'robot2 joined with its program');
  assert.ok(await page.evaluate(() => window.juniorArena.music.scheduled()) > 5, 'notes were handed to WebAudio');
  assert.match(await page.textContent('#score'), /on the beat \d+ %/);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/dance.png' });
  // The same duet headless gives the feedback the CLI gives.
  const outcome = await page.evaluate(() => window.juniorArena.run({}));
  assert.equal(outcome.score.metrics.coordination, 1);
  assert.ok(outcome.events.some((e) => e.kind === 'beat') && outcome.events.some((e) => e.kind === 'move_change'));
  // Played to the end: the feedback with its tips appears in the console.
  await page.selectOption('#speed', '0');
  await page.waitForFunction(() => /Feedback on the routine/.test(document.querySelector('#console').textContent), null, { timeout: 90_000 });
  assert.match(await page.textContent('#console'), /Tip:/);
  // The judges' sheets open in a new tab, with the team's name, fields that add up, and a CSV download.
  page.once('dialog', (dialog) => dialog.accept('Stars'));
  const [sheets] = await Promise.all([page.context().waitForEvent('page'), page.click('#judges-sheets')]);
  await sheets.waitForLoadState();
  assert.match(await sheets.textContent('h1'), /Stars/);
  assert.equal(await sheets.locator('section.sheet').count(), 3);
  const first = sheets.locator('section.sheet').first();
  await first.locator('[name=visual]').fill('10');
  await first.locator('[name=interaction]').fill('9');
  await first.locator('[name=restarts]').fill('1');
  assert.equal(await first.locator('.sum').textContent(), '16');
  // The official 2025 row texts; the automatic feedback comes after the judges' sheets, not above them.
  assert.match(await first.textContent(), /Visual Impact and Quality of the Whole Performance/);
  assert.match(await first.textContent(), /Props are interactive and add value to the performance/);
  assert.ok(await sheets.evaluate(() => {
    const all = document.querySelectorAll('section.sheet');
    return Boolean(all[all.length - 1].compareDocumentPosition(document.querySelector('section.feedback')) & Node.DOCUMENT_POSITION_FOLLOWING);
  }), 'feedback after the last sheet');
  // A mark over its row's maximum is flagged, counted as the maximum, and stops the CSV download.
  await first.locator('[name=visual]').fill('15');
  assert.equal(await first.locator('[name=visual]').getAttribute('aria-invalid'), 'true');
  assert.equal(await first.locator('.sum').textContent(), '18', '12 + 9 - 3');
  assert.match(await first.locator('.problems').textContent(), /Visual impact: 15 is over the most this row gives, 12/);
  let refused = '';
  sheets.once('dialog', (dialog) => { refused = dialog.message(); dialog.accept(); });
  await sheets.click('#csv');
  assert.match(refused, /nothing was downloaded/);
  await first.locator('[name=visual]').fill('10');
  assert.equal(await first.locator('[name=visual]').getAttribute('aria-invalid'), 'false');
  assert.equal(await first.locator('.problems').textContent(), '');
  await first.locator('[name=comments]').fill('Lovely costumes, "wobbly" lift');
  await sheets.selectOption('[name=performance]', '2');
  const [download] = await Promise.all([sheets.waitForEvent('download'), sheets.click('#csv')]);
  const csv = await readFile(await download.path(), 'utf8');
  assert.match(csv.split('\n')[0], /,comments,length_override,performance$/);
  assert.match(csv.split('\n')[1], /^Stars,1,10,9,0,0,0,0,1,0,0,[0-9.]+,"Lovely costumes, ""wobbly"" lift",,2$/);
  await sheets.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/judges-sheet.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

/// A WAV file: `secs` of a drum hit on each of `times` (seconds).
function clickTrackWav(times, secs, rate = 22050) {
  const n = secs * rate;
  const data = Buffer.alloc(44 + 2 * n);
  data.write('RIFF', 0); data.writeUInt32LE(36 + 2 * n, 4); data.write('WAVEfmt ', 8);
  data.writeUInt32LE(16, 16); data.writeUInt16LE(1, 20); data.writeUInt16LE(1, 22); data.writeUInt32LE(rate, 24);
  data.writeUInt32LE(2 * rate, 28); data.writeUInt16LE(2, 32); data.writeUInt16LE(16, 34); data.write('data', 36);
  data.writeUInt32LE(2 * n, 40);
  let x = 3;
  const noise = () => { x = (x * 1103515245 + 12345) >>> 0; return x / 2 ** 31 - 1; };
  const samples = new Float32Array(n);
  for (const t of times) {
    const start = Math.round(t * rate);
    for (let i = 0; i < rate * 0.03 && start + i < n; i++) samples[start + i] += 0.8 * noise() * Math.exp(-i / (rate * 0.006));
  }
  for (let i = 0; i < n; i++) data.writeInt16LE(Math.max(-32767, Math.min(32767, Math.round((samples[i] + 0.01 * noise()) * 32767))), 44 + 2 * i);
  return data;
}

test('a team\'s own recording: its beats are found, used for the routine and kept with the scenario', async () => {
  const { page, problems } = await openPage();
  await page.evaluate(() => window.juniorArena.load('dance-stage'));
  // 32 beats at 100 bpm from 0.4 s, then the band speeds up to 130 bpm.
  const hits = [];
  for (let k = 0; k < 32; k++) hits.push(0.4 + k * 0.6);
  for (let k = 0; k < 32; k++) hits.push(19.6 + (k * 60) / 130);
  await page.setInputFiles('#own-music-file', { name: 'our-song.wav', mimeType: 'audio/wav', buffer: clickTrackWav(hits, 36) });
  await page.waitForFunction(() => document.querySelector('#own-music-bpm').value !== '', null, { timeout: 30_000 });
  const bpm = Number(await page.inputValue('#own-music-bpm'));
  assert.ok(Math.abs(bpm - 100) <= 1, `detected ${bpm} bpm`);
  assert.match(await page.textContent('#own-music-status'), /130 bpm from beat 32/);
  await page.click('#own-music-apply');
  const song = await page.evaluate(() => JSON.parse(window.juniorArena.handle.music()));
  assert.equal(song.name, 'my-music');
  assert.equal(song.tempo.length, 2, JSON.stringify(song.tempo));
  assert.equal(await page.inputValue('#song'), 'my-music');
  // A routine on the recording's beats: beat 8 is at 0.4 s + 8 × 0.6 s, beat 40 eight beats of 130 bpm after 19.6 s.
  const outcome = await page.evaluate(() => {
    window.juniorArena.setProgram('robot1', 'wait_until_beat(8)\nprint(time())\nwait_until_beat(40)\nprint(time())\n');
    return window.juniorArena.run({ duration: 25 });
  });
  const [beat8, beat40] = outcome.console.map((line) => Number(line.text));
  assert.ok(Math.abs(beat8 - 5200) <= 30, `beat 8 at ${beat8} ms`);
  assert.ok(Math.abs(beat40 - (19600 + 8 * 60000 / 130)) <= 30, `beat 40 at ${beat40} ms`);
  await page.reload();
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  assert.equal((await page.evaluate(() => JSON.parse(window.juniorArena.handle.music()))).name, 'my-music', 'the beats are kept');
  assert.deepEqual(problems, []);
  await page.close();
});

test('a performer walks the stage on the beat, the robot waves at her and pushes a gift, as natively', async () => {
  const { page, problems } = await openPage();
  const golden_case = golden.cases['dance-performer-python'];
  const routine = await readFile(repo + golden_case.programs.robot1, 'utf8');
  const outcome = await page.evaluate(({ routine, seed, duration }) => {
    window.juniorArena.load('dance-performer');
    window.juniorArena.setProgram('robot1', routine);
    return window.juniorArena.run({ seed, duration });
  }, { routine, seed: golden_case.seed, duration: golden_case.duration_secs });
  assert.equal(outcome.state_hash, golden_case.state_hash);
  assert.ok(outcome.events.some((e) => e.kind === 'led' && e.color === 'pink'), 'the robot waved at Aiko');
  // Watched at speed: Aiko half way across the stage, the robot turned to face her.
  await watchUntil(page, { speed: 4, tick: 1100, shot: 'dance-performer.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

test('a student picks a lesson, gets hints, checks a solution with ticks and crosses and hands it in', async () => {
  const { page, problems } = await openPage();
  const arenaHeight = async () => (await page.locator('#arena-canvas').boundingBox()).height;
  const closedHeight = await arenaHeight();
  await page.click('#open-lessons');
  assert.equal(await page.locator('.lesson-card').count(), 49, 'four packs, 49 lessons');
  // The picker lies over the page: the arena keeps its size. Escape closes it and gives the keyboard back.
  assert.equal(await arenaHeight(), closedHeight, 'the arena is not squeezed while the picker is open');
  assert.equal(await page.getAttribute('#open-lessons', 'aria-expanded'), 'true');
  await page.keyboard.press('Escape');
  assert.ok(await page.locator('#lesson-picker').isHidden(), 'Escape closes the picker');
  assert.equal(await page.getAttribute('#open-lessons', 'aria-expanded'), 'false');
  assert.equal(await page.evaluate(() => document.activeElement?.id), 'open-lessons');
  await page.click('#open-lessons');
  await page.selectOption('#lesson-pack-filter', 'first-steps');
  await page.selectOption('#lesson-skill-filter', 'mechanics');
  assert.equal(await page.locator('.lesson-card').count(), 2, 'two First steps lessons train mechanics');
  await page.selectOption('#lesson-skill-filter', '');
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/lesson-picker.png' });
  await page.click('.lesson-card[data-lesson="first-steps#drive-forward"]');
  assert.match(await page.textContent('#lesson-title'), /Drive to the green spot/);
  assert.match(await page.inputValue('#scenario'), /^lesson:first-steps#drive-forward$/);
  // The starter is in the editor; only the lesson's blocks are offered.
  assert.match(await page.evaluate(() => window.juniorArena.state().scenario), /lesson:first-steps#drive-forward/);
  await page.click('#lesson-hint');
  assert.equal(await page.locator('.lesson-hint').count(), 1);
  // The starter does not pass: a cross, with what happened.
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade');
  assert.match(await page.textContent('#lesson-results'), /not yet/);
  assert.ok(await page.locator('#lesson-results li.failed').count() >= 1);
  // The solution passes, as `arena grade` says (the same grader in wasm).
  await page.evaluate(() => window.juniorArena.setProgram('robot', 'motors(50, 50)\nwait(5000)\nstop()\n'));
  await page.click('#lesson-check');
  await page.waitForFunction(() => /Passed: 100/.test(document.querySelector('#lesson-results').textContent));
  assert.equal(await page.locator('#lesson-results li.failed').count(), 0);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/lesson.png' });
  // Handing in saves a file `arena grade` reads: the lesson, the Python and the grade.
  page.once('dialog', (dialog) => dialog.accept('Aiko'));
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#lesson-export')]);
  assert.equal(download.suggestedFilename(), 'Aiko-first-steps_drive-forward.submission.json');
  const file = JSON.parse(await readFile(await download.path(), 'utf8'));
  assert.equal(file.format, 'junior-arena-submission');
  assert.equal(file.lesson, 'first-steps#drive-forward');
  assert.equal(file.grade.score, 100);
  // The teacher's `arena grade` gives the same grade for the file (the binary the Rust tests built).
  const arena = arenaBin;
  if (existsSync(arena)) {
    const native = spawnSync(arena, ['grade', '--submission', await download.path(), '--json'], { encoding: 'utf8' });
    assert.equal(native.status, 0, native.stderr);
    assert.deepEqual(JSON.parse(native.stdout), file.grade, 'the same grade in the browser and in arena grade');
  }
  // Progress is kept: after a reload the lesson is open again and the picker shows it passed.
  await page.reload();
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  assert.match(await page.textContent('#lesson-title'), /Drive to the green spot/);
  await page.click('#open-lessons');
  assert.match(await page.textContent('.lesson-card[data-lesson="first-steps#drive-forward"] .lesson-mark'), /✓/);
  // And how far the student is through each pack.
  const through = await page.locator('.lesson-pack-progress').first().textContent();
  assert.match(through, /^ ?1 of \d+ lessons passed$/, through);
  await page.keyboard.press('Escape');
  // In Japanese, the lesson and the grader's messages are Japanese.
  await page.selectOption('#language', 'ja');
  assert.match(await page.textContent('#lesson-title'), /緑の点/);
  await page.click('#lesson-check');
  await page.waitForFunction(() => /合格/.test(document.querySelector('#lesson-results').textContent));
  assert.deepEqual(problems, []);
  await page.close();
});

test('a lesson that starts in blocks offers only its blocks, counts them and shows the run a check failed', async () => {
  const { page, problems } = await openPage();
  const pack = JSON.parse(await readFile(repo + 'lessons/packs/first-steps.json', 'utf8'));
  const lesson = pack.lessons.find((l) => l.id === 'square-dance');
  await page.evaluate(() => window.juniorArena.lessons.open('first-steps#square-dance'));
  // The starter is in the block editor, and its Python is the pack's.
  assert.equal(await page.evaluate(() => window.juniorArena.blocks.tab()), 'blocks');
  assert.equal(await page.evaluate(() => window.juniorArena.blocks.python()), lesson.starter.python);
  // Only the lesson's robot blocks are offered: motors, wait and stop (and "forever", a loop); no sensors, no
  // dance moves.
  const toolbox = await page.evaluate(() => window.juniorArena.blocks.toolbox());
  const offered = ['robot_forever', 'robot_motors', 'robot_stop', 'robot_wait'];
  assert.deepEqual([...toolbox.find((c) => c.name === 'Motion').blocks].sort(), offered);
  const robotBlocks = toolbox.flatMap((c) => c.blocks).filter((type) => type.startsWith('robot_'));
  assert.deepEqual([...new Set(robotBlocks)].sort(), offered);
  assert.ok(!toolbox.some((c) => c.name === 'Sensing' || c.name === 'Dance'), JSON.stringify(toolbox));
  assert.ok(toolbox.some((c) => c.name === 'Loops'));
  // The starter fails; the run behind a failed check is one click away, and plays in the simulator.
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade');
  assert.match(await page.textContent('#lesson-results'), /not yet/);
  assert.equal(await page.locator('#lesson-results .lesson-watch').count(), 1, 'one run, shown under the first check it failed');
  await page.click('#lesson-results .lesson-watch');
  assert.match(await page.textContent('.lesson-watching'), /Press Run to try your program again/);
  await page.waitForFunction(() => window.juniorArena.state().shown_tick > 30);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/lesson-blocks.png' });
  // Run goes back to the lesson with the student's program.
  await page.click('#run');
  assert.equal(await page.evaluate(() => window.juniorArena.state().scenario), 'lesson:first-steps#square-dance');
  assert.equal(await page.locator('.lesson-watching').count(), 0);
  // The solution in blocks passes, its 6 blocks under the budget of 8, and `arena grade` agrees on the file.
  await page.evaluate((blocks) => window.juniorArena.blocks.load(blocks), lesson.solution.blocks);
  assert.equal(await page.evaluate(() => window.juniorArena.blocks.python()), lesson.solution.python);
  await page.click('#lesson-check');
  await page.waitForFunction(() => /Passed: 100/.test(document.querySelector('#lesson-results').textContent));
  assert.match(await page.textContent('#lesson-results'), /Blocks: 6\./);
  page.once('dialog', (dialog) => dialog.accept('Ren'));
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#lesson-export')]);
  const file = JSON.parse(await readFile(await download.path(), 'utf8'));
  assert.ok(file.blocks?.blocks, 'the blocks are handed in');
  const arena = arenaBin;
  if (existsSync(arena)) {
    const native = spawnSync(arena, ['grade', '--submission', await download.path(), '--json'], { encoding: 'utf8' });
    assert.equal(native.status, 0, native.stderr);
    assert.deepEqual(JSON.parse(native.stdout), file.grade, 'the same grade (and block count) in arena grade');
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('a soccer lesson is graded in a worker: the page stays usable until the grade comes', async () => {
  const { page, problems } = await openPage();
  await page.evaluate(() => window.juniorArena.lessons.open('soccer#goalie'));
  assert.match(await page.textContent('#lesson-title'), /Be the goalie/);
  await page.click('#lesson-check');
  // While three matches are played in the worker, hints still open.
  await page.click('#lesson-hint');
  assert.equal(await page.locator('.lesson-hint').count(), 1);
  assert.equal(await page.locator('#lesson-results li.checking').count(), 1, 'still checking');
  await page.waitForSelector('#lesson-results li.grade', { timeout: 120_000 });
  assert.match(await page.textContent('#lesson-results'), /not yet/, 'the starter stands still and does not win');
  assert.match(await page.textContent('#lesson-results'), /matches/);
  assert.match(await page.textContent('#lesson-results .lesson-watch'), /Watch this match \(seed \d+\)/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a team lesson runs the editor\'s program on both robots of the team', async () => {
  const { page, problems } = await openPage();
  await page.evaluate(() => window.juniorArena.lessons.open('soccer#switch-roles'));
  assert.match(await page.textContent('#lesson-title'), /switch roles by radio/);
  await page.evaluate(() => window.juniorArena.setProgram('yellow1', 'led("green")\nwhile True:\n    wait(100)\n'));
  await page.click('#run');
  await page.waitForFunction(() => window.juniorArena.state().tick > 50, null, { timeout: 30_000 });
  const lit = await page.evaluate(() => window.juniorArena.state().outcome.events
    .filter((e) => e.kind === 'led' && e.color === 'green').map((e) => e.slot).sort());
  assert.deepEqual(lit, ['yellow1', 'yellow2'], 'the team-mate runs the same program');
  assert.deepEqual(problems, []);
  await page.close();
});

test('the ramps lesson: the gentle starter stalls, power that follows tilt() passes, and the robot is seen on the ramp', async () => {
  const { page, problems } = await openPage();
  await page.click('#open-lessons');
  await page.click('.lesson-card[data-lesson="rescue-line#ramps"]');
  assert.match(await page.textContent('#lesson-title'), /Ramps and a seesaw/);
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade');
  assert.match(await page.textContent('#lesson-results'), /not yet/);
  const pack = JSON.parse(await readFile(repo + 'lessons/packs/rescue-line.json', 'utf8'));
  const solution = pack.lessons.find((l) => l.id === 'ramps').solution.python;
  await page.evaluate((src) => window.juniorArena.setProgram('robot', src), solution);
  await page.click('#lesson-check');
  await page.waitForFunction(() => /Passed: 100/.test(document.querySelector('#lesson-results').textContent), null, { timeout: 60_000 });
  assert.match(await page.textContent('#lesson-results'), /needs the tilt sensor/);
  // Watched: half way up the 25° ramp the readings say so.
  await watchUntil(page, { speed: 4, tick: 520, shot: 'rescue-ramps.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

test('the white-line lesson: with the ball by the side line the starter goes out of bounds, the solution backs off and waits for the ball', async () => {
  const { page, problems } = await openPage();
  await page.evaluate(() => window.juniorArena.lessons.open('soccer#white-line'));
  assert.match(await page.textContent('#lesson-title'), /Stay inside the white line/);
  await page.waitForSelector('#setup', { state: 'visible' });
  const names = await page.$$eval('#setup option', (options) => options.map((o) => o.textContent));
  const byTheLine = names.findIndex((name) => /behind you by the left side line/.test(name));
  assert.ok(byTheLine > 0, names.join(' | '));
  await page.selectOption('#setup', String(byTheLine));
  const pack = JSON.parse(await readFile(repo + 'lessons/packs/soccer.json', 'utf8'));
  const lesson = pack.lessons.find((l) => l.id === 'white-line');
  const outs = async (source) => {
    await page.evaluate((src) => window.juniorArena.setProgram('yellow1', src), source);
    const outcome = await page.evaluate(() => window.juniorArena.run({ duration: 15 }));
    return outcome.events.filter((e) => e.kind === 'out_of_bounds').length;
  };
  assert.ok(await outs(lesson.starter.python) > 0, 'the starter never looks at the floor and touches the wall');
  assert.equal(await outs(lesson.solution.python), 0, 'the solution backs away from the line');
  // Watched: backed off the line, the robot waits while the wedge rolls the ball back into the field.
  await page.evaluate((src) => window.juniorArena.setProgram('yellow1', src), lesson.solution.python);
  await watchUntil(page, { speed: 2, tick: 200, shot: 'soccer-white-line.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

test("over the classroom server's rate limit (a class arriving at once): the kept copy instead of a refusal, refused tiles asked again", async () => {
  const context = await browser.newContext({ viewport: { width: 1366, height: 768 } });
  // The server refuses one tile once, as it does when a whole class fills its offline caches together.
  let tileRefusals = 0;
  await context.route(/\/tiles\/007\.png$/, (route) => {
    if (tileRefusals++ === 0) return route.fulfill({ status: 429, headers: { 'retry-after': '1' }, body: 'Too many requests' });
    return route.continue();
  });
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(url);
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  await page.waitForFunction(() => navigator.serviceWorker?.controller != null, null, { timeout: 90_000 });
  // The refused tile is asked for again after the server's Retry-After, and kept.
  for (let i = 0; i < 180 && !(await page.evaluate(async () => Boolean(await caches.match('tiles/007.png')))); i += 1) {
    await page.waitForTimeout(500);
  }
  assert.ok(await page.evaluate(async () => Boolean(await caches.match('tiles/007.png'))), 'the refused tile was never kept');
  assert.ok(tileRefusals >= 2, `the tile was asked for ${tileRefusals} time(s)`);
  // Now the server refuses the page's biggest files: the page still starts, from the kept copies.
  const refused = [];
  await context.route(/\/(app\.js|pkg\/arena_web_bg\.wasm|style\.css)$/, (route) => {
    refused.push(new URL(route.request().url()).pathname);
    return route.fulfill({ status: 429, headers: { 'retry-after': '1' }, body: 'Too many requests' });
  });
  const fromWorker = [];
  page.on('response', (response) => { if (response.url().endsWith('/app.js') && response.fromServiceWorker()) fromWorker.push(response.status()); });
  await page.reload();
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  assert.deepEqual(refused.sort(), ['/app.js', '/pkg/arena_web_bg.wasm', '/style.css']);
  assert.deepEqual(fromWorker, [200], 'app.js came from the offline cache');
  await runGoldenFollower(page);
  assert.deepEqual(problems, []);
  await context.close();
});

test('offline: after the first visit the page loads, runs, checks a lesson and says the class is unreachable with the server gone', async () => {
  // A classroom server of its own, so that stopping it leaves the other tests' server running.
  const data = await mkdtemp(join(tmpdir(), 'arena-offline-'));
  const server = spawn(arenaBin, ['serve', '--addr', '127.0.0.1:0', '--site', repo + 'web/dist', '--data', data, '--workers', '0'],
    { stdio: ['ignore', 'pipe', 'inherit'] });
  const own = await new Promise((resolve, reject) => {
    let out = '';
    server.stdout.on('data', (chunk) => {
      out += chunk;
      const address = out.match(/on (http:\/\/127\.0\.0\.1:\d+\/)/);
      if (address) resolve(address[1]);
    });
    server.on('exit', (code) => reject(new Error(`the server stopped (${code}): ${out}`)));
  });
  const context = await browser.newContext({ viewport: { width: 1366, height: 768 } });
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(own);
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  assert.equal(await page.isVisible('#offline-note'), false, 'online, no offline note');
  // The offline cache is filled and the page is under its worker.
  await page.waitForFunction(() => navigator.serviceWorker?.controller !== null && navigator.serviceWorker?.controller !== undefined,
    null, { timeout: 90_000 });
  const manifest = await page.evaluate(async () => (await fetch('manifest.webmanifest')).json());
  assert.equal(manifest.name, 'Junior Arena');
  // A student who joined a class on this computer before.
  await page.evaluate(() => localStorage.setItem('junior-arena:class-session',
    JSON.stringify({ token: 'gone', code: 'ABC234', className: '5B robotics', nickname: 'aiko', pin: '123456' })));
  // The network drops and the server is gone.
  server.kill();
  await once(server, 'exit');
  await context.setOffline(true);
  await page.reload();
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  // The note comes from navigator.onLine or from a request to the server that cannot get through.
  await page.waitForSelector('#offline-note:not([hidden])', { timeout: 10_000 });
  assert.match(await page.textContent('#offline-note'), /You are offline/);
  // The simulator runs as online, to the same state hash as the native simulator.
  await runGoldenFollower(page);
  // A lesson is checked by the grader's worker, its wasm from the cache too.
  await page.evaluate(() => window.juniorArena.lessons.open('first-steps#drive-forward'));
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade', { timeout: 90_000 });
  // The Class button stays and says the class cannot be reached; handing in says the work is kept.
  assert.equal(await page.isVisible('#open-class'), true);
  await page.click('#open-class');
  assert.match(await page.textContent('#class-panel'), /aiko in 5B robotics: the classroom server does not answer/);
  await page.click('#lesson-hand-in');
  await page.waitForFunction(() => /Your work stays saved in this browser/.test(document.querySelector('.lesson-handed-in')?.textContent ?? ''));
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/offline.png' });
  // The teacher's dashboard needs the server: offline it fails as any page would, not as the student app.
  const dashboard = await context.newPage();
  await assert.rejects(dashboard.goto(own + 'teacher.html'));
  await dashboard.close();
  assert.deepEqual(problems, []);
  await context.close();
});

test('a course lesson: the student builds a course in the editor, watches both robots on it and checks it', async () => {
  const { page, problems } = await openPage();
  await page.evaluate(() => localStorage.removeItem('junior-arena:course-editor'));
  await page.evaluate(() => window.juniorArena.lessons.open('rescue-line#break-the-robot'));
  assert.match(await page.textContent('#lesson-title'), /Build a course that breaks a robot/);
  assert.equal(await page.textContent('#lesson-check'), 'Check my course');
  // No course yet: the check says where to build one.
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade');
  assert.match(await page.textContent('#lesson-results'), /There is no course in this hand-in/);
  // The editor opens on the lesson's starter course: the first course, which is built in.
  await page.click('#lesson-build-course');
  assert.equal(await page.isVisible('#course-editor'), true);
  assert.equal((await page.evaluate(() => window.juniorArena.courseEditor.course())).tiles.length, 9);
  await page.click('#course-close');
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade');
  assert.match(await page.textContent('#lesson-results'), /built-in course rescue-first-line unchanged/);
  // A brick on the straight before the first curve: line-basic pushes against it, line-pro goes round.
  await page.click('#lesson-build-course');
  await page.click('.tool[data-tool="obstacle"]');
  await page.click('#course-grid [data-at="1,0"]');
  await page.click('#course-close');
  await page.click('.lesson-drive-course[data-bot="bot:line-basic"]');
  await page.waitForFunction(() => window.juniorArena.state().tick > 300, null, { timeout: 30_000 });
  assert.match(await page.textContent('.lesson-driving'), /line-basic is driving your course/);
  assert.equal(await page.isVisible('#lesson-title'), true, 'the lesson stays open beside the run');
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade.passed', { timeout: 60_000 });
  assert.match(await page.textContent('#lesson-results'), /bot:line-pro: 0 lack of progress, exit reached: yes/);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/course-lesson.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

/// A teacher account `name` in the server's store (the one `cargo xtask test` gave it, or `cargo xtask serve`'s),
/// signed in on the dashboard in a browser context of its own, with a class `className` made: `{ context, teacher,
/// problems, code }` (the page's errors collect in `problems`).
async function teacherWithClass(name, password, className, viewport = { width: 1366, height: 768 }) {
  const data = process.env.ARENA_DATA_DIR ?? repo + 'arena-data';
  const added = spawnSync(arenaBin, ['teacher', 'add', name, '--password-stdin', '--data', data], { input: `${password}\n`, encoding: 'utf8' });
  assert.equal(added.status, 0, added.stderr);
  const context = await browser.newContext({ viewport });
  const teacher = await context.newPage();
  const problems = [];
  teacher.on('pageerror', (e) => problems.push(e.message));
  await teacher.goto(url + 'teacher.html');
  await teacher.fill('input[name=name]', name);
  await teacher.fill('input[name=password]', password);
  await teacher.click('button[type=submit]');
  await teacher.waitForSelector('text=Make a class');
  await teacher.fill('input[name=name]', className);
  await teacher.click('button[type=submit]');
  await teacher.waitForSelector('.join-code strong');
  const code = (await teacher.textContent('.join-code strong')).trim();
  return { context, teacher, problems, code };
}

test('a class on the classroom server: the teacher makes it, students join and hand in, a cup plays live', async () => {
  const shots = process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target';
  const { context: teacherContext, teacher, problems, code } = await teacherWithClass('ms-sato', 'tea-time-42', '5B robotics');
  assert.match(code, /^[A-Z2-9]{6}$/);
  // A student in a browser of her own (in `language`, if given) opens Class and joins with `classCode`.
  const joinClass = async (classCode, nickname, { language } = {}) => {
    const context = await browser.newContext({ viewport: { width: 1366, height: 768 } });
    if (language) await context.addInitScript((lang) => localStorage.setItem('junior-arena:language', lang), language);
    const page = await context.newPage();
    page.on('pageerror', (e) => problems.push(e.message));
    await page.goto(url);
    await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
    await page.waitForSelector('#open-class:not([hidden])');
    await page.click('#open-class');
    await page.fill('#class-panel input[name=code]', classCode);
    await page.fill('#class-panel input[name=nickname]', nickname);
    await page.click('#class-panel button[type=submit]');
    return { context, page };
  };
  // Two students, each in their own browser, join with the code and hand in a soccer lesson.
  const striker = await readFile(repo + 'examples/soccer/striker.py', 'utf8');
  const chaser = await readFile(repo + 'examples/soccer/chaser.py', 'utf8');
  for (const [nickname, program] of [['aiko', striker], ['ren', chaser]]) {
    const { context, page } = await joinClass(code.toLowerCase(), nickname);
    await page.waitForFunction(() => /Your PIN is \d{6}/.test(document.querySelector('#class-panel').textContent));
    await page.evaluate(() => window.juniorArena.lessons.open('soccer#beat-level1'));
    await page.evaluate((source) => window.juniorArena.setProgram(document.querySelector('#slot').value, source), program);
    // The report answer is typed under the question, kept over a reload, and handed in with the program.
    await page.click('.lesson-report summary');
    await page.fill('#lesson-report-answer', `${nickname}: my striker gets behind the ball first.`);
    if (nickname === 'aiko') {
      await page.reload();
      await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
      await page.evaluate(() => window.juniorArena.lessons.open('soccer#beat-level1'));
      assert.equal(await page.inputValue('#lesson-report-answer'), 'aiko: my striker gets behind the ball first.');
      assert.ok(await page.evaluate(() => document.querySelector('.lesson-report').open), 'an answer keeps the report open');
      await page.evaluate((source) => window.juniorArena.setProgram(document.querySelector('#slot').value, source), program);
      await page.locator('#lesson-report-answer').scrollIntoViewIfNeeded();
      await page.screenshot({ path: shots + '/report-box.png' });
    }
    // The page waits for the grade on the submission's event stream, not by asking again and again.
    const asked = [];
    page.on('request', (request) => {
      const path = new URL(request.url()).pathname;
      if (/^\/api\/submissions\/\d+(\/events)?$/.test(path)) asked.push(path);
    });
    await page.click('#lesson-hand-in');
    await page.waitForFunction(() => /Your teacher has your work: \d+ \/ 100/.test(document.querySelector('.lesson-handed-in')?.textContent ?? ''), null, { timeout: 120_000 });
    assert.ok(asked.length === 1 && asked[0].endsWith('/events'), `the page polled: ${asked.join(' ')}`);
    if (nickname === 'aiko') await page.screenshot({ path: shots + '/class-hand-in.png' });
    await context.close();
  }
  // A refusal is in the student's language: a wrong class code, in Japanese.
  {
    const { context, page } = await joinClass('QQQQQQ', 'hana', { language: 'ja' });
    await page.waitForFunction(() => /コード QQQQQQ のクラスはありません/.test(document.querySelector('#class-panel .class-message').textContent));
    await context.close();
  }
  // The dashboard shows both students with their grade for the lesson.
  await teacher.reload();
  await teacher.click(`button[data-code="${code}"]`);
  await teacher.waitForSelector('.progress-table');
  const table = await teacher.textContent('.progress-table');
  assert.match(table, /aiko/);
  assert.match(table, /ren/);
  assert.match(table, /Beat level 1|level 1/i);
  assert.match(await teacher.textContent('.problems'), /not yet for \d of 2/, 'where the class is stuck');
  assert.deepEqual(await seriousViolations(teacher), [], "the dashboard's class page: serious accessibility violations");
  // Their report answers, one per student, under the table (✎ in the table says who wrote one).
  assert.match(table, /✎/);
  const answers = await teacher.textContent('.report-answers');
  assert.match(answers, /aiko — .*/);
  assert.ok(await teacher.evaluate(() => document.querySelector('.report-answer').open), 'a few answers are shown open');
  assert.match(await teacher.textContent('.report-answer .report-text'), /my striker gets behind the ball first/);
  // The teacher publishes a lesson pack of her own; a student of the class finds it among the lessons, checks her
  // solution in the page and hands it in, graded by the server with the same pack.
  await teacher.setInputFiles('input[name=pack]', repo + 'examples/lesson-pack/class-extras.json');
  await teacher.waitForFunction(() => /Our class's extras \(class-extras\) — lessons: 1/.test(document.querySelector('.packs')?.textContent ?? ''));
  await teacher.screenshot({ path: shots + '/teacher-dashboard.png' });
  {
    const { context, page } = await joinClass(code, 'sora');
    await page.waitForFunction(() => /Your PIN is \d{6}/.test(document.querySelector('#class-panel').textContent));
    await page.click('#open-class');
    await page.click('#open-lessons');
    await page.click('.lesson-card[data-lesson="class-extras#drive-to-the-far-spot"]');
    assert.match(await page.textContent('#lesson-title'), /Drive to the far spot/);
    await page.evaluate(() => window.juniorArena.setProgram('robot', 'motors(50, 50)\nwait(7000)\nstop()\n'));
    await page.click('#lesson-check');
    await page.waitForFunction(() => /Passed: 100/.test(document.querySelector('#lesson-results').textContent), null, { timeout: 60_000 });
    await page.click('#lesson-hand-in');
    await page.waitForFunction(() => /Your teacher has your work: 100 \/ 100/.test(document.querySelector('.lesson-handed-in')?.textContent ?? ''), null, { timeout: 120_000 });
    // After a reload the class lesson is still open.
    await page.reload();
    await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
    assert.match(await page.textContent('#lesson-title'), /Drive to the far spot/);
    await context.close();
  }
  // A cup from their hand-ins: the standings fill in live on the projector.
  await teacher.fill('input[name=name] >> nth=-1', 'Friday cup');
  await teacher.selectOption('select[name=lesson]', 'soccer#beat-level1');
  await teacher.fill('input[name=minutes]', '1');
  await teacher.click('text=Start the competition');
  await teacher.waitForSelector('.standings-table');
  await teacher.waitForFunction(() => /All 2 matches played/.test(document.querySelector('.standings').textContent), null, { timeout: 120_000 });
  assert.equal(await teacher.locator('.standings-table tbody tr').count(), 2);
  await teacher.screenshot({ path: shots + '/standings.png' });
  // Every match opens in the simulator from its replay.
  const [match] = await Promise.all([teacherContext.waitForEvent('page'), teacher.click('.match-list a >> nth=0')]);
  await match.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  await match.waitForFunction(() => {
    const state = window.juniorArena.state();
    return state.scenario === 'soccer-1v1' && state.tick === 6000 && state.shown_tick > 0;
  }, null, { timeout: 60_000 });
  // Three more students hand in over the API (as a script would), so the knockout has byes and three rounds.
  const post = async (path, body, token) => {
    const response = await fetch(url + path.slice(1), { method: 'POST', body: JSON.stringify(body),
      headers: { 'content-type': 'application/json', ...(token ? { authorization: `Bearer ${token}` } : {}) } });
    if (!response.ok) assert.fail(`${path}: ${response.status} ${await response.text()}`);
    return response.json();
  };
  for (const [nickname, example] of [['mai', 'level2'], ['yuki', 'level1'], ['kenji', 'goalie']]) {
    const { token } = await post(`/api/classes/${code}/join`, { nickname });
    const python = await readFile(repo + `examples/soccer/${example}.py`, 'utf8');
    const { id } = await post('/api/submissions', { lesson: 'soccer#beat-level1', python }, token);
    for (let status = 'queued'; status === 'queued'; await new Promise((r) => setTimeout(r, 200))) {
      ({ status } = await (await fetch(`${url}api/submissions/${id}`, { headers: { authorization: `Bearer ${token}` } })).json());
    }
  }
  // A knockout: the bracket fills in as ties are decided, and names the champion.
  await teacher.click('text=Back to the class');
  await teacher.waitForSelector('select[name=lesson]');
  await teacher.fill('input[name=name] >> nth=-1', 'Knockout cup');
  await teacher.selectOption('select[name=lesson]', 'soccer#beat-level1');
  await teacher.selectOption('select[name=format]', 'knockout');
  await teacher.fill('input[name=minutes]', '1');
  await teacher.click('text=Start the competition');
  await teacher.waitForSelector('.bracket');
  await teacher.waitForFunction(() => /Champion: \w+/.test(document.querySelector('.standings').textContent), null, { timeout: 180_000 });
  const rounds = await teacher.locator('.bracket-round h4').allTextContents();
  assert.deepEqual(rounds, ['Quarter-finals', 'Semi-finals', 'Final']);
  await teacher.screenshot({ path: shots + '/bracket.png' });
  assert.deepEqual(problems, []);
  await teacherContext.close();
});

test('screenshot of the main screen for the README', async () => {
  const { page } = await openPage();
  await page.evaluate((src) => { window.juniorArena.load('line-oval'); window.juniorArena.setProgram('robot', src); }, follower);
  await page.click('#run');
  await page.selectOption('#speed', '4');
  await page.waitForTimeout(3500);
  await page.click('#pause');
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/screenshot.png' });
  const state = await page.evaluate(() => window.juniorArena.state());
  assert.ok(state.tick > 100, 'the simulation advanced: ' + state.tick);
  await page.close();
});

const n = (value) => ({ block: { type: 'math_number', fields: { NUM: value } } });
const op = (OP, A, B) => ({ block: { type: 'math_arithmetic', fields: { OP }, inputs: { A, B } } });
const lightError = () => op('MINUS', { block: { type: 'robot_light', fields: { I: 0 } } }, n(48));
const LINE_FOLLOWER_BLOCKS = {
  type: 'robot_forever',
  inputs: { DO: { block: {
    type: 'robot_motors',
    inputs: { LEFT: op('ADD', n(30), op('MULTIPLY', n(0.6), lightError())), RIGHT: op('MINUS', n(30), op('MULTIPLY', n(0.6), lightError())) },
    next: { block: { type: 'robot_wait', inputs: { MS: n(10) } } },
  } } },
};

test('a blocks program generates readable Python that follows the line', async () => {
  const { page, problems } = await openPage();
  const python = await page.evaluate((json) => {
    window.juniorArena.load('line-oval');
    window.juniorArena.blocks.clear();
    window.juniorArena.blocks.add(json);
    return window.juniorArena.blocks.python();
  }, LINE_FOLLOWER_BLOCKS);
  assert.match(python, /^while True:\n {2}motors\(30 \+ 0\.6 \* \(light\(0\) - 48\), 30 - 0\.6 \* \(light\(0\) - 48\)\)\n {2}wait\(10\)\n$/);
  // Blockly reports changes asynchronously; the live preview follows within a moment.
  await page.waitForFunction(() => document.querySelector('#blocks-python').textContent.includes('while True:'));
  const outcome = await page.evaluate(() => {
    window.juniorArena.runFromEditor();
    return window.juniorArena.run({ seed: 1, duration: 40 });
  });
  assert.deepEqual(outcome.errors, []);
  assert.ok(outcome.score.robot.on_line_pct > 90, JSON.stringify(outcome.score));
  assert.ok(outcome.score.robot.laps >= 1, JSON.stringify(outcome.score));
  assert.deepEqual(problems, []);
  await page.close();
});

test('typed Python goes back to blocks when every line has one; otherwise the page names the line and asks first', async () => {
  const { page, problems } = await openPage();
  await page.evaluate(() => { window.juniorArena.load('sandbox'); window.juniorArena.blocks.clear(); });
  await page.click('#tab-python');
  await page.click('.cm-content');
  await page.keyboard.type('motors(10, 10)  # typed by hand');
  // Every line has a block: the Blocks tab opens on them, without a question.
  let asked = [];
  page.on('dialog', (dialog) => { asked.push(dialog.message()); dialog.dismiss(); });
  await page.click('#tab-blocks');
  assert.deepEqual(asked, []);
  assert.equal(await page.getAttribute('#tab-blocks', 'aria-selected'), 'true');
  const made = await page.evaluate(() => window.juniorArena.blocks.save().blocks.blocks.map((b) => b.type));
  assert.deepEqual(made, ['robot_motors']);
  assert.equal(await page.evaluate(() => window.juniorArena.blocks.python()), 'motors(10, 10)\n');
  assert.match(await page.textContent('#status'), /blocks do not keep # comments/);
  assert.match(await page.evaluate(() => localStorage.getItem('junior-arena:work:sandbox:robot:python-backup')), /typed by hand/);
  // A line without a block: the question names it; Cancel stays in Python with the text as typed.
  await page.click('#tab-python');
  await page.click('.cm-content');
  await page.keyboard.press('Control+a');
  await page.keyboard.type('speeds = [10, 20]\nmotors(speeds[0], 10)');
  await page.click('#tab-blocks');
  assert.equal(asked.length, 1);
  assert.match(asked[0], /Line 1 has no block: speeds = \[10, 20\]/);
  assert.equal(await page.getAttribute('#tab-python', 'aria-selected'), 'true');
  assert.match(await page.textContent('.cm-content'), /speeds = \[10, 20\]/);
  // OK goes back to the blocks there were, the typed Python kept as a backup.
  page.removeAllListeners('dialog');
  page.once('dialog', (dialog) => { asked.push(dialog.message()); dialog.accept(); });
  await page.click('#tab-blocks');
  assert.equal(asked.length, 2);
  assert.equal(await page.getAttribute('#tab-blocks', 'aria-selected'), 'true');
  assert.equal(await page.evaluate(() => window.juniorArena.blocks.python()), 'motors(10, 10)\n');
  assert.match(await page.evaluate(() => localStorage.getItem('junior-arena:work:sandbox:robot:python-backup')), /speeds = \[10, 20\]/);
  // In Japanese, the line is named in Japanese.
  await page.selectOption('#language', 'ja');
  await page.click('#tab-python');
  await page.click('.cm-content');
  await page.keyboard.press('Control+a');
  await page.keyboard.type('x = {}');
  page.once('dialog', (dialog) => { asked.push(dialog.message()); dialog.dismiss(); });
  await page.click('#tab-blocks');
  assert.match(asked[2], /1 行目にはブロックがありません：x = \{\}/);
  // A whole line follower, typed in Python, as blocks (docs/python-to-blocks.png).
  await page.selectOption('#language', 'en');
  const follower = 'edge = 50\nwhile True:\n    if light(0) < edge:\n        motors(40, 10)\n    else:\n        motors(10, 40)\n    wait(10)\n';
  await page.evaluate((source) => window.juniorArena.setProgram('robot', source), follower);
  await page.click('#tab-blocks');
  assert.equal(asked.length, 3, 'no question: every line has a block');
  const top = await page.evaluate(() => window.juniorArena.blocks.save().blocks.blocks.map((b) => b.type));
  assert.deepEqual(top, ['variables_set']);
  assert.match(await page.evaluate(() => window.juniorArena.blocks.python()), /while True:\n {2}if light\(0\) < edge:/);
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/python-to-blocks.png' });
  assert.deepEqual(problems, []);
  await page.close();
});

test('errors are explained in Japanese when the interface is Japanese', async () => {
  const { page } = await openPage();
  await page.selectOption('#language', 'ja');
  await page.evaluate(() => window.juniorArena.setProgram('robot', 'x = 0\nwhile True:\n    x = x + 1\n'));
  await page.click('#run');
  await page.waitForSelector('#console .err', { timeout: 30_000 });
  const text = await page.textContent('#console .err');
  assert.match(text, /wait\(\) を入れましょう/);
  await page.close();
});

test('a teacher picks a ten-week plan, reads a lesson guide, and sees the guide beside the lesson; a student does not', async () => {
  const shots = process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target';
  const { context, teacher, problems } = await teacherWithClass('mr-ito', 'plan-ahead-77', '2A robot club', { width: 1366, height: 900 });
  await teacher.click('.plans-open');
  await teacher.waitForSelector('.plan h2');
  // Three plans, ten weeks each; the Rescue plan is first, with the final time trial.
  assert.equal(await teacher.locator('#plan-picker option').count(), 3);
  assert.equal(await teacher.locator('.plan-week').count(), 10);
  assert.match(await teacher.textContent('.plan h2'), /Rescue Line in ten weeks/);
  assert.match(await teacher.textContent('.plan-week h3 >> nth=0'), /Week 1: .* \(85 min\)/);
  // A lesson's guide opens in place: objectives, misconceptions, the answer key, rubric and timing.
  const lesson = teacher.locator('.plan-lesson').filter({ has: teacher.locator('summary', { hasText: /^Sharp corners/ }) });
  await lesson.locator('summary').click();
  for (const heading of ['Objectives', 'Common misconceptions', 'Report question', 'Answer key', 'Rubric', 'Timing', 'Before this lesson']) {
    assert.match(await lesson.textContent(), new RegExp(heading));
  }
  assert.match(await lesson.textContent(), /Your first Rescue Line course/);
  await lesson.scrollIntoViewIfNeeded();
  await teacher.screenshot({ path: `${shots}/teacher-guide.png` });
  assert.equal(await teacher.locator('#start-final').count(), 1);
  // In Japanese.
  await teacher.selectOption('#language', 'ja');
  await teacher.waitForFunction(() => document.querySelector('.plan h2')?.textContent === '10 週間でレスキューライン');
  assert.match(await teacher.textContent('.plan-week h3 >> nth=0'), /第 1 週：.*（85 分）/);
  assert.match(await teacher.textContent('.plan'), /するどい角/);
  await teacher.selectOption('#language', 'en');
  // The soccer plan ends in a round robin.
  await teacher.selectOption('#plan-picker', 'soccer-ten-weeks');
  await teacher.waitForFunction(() => document.querySelector('.plan h2')?.textContent === 'Soccer in ten weeks');
  assert.match(await teacher.textContent('.plan-final'), /round robin/);
  // The same teacher in the simulator sees the guide beside the lesson.
  const page = await context.newPage();
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(url);
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  await page.evaluate(() => window.juniorArena.lessons.open('rescue-line#sharp-corners'));
  await page.waitForSelector('.lesson-guide summary');
  assert.match(await page.textContent('.lesson-guide summary'), /Teacher's guide/);
  await page.click('.lesson-guide summary');
  assert.match(await page.textContent('.lesson-guide'), /Answer key/);
  // A student (no teacher session) sees no guide.
  const student = await browser.newPage({ viewport: { width: 1366, height: 768 } });
  await student.goto(url);
  await student.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  await student.evaluate(() => window.juniorArena.lessons.open('rescue-line#sharp-corners'));
  await student.waitForSelector('#lesson-title');
  assert.equal(await student.locator('.lesson-guide').count(), 0);
  assert.deepEqual(problems, []);
  await student.close();
  await context.close();
});

test('the Seed box runs the scenario again with another seed: another random course, the same one for the same seed', async () => {
  const { page, problems } = await openPage();
  assert.equal(await page.isVisible('#seed'), false, 'no Seed box where a seed makes no other course');
  await page.evaluate(() => window.juniorArena.load('rescue-random-easy'));
  assert.equal(await page.isVisible('#seed'), true);
  assert.equal(await page.inputValue('#seed'), '1');
  const first = await page.evaluate(() => window.juniorArena.run({ duration: 5 }));
  await page.fill('#seed', '7');
  await page.dispatchEvent('#seed', 'change');
  assert.equal(await page.evaluate(() => window.juniorArena.state().seed), 7);
  const seventh = await page.evaluate(() => window.juniorArena.run({ duration: 5 }));
  assert.equal(seventh.seed, 7);
  assert.notEqual(seventh.state_hash, first.state_hash, 'seed 7 is another course');
  // The same seed again gives the same run, as natively.
  const native = spawnSync(arenaBin, ['run', 'rescue-random-easy', '--seed', '7', '--duration', '5', '--json'], { encoding: 'utf8' });
  assert.equal(JSON.parse(native.stdout).state_hash, seventh.state_hash);
  // Nonsense in the box becomes a seed, not an error.
  await page.fill('#seed', '-3');
  await page.dispatchEvent('#seed', 'change');
  assert.equal(await page.inputValue('#seed'), '0');
  assert.deepEqual(problems, []);
  await page.close();
});

test('a lesson with setups opens in any of them: the keeper sees the shot it is graded on', async () => {
  const { page, problems } = await openPage();
  assert.equal(await page.isVisible('#setup'), false, 'no Setup list outside a lesson with conditions');
  await page.evaluate(() => window.juniorArena.lessons.open('soccer#penalty-save'));
  await page.waitForSelector('#setup', { state: 'visible' });
  const names = await page.$$eval('#setup option', (options) => options.map((o) => o.textContent));
  assert.equal(names.length, 13, 'the lesson itself and its 12 shots');
  assert.equal(names[0], 'As in the lesson');
  assert.match(names[1], /shot from the middle at the top corner/);
  const still = 'while True:\n    stop()\n    wait(100)\n';
  // As in the lesson the ball lies on the spot: nothing goes in.
  await page.evaluate((source) => window.juniorArena.setProgram('blue1', source), still);
  const resting = await page.evaluate(() => window.juniorArena.run({ duration: 3 }));
  assert.equal(resting.score.yellow, 0);
  // The first shot rolls past a keeper that stands still, as the grader's drill does.
  await page.selectOption('#setup', '1');
  await page.evaluate((source) => window.juniorArena.setProgram('blue1', source), still);
  const shot = await page.evaluate(() => window.juniorArena.run({ duration: 3 }));
  assert.equal(shot.score.yellow, 1, 'the rolled shot went in');
  // The setup is kept over a reload, per lesson, and speaks the student's language.
  await page.reload();
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  assert.equal(await page.inputValue('#setup'), '1');
  await page.selectOption('#language', 'ja');
  assert.equal(await page.textContent('#setup option >> nth=0'), 'レッスンのとおり');
  assert.match(await page.textContent('#setup option >> nth=1'), /シュートが真ん中から上のすみへ来るとき/);
  await page.selectOption('#language', 'en');
  // A lesson without conditions has no Setup list.
  await page.evaluate(() => window.juniorArena.lessons.open('soccer#goalie'));
  assert.equal(await page.isVisible('#setup'), false);
  assert.deepEqual(problems, []);
  await page.close();
});
