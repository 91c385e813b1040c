// Browser benchmark (not a test): first-load transfer size, time until interactive,
// frame CPU time (medians) with four robots at 1× and 8×, and in-page run() speed.
// `cargo xtask bench-web` builds and serves the site, then runs this; by hand:
// ARENA_URL=http://127.0.0.1:8080/ node web/bench/page.mjs while `cargo xtask serve` runs.
import { readFile } from 'node:fs/promises';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const url = process.env.ARENA_URL ?? 'http://127.0.0.1:8080/';
const repo = fileURLToPath(new URL('../../', import.meta.url));
const wanderer = await readFile(repo + 'examples/wanderer.py', 'utf8');
const follower = await readFile(repo + 'examples/line_follower.py', 'utf8');
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--no-first-run'],
});
const mb = (bytes) => (bytes / 1e6).toFixed(2) + ' MB';

// 1. Transfer size and time until interactive, from a cold browser cache.
const context = await browser.newContext({ viewport: { width: 1366, height: 768 } });
const page = await context.newPage();
const transferred = new Map();
page.on('requestfinished', async (request) => {
  const sizes = await request.sizes();
  const path = new URL(request.url()).pathname;
  transferred.set(path, sizes.responseBodySize + sizes.responseHeadersSize);
});
const started = Date.now();
await page.goto(url);
await page.waitForSelector('body[data-ready=true]', { timeout: 120_000 });
const interactiveMs = Date.now() - started;
await page.waitForTimeout(500);
const groups = { wasm: 0, js: 0, 'html + css': 0, 'other (icons, i18n)': 0 };
for (const [path, bytes] of transferred) {
  const group = path.endsWith('.wasm') ? 'wasm' : path.endsWith('.js') ? 'js'
    : (path.endsWith('.css') || path.endsWith('/') || path.endsWith('.html')) ? 'html + css' : 'other (icons, i18n)';
  groups[group] += bytes;
}
const total = [...transferred.values()].reduce((a, b) => a + b, 0);
console.log('first load (as transferred, compressed):');
for (const [group, bytes] of Object.entries(groups)) console.log(`  ${group.padEnd(22)} ${mb(bytes)}`);
console.log(`  ${'total'.padEnd(22)} ${mb(total)}   (target ≤ 4 MB)`);
console.log(`time until interactive: ${interactiveMs} ms`);

// 2. Frame CPU time (eframe's cpu_usage) with four robots.
async function frameMs(scenario, programs, speed) {
  await page.evaluate(({ scenario, programs, speed }) => {
    const arena = window.juniorArena;
    arena.load(scenario);
    for (const [slot, source] of Object.entries(programs)) arena.handle.setProgram(slot, source);
    arena.handle.setSpeed(speed);
    arena.play();
  }, { scenario, programs, speed });
  await page.waitForTimeout(1000); // past the start of the run
  const window3s = await page.evaluate(() => new Promise((resolve) => {
    const h = window.juniorArena.handle;
    h.clearFrameStats();
    const tick0 = window.juniorArena.state().tick;
    let frames = 0;
    const count = () => { frames += 1; requestAnimationFrame(count); };
    requestAnimationFrame(count);
    setTimeout(() => resolve({ frames, ticks: window.juniorArena.state().tick - tick0 }), 3000);
  }));
  return page.evaluate((w) => {
    const h = window.juniorArena.handle;
    return [h.frameCpuMs(), h.frameUpdateMs(), h.frameSimMs(), w.frames / 3, w.ticks / Math.max(1, w.frames)];
  }, window3s);
}
const four = Object.fromEntries(['robot1', 'robot2', 'robot3', 'robot4'].map((slot) => [slot, wanderer]));
const report = (what, [whole, update, sim, fps, ticksPerFrame]) => console.log(
  `frame CPU, ${what} (${fps.toFixed(0)} frames/s, ${ticksPerFrame.toFixed(1)} ticks/frame): simulation ${sim.toFixed(2)} ms, our update (simulation + egui layout) ${update.toFixed(2)} ms, ` +
  `eframe's whole frame (+ tessellation, wgpu/WebGL submission) ${whole.toFixed(2)} ms`);
for (const speed of [1, 8]) report(`sandbox-four (4 robots) at ${speed}×`, await frameMs('sandbox-four', four, speed));
report('line-oval (1 robot) at 1×', await frameMs('line-oval', { robot: follower }, 1));

// 3. In-page headless run of the line follower, 600 s simulated.
const runMs = await page.evaluate((source) => {
  const arena = window.juniorArena;
  arena.handle.pause();
  arena.load('line-oval');
  arena.setProgram('robot', source);
  const t0 = performance.now();
  arena.run({ seed: 1, duration: 600 });
  return performance.now() - t0;
}, follower);
console.log(`in-page run(), line-oval + line follower, 600 s simulated: ${(runMs / 1000).toFixed(2)} s = ${Math.round(600_000 / runMs)}× real time`);
await browser.close();
