// A lesson's teacher's guide as the dashboard and (to a signed-in teacher) the lesson panel show it: objectives,
// prerequisites, misconceptions, the report question, the answer key, a rubric and the timing. The guide is data
// in the pack (`lesson.guide`, see lessons/src/guide.rs); `arena lessons guide` prints the same sections.
import { markdown, localised } from './markdown.js';

const SECTIONS = ['objectives', 'prerequisites', 'misconceptions', 'report', 'answers', 'rubric', 'timing'];

/// A `<div class="guide">` with the guide of `lesson` in `language` (`t` translates the headings), or a line
/// saying it has none.
export function guideElement(lesson, language, t, titleOf = (id) => id) {
  const box = document.createElement('div');
  box.className = 'guide';
  const guide = lesson.guide;
  if (!guide) {
    box.textContent = t('guide.none');
    return box;
  }
  for (const key of SECTIONS) {
    let html;
    if (key === 'prerequisites') {
      if (!guide.prerequisites?.length) continue;
      const items = guide.prerequisites.map((id) => `<li>${markdown(titleOf(id)).replace(/^<p>|<\/p>\s*$/g, '')}</li>`);
      html = `<ul>${items.join('')}</ul>`;
    } else if (key === 'report') {
      if (!lesson.report) continue;
      html = markdown(localised(lesson.report, language));
    } else {
      html = markdown(localised(guide[key], language));
    }
    const section = document.createElement('section');
    section.className = `guide-${key}`;
    const heading = document.createElement('h4');
    heading.textContent = t(`guide.${key}`);
    const body = document.createElement('div');
    body.innerHTML = html;
    section.append(heading, body);
    box.append(section);
  }
  return box;
}
