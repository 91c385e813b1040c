// A lesson's teacher's guide as the dashboard and (to a signed-in teacher) the lesson panel show it: objectives,
// prerequisites, misconceptions, the report question, the answer key, a rubric and the timing. The guide is data
// in the pack (`lesson.guide`, see lessons/src/guide.rs); `arena lessons guide` prints the same sections.
import { markdown } from './markdown.js';
import { findLesson, localised } from './packs.js';

const SECTIONS = ['objectives', 'prerequisites', 'misconceptions', 'report', 'answers', 'rubric', 'timing'];

/// A `<div class="guide">` with the guide of `lesson` (of `pack`) in `language` — `t` translates the headings,
/// `packs` name the prerequisites by their titles — or a line saying it has none.
export function guideElement(pack, lesson, language, t, packs) {
  const box = document.createElement('div');
  box.className = 'guide';
  const guide = lesson.guide;
  if (!guide) {
    box.textContent = t('guide.none');
    return box;
  }
  for (const key of SECTIONS) {
    const body = document.createElement('div');
    if (key === 'prerequisites') {
      if (!guide.prerequisites?.length) continue;
      // `LESSON` is in this pack, `PACK#LESSON` anywhere (as lessons/src/guide.rs reads them).
      const list = document.createElement('ul');
      for (const id of guide.prerequisites) {
        const found = findLesson(packs, id.includes('#') ? id : `${pack.id}#${id}`);
        const item = document.createElement('li');
        item.textContent = found ? localised(found.lesson.title, language) : id;
        list.append(item);
      }
      body.append(list);
    } else if (key === 'report') {
      if (!lesson.report) continue;
      body.innerHTML = markdown(localised(lesson.report, language));
    } else {
      body.innerHTML = markdown(localised(guide[key], language));
    }
    const section = document.createElement('section');
    section.className = `guide-${key}`;
    const heading = document.createElement('h4');
    heading.textContent = t(`guide.${key}`);
    section.append(heading, body);
    box.append(section);
  }
  return box;
}
