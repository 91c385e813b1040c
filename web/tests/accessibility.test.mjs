// Accessibility in a real Chromium: axe-core's WCAG 2.1 A/AA rules on every screen of the page (no serious or
// critical violation), the page used with the keyboard alone (visible focus, every control reachable, Escape
// closes what it opened), the spoken summary of the simulation, and reduced motion.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { fileURLToPath } from 'node:url';
import { launchChromium, openPage as openPageIn, seriousViolations, url } from './page.mjs';

const repo = fileURLToPath(new URL('../../', import.meta.url));
let browser;
before(async () => { browser = await launchChromium(); });
after(async () => browser?.close());
const openPage = (options) => openPageIn(browser, options);

test('axe-core finds no serious accessibility violation on any screen, in English and Japanese', async () => {
  const { page, problems } = await openPage();
  const found = [];
  const check = async (screen) => { for (const v of await seriousViolations(page)) found.push(`${screen}: ${v}`); };
  await check('start (blocks)');
  await page.click('#tab-python');
  await check('Python editor');
  await page.click('#help');
  await check('help open');
  await page.click('#help');
  await page.click('#open-lessons');
  await check('lesson picker');
  await page.keyboard.press('Escape');
  await page.click('#open-class');
  await check('class box');
  await page.keyboard.press('Escape');
  await page.evaluate(() => window.juniorArena.lessons.open('first-steps#drive-forward'));
  await page.click('#lesson-check');
  await page.waitForSelector('#lesson-results li.grade', { timeout: 90_000 });
  await check('a lesson, checked');
  await page.evaluate(() => window.juniorArena.load('soccer-2v2'));
  await check('soccer');
  await page.click('#open-course-editor');
  await check('course editor');
  await page.click('#course-close');
  await page.selectOption('#language', 'ja');
  await check('Japanese');
  // The teacher's dashboard, at its sign-in.
  await page.goto(url + 'teacher.html');
  await page.waitForSelector('form');
  await check('teacher sign-in');
  assert.deepEqual(found, [], 'serious accessibility violations:\n' + found.join('\n'));
  assert.deepEqual(problems, []);
  await page.close();
});

/// What has the keyboard focus now: its id, or its tag and text.
const focused = (page) => page.evaluate(() => {
  const e = document.activeElement;
  return e?.id || `${e?.tagName.toLowerCase()}:${e?.textContent.trim().slice(0, 30)}`;
});

/// Whether the focused element shows where the focus is: an outline or a box shadow drawn for it, or — for an
/// invisible control inside a visible one (the file input inside its "Open…" label) — for the one around it.
const focusShows = (page) => page.evaluate(() => {
  const marked = (e) => {
    const style = getComputedStyle(e);
    return (style.outlineStyle !== 'none' && parseFloat(style.outlineWidth) >= 2) || style.boxShadow !== 'none';
  };
  const e = document.activeElement;
  return getComputedStyle(e).opacity === '0' ? marked(e.parentElement) : marked(e);
});

/// Presses Tab until `id` has the focus (at most `limit` times), checking every stop shows its focus.
async function tabTo(page, id, limit = 60) {
  const stops = [];
  for (let i = 0; i < limit; i += 1) {
    await page.keyboard.press('Tab');
    const now = await focused(page);
    stops.push(now);
    assert.ok(await focusShows(page), `the focus on ${now} is not visible`);
    if (now === id) return stops;
  }
  assert.fail(`Tab never reached #${id}; it went ${stops.join(' → ')}`);
}

test('the keyboard alone: pick a lesson, write the program, run, pause, check it, with the focus always visible', async () => {
  const { page, problems } = await openPage();
  // The keyboard starts at the top of the page, not inside the simulator view.
  assert.notEqual(await focused(page), 'arena-canvas');
  // The lesson picker from its button; Tab goes into the cards; Enter opens one; the picker closes.
  await tabTo(page, 'open-lessons');
  await page.keyboard.press('Enter');
  assert.equal(await page.isVisible('#lesson-picker'), true);
  assert.equal(await page.getAttribute('#open-lessons', 'aria-expanded'), 'true');
  for (let i = 0; i < 10 && !(await page.evaluate(() => document.activeElement?.dataset.lesson)); i += 1) {
    await page.keyboard.press('Tab');
    assert.ok(await focusShows(page), `the focus on ${await focused(page)} is not visible`);
  }
  assert.equal(await page.evaluate(() => document.activeElement.dataset.lesson), 'first-steps#drive-forward');
  await page.screenshot({ path: (process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target') + '/keyboard-focus.png' });
  await page.keyboard.press('Enter');
  assert.equal(await page.isVisible('#lesson-picker'), false);
  assert.match(await page.textContent('#lesson-title'), /Drive/);
  // The Python tab, then into the editor: type a program.
  await tabTo(page, 'tab-python');
  await page.keyboard.press('Enter');
  await page.locator('.cm-content').focus();
  await page.keyboard.press('Control+a');
  await page.keyboard.type('motors(50, 50)\nwait(2000)\nstop()\n');
  // Ctrl+Enter runs from the editor; Space on the focused Pause button pauses (and only presses that button).
  await page.keyboard.press('Control+Enter');
  await page.waitForFunction(() => window.juniorArena.state().playing);
  await page.focus('#pause');
  await page.keyboard.press(' ');
  await page.waitForFunction(() => !window.juniorArena.state().playing);
  // Step with the focused Step button and Enter: one tick further.
  const tick = await page.evaluate(() => window.juniorArena.state().tick);
  await page.focus('#step');
  await page.keyboard.press('Enter');
  await page.waitForFunction((t) => window.juniorArena.state().tick === t + 1, tick);
  // Check my solution from the lesson panel, by keyboard.
  await page.focus('#lesson-check');
  assert.ok(await focusShows(page), 'the focus on Check my solution is not visible');
  await page.keyboard.press('Enter');
  await page.waitForSelector('#lesson-results li.grade', { timeout: 90_000 });
  // The help opens and closes with Enter; Escape closes the lesson picker and gives the focus back to its button.
  await page.focus('#open-lessons');
  await page.keyboard.press('Enter');
  await page.keyboard.press('Escape');
  assert.equal(await page.isVisible('#lesson-picker'), false);
  assert.equal(await focused(page), 'open-lessons');
  // The Class box (this is a classroom server) opens over the page with the keyboard on the class code, leaves
  // the arena as it was, and Escape closes it, back to its button.
  const arenaBox = () => page.evaluate(() => JSON.stringify(document.querySelector('#arena-canvas').getBoundingClientRect()));
  const before = await arenaBox();
  await page.focus('#open-class');
  await page.keyboard.press('Enter');
  assert.equal(await page.isVisible('#class-panel'), true);
  assert.equal(await page.evaluate(() => document.activeElement.name), 'code');
  assert.equal(await arenaBox(), before, 'the Class box moved the arena');
  await page.keyboard.press('Escape');
  assert.equal(await page.isVisible('#class-panel'), false);
  assert.equal(await focused(page), 'open-class');
  assert.equal(await page.getAttribute('#open-class', 'aria-expanded'), 'false');
  assert.deepEqual(problems, []);
  await page.close();
});

test('a screen reader hears the clock, the score and the readings, politely, and in the page language', async () => {
  const { page, problems } = await openPage();
  assert.equal(await page.getAttribute('#sim-summary', 'aria-live'), 'polite');
  await page.evaluate(() => {
    window.juniorArena.load('soccer-2v2');
    window.juniorArena.handle.setSpeed(8);
    window.juniorArena.play();
  });
  await page.waitForFunction(() => window.juniorArena.state().tick > 300, null, { timeout: 60_000 });
  await page.click('#pause');
  await page.waitForFunction(() => /Paused/.test(document.querySelector('#sim-summary').textContent));
  const summary = await page.textContent('#sim-summary');
  // The clock, the status, the score line, and each robot's readings by name.
  assert.match(summary, /^\d+\.\d s\. Paused\. /, summary);
  assert.match(summary, /Yellow|yellow/, summary);
  assert.match(summary, /distance\(0\) \d/, summary);
  // While playing it does not change with every frame: at most every 5 s.
  await page.evaluate(() => window.juniorArena.play());
  const changes = await page.evaluate(() => new Promise((resolve) => {
    let count = 0;
    const observer = new MutationObserver(() => { count += 1; });
    observer.observe(document.querySelector('#sim-summary'), { childList: true, characterData: true, subtree: true });
    setTimeout(() => { observer.disconnect(); resolve(count); }, 3000);
  }));
  assert.ok(changes <= 1, `the summary changed ${changes} times in 3 s of play`);
  await page.click('#pause');
  await page.selectOption('#language', 'ja');
  await page.waitForFunction(() => /秒/.test(document.querySelector('#sim-summary').textContent));
  assert.deepEqual(problems, []);
  await page.close();
});

test('reduced motion: the page does not animate for someone who asked for less motion', async () => {
  const { page, problems } = await openPage({ reducedMotion: 'reduce' });
  await page.click('#open-course-editor');
  const motion = await page.evaluate(() => {
    const tile = document.querySelector('.palette-tile img');
    const cell = document.querySelector('.course-cell');
    cell.classList.add('flash');
    const seconds = (text) => Math.max(...text.split(',').map((d) => parseFloat(d) * (d.trim().endsWith('ms') ? 0.001 : 1)));
    return { transition: seconds(getComputedStyle(tile).transitionDuration), animation: seconds(getComputedStyle(cell).animationDuration) };
  });
  assert.ok(motion.transition < 0.01 && motion.animation < 0.01, JSON.stringify(motion));
  assert.deepEqual(problems, []);
  await page.close();
});
