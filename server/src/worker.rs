//! A worker: takes jobs from the store's queue, grades submissions with the same grader as `arena grade`, and
//! stores the result — in its own process (`arena worker`), never in the server's, so a student program that
//! brings the interpreter down takes only a worker with it; the server starts it again and the job goes back to
//! the queue when its lease runs out. A job that brought [`MAX_ATTEMPTS`] workers down is failed with a message.

use std::time::Duration;

use anyhow::Context as _;
use serde_json::json;

use crate::auth::random_hex;
use crate::store::{ClaimedJob, JobFailure, JobKind, Store, SubmissionRow};

/// How often an idle worker looks for knockouts that stalled between two rounds.
const STALL_CHECK: Duration = Duration::from_secs(3);

/// How many times a job is tried before it is given up.
pub const MAX_ATTEMPTS: i64 = 3;

/// How a worker runs.
#[derive(Clone, Debug)]
pub struct WorkerOptions {
    /// Its name in the jobs table (host and process id by default).
    pub name: String,
    /// How long a taken job stays this worker's without a renewal.
    pub lease_ms: i64,
    /// How long to wait when the queue is empty.
    pub idle_poll: Duration,
    /// Stop when the queue is empty (for `arena worker --drain`).
    pub drain: bool,
    /// Stop after this many jobs (for `arena worker --max-jobs`).
    pub max_jobs: Option<u64>,
}

impl Default for WorkerOptions {
    fn default() -> Self {
        let host = std::env::var("HOSTNAME").unwrap_or_else(|_| "localhost".to_owned());
        Self {
            name: format!("{host}:{}", std::process::id()),
            lease_ms: 20_000,
            idle_poll: Duration::from_millis(150),
            drain: false,
            max_jobs: None,
        }
    }
}

/// Takes and does jobs until the queue is empty (with `drain`), `max_jobs` are done, or for ever; the number of
/// jobs done.
pub async fn run(store: &Store, options: &WorkerOptions) -> anyhow::Result<u64> {
    let mut done = 0;
    let mut last_stall_check = std::time::Instant::now();
    loop {
        if options.max_jobs.is_some_and(|max| done >= max) {
            return Ok(done);
        }
        let job =
            store.claim_job(&options.name, &random_hex(16), options.lease_ms).await.context("cannot take a job")?;
        match job {
            Some(job) => {
                work(store, options, job).await?;
                done += 1;
            }
            None if last_stall_check.elapsed() >= STALL_CHECK || options.drain => {
                last_stall_check = std::time::Instant::now();
                if crate::bracket::advance_stalled(store).await.context("cannot advance a knockout")? == 0
                    && options.drain
                {
                    return Ok(done);
                }
            }
            None => tokio::time::sleep(options.idle_poll).await,
        }
    }
}

async fn work(store: &Store, options: &WorkerOptions, job: ClaimedJob) -> anyhow::Result<()> {
    if job.attempts > MAX_ATTEMPTS {
        if let (JobKind::Match, Some(match_id)) = (job.kind, job.match_id) {
            let message = format!(
                "the simulator stopped {MAX_ATTEMPTS} times on this match (a program may use more memory or recursion than it allows): it counts 0–0"
            );
            let failure = JobFailure::coded(message, "match_stopped", json!({ "attempts": MAX_ATTEMPTS }));
            return give_up_match(store, &job, match_id, &failure).await;
        }
        let message = format!(
            "the grader stopped {MAX_ATTEMPTS} times on this submission (the program may use more memory or recursion than the grader allows): simplify it and hand it in again"
        );
        let failure = JobFailure::coded(message, "grader_stopped", json!({ "attempts": MAX_ATTEMPTS }));
        store.fail_job(&job, &failure).await?;
        return Ok(());
    }
    match job.kind {
        JobKind::Grade => {
            let Some(id) = job.submission_id else {
                store.fail_job(&job, &JobFailure::text("a grading job without a submission")).await?;
                return Ok(());
            };
            let Some(submission) = store.submission(id).await? else {
                store.fail_job(&job, &JobFailure::text("its submission is gone")).await?;
                return Ok(());
            };
            let owner = crate::packs::Owner::Student(submission.student_id);
            let pack = match crate::packs::find(store, owner, &submission.lesson).await? {
                Ok(pack) => pack.into_owned(),
                // The lesson's pack was taken off the class after the hand-in.
                Err(message) => {
                    let failure = JobFailure::coded(message, "no_such_lesson", json!({ "lesson": submission.lesson }));
                    store.fail_job(&job, &failure).await?;
                    return Ok(());
                }
            };
            let graded = holding_lease(store, &job, options.lease_ms, move || grade(&pack, &submission)).await?;
            match graded {
                Some(Ok(graded)) => {
                    let stored = store
                        .finish_grade(&job, id, graded.score, graded.passed, &graded.grade, &graded.replays)
                        .await?;
                    if !stored {
                        eprintln!(
                            "worker {}: job {} was taken over before it finished; its grade is not stored twice",
                            options.name, job.id
                        );
                    }
                }
                Some(Err(message)) => {
                    store.fail_job(&job, &JobFailure::text(message)).await?;
                }
                None => eprintln!("worker {}: lost the lease of job {}", options.name, job.id),
            }
        }
        JobKind::Match => play_match(store, options, &job).await?,
    }
    Ok(())
}

/// Plays a competition match and stores its result.
async fn play_match(store: &Store, options: &WorkerOptions, job: &ClaimedJob) -> anyhow::Result<()> {
    let Some(played) = (match job.match_id {
        Some(id) => store.match_by_id(id).await?,
        None => None,
    }) else {
        store.fail_job(job, &JobFailure::text("a match job without its match")).await?;
        return Ok(());
    };
    let Some(competition) = store.competition(played.competition_id).await? else {
        store.fail_job(job, &JobFailure::text("its competition is gone")).await?;
        return Ok(());
    };
    let entries = store.entry_programs(competition.id).await?;
    let (match_id, competition_id) = (played.id, competition.id);
    let outcome =
        holding_lease(store, job, options.lease_ms, move || crate::matches::play(&competition, &entries, &played))
            .await?;
    match outcome {
        Some(Ok(outcome)) => {
            if store.finish_match(job, match_id, outcome.scores, &outcome.result, &outcome.replay).await? {
                crate::bracket::advance(store, competition_id).await?;
            }
        }
        Some(Err(message)) => give_up_match(store, job, match_id, &JobFailure::text(message)).await?,
        None => eprintln!("worker {}: lost the lease of job {}", options.name, job.id),
    }
    Ok(())
}

/// Fails a match job that cannot be played: the match counts 0–0 with `failure` as its reason (so standings and
/// brackets go on without it), and a knockout gets its next fixtures.
async fn give_up_match(store: &Store, job: &ClaimedJob, match_id: i64, failure: &JobFailure) -> anyhow::Result<()> {
    if store.fail_match(job, match_id, failure).await?
        && let Some(played) = store.match_by_id(match_id).await?
    {
        crate::bracket::advance(store, played.competition_id).await?;
    }
    Ok(())
}

/// Runs `task` on a blocking thread, renewing the job's lease meanwhile; None when the lease was lost.
async fn holding_lease<T: Send + 'static>(
    store: &Store,
    job: &ClaimedJob,
    lease_ms: i64,
    task: impl FnOnce() -> T + Send + 'static,
) -> anyhow::Result<Option<T>> {
    let mut handle = tokio::task::spawn_blocking(task);
    let mut renew = tokio::time::interval(Duration::from_millis((lease_ms / 3).max(100) as u64));
    renew.tick().await;
    loop {
        tokio::select! {
            result = &mut handle => return Ok(Some(result.context("the grading thread stopped")?)),
            _ = renew.tick() => {
                if !store.renew_lease(job, lease_ms).await? {
                    handle.abort();
                    return Ok(None);
                }
            }
        }
    }
}

/// What a finished grading stores.
struct Graded {
    score: i64,
    passed: bool,
    grade: String,
    replays: String,
}

/// Grades a submission with its lesson's `pack` exactly as `arena grade` does; an error message when its lesson
/// cannot be graded.
fn grade(pack: &lessons::LessonPack, submission: &SubmissionRow) -> Result<Graded, String> {
    let (pack, lesson) = lessons::find(std::slice::from_ref(pack), &submission.lesson)?;
    let blocks = submission.blocks.as_deref().and_then(|text| lessons::json::from_str(text).ok());
    let course = submission.course.as_deref().and_then(|text| lessons::json::from_str(text).ok());
    let kit = submission.kit.as_deref().and_then(|text| lessons::json::from_str(text).ok());
    let work = lessons::Submission {
        python: submission.python.clone(),
        blocks,
        file_name: "robot.py".to_owned(),
        course,
        kit,
    };
    let report = lessons::grade(pack, lesson, &work, &submission.language).map_err(|e| e.to_string())?;
    let replays: Vec<_> =
        report.replays.iter().map(|(check, replay)| json!({ "check": check, "replay": replay })).collect();
    Ok(Graded {
        score: i64::from(report.grade.score),
        passed: report.grade.passed,
        grade: serde_json::to_string(&report.grade).map_err(|e| e.to_string())?,
        replays: serde_json::to_string(&replays).map_err(|e| e.to_string())?,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The worker grades a course hand-in from its stored course text, as `arena grade` grades the course file.
    #[test]
    fn a_stored_course_is_graded_as_the_course() {
        let pack = lessons::builtin_packs().iter().find(|p| p.id == "rescue-line").unwrap();
        let course = pack.lesson("break-the-robot").unwrap().solution.course.clone().unwrap();
        let row = |course: Option<String>| SubmissionRow {
            id: 1,
            student_id: 1,
            lesson: "rescue-line#break-the-robot".to_owned(),
            python: String::new(),
            blocks: None,
            course,
            kit: None,
            report: None,
            language: "en".to_owned(),
            created_ms: 0,
            grade: None,
            error: None,
        };
        let graded = grade(pack, &row(Some(course.to_string()))).unwrap();
        assert!(graded.passed && graded.score == 100, "{}", graded.grade);
        let without = grade(pack, &row(None)).unwrap();
        assert!(!without.passed && without.grade.contains("no course"), "{}", without.grade);
    }
}
