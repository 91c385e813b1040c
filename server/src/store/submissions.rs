//! Submissions and their grades. A submission is stored together with its grading job in one transaction, so an
//! accepted submission is never without a job; a grade is stored once per submission (its primary key).

use sqlx::Row as _;
use sqlx::any::AnyRow;

use super::{Store, now_ms};

/// A submission, with its grade when it has one.
#[derive(Clone, Debug)]
pub struct SubmissionRow {
    /// Its id.
    pub id: i64,
    /// The student who handed it in.
    pub student_id: i64,
    /// `PACK#LESSON`.
    pub lesson: String,
    /// The program.
    pub python: String,
    /// The blocks (Blockly JSON text), when made with blocks.
    pub blocks: Option<String>,
    /// The course (JSON text), when the lesson's hand-in is a course.
    pub course: Option<String>,
    /// The student's own robot kit (JSON text), when they handed one in.
    pub kit: Option<String>,
    /// The student's answers to the lesson's report questions, when written.
    pub report: Option<String>,
    /// The language of the grade's messages (`en`, `ja`).
    pub language: String,
    /// When it arrived.
    pub created_ms: i64,
    /// The grade, once graded.
    pub grade: Option<GradeRow>,
    /// Why it could not be graded (the job failed), when it could not.
    pub error: Option<SubmissionError>,
}

/// What a student hands in, as it is stored.
#[derive(Clone, Copy, Debug)]
pub struct HandedIn<'a> {
    /// `PACK#LESSON`.
    pub lesson: &'a str,
    /// The program (empty when the hand-in is a course).
    pub python: &'a str,
    /// The blocks (Blockly JSON text), when made with blocks.
    pub blocks: Option<&'a str>,
    /// The course (JSON text), when the lesson's hand-in is a course.
    pub course: Option<&'a str>,
    /// The student's own robot kit (JSON text).
    pub kit: Option<&'a str>,
    /// The answers to the report questions.
    pub report: Option<&'a str>,
    /// The language of the grade's messages.
    pub language: &'a str,
}

/// Why a submission could not be graded, as stored (see [`super::jobs::JobFailure`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SubmissionError {
    /// In English.
    pub message: String,
    /// The code the page translates, when there is one.
    pub code: Option<String>,
    /// The code's values (JSON text).
    pub params: Option<String>,
}

/// Where a submission is: waiting for a worker, graded, or given up.
#[derive(Clone, Copy, Debug)]
pub enum SubmissionStatus<'a> {
    /// Waiting for (or being graded by) a worker.
    Queued,
    /// Graded.
    Graded(&'a GradeRow),
    /// It could not be graded, and why.
    Failed(&'a SubmissionError),
}

impl SubmissionStatus<'_> {
    /// `queued`, `graded` or `failed`, as the API and the CSV say it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Graded(_) => "graded",
            Self::Failed(_) => "failed",
        }
    }
}

impl SubmissionRow {
    /// Where it is: a grade wins over an error (a retried job that then succeeded).
    pub fn status(&self) -> SubmissionStatus<'_> {
        match (&self.grade, &self.error) {
            (Some(grade), _) => SubmissionStatus::Graded(grade),
            (None, Some(error)) => SubmissionStatus::Failed(error),
            (None, None) => SubmissionStatus::Queued,
        }
    }
}

/// A stored grade.
#[derive(Clone, Debug)]
pub struct GradeRow {
    /// 0–100.
    pub score: i64,
    /// Every check passed.
    pub passed: bool,
    /// The grade JSON, as `arena grade --json` prints it.
    pub grade: String,
}

/// A query for submissions with their programs and grades (and why grading failed), ending with `$tail`. Not
/// their replays (a failed Rescue run's is ≈ 1 MB, and the page asks for a submission every second while it is
/// graded): [`Store::submission_replays`] fetches those, one submission at a time.
macro_rules! select_submissions {
    ($tail:literal) => {
        concat!(
            "SELECT s.id, s.student_id, s.lesson, s.python, s.blocks, s.course, s.kit, s.report, s.language, ",
            "s.created_ms, ",
            "g.score, g.passed, g.grade, j.error, j.error_code, j.error_params ",
            "FROM submissions s LEFT JOIN grades g ON g.submission_id = s.id ",
            "LEFT JOIN jobs j ON j.submission_id = s.id AND j.kind = 'grade' ",
            $tail
        )
    };
}

/// The same for lists: without the programs either (a class list of a term's hand-ins must not load them all), but
/// with the report answers (a few lines each, for the teacher's dashboard and the grades CSV).
macro_rules! select_submission_summaries {
    ($tail:literal) => {
        concat!(
            "SELECT s.id, s.student_id, s.lesson, CAST('' AS TEXT) AS python, CAST(NULL AS TEXT) AS blocks, ",
            "CAST(NULL AS TEXT) AS course, CAST(NULL AS TEXT) AS kit, s.report, ",
            "s.language, s.created_ms, g.score, g.passed, g.grade, ",
            "j.error, j.error_code, j.error_params ",
            "FROM submissions s LEFT JOIN grades g ON g.submission_id = s.id ",
            "LEFT JOIN jobs j ON j.submission_id = s.id AND j.kind = 'grade' ",
            $tail
        )
    };
}

fn submission(row: &AnyRow) -> Result<SubmissionRow, sqlx::Error> {
    let score: Option<i64> = row.try_get("score")?;
    let grade = match score {
        Some(score) => {
            Some(GradeRow { score, passed: row.try_get::<i64, _>("passed")? != 0, grade: row.try_get("grade")? })
        }
        None => None,
    };
    Ok(SubmissionRow {
        id: row.try_get("id")?,
        student_id: row.try_get("student_id")?,
        lesson: row.try_get("lesson")?,
        python: row.try_get("python")?,
        blocks: row.try_get("blocks")?,
        course: row.try_get("course")?,
        kit: row.try_get("kit")?,
        report: row.try_get("report")?,
        language: row.try_get("language")?,
        created_ms: row.try_get("created_ms")?,
        grade,
        error: match row.try_get::<Option<String>, _>("error")? {
            Some(message) => Some(SubmissionError {
                message,
                code: row.try_get("error_code")?,
                params: row.try_get("error_params")?,
            }),
            None => None,
        },
    })
}

impl Store {
    /// Stores a submission and queues its grading, in one transaction; the new submission's id.
    pub async fn submit(&self, student_id: i64, work: &HandedIn<'_>) -> Result<i64, sqlx::Error> {
        let now = now_ms();
        let mut transaction = self.pool().begin().await?;
        let id: i64 = sqlx::query(
            "INSERT INTO submissions (student_id, lesson, python, blocks, course, kit, report, language, created_ms) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) RETURNING id",
        )
        .bind(student_id)
        .bind(work.lesson)
        .bind(work.python)
        .bind(work.blocks)
        .bind(work.course)
        .bind(work.kit)
        .bind(work.report)
        .bind(work.language)
        .bind(now)
        .fetch_one(&mut *transaction)
        .await?
        .try_get("id")?;
        sqlx::query(
            "INSERT INTO jobs (kind, submission_id, state, attempts, created_ms) VALUES ('grade', $1, 'queued', 0, $2)",
        )
        .bind(id)
        .bind(now)
        .execute(&mut *transaction)
        .await?;
        transaction.commit().await?;
        Ok(id)
    }

    /// The submission with `id`.
    pub async fn submission(&self, id: i64) -> Result<Option<SubmissionRow>, sqlx::Error> {
        let row = sqlx::query(select_submissions!("WHERE s.id = $1")).bind(id).fetch_optional(self.pool()).await?;
        row.as_ref().map(submission).transpose()
    }

    /// A submission without its program and replays: what a status check needs.
    pub async fn submission_summary(&self, id: i64) -> Result<Option<SubmissionRow>, sqlx::Error> {
        let row =
            sqlx::query(select_submission_summaries!("WHERE s.id = $1")).bind(id).fetch_optional(self.pool()).await?;
        row.as_ref().map(submission).transpose()
    }

    /// How many grading jobs wait in the queue before submission `id`'s (0 once its own is being graded).
    pub async fn jobs_ahead_of(&self, id: i64) -> Result<i64, sqlx::Error> {
        sqlx::query(
            "SELECT COUNT(*) AS ahead FROM jobs WHERE state = 'queued' AND id < \
             (SELECT MIN(id) FROM jobs WHERE submission_id = $1 AND kind = 'grade' AND state = 'queued')",
        )
        .bind(id)
        .fetch_one(self.pool())
        .await?
        .try_get("ahead")
    }

    /// The replays of a submission's failed runs, as stored (JSON `[{ "check": i, "replay": … }]`); `None` before
    /// it is graded.
    pub async fn submission_replays(&self, id: i64) -> Result<Option<String>, sqlx::Error> {
        let row = sqlx::query("SELECT replays FROM grades WHERE submission_id = $1")
            .bind(id)
            .fetch_optional(self.pool())
            .await?;
        row.map(|row| row.try_get("replays")).transpose()
    }

    /// A student's submissions, newest first (resubmissions keep the history), without their programs and
    /// replays: at most `limit` of them, older than submission `before` when given.
    pub async fn submissions_of(
        &self,
        student_id: i64,
        before: Option<i64>,
        limit: i64,
    ) -> Result<Vec<SubmissionRow>, sqlx::Error> {
        let rows = sqlx::query(select_submission_summaries!(
            "WHERE s.student_id = $1 AND s.id < $2 ORDER BY s.id DESC LIMIT $3"
        ))
        .bind(student_id)
        .bind(before.unwrap_or(i64::MAX))
        .bind(limit)
        .fetch_all(self.pool())
        .await?;
        rows.iter().map(submission).collect()
    }

    /// Every submission of a class's students, oldest first, without their programs and replays.
    pub async fn submissions_of_class(&self, class_id: i64) -> Result<Vec<SubmissionRow>, sqlx::Error> {
        let rows = sqlx::query(select_submission_summaries!(
            "JOIN students st ON st.id = s.student_id WHERE st.class_id = $1 ORDER BY s.id"
        ))
        .bind(class_id)
        .fetch_all(self.pool())
        .await?;
        rows.iter().map(submission).collect()
    }

    /// How many of a student's submissions wait for a grade.
    pub async fn waiting_of(&self, student_id: i64) -> Result<i64, sqlx::Error> {
        sqlx::query(
            "SELECT COUNT(*) AS n FROM jobs j JOIN submissions s ON s.id = j.submission_id \
             WHERE s.student_id = $1 AND j.state IN ('queued', 'running')",
        )
        .bind(student_id)
        .fetch_one(self.pool())
        .await?
        .try_get("n")
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    /// Issue 20: every list query loaded all programs and stored replays (≈ 1 MB each for a failed Rescue run),
    /// so a student's ≈ 280 graded hand-ins made their own list, then the teacher's class page, abort the server.
    /// Lists now carry neither; one submission still has both.
    #[tokio::test]
    async fn lists_carry_no_programs_and_only_the_replays_query_carries_replays() {
        let (store, student, dir) = super::super::scratch_store("lists").await;
        let program = "motors(50, 50)\n".repeat(1000);
        let replays = format!("[{{\"check\": 0, \"replay\": \"{}\"}}]", "x".repeat(2_000_000));
        for _ in 0..3 {
            let work = super::HandedIn {
                lesson: "first-steps#drive-forward",
                python: &program,
                blocks: None,
                course: None,
                kit: None,
                report: None,
                language: "en",
            };
            let id = store.submit(student.id, &work).await.unwrap();
            let job = store.claim_job("w", &format!("lease-{id}"), 60_000).await.unwrap().unwrap();
            assert!(store.finish_grade(&job, id, 40, false, "{\"score\": 40}", &replays).await.unwrap());
        }
        let page = store.submissions_of(student.id, Some(3), 1).await.unwrap();
        assert_eq!(page.iter().map(|s| s.id).collect::<Vec<_>>(), [2], "one page, older than 3");
        for list in [
            store.submissions_of(student.id, None, 50).await.unwrap(),
            store.submissions_of_class(student.class_id).await.unwrap(),
        ] {
            assert_eq!(list.len(), 3);
            for row in &list {
                let grade = row.grade.as_ref().unwrap();
                assert_eq!((row.python.as_str(), grade.score), ("", 40));
            }
        }
        let one = store.submission(1).await.unwrap().unwrap();
        assert_eq!(one.python, program);
        assert_eq!(store.submission_replays(1).await.unwrap().unwrap().len(), replays.len());
        assert_eq!(store.submission_replays(99).await.unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A course lesson's hand-in keeps its course (issue 23), beside an empty program; lists do not carry it.
    #[tokio::test]
    async fn a_course_hand_in_keeps_its_course() {
        let (store, student, dir) = super::super::scratch_store("course").await;
        let course = r#"{"name": "my-course", "start": [0, 0], "tiles": []}"#;
        let work = super::HandedIn {
            lesson: "rescue-line#break-the-robot",
            python: "",
            blocks: None,
            course: Some(course),
            kit: Some(r#"{"name": "my-kit"}"#),
            report: Some("The brick stops it."),
            language: "ja",
        };
        let id = store.submit(student.id, &work).await.unwrap();
        let one = store.submission(id).await.unwrap().unwrap();
        assert_eq!(one.kit.as_deref(), Some(r#"{"name": "my-kit"}"#), "the kit is kept beside the course");
        assert_eq!((one.course.as_deref(), one.python.as_str(), one.language.as_str()), (Some(course), "", "ja"));
        let listed = store.submissions_of(student.id, None, 50).await.unwrap();
        assert_eq!(listed[0].course, None, "lists carry no courses, as no programs");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
