-- A lesson whose hand-in is a Rescue Line course: the course (the course editor's JSON text).
ALTER TABLE submissions ADD COLUMN course TEXT;
