// Lesson packs as the page and the dashboard read them: a text in the reader's language, a lesson by its
// `PACK#LESSON` id.

/// The text of a `{ en, ja }` map in `language` (English, else the first there is, when missing).
export const localised = (text, language) => text?.[language] ?? text?.en ?? Object.values(text ?? {})[0] ?? '';

/// `{ pack, lesson }` for `PACK#LESSON` among `packs`, or null.
export function findLesson(packs, id) {
  const [packId, lessonId] = id.split('#');
  const pack = packs.find((p) => p.id === packId);
  const lesson = pack?.lessons.find((l) => l.id === lessonId);
  return lesson ? { pack, lesson } : null;
}
