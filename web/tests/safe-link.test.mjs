// Issue 20: Markdown in teachers' packs rendered `javascript:` links (only the CSP stopped them). No browser needed.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { Marked } from 'marked';
import { safeLink, safeLinkRenderer } from '../src-js/safe-link.js';

test('links to http(s), mailto and this site are kept', () => {
  for (const href of ['https://junior.robocup.org/', 'http://example.com/a?b=c', 'mailto:teacher@example.com', '#goal', 'docs/robot-api.md', '/api/lessons', '//cdn.example.com/x.png']) {
    assert.equal(safeLink(href), true, href);
  }
});

test('every other scheme is refused, however it is spelt', () => {
  for (const href of ['javascript:alert(1)', 'JavaScript:alert(1)', ' javascript:alert(1)', 'java\tscript:alert(1)', 'java\u0000script:x',
    '&#106;avascript:alert(1)', '&#x6A;avascript:alert(1)', 'javascript&colon;alert(1)', 'data:text/html,<script>alert(1)</script>',
    'vbscript:msgbox', 'file:///etc/passwd']) {
    assert.equal(safeLink(href), false, JSON.stringify(href));
  }
});

test('the lesson renderer shows an unsafe link as its text', () => {
  const renderer = new Marked({ renderer: safeLinkRenderer });
  const html = renderer.parse('[click me](javascript:alert(1)) and [rules](https://junior.robocup.org/) ![x](javascript:alert(2))', { async: false });
  assert.ok(!html.includes('javascript'), html);
  assert.ok(html.includes('click me') && html.includes('href="https://junior.robocup.org/"'), html);
});
