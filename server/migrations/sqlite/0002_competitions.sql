-- Competitions: a teacher's class plays its students' latest graded programs of a lesson against each other
-- (soccer: every pairing over some seeds with sides swapped) or one after another (a Rescue time trial, a Dance
-- showcase). Each match is a job for the workers; standings are worked out from the finished matches.
CREATE TABLE competitions (
    id INTEGER PRIMARY KEY,
    class_id INTEGER NOT NULL REFERENCES classes(id),
    name TEXT NOT NULL,
    kind TEXT NOT NULL,
    lesson TEXT NOT NULL,
    scenario TEXT NOT NULL,
    seeds INTEGER NOT NULL,
    duration_secs INTEGER,
    created_ms INTEGER NOT NULL
);

CREATE TABLE entries (
    competition_id INTEGER NOT NULL REFERENCES competitions(id),
    idx INTEGER NOT NULL,
    student_id INTEGER NOT NULL REFERENCES students(id),
    nickname TEXT NOT NULL,
    submission_id INTEGER NOT NULL REFERENCES submissions(id),
    PRIMARY KEY (competition_id, idx)
);

CREATE TABLE matches (
    id INTEGER PRIMARY KEY,
    competition_id INTEGER NOT NULL REFERENCES competitions(id),
    fixture TEXT NOT NULL,
    stage TEXT NOT NULL,
    yellow INTEGER NOT NULL,
    blue INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    yellow_score INTEGER,
    blue_score INTEGER,
    result TEXT,
    replay TEXT,
    finished_ms INTEGER,
    UNIQUE (competition_id, fixture)
);

ALTER TABLE jobs ADD COLUMN match_id INTEGER REFERENCES matches(id);
