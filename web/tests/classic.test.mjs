// The seed's classic events in the page: RoboCupJunior 2000's soccer on the greyscale mat, and the Japan Open 2001's
// glowing ball with goal beacons — played as natively (the same state hash as `arena run`), drawn and read out.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { launchChromium, openPage } from './page.mjs';

const repo = fileURLToPath(new URL('../../', import.meta.url));
const arenaBin = process.env.ARENA_BIN ?? repo + 'target/release/arena';
const shots = process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target';
let browser;

before(async () => { browser = await launchChromium(); });
after(async () => browser?.close());

for (const { scenario, reading, shot } of [
  { scenario: 'soccer-2000', reading: /light\(0\) 6\d/, shot: 'soccer-2000.png' },
  { scenario: 'soccer-japan-2001', reading: /beacon\("blue"\) \(-?\d/, shot: 'soccer-japan-2001.png' },
]) {
  test(`${scenario} plays in the page as natively, and its robots read what the field offers`, async () => {
    const { page, problems } = await openPage(browser);
    const outcome = await page.evaluate((name) => {
      window.juniorArena.load(name);
      return window.juniorArena.run({ seed: 3, duration: 60 });
    }, scenario);
    const native = spawnSync(arenaBin, ['run', scenario, '--seed', '3', '--duration', '60', '--json'], { encoding: 'utf8' });
    assert.equal(native.status, 0, native.stderr);
    assert.equal(outcome.state_hash, JSON.parse(native.stdout).state_hash);
    assert.deepEqual(outcome.errors, []);
    // The readout of yellow1 at the start: on the greyscale mat near the white end, or the blue goal's beacon ahead.
    const readings = await page.evaluate(() => JSON.parse(window.juniorArena.handle.readings()));
    const text = readings.filter((r) => r.slot === 'yellow1').map((r) => `${r.call} ${r.text}`).join(' ');
    assert.match(text, reading);
    await page.evaluate(() => { window.juniorArena.handle.setSpeed(4); window.juniorArena.play(); });
    for (let i = 0; i < 100 && (await page.evaluate(() => window.juniorArena.state().tick)) < 800; i++) await page.waitForTimeout(50);
    await page.click('#pause');
    await page.screenshot({ path: `${shots}/${shot}` });
    assert.deepEqual(problems, []);
    await page.close();
  });
}
