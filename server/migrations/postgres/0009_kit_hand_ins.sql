-- A lesson that takes own robot kits: the student's kit (the kit builder's JSON text), when they handed one in.
ALTER TABLE submissions ADD COLUMN kit TEXT;
