// Which link and picture addresses in a teacher's lesson text the page may follow: http(s), mailto and addresses
// in this site (relative, `#…`). `javascript:`, `data:`, `vbscript:` and every other scheme are not, however they
// are spelt — HTML entities, upper case, or tabs and control characters inside, which browsers drop.

const NAMED = { colon: ':', tab: '\t', newline: '\n', amp: '&', sol: '/', lpar: '(', rpar: ')', period: '.' };

/// `text` with its HTML character references decoded (numeric ones, and the few named ones a scheme can hide in).
function decodeEntities(text) {
  return text.replace(/&(#x[0-9a-f]+|#[0-9]+|[a-z]+);?/gi, (entity, body) => {
    if (body[0] === '#') {
      const code = body[1] === 'x' || body[1] === 'X' ? parseInt(body.slice(2), 16) : parseInt(body.slice(1), 10);
      return Number.isFinite(code) && code <= 0x10ffff ? String.fromCodePoint(code) : '';
    }
    return NAMED[body.toLowerCase()] ?? entity;
  });
}

/// Whether `href` may be a link or picture address in a lesson text.
export function safeLink(href) {
  const bare = decodeEntities(String(href ?? '')).replace(/[\u0000-\u0020\u007f-\u009f]/g, '');
  const scheme = /^([a-z][a-z0-9+.-]*):/i.exec(bare);
  return !scheme || ['http', 'https', 'mailto'].includes(scheme[1].toLowerCase());
}

/// The Markdown renderer parts (for `marked.use`) that show a link or picture to anywhere else as its text.
export const safeLinkRenderer = {
  link(token) {
    return safeLink(token.href) ? false : this.parser.parseInline(token.tokens);
  },
  image(token) {
    return safeLink(token.href) ? false : String(token.text ?? '').replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
  },
};
