// The lesson grader in a Web Worker: the same wasm as the page (its free `gradeLesson` function), so grading a
// lesson with several soccer matches does not freeze the page. Messages: `{ id, lesson, python, blocks, language,
// pack?, course?, kit? }` in (`pack`: the JSON of a pack that is not built in, one the teacher published to the class;
// `course`: the course, in a lesson whose hand-in is a course; `kit`: the student's own kit),
// `{ id, result }` (the JSON `gradeLesson` returns: the grade and the replays of failed runs) or `{ id, error }` out.
import init, { gradeLesson } from '../dist/pkg/arena_web.js';

let ready = null;

self.onmessage = async ({ data }) => {
  try {
    ready ??= init({ module_or_path: 'pkg/arena_web_bg.wasm' });
    await ready;
    const { python, blocks, course, kit } = data;
    const result = gradeLesson(data.lesson, JSON.stringify({ python, blocks, course, kit }), data.language, data.pack);
    self.postMessage({ id: data.id, result });
  } catch (err) {
    self.postMessage({ id: data.id, error: String(err?.message ?? err) });
  }
};
