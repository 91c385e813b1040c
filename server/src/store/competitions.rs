//! Competitions, their entries (a student's submission each) and their matches. A competition is stored with all
//! its matches and one job per match in one transaction; a match result is stored once, under the job's lease.

use sqlx::Row as _;
use sqlx::any::AnyRow;

use super::jobs::{ClaimedJob, JobFailure};
use super::{Store, now_ms};

/// A competition.
#[derive(Clone, Debug)]
pub struct CompetitionRow {
    /// Its id.
    pub id: i64,
    /// The class it is for.
    pub class_id: i64,
    /// Its name.
    pub name: String,
    /// `soccer`, `rescue` or `dance`.
    pub kind: String,
    /// The lesson whose submissions entered.
    pub lesson: String,
    /// The built-in scenario played.
    pub scenario: String,
    /// Seeds per pairing.
    pub seeds: i64,
    /// Simulated seconds per match or run, when shorter than the scenario's.
    pub duration_secs: Option<i64>,
    /// `round-robin`, `knockout` or `friendship` (soccer); `trial` (Rescue, Dance).
    pub format: String,
}

/// One entry: a student and the submission that plays for them.
#[derive(Clone, Debug)]
pub struct EntryRow {
    /// Place in the competition's list.
    pub index: i64,
    /// The student.
    pub student_id: i64,
    /// Their nickname (as it was when the competition was made).
    pub nickname: String,
    /// The submission.
    pub submission_id: i64,
}

/// A match (or, in a trial, one entry's run), played or not yet.
#[derive(Clone, Debug)]
pub struct MatchRow {
    /// Its id.
    pub id: i64,
    /// The competition.
    pub competition_id: i64,
    /// The fixture id, e.g. `rr001-seed1-a`.
    pub fixture: String,
    /// The stage, e.g. `round-robin`.
    pub stage: String,
    /// The entry playing yellow (the one running, in a trial).
    pub yellow: i64,
    /// The entry playing blue; -1 in a trial.
    pub blue: i64,
    /// Yellow's second robot in a friendship match (-1: a house robot); None otherwise.
    pub yellow2: Option<i64>,
    /// Blue's second robot in a friendship match.
    pub blue2: Option<i64>,
    /// The seed.
    pub seed: i64,
    /// Yellow's goals (a trial's points); None until played.
    pub yellow_score: Option<i64>,
    /// Blue's goals.
    pub blue_score: Option<i64>,
    /// The result JSON (`competition::Played`, or a trial's run).
    pub result: Option<String>,
}

/// A match to add to a competition.
#[derive(Clone, Debug)]
pub struct NewMatch {
    /// The fixture id, unique in the competition.
    pub fixture: String,
    /// The stage.
    pub stage: String,
    /// The entry playing yellow (running, in a trial); -1 for a house robot.
    pub yellow: i64,
    /// The entry playing blue; -1 in a trial or for a house robot.
    pub blue: i64,
    /// Second robots of a friendship match.
    pub second: Option<(i64, i64)>,
    /// The seed.
    pub seed: i64,
}

impl From<competition::Fixture> for NewMatch {
    fn from(f: competition::Fixture) -> Self {
        Self {
            fixture: f.id,
            stage: f.stage,
            yellow: f.yellow as i64,
            blue: f.blue as i64,
            second: None,
            seed: f.seed as i64,
        }
    }
}

/// `SELECT` of a competition row's columns, then `$tail`.
macro_rules! select_competitions {
    ($tail:literal) => {
        concat!(
            "SELECT id, class_id, name, kind, lesson, scenario, seeds, duration_secs, format FROM competitions ",
            $tail
        )
    };
}

/// `SELECT` of a match row's columns, then `$tail`.
macro_rules! select_matches {
    ($tail:literal) => {
        concat!(
            "SELECT id, competition_id, fixture, stage, yellow, blue, yellow2, blue2, seed, yellow_score, blue_score, ",
            "result FROM matches ",
            $tail
        )
    };
}

fn competition(row: &AnyRow) -> Result<CompetitionRow, sqlx::Error> {
    Ok(CompetitionRow {
        id: row.try_get("id")?,
        class_id: row.try_get("class_id")?,
        name: row.try_get("name")?,
        kind: row.try_get("kind")?,
        lesson: row.try_get("lesson")?,
        scenario: row.try_get("scenario")?,
        seeds: row.try_get("seeds")?,
        duration_secs: row.try_get("duration_secs")?,
        format: row.try_get("format")?,
    })
}

fn match_row(row: &AnyRow) -> Result<MatchRow, sqlx::Error> {
    Ok(MatchRow {
        id: row.try_get("id")?,
        competition_id: row.try_get("competition_id")?,
        fixture: row.try_get("fixture")?,
        stage: row.try_get("stage")?,
        yellow: row.try_get("yellow")?,
        blue: row.try_get("blue")?,
        yellow2: row.try_get("yellow2")?,
        blue2: row.try_get("blue2")?,
        seed: row.try_get("seed")?,
        yellow_score: row.try_get("yellow_score")?,
        blue_score: row.try_get("blue_score")?,
        result: row.try_get("result")?,
    })
}

impl Store {
    /// Stores a competition with its entries and matches, and queues a job per match; its id.
    pub async fn create_competition(
        &self,
        competition: &CompetitionRow,
        entries: &[EntryRow],
        matches: &[NewMatch],
    ) -> Result<i64, sqlx::Error> {
        let now = now_ms();
        let mut transaction = self.pool().begin().await?;
        let id: i64 = sqlx::query(
            "INSERT INTO competitions (class_id, name, kind, lesson, scenario, seeds, duration_secs, created_ms, format) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) RETURNING id",
        )
        .bind(competition.class_id)
        .bind(&competition.name)
        .bind(&competition.kind)
        .bind(&competition.lesson)
        .bind(&competition.scenario)
        .bind(competition.seeds)
        .bind(competition.duration_secs)
        .bind(now)
        .bind(&competition.format)
        .fetch_one(&mut *transaction)
        .await?
        .try_get("id")?;
        for entry in entries {
            sqlx::query("INSERT INTO entries (competition_id, idx, student_id, nickname, submission_id) VALUES ($1, $2, $3, $4, $5)")
                .bind(id)
                .bind(entry.index)
                .bind(entry.student_id)
                .bind(&entry.nickname)
                .bind(entry.submission_id)
                .execute(&mut *transaction)
                .await?;
        }
        insert_matches(&mut transaction, id, matches, now).await?;
        transaction.commit().await?;
        Ok(id)
    }

    /// Adds `matches` (those not there yet, by fixture id) to competition `id` with a job each; how many were
    /// new. Safe to call twice with the same matches, from two workers at once too.
    pub async fn add_matches(&self, id: i64, matches: &[NewMatch]) -> Result<usize, sqlx::Error> {
        let mut transaction = self.pool().begin().await?;
        let added = insert_matches(&mut transaction, id, matches, now_ms()).await?;
        transaction.commit().await?;
        Ok(added)
    }

    /// Marks a competition finished (a knockout with its champion).
    pub async fn finish_competition(&self, id: i64) -> Result<(), sqlx::Error> {
        sqlx::query("UPDATE competitions SET finished_ms = $1 WHERE id = $2 AND finished_ms IS NULL")
            .bind(now_ms())
            .bind(id)
            .execute(self.pool())
            .await?;
        Ok(())
    }

    /// Knockouts without a champion whose every match is played: a worker stopped between storing a result and
    /// adding the next round's matches.
    pub async fn stalled_knockouts(&self) -> Result<Vec<i64>, sqlx::Error> {
        let rows = sqlx::query(
            "SELECT c.id FROM competitions c WHERE c.format = 'knockout' AND c.finished_ms IS NULL \
             AND NOT EXISTS (SELECT 1 FROM matches m WHERE m.competition_id = c.id AND m.finished_ms IS NULL)",
        )
        .fetch_all(self.pool())
        .await?;
        rows.iter().map(|row| row.try_get("id")).collect()
    }

    /// The competition with `id`.
    pub async fn competition(&self, id: i64) -> Result<Option<CompetitionRow>, sqlx::Error> {
        let row = sqlx::query(select_competitions!("WHERE id = $1")).bind(id).fetch_optional(self.pool()).await?;
        row.as_ref().map(competition).transpose()
    }

    /// A class's competitions, newest first.
    pub async fn competitions_of(&self, class_id: i64) -> Result<Vec<CompetitionRow>, sqlx::Error> {
        let rows = sqlx::query(select_competitions!("WHERE class_id = $1 ORDER BY id DESC"))
            .bind(class_id)
            .fetch_all(self.pool())
            .await?;
        rows.iter().map(competition).collect()
    }

    /// A competition's entries, in order.
    pub async fn entries(&self, competition_id: i64) -> Result<Vec<EntryRow>, sqlx::Error> {
        let rows = sqlx::query(
            "SELECT idx, student_id, nickname, submission_id FROM entries WHERE competition_id = $1 ORDER BY idx",
        )
        .bind(competition_id)
        .fetch_all(self.pool())
        .await?;
        rows.iter()
            .map(|row| {
                Ok(EntryRow {
                    index: row.try_get("idx")?,
                    student_id: row.try_get("student_id")?,
                    nickname: row.try_get("nickname")?,
                    submission_id: row.try_get("submission_id")?,
                })
            })
            .collect()
    }

    /// Each entry's nickname and program (its submission's Python), in entry order: what a worker needs to play
    /// a match, in one query.
    pub async fn entry_programs(&self, competition_id: i64) -> Result<Vec<(String, String)>, sqlx::Error> {
        let rows = sqlx::query(
            "SELECT e.nickname, s.python FROM entries e JOIN submissions s ON s.id = e.submission_id \
             WHERE e.competition_id = $1 ORDER BY e.idx",
        )
        .bind(competition_id)
        .fetch_all(self.pool())
        .await?;
        rows.iter().map(|row| Ok((row.try_get("nickname")?, row.try_get("python")?))).collect()
    }

    /// A competition's matches, in schedule order.
    pub async fn matches(&self, competition_id: i64) -> Result<Vec<MatchRow>, sqlx::Error> {
        let rows = sqlx::query(select_matches!("WHERE competition_id = $1 ORDER BY id"))
            .bind(competition_id)
            .fetch_all(self.pool())
            .await?;
        rows.iter().map(match_row).collect()
    }

    /// The match with `id`.
    pub async fn match_by_id(&self, id: i64) -> Result<Option<MatchRow>, sqlx::Error> {
        let row = sqlx::query(select_matches!("WHERE id = $1")).bind(id).fetch_optional(self.pool()).await?;
        row.as_ref().map(match_row).transpose()
    }

    /// The replay JSON of a played match.
    pub async fn match_replay(&self, competition_id: i64, fixture: &str) -> Result<Option<String>, sqlx::Error> {
        let row = sqlx::query("SELECT replay FROM matches WHERE competition_id = $1 AND fixture = $2")
            .bind(competition_id)
            .bind(fixture)
            .fetch_optional(self.pool())
            .await?;
        Ok(row.map(|row| row.try_get::<Option<String>, _>("replay")).transpose()?.flatten())
    }

    /// `(played, total)`: how many of a competition's matches are played, of how many.
    pub async fn match_counts(&self, competition_id: i64) -> Result<(i64, i64), sqlx::Error> {
        let row = sqlx::query(
            "SELECT SUM(CASE WHEN finished_ms IS NOT NULL THEN 1 ELSE 0 END) AS played, COUNT(*) AS total \
             FROM matches WHERE competition_id = $1",
        )
        .bind(competition_id)
        .fetch_one(self.pool())
        .await?;
        Ok((row.try_get::<Option<i64>, _>("played")?.unwrap_or(0), row.try_get("total")?))
    }

    /// Stores a match's result and finishes its job; false (nothing stored) when the lease was lost.
    pub async fn finish_match(
        &self,
        job: &ClaimedJob,
        match_id: i64,
        scores: (i64, i64),
        result_json: &str,
        replay_json: &str,
    ) -> Result<bool, sqlx::Error> {
        self.close_match(job, match_id, scores, result_json, Some(replay_json), None).await
    }

    /// Gives up on a match that could not be played (its programs stopped the simulator too often): the job fails
    /// with `error`, and the match counts 0–0 with the reason (and its code, if any) as its result, so the
    /// competition still finishes. False when the lease was lost.
    pub async fn fail_match(&self, job: &ClaimedJob, match_id: i64, error: &JobFailure) -> Result<bool, sqlx::Error> {
        let mut result = serde_json::json!({ "error": error.message });
        if let Some((code, params)) = &error.code {
            result["code"] = (*code).into();
            result["params"] = params.clone();
        }
        self.close_match(job, match_id, (0, 0), &result.to_string(), None, Some(error)).await
    }

    /// Stores a match's scores, result and replay and finishes its job (failed with `error`, when given) in one
    /// transaction under the job's lease; false, and nothing stored, when the lease was lost.
    async fn close_match(
        &self,
        job: &ClaimedJob,
        match_id: i64,
        scores: (i64, i64),
        result_json: &str,
        replay_json: Option<&str>,
        error: Option<&JobFailure>,
    ) -> Result<bool, sqlx::Error> {
        let now = now_ms();
        let Some(mut transaction) = self.begin_finishing(job, now, error).await? else { return Ok(false) };
        sqlx::query(
            "UPDATE matches SET yellow_score = $1, blue_score = $2, result = $3, replay = $4, finished_ms = $5 WHERE id = $6",
        )
        .bind(scores.0)
        .bind(scores.1)
        .bind(result_json)
        .bind(replay_json)
        .bind(now)
        .bind(match_id)
        .execute(&mut *transaction)
        .await?;
        transaction.commit().await?;
        Ok(true)
    }
}

/// Inserts the `matches` competition `id` does not have yet, each with a queued job; how many were new.
async fn insert_matches(
    transaction: &mut sqlx::Transaction<'_, sqlx::Any>,
    id: i64,
    matches: &[NewMatch],
    now: i64,
) -> Result<usize, sqlx::Error> {
    let mut added = 0;
    for m in matches {
        let inserted = sqlx::query(
            "INSERT INTO matches (competition_id, fixture, stage, yellow, blue, yellow2, blue2, seed) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8) ON CONFLICT (competition_id, fixture) DO NOTHING RETURNING id",
        )
        .bind(id)
        .bind(&m.fixture)
        .bind(&m.stage)
        .bind(m.yellow)
        .bind(m.blue)
        .bind(m.second.map(|s| s.0))
        .bind(m.second.map(|s| s.1))
        .bind(m.seed)
        .fetch_optional(&mut **transaction)
        .await?;
        let Some(row) = inserted else { continue };
        let match_id: i64 = row.try_get("id")?;
        sqlx::query(
            "INSERT INTO jobs (kind, match_id, state, attempts, created_ms) VALUES ('match', $1, 'queued', 0, $2)",
        )
        .bind(match_id)
        .bind(now)
        .execute(&mut **transaction)
        .await?;
        added += 1;
    }
    Ok(added)
}
