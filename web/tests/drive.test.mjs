// Drive it yourself: a beginner drives a robot with the keyboard before writing a line, two players share one
// keyboard for remote-control soccer, a gamepad and the on-screen pad drive too, and the replay keeps the drive.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { fileURLToPath } from 'node:url';
import { launchChromium, openPage, seriousViolations } from './page.mjs';

const repo = fileURLToPath(new URL('../../', import.meta.url));
const shots = process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target';
let browser;

before(async () => { browser = await launchChromium(); });
after(async () => browser?.close());

const state = (page) => page.evaluate(() => window.juniorArena.state());
const robot = (s, slot) => s.outcome.robots.find((r) => r.slot === slot);
const inputsOf = (page, slot) => page.evaluate((name) => JSON.parse(window.juniorArena.handle.replay()).programs[name]?.inputs, slot);

/// Waits until the simulation has run past `tick` (polled: the page's clock is real time).
async function untilTick(page, tick) {
  for (let i = 0; i < 300; i++) {
    if ((await state(page)).tick > tick) return;
    await page.waitForTimeout(50);
  }
  assert.fail(`the run never reached tick ${tick}`);
}

/// Holds `key` for `ticks` simulated ticks from now.
async function holdKey(page, key, ticks) {
  const from = (await state(page)).tick;
  await page.keyboard.down(key);
  await untilTick(page, from + ticks);
  await page.keyboard.up(key);
}

test('a beginner drives the robot with the keyboard before writing a line, and the replay keeps the drive', async () => {
  const { page, problems } = await openPage(browser);
  await page.evaluate(() => window.juniorArena.load('rc-first-drive'));
  // A remote-control scenario opens with the drive pad on and says which keys drive.
  assert.equal(await page.getAttribute('#drive', 'aria-pressed'), 'true');
  assert.ok(await page.isVisible('#drive-bar'));
  assert.match(await page.textContent('#drive-hint'), /W A S D/);
  assert.equal(await page.locator('#drive-pads .drive-button').count(), 4, 'a LEGO-style robot: no sideways, no kick');
  await page.click('#run');
  const start = robot(await state(page), 'robot');
  await holdKey(page, 'KeyW', 80);
  await page.waitForTimeout(200);
  const ahead = robot(await state(page), 'robot');
  assert.ok(ahead.distance_travelled_cm > 10, `held W for 0.8 s: ${ahead.distance_travelled_cm} cm`);
  assert.ok(Math.abs(ahead.heading_deg - start.heading_deg) < 3, 'W alone does not turn');
  // ← turns left, and drives the robot rather than stepping the simulation.
  await holdKey(page, 'ArrowLeft', 50);
  const turned = robot(await state(page), 'robot');
  const turnedBy = ((turned.heading_deg - ahead.heading_deg + 540) % 360) - 180;
  assert.ok(Math.abs(turnedBy) > 20, `held ← for 0.5 s: turned ${turnedBy}°`);
  assert.ok((await state(page)).playing, 'the arrow keys drive; they do not pause or step');
  const inputs = await inputsOf(page, 'robot');
  assert.deepEqual(inputs.map((i) => [i.forward, i.turn]), [[60, 0], [0, 0], [0, 35], [0, 0]]);
  await page.screenshot({ path: `${shots}/drive-it-yourself.png` });
  // Keys typed into the editor are program text, not driving.
  await page.click('#tab-python');
  await page.click('.cm-content');
  await page.keyboard.type('www');
  assert.equal((await inputsOf(page, 'robot')).length, inputs.length);
  // The replay drives the robot the same way: opened again, it re-simulates to the recorded hash.
  await page.click('#pause');
  const replay = await page.evaluate(() => window.juniorArena.handle.replay());
  const matched = await page.evaluate((text) => {
    window.juniorArena.load('line-oval');
    return window.juniorArena.handle.loadReplay('drive.replay.json', text);
  }, replay);
  assert.equal(matched, true);
  assert.deepEqual(problems, []);
  await page.close();
});

test('two players share one keyboard for soccer; a gamepad and the on-screen pad drive too', async () => {
  const page = await browser.newPage({ viewport: { width: 1366, height: 768 } });
  // A pretend gamepad the test moves (Chromium headless has none).
  await page.addInitScript(() => {
    window.testPad = { connected: true, axes: [0, 0, 0, 0], buttons: Array.from({ length: 17 }, () => ({ pressed: false })) };
    navigator.getGamepads = () => [window.testPad, null, null, null];
  });
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') problems.push(m.text()); });
  await page.goto(process.env.ARENA_URL ?? 'http://127.0.0.1:8080/');
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  await page.evaluate(() => window.juniorArena.load('rc-soccer-1v1'));
  assert.ok(await page.isVisible('#drive-players-box'));
  await page.selectOption('#drive-players', '2');
  assert.match(await page.textContent('#drive-hint'), /yellow1.*W A S D.*F kicks.*blue1.*arrow keys.*Enter kicks/);
  assert.equal(await page.locator('.drive-pad').count(), 2);
  await page.click('#run');
  await page.keyboard.down('KeyW');
  await page.keyboard.down('ArrowUp');
  await untilTick(page, 60);
  await page.keyboard.up('KeyW');
  await page.keyboard.up('ArrowUp');
  const yellow = await inputsOf(page, 'yellow1');
  const blue = await inputsOf(page, 'blue1');
  assert.equal(yellow[0].forward, 60, 'W drives yellow1');
  assert.equal(blue[0].forward, 60, '↑ drives blue1, not yellow1');
  assert.ok(yellow.every((i) => i.at_us < 10_000_000) && yellow.length === 2, JSON.stringify(yellow));
  // The gamepad's left stick pushed forward and to the left: yellow1 drives and turns left.
  await page.evaluate(() => { window.testPad.axes = [-0.5, -1, 0, 0]; });
  await page.waitForTimeout(300);
  await page.evaluate(() => { window.testPad.axes = [0, 0, 0, 0]; });
  await page.waitForTimeout(300);
  const withPad = await inputsOf(page, 'yellow1');
  assert.ok(withPad.some((i) => i.forward === 60 && i.turn === 20), JSON.stringify(withPad));
  // Button A kicks once per press.
  await page.evaluate(() => { window.testPad.buttons[0].pressed = true; });
  await page.waitForTimeout(300);
  await page.evaluate(() => { window.testPad.buttons[0].pressed = false; });
  await page.waitForTimeout(300);
  assert.equal((await inputsOf(page, 'yellow1')).filter((i) => i.kick).length, 1);
  // The on-screen pad, held down with a finger (a pointer), drives blue1 until it is let go.
  const button = page.locator('.drive-pad').nth(1).locator('.drive-forward');
  const box = await button.boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.waitForTimeout(300);
  await page.mouse.up();
  await page.waitForTimeout(200);
  const padded = await inputsOf(page, 'blue1');
  assert.deepEqual(padded.slice(-2).map((i) => i.forward), [60, 0], JSON.stringify(padded));
  assert.deepEqual(await seriousViolations(page), []);
  // One player again: blue1 plays its bot again, not a robot nobody drives.
  await page.selectOption('#drive-players', '1');
  const programs = () => page.evaluate(() => JSON.parse(window.juniorArena.handle.replay()).programs);
  assert.deepEqual((await programs()).blue1, { kind: 'builtin', name: 'level1' });
  assert.equal((await programs()).yellow1.kind, 'remote');
  // Drive off: the pad is gone and Run gives yellow1 the editor's program.
  await page.click('#drive');
  assert.equal(await page.isVisible('#drive-bar'), false);
  assert.equal(await page.locator('.drive-pad').count(), 0);
  await page.click('#run');
  assert.equal((await programs()).yellow1.kind, 'python');
  assert.deepEqual((await programs()).blue1, { kind: 'builtin', name: 'level1' });
  assert.deepEqual(problems, []);
  await page.close();
});
