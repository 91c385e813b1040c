//! The job queue. A worker takes the oldest job that is queued (or whose worker's lease ran out: it died), holds
//! it under a lease it renews while it works, and finishes it in one transaction with its result — only while it
//! still holds the lease, so a job is finished once even when a slow worker and its replacement both ran it.
//! PostgreSQL takes jobs with `FOR UPDATE SKIP LOCKED` (workers on several machines never wait for each other);
//! SQLite has one writer at a time, which makes the same statement safe without row locks.

use sqlx::Row as _;

use super::{Dialect, Store, now_ms};

/// What a job does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobKind {
    /// Grade a submission.
    Grade,
    /// Play a competition's match.
    Match,
}

impl JobKind {
    fn parse(text: &str) -> Option<Self> {
        match text {
            "grade" => Some(Self::Grade),
            "match" => Some(Self::Match),
            _ => None,
        }
    }
}

/// Why a job was given up: the English text (logs, and failures the page has no words for) and, when the page can
/// say it in the student's language, a code with its values, as the API's refusals have (`api.{code}` in
/// `assets/i18n/`).
#[derive(Clone, Debug, PartialEq)]
pub struct JobFailure {
    /// What went wrong, in English.
    pub message: String,
    /// The translatable form: code and values.
    pub code: Option<(&'static str, serde_json::Value)>,
}

impl JobFailure {
    /// A failure the page shows as it is.
    pub fn text(message: impl Into<String>) -> Self {
        Self { message: message.into(), code: None }
    }

    /// A failure the page translates (`code` with `params`); `message` for everyone else.
    pub fn coded(message: impl Into<String>, code: &'static str, params: serde_json::Value) -> Self {
        Self { message: message.into(), code: Some((code, params)) }
    }
}

/// Jobs by state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct JobCounts {
    /// Waiting for a worker.
    pub queued: i64,
    /// Being done.
    pub running: i64,
    /// Done.
    pub done: i64,
    /// Given up.
    pub failed: i64,
    /// Taken more than once (a worker stopped or lost its lease while on it).
    pub retried: i64,
}

/// A job a worker holds.
#[derive(Clone, Debug)]
pub struct ClaimedJob {
    /// Its id.
    pub id: i64,
    /// What to do.
    pub kind: JobKind,
    /// The submission to grade (for [`JobKind::Grade`]).
    pub submission_id: Option<i64>,
    /// The match to play (for [`JobKind::Match`]).
    pub match_id: Option<i64>,
    /// How many times a worker has taken it, this time included.
    pub attempts: i64,
    /// The lease this worker holds it under.
    pub lease_token: String,
}

/// The statement that takes a job: the oldest queued one, or one whose lease ran out; `$lock` locks its row.
macro_rules! claim_sql {
    ($lock:literal) => {
        concat!(
            "UPDATE jobs SET state = 'running', attempts = attempts + 1, lease_token = $1, lease_until_ms = $2, worker = $3 ",
            "WHERE id = (SELECT id FROM jobs WHERE state = 'queued' OR (state = 'running' AND lease_until_ms < $4) ",
            "ORDER BY id LIMIT 1",
            $lock,
            ") RETURNING id, kind, submission_id, match_id, attempts"
        )
    };
}

impl Store {
    /// Takes the next job for `worker`, leased for `lease_ms`.
    pub async fn claim_job(
        &self,
        worker: &str,
        lease_token: &str,
        lease_ms: i64,
    ) -> Result<Option<ClaimedJob>, sqlx::Error> {
        let now = now_ms();
        let sql = match self.dialect() {
            Dialect::Postgres => claim_sql!(" FOR UPDATE SKIP LOCKED"),
            Dialect::Sqlite => claim_sql!(""),
        };
        let Some(row) = sqlx::query(sql)
            .bind(lease_token)
            .bind(now + lease_ms)
            .bind(worker)
            .bind(now)
            .fetch_optional(self.pool())
            .await?
        else {
            return Ok(None);
        };
        let kind: String = row.try_get("kind")?;
        let Some(kind) = JobKind::parse(&kind) else {
            return Err(sqlx::Error::Protocol(format!(
                "job {} has an unknown kind '{kind}'",
                row.try_get::<i64, _>("id")?
            )));
        };
        Ok(Some(ClaimedJob {
            id: row.try_get("id")?,
            kind,
            submission_id: row.try_get("submission_id")?,
            match_id: row.try_get("match_id")?,
            attempts: row.try_get("attempts")?,
            lease_token: lease_token.to_owned(),
        }))
    }

    /// Extends a held lease; false when the lease was lost (the job went to another worker).
    pub async fn renew_lease(&self, job: &ClaimedJob, lease_ms: i64) -> Result<bool, sqlx::Error> {
        let done =
            sqlx::query("UPDATE jobs SET lease_until_ms = $1 WHERE id = $2 AND lease_token = $3 AND state = 'running'")
                .bind(now_ms() + lease_ms)
                .bind(job.id)
                .bind(&job.lease_token)
                .execute(self.pool())
                .await?;
        Ok(done.rows_affected() == 1)
    }

    /// Finishes a grading job with its grade; false (and nothing stored) when the lease was lost.
    pub async fn finish_grade(
        &self,
        job: &ClaimedJob,
        submission_id: i64,
        score: i64,
        passed: bool,
        grade_json: &str,
        replays_json: &str,
    ) -> Result<bool, sqlx::Error> {
        let now = now_ms();
        let Some(mut transaction) = self.begin_finishing(job, now, None).await? else { return Ok(false) };
        sqlx::query(
            "INSERT INTO grades (submission_id, job_id, score, passed, grade, replays, graded_ms) VALUES ($1, $2, $3, $4, $5, $6, $7)",
        )
        .bind(submission_id)
        .bind(job.id)
        .bind(score)
        .bind(i64::from(passed))
        .bind(grade_json)
        .bind(replays_json)
        .bind(now)
        .execute(&mut *transaction)
        .await?;
        transaction.commit().await?;
        Ok(true)
    }

    /// Starts the transaction that finishes `job` at `now` — done, or failed with `error` — or None, and nothing
    /// changed, when the worker no longer holds its lease (the job went to another worker, which finishes it).
    pub(crate) async fn begin_finishing(
        &self,
        job: &ClaimedJob,
        now: i64,
        error: Option<&JobFailure>,
    ) -> Result<Option<sqlx::Transaction<'static, sqlx::Any>>, sqlx::Error> {
        let mut transaction = self.pool().begin().await?;
        let code = error.and_then(|e| e.code.as_ref());
        let held = sqlx::query(
            "UPDATE jobs SET state = $1, error = $2, error_code = $3, error_params = $4, finished_ms = $5, \
             lease_token = NULL WHERE id = $6 AND lease_token = $7 AND state = 'running'",
        )
        .bind(if error.is_some() { "failed" } else { "done" })
        .bind(error.map(|e| e.message.as_str()))
        .bind(code.map(|(code, _)| *code))
        .bind(code.map(|(_, params)| params.to_string()))
        .bind(now)
        .bind(job.id)
        .bind(&job.lease_token)
        .execute(&mut *transaction)
        .await?;
        if held.rows_affected() != 1 {
            transaction.rollback().await?;
            return Ok(None);
        }
        Ok(Some(transaction))
    }

    /// Gives up on a job (its program broke the grader too often, or the lesson cannot be graded): stored with the
    /// reason, never taken again. False when the lease was lost.
    pub async fn fail_job(&self, job: &ClaimedJob, error: &JobFailure) -> Result<bool, sqlx::Error> {
        let Some(transaction) = self.begin_finishing(job, now_ms(), Some(error)).await? else { return Ok(false) };
        transaction.commit().await?;
        Ok(true)
    }

    /// How many jobs there are in each state, and how many were taken more than once.
    pub async fn job_counts(&self) -> Result<JobCounts, sqlx::Error> {
        let rows = sqlx::query(
            "SELECT state, COUNT(*) AS n, SUM(CASE WHEN attempts > 1 THEN 1 ELSE 0 END) AS retried FROM jobs GROUP BY state",
        )
        .fetch_all(self.pool())
        .await?;
        let mut counts = JobCounts::default();
        for row in rows {
            let n: i64 = row.try_get("n")?;
            counts.retried += row.try_get::<Option<i64>, _>("retried")?.unwrap_or(0);
            match row.try_get::<String, _>("state")?.as_str() {
                "queued" => counts.queued = n,
                "running" => counts.running = n,
                "done" => counts.done = n,
                _ => counts.failed += n,
            }
        }
        Ok(counts)
    }

    /// Puts every running job back in the queue: on the start of a server whose store only its own workers use
    /// (SQLite), nobody can be working on them any more. A worker that somehow still is cannot finish them: its
    /// lease is gone.
    pub async fn requeue_running(&self) -> Result<u64, sqlx::Error> {
        let done = sqlx::query(
            "UPDATE jobs SET state = 'queued', lease_token = NULL, lease_until_ms = NULL WHERE state = 'running'",
        )
        .execute(self.pool())
        .await?;
        Ok(done.rows_affected())
    }
}
