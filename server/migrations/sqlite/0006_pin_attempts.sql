-- Wrong PINs per student: after a few, the student's login waits (doubling) however many addresses try.
ALTER TABLE students ADD COLUMN failed_logins INTEGER NOT NULL DEFAULT 0;
ALTER TABLE students ADD COLUMN locked_until_ms INTEGER NOT NULL DEFAULT 0;
