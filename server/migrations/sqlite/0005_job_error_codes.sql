-- Why a job was given up, in a form the page translates: a code and its values (JSON), as the API's refusals
-- have. `error` keeps the English text for logs and for failures without a code.
ALTER TABLE jobs ADD COLUMN error_code TEXT;
ALTER TABLE jobs ADD COLUMN error_params TEXT;
