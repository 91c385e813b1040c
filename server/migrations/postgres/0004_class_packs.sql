-- Lesson packs a teacher publishes to a class: the pack's JSON as published (checked on the way in), one row per
-- pack id; its students see and hand in its lessons like the built-in ones.
CREATE TABLE class_packs (
    class_id BIGINT NOT NULL REFERENCES classes(id),
    pack_id TEXT NOT NULL,
    pack TEXT NOT NULL,
    published_ms BIGINT NOT NULL,
    PRIMARY KEY (class_id, pack_id)
);
