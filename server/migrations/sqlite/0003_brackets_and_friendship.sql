-- Knockout brackets and friendship games. A competition has a format: `round-robin`, `knockout` (its later rounds
-- are added as earlier ones finish; `finished_ms` is set when the bracket has a champion) or `friendship` (two
-- students a side, partners changing every round). A friendship match names a second robot per side; -1 is a
-- house robot filling a side when the class does not divide into fours.
ALTER TABLE competitions ADD COLUMN format TEXT NOT NULL DEFAULT 'round-robin';
ALTER TABLE competitions ADD COLUMN finished_ms INTEGER;
ALTER TABLE matches ADD COLUMN yellow2 INTEGER;
ALTER TABLE matches ADD COLUMN blue2 INTEGER;
