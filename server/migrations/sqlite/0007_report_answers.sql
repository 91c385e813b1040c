-- The student's answers to a lesson's report questions, handed in with the program (plain text).
ALTER TABLE submissions ADD COLUMN report TEXT;
