// What the browser test files share: starting Debian's Chromium headless and opening the app ready to use.
import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const axeSource = await readFile(createRequire(import.meta.url).resolve('axe-core/axe.min.js'), 'utf8');

export const url = process.env.ARENA_URL ?? 'http://127.0.0.1:8080/';
const repo = fileURLToPath(new URL('../../', import.meta.url));
/// The `arena` CLI the page is compared with (`ARENA_BIN`, else the release build).
export const arenaBin = process.env.ARENA_BIN ?? repo + 'target/release/arena';
/// Where screenshots go (`ARENA_SCREENSHOT_DIR`, else `target/`).
export const shots = process.env.ARENA_SCREENSHOT_DIR ?? repo + 'target';

/// Headless Chromium (`CHROMIUM`, else /usr/bin/chromium), without the background traffic a test has no use for.
export function launchChromium() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
}

/// A new page on the app at 1366 × 768 (a classroom laptop), waited for until it is ready; `problems` collects
/// console errors and uncaught exceptions, `log` every console line. `options` go to `browser.newPage`.
export async function openPage(browser, options = {}) {
  const page = await browser.newPage({ viewport: { width: 1366, height: 768 }, ...options });
  const problems = [];
  const log = [];
  page.on('console', (m) => { log.push(m.text()); if (m.type() === 'error') problems.push(m.text()); });
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(url);
  await page.waitForSelector('body[data-ready=true]', { timeout: 90_000 });
  return { page, problems, log };
}

/// axe-core's serious and critical WCAG 2.1 A/AA violations on the page as it is now, one line each (rule, where,
/// why). The simulator's own canvas is one labelled image to axe; what it shows is in the spoken summary.
export async function seriousViolations(page) {
  // page.evaluate is not subject to the server's content-security policy, which would refuse an injected script.
  await page.evaluate(axeSource);
  const violations = await page.evaluate(async () => {
    const result = await window.axe.run(document, { runOnly: { type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa'] } });
    return result.violations.filter((v) => v.impact === 'serious' || v.impact === 'critical')
      .map((v) => `${v.id} (${v.impact}): ${v.help} — ${v.nodes.slice(0, 3).map((n) => n.target.join(' ')).join(' | ')}${v.nodes.length > 3 ? ` and ${v.nodes.length - 3} more` : ''}`);
  });
  return violations;
}
