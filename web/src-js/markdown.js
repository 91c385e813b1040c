// Markdown of lessons, guides and plans, as the page shows it: raw HTML in it is shown as text, never run, and
// links go only where safeLink says (a link elsewhere is shown as its text). Teachers' own packs come through here.
import { marked } from 'marked';
import { safeLinkRenderer } from './safe-link.js';

export const escapeHtml = (text) => text.replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
marked.use({ renderer: { html: (token) => escapeHtml(token.text ?? token.raw ?? ''), ...safeLinkRenderer } });

/// `text` (Markdown) as safe HTML.
export const markdown = (text) => marked.parse(text ?? '', { async: false });

/// One line of Markdown (no paragraph) as safe HTML.
export const markdownInline = (text) => marked.parseInline(text ?? '', { async: false });
