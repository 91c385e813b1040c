//! The judges' side of Dance: the 2025 OnStage performance sheet (visual
//! impact 12, robotic interaction 12, four chosen features 4 × 4, deductions
//! of 3 per restart, human intervention or 10 s over time; a routine under
//! 90 s scores 0 unless the head judge counts it, with a reason) and a panel
//! of judges' sheets combined into a team's performance score (the mean of the
//! judges' totals, and the best performance when a team performed more than
//! once: "the highest of all performance scores will be used", rules 2025 §
//! Totaling).

use serde::{Deserialize, Serialize};

/// Most points for visual impact, for robotic interaction, and for each of the four features.
pub const VISUAL_MAX: f64 = 12.0;
/// See [`VISUAL_MAX`].
pub const INTERACTION_MAX: f64 = 12.0;
/// See [`VISUAL_MAX`].
pub const FEATURE_MAX: f64 = 4.0;
/// Points off for each restart, human intervention or 10 s over time.
pub const DEDUCTION: f64 = 3.0;
/// The performance sheet's total before deductions.
pub const SHEET_MAX: f64 = VISUAL_MAX + INTERACTION_MAX + 4.0 * FEATURE_MAX;
/// The shortest routine the rules score; a shorter one scores 0.
pub const MIN_ROUTINE_SECS: f64 = 90.0;
/// The longest comment or reason kept on a sheet, in characters.
pub const MAX_TEXT_CHARS: usize = 2000;

/// One judge's sheet for one team.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JudgeSheet {
    /// The team.
    pub team: String,
    /// Which of the team's performances (1, 2, …) the sheet marks.
    #[serde(default = "first_performance")]
    pub performance: u32,
    /// The judge (a name or a number).
    pub judge: String,
    /// Visual impact, 0–12.
    pub visual: f64,
    /// Robotic interaction, 0–12.
    pub interaction: f64,
    /// The four features the team chose, 0–4 each.
    pub features: [f64; 4],
    /// Restarts.
    pub restarts: u32,
    /// Human interventions.
    pub interventions: u32,
    /// Whole 10 s periods over the time.
    pub overtime_10s: u32,
    /// The routine's length in seconds (under 90 s the performance scores 0).
    pub duration_secs: f64,
    /// The judge's comments for the team.
    #[serde(default)]
    pub comments: String,
    /// The head judge's reason for counting a routine measured under 90 s (the measurement started late, the
    /// music stopped early, …); empty: the minimum applies.
    #[serde(default)]
    pub length_override: String,
}

/// Why a sheet cannot be counted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("team {team}, judge {judge}: {message}")]
pub struct SheetError {
    /// The team.
    pub team: String,
    /// The judge.
    pub judge: String,
    /// What is wrong.
    pub message: String,
}

fn first_performance() -> u32 {
    1
}

/// The most performances a team can have at one event.
pub const MAX_PERFORMANCES: u32 = 9;

impl JudgeSheet {
    /// Checks every mark is within its range.
    pub fn check(&self) -> Result<(), SheetError> {
        let fail = |message: String| SheetError { team: self.team.clone(), judge: self.judge.clone(), message };
        let within = |name: &str, value: f64, max: f64| {
            if (0.0..=max).contains(&value) { Ok(()) } else { Err(fail(format!("{name} is {value}: give 0 to {max}"))) }
        };
        if !(1..=MAX_PERFORMANCES).contains(&self.performance) {
            return Err(fail(format!(
                "performance is {}: number the performances from 1 to {MAX_PERFORMANCES}",
                self.performance
            )));
        }
        within("visual impact", self.visual, VISUAL_MAX)?;
        within("robotic interaction", self.interaction, INTERACTION_MAX)?;
        for (i, f) in self.features.iter().enumerate() {
            within(&format!("feature {}", i + 1), *f, FEATURE_MAX)?;
        }
        if !(self.duration_secs >= 0.0 && self.duration_secs.is_finite()) {
            return Err(fail(format!("the routine's length is {}: give seconds", self.duration_secs)));
        }
        for (name, text) in
            [("the comments are", &self.comments), ("the length override's reason is", &self.length_override)]
        {
            let chars = text.chars().count();
            if chars > MAX_TEXT_CHARS {
                return Err(fail(format!("{name} {chars} characters long: keep it under {MAX_TEXT_CHARS}")));
            }
        }
        Ok(())
    }

    /// Points before deductions.
    pub fn marks(&self) -> f64 {
        self.visual + self.interaction + self.features.iter().sum::<f64>()
    }

    /// Points off.
    pub fn deductions(&self) -> f64 {
        DEDUCTION * f64::from(self.restarts + self.interventions + self.overtime_10s)
    }

    /// Whether the routine is scored 0 for being under the minimum length (and the head judge did not count it).
    pub fn too_short(&self) -> bool {
        self.duration_secs < MIN_ROUTINE_SECS && self.length_override.trim().is_empty()
    }

    /// This judge's performance total: marks minus deductions, at least 0; 0 for a routine under 90 s that the
    /// head judge did not count.
    pub fn total(&self) -> f64 {
        if self.too_short() { 0.0 } else { (self.marks() - self.deductions()).max(0.0) }
    }
}

/// A team's performance score from its judges' sheets.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TeamResult {
    /// The team.
    pub team: String,
    /// Each judge's total in the best performance, in the sheets' order.
    pub judges: Vec<(String, f64)>,
    /// Each performance's score (the mean of its judges' totals, to two decimals), by performance number.
    pub performances: Vec<(u32, f64)>,
    /// The team's performance score: its best performance.
    pub performance: f64,
}

/// One performance's number and its judges' totals.
type PerformanceMarks = (u32, Vec<(String, f64)>);

/// Combines sheets into one result per team, best first (ties by name): each performance scores the mean of its
/// judges' totals, and a team's score is its best performance.
pub fn combine(sheets: &[JudgeSheet]) -> Result<Vec<TeamResult>, SheetError> {
    // team → performance → judges' totals, in the sheets' order.
    let mut teams: Vec<(String, Vec<PerformanceMarks>)> = Vec::new();
    for sheet in sheets {
        sheet.check()?;
        let team = match teams.iter().position(|(name, _)| *name == sheet.team) {
            Some(i) => i,
            None => {
                teams.push((sheet.team.clone(), Vec::new()));
                teams.len() - 1
            }
        };
        let performances = &mut teams[team].1;
        let performance = match performances.iter().position(|(n, _)| *n == sheet.performance) {
            Some(i) => i,
            None => {
                performances.push((sheet.performance, Vec::new()));
                performances.len() - 1
            }
        };
        performances[performance].1.push((sheet.judge.clone(), sheet.total()));
    }
    let mean = |judges: &[(String, f64)]| {
        let sum: f64 = judges.iter().map(|(_, t)| t).sum();
        (sum / judges.len().max(1) as f64 * 100.0).round() / 100.0
    };
    let mut results: Vec<TeamResult> = teams
        .into_iter()
        .map(|(team, mut performances)| {
            performances.sort_by_key(|(n, _)| *n);
            let scores: Vec<(u32, f64)> = performances.iter().map(|(n, judges)| (*n, mean(judges))).collect();
            // The first of the best, so that a tie keeps the earlier performance's judges.
            let best = scores
                .iter()
                .enumerate()
                .fold(0, |best, (i, (_, score))| if *score > scores[best].1 { i } else { best });
            TeamResult {
                team,
                judges: performances.swap_remove(best).1,
                performance: scores[best].1,
                performances: scores,
            }
        })
        .collect();
    results.sort_by(|a, b| b.performance.total_cmp(&a.performance).then_with(|| a.team.cmp(&b.team)));
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sheet(team: &str, judge: &str, visual: f64, restarts: u32, duration_secs: f64) -> JudgeSheet {
        JudgeSheet {
            team: team.to_owned(),
            performance: 1,
            judge: judge.to_owned(),
            visual,
            interaction: 10.0,
            features: [3.0, 3.0, 4.0, 2.0],
            restarts,
            interventions: 0,
            overtime_10s: 0,
            duration_secs,
            comments: String::new(),
            length_override: String::new(),
        }
    }

    #[test]
    fn a_sheet_adds_its_marks_and_takes_three_per_deduction() {
        let s = sheet("Stars", "A", 11.0, 1, 120.0);
        assert_eq!(s.marks(), 33.0);
        assert_eq!(s.total(), 30.0);
        assert_eq!(sheet("Stars", "A", 11.0, 0, 80.0).total(), 0.0, "under 90 s scores 0");
        assert_eq!(SHEET_MAX, 40.0);
    }

    #[test]
    fn a_panel_is_averaged_and_teams_are_ranked() {
        let sheets = vec![
            sheet("Stars", "A", 11.0, 0, 120.0),
            sheet("Stars", "B", 9.0, 0, 120.0),
            sheet("Moons", "A", 12.0, 0, 120.0),
        ];
        let results = combine(&sheets).unwrap_or_default();
        assert_eq!(results[0].team, "Moons");
        assert_eq!(results[0].performance, 34.0);
        assert_eq!(results[1].performance, 32.0);
        assert_eq!(results[1].judges.len(), 2);
    }

    #[test]
    fn the_head_judge_can_count_a_short_routine_with_a_reason() {
        let mut short = sheet("Stars", "A", 11.0, 0, 85.0);
        assert!(short.too_short());
        short.length_override = "   ".to_owned();
        assert_eq!(short.total(), 0.0, "a blank reason is no reason");
        short.length_override = "the timer started 10 s late".to_owned();
        assert!(!short.too_short());
        assert_eq!(short.total(), 33.0);
        assert_eq!(sheet("Stars", "A", 11.0, 0, 90.0).total(), 33.0, "exactly 90 s counts");
    }

    #[test]
    fn comments_are_kept_and_bounded() {
        let mut s = sheet("Stars", "A", 11.0, 0, 120.0);
        s.comments = "Lovely costumes; the lift at 1:10 wobbled.".to_owned();
        assert!(s.check().is_ok());
        s.comments = "x".repeat(MAX_TEXT_CHARS + 1);
        let err = s.check().expect_err("an essay is refused");
        assert!(err.to_string().contains("keep it under 2000"), "{err}");
    }

    #[test]
    fn the_best_performance_counts_not_the_mean_of_both() {
        let mut second = vec![sheet("Stars", "A", 4.0, 0, 120.0), sheet("Stars", "B", 6.0, 0, 120.0)];
        for s in &mut second {
            s.performance = 2;
        }
        let mut sheets = vec![sheet("Stars", "A", 11.0, 0, 120.0), sheet("Stars", "B", 9.0, 0, 120.0)];
        sheets.extend(second.clone());
        let results = combine(&sheets).unwrap_or_default();
        assert_eq!(results[0].performances, vec![(1, 32.0), (2, 27.0)]);
        assert_eq!(results[0].performance, 32.0, "the first performance was the better one");
        assert_eq!(results[0].judges, vec![("A".to_owned(), 33.0), ("B".to_owned(), 31.0)]);
        // Listed second first, or better the second time: still the best.
        second.iter_mut().for_each(|s| s.visual = 12.0);
        let mut reversed = second;
        reversed.extend(sheets[..2].iter().cloned());
        let results = combine(&reversed).unwrap_or_default();
        assert_eq!(results[0].performances, vec![(1, 32.0), (2, 34.0)]);
        assert_eq!(results[0].performance, 34.0);
        let mut zero = sheet("Stars", "A", 11.0, 0, 120.0);
        zero.performance = 0;
        assert!(combine(&[zero]).is_err(), "performances are numbered from 1");
    }

    #[test]
    fn a_mark_out_of_range_names_the_team_judge_and_mark() {
        let err = combine(&[sheet("Stars", "B", 13.0, 0, 120.0)]).expect_err("13 of 12 is refused");
        assert_eq!(err.to_string(), "team Stars, judge B: visual impact is 13: give 0 to 12");
    }
}
