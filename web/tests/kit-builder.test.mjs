// The kit builder: build a robot in the page (start from a kit, drag a sensor on the top view, move it with the
// keyboard, change the mass), see each league's inspection pass or fail as it changes, save it as kit JSON that
// `arena kits` reads and `arena run --kit` runs to the same state hash as the page, and refuse a kit in a lesson
// that gives everyone the same robot.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { readFile, writeFile, mkdtemp } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { arenaBin, launchChromium, openPage, seriousViolations, shots } from './page.mjs';

let browser;

before(async () => { browser = await launchChromium(); });
after(async () => browser?.close());

const verdict = (page, rules) => page.textContent(`#kit-inspection tr[data-rules="${rules}"] .verdict`);

test('a kit built in the page passes or fails inspection live, saves as JSON the CLI reads, and runs as natively', async () => {
  const { page, problems } = await openPage(browser, { acceptDownloads: true });
  await page.evaluate(() => { localStorage.removeItem('junior-arena:kit-builder'); window.juniorArena.load('soccer-1v1'); });
  await page.click('#open-kit-builder');
  await page.selectOption('#kit-start', 'omni-soccer');
  await page.waitForSelector('#kit-inspection table');
  assert.equal(await verdict(page, 'lightweight-2v2'), 'Passes');
  assert.equal(await verdict(page, 'open-2v2'), 'Fails');

  // Drag the first placed sensor (the IR seeker at the centre) 20 cm forward, 9.5 cm past the front edge: too big for
  // Lightweight now, with the size shown in the table.
  const view = await page.locator('.kit-view').boundingBox();
  const marker = page.locator('.kit-view [data-sensor="0"]');
  const start = await marker.boundingBox();
  const cm = view.height / Number((await page.getAttribute('.kit-view', 'viewBox')).split(' ')[3]);
  await page.mouse.move(start.x + start.width / 2, start.y + start.height / 2);
  await page.mouse.down();
  await page.mouse.move(start.x + start.width / 2, start.y + start.height / 2 - 20 * cm, { steps: 5 });
  await page.mouse.up();
  const x = Number(await page.inputValue('#kit-sensor-0-x'));
  assert.ok(x > 19 && x < 21, `dragged 20 cm forward: x = ${x}`);
  assert.equal(await verdict(page, 'lightweight-2v2'), 'Fails');
  assert.match(await page.textContent('#kit-inspection tr[data-rules="lightweight-2v2"]'), /✗ 3\d\.\d \/ 22 cm/);
  await page.screenshot({ path: `${shots}/kit-builder.png` });

  // Back with the keyboard: the arrow keys move the focused sensor 0.5 cm (Shift: 2.5 cm).
  await page.focus('.kit-view [data-sensor="0"]');
  for (let i = 0; i < 8; i++) await page.keyboard.press('Shift+ArrowDown');
  assert.equal(Number(await page.inputValue('#kit-sensor-0-x')), Math.round((x - 20) * 10) / 10);
  assert.equal(await verdict(page, 'lightweight-2v2'), 'Passes');
  assert.ok(await page.evaluate(() => document.activeElement?.dataset.sensor === '0'), 'the sensor keeps the focus');

  // Heavier than Lightweight allows, by one gram; then back.
  await page.fill('#kit-mass', '1401');
  await page.press('#kit-mass', 'Enter');
  await page.locator('#kit-mass').blur();
  assert.equal(await verdict(page, 'lightweight-2v2'), 'Fails');
  assert.match(await page.textContent('#kit-status'), /1401 g/, 'the scenario\'s referee (Entry) says why it would refuse it');
  await page.fill('#kit-mass', '1250');
  await page.locator('#kit-mass').blur();
  assert.equal(await verdict(page, 'lightweight-2v2'), 'Passes');
  await page.fill('#kit-name', 'my-striker');
  await page.locator('#kit-name').blur();

  // A value out of range is named by its field; nothing is lost.
  await page.fill('#kit-speed', '5000');
  await page.locator('#kit-speed').blur();
  assert.match(await page.textContent('#kit-problems'), /drive\.max_wheel_speed_cm_per_s/);
  await page.click('#kit-undo');
  assert.equal(await page.textContent('#kit-problems'), '');
  assert.deepEqual(await seriousViolations(page), []);

  // Save: the kit JSON, which `arena kits` checks and measures as the page did.
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#kit-save')]);
  assert.equal(download.suggestedFilename(), 'my-striker.json');
  const dir = await mkdtemp(`${tmpdir()}/kit-`);
  const file = `${dir}/my-striker.json`;
  await download.saveAs(file);
  const listed = spawnSync(arenaBin, ['kits', file], { encoding: 'utf8' });
  assert.equal(listed.status, 0, listed.stderr);
  assert.match(listed.stdout, /lightweight-2v2 +pass/);
  assert.match(listed.stdout, /1250 g/);

  // Use in this run: the page runs the kit, and `arena run --kit` gives the same state hash.
  await page.click('#kit-use');
  assert.match(await page.textContent('#kit-status'), /blue1|yellow1/);
  const kitSlot = (await page.textContent('#kit-status')).match(/(blue1|yellow1)/)[1];
  const outcome = await page.evaluate(() => window.juniorArena.run({ seed: 4, duration: 20 }));
  const native = spawnSync(arenaBin, ['run', 'soccer-1v1', '--kit', `${kitSlot}=${file}`, '--seed', '4', '--duration', '20', '--json'], { encoding: 'utf8' });
  assert.equal(native.status, 0, native.stderr);
  assert.equal(outcome.state_hash, JSON.parse(native.stdout).state_hash, 'page and CLI on the same kit');
  const onRobot = await page.evaluate((s) => JSON.parse(window.juniorArena.handle.kitOf(s)).name, kitSlot);
  assert.equal(onRobot, 'my-striker');

  // A file that is not a kit is not opened: the kit being built stays.
  await writeFile(`${dir}/bad.json`, JSON.stringify({ name: 'x' }));
  await page.setInputFiles('#kit-file', `${dir}/bad.json`);
  await page.waitForFunction(() => /not a robot kit/.test(document.querySelector('#kit-status').textContent));
  assert.match(await page.textContent('#kit-status'), /description/, 'the message names the missing field');
  assert.equal(await page.inputValue('#kit-name'), 'my-striker');
  assert.equal(JSON.parse(await readFile(file, 'utf8')).name, 'my-striker');
  assert.deepEqual(problems, []);
  await page.close();
});

test('a lesson that gives everyone the same robot does not take a kit; one that takes own kits grades with it', async () => {
  const { page, problems } = await openPage(browser);
  await page.evaluate(() => window.juniorArena.load('soccer-1v1'));
  await page.click('#open-kit-builder');
  await page.selectOption('#kit-start', 'omni-soccer');
  await page.click('#kit-close');
  await page.evaluate(() => window.juniorArena.lessons.open('soccer#score-empty-goal'));
  await page.click('#open-kit-builder');
  await page.click('#kit-use');
  assert.match(await page.textContent('#kit-status'), /same robot/);
  await page.click('#kit-close');
  await page.evaluate(() => window.juniorArena.lessons.open('soccer#beat-level1'));
  await page.click('#open-kit-builder');
  await page.click('#kit-use');
  assert.match(await page.textContent('#kit-status'), /Press Run/);
  await page.click('#kit-close');
  const grade = await page.evaluate(() => window.juniorArena.lessons.check());
  const note = grade.checks.find((c) => c.kind === 'kit');
  assert.ok(note?.passed, JSON.stringify(grade.checks.map((c) => [c.kind, c.result])));
  assert.deepEqual(problems, []);
  await page.close();
});
