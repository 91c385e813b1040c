-- The classroom: teachers, their classes, students who joined with a class code, sessions, submissions, the job
-- queue the workers take from, and the grades they store (one per submission: graded exactly once).
CREATE TABLE teachers (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    password_hash TEXT NOT NULL,
    created_ms INTEGER NOT NULL
);

CREATE TABLE classes (
    id INTEGER PRIMARY KEY,
    code TEXT NOT NULL UNIQUE,
    name TEXT NOT NULL,
    teacher_id INTEGER NOT NULL REFERENCES teachers(id),
    created_ms INTEGER NOT NULL
);

CREATE TABLE students (
    id INTEGER PRIMARY KEY,
    class_id INTEGER NOT NULL REFERENCES classes(id),
    nickname TEXT NOT NULL,
    pin TEXT NOT NULL,
    created_ms INTEGER NOT NULL,
    UNIQUE (class_id, nickname)
);

CREATE TABLE sessions (
    token_hash TEXT PRIMARY KEY,
    teacher_id INTEGER REFERENCES teachers(id),
    student_id INTEGER REFERENCES students(id),
    csrf TEXT NOT NULL,
    expires_ms INTEGER NOT NULL
);

CREATE TABLE submissions (
    id INTEGER PRIMARY KEY,
    student_id INTEGER NOT NULL REFERENCES students(id),
    lesson TEXT NOT NULL,
    python TEXT NOT NULL,
    blocks TEXT,
    language TEXT NOT NULL,
    created_ms INTEGER NOT NULL
);
CREATE INDEX submissions_by_student ON submissions (student_id, lesson, id);

CREATE TABLE jobs (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL,
    submission_id INTEGER REFERENCES submissions(id),
    payload TEXT,
    state TEXT NOT NULL,
    attempts INTEGER NOT NULL,
    lease_token TEXT,
    lease_until_ms INTEGER,
    worker TEXT,
    error TEXT,
    created_ms INTEGER NOT NULL,
    finished_ms INTEGER
);
CREATE INDEX jobs_queue ON jobs (state, id);

CREATE TABLE grades (
    submission_id INTEGER PRIMARY KEY REFERENCES submissions(id),
    job_id INTEGER NOT NULL REFERENCES jobs(id),
    score INTEGER NOT NULL,
    passed INTEGER NOT NULL,
    grade TEXT NOT NULL,
    replays TEXT NOT NULL,
    graded_ms INTEGER NOT NULL
);
