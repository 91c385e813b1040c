//! The judges' side of Dance: the 2025 OnStage performance sheet (visual
//! impact 12, robotic interaction 12, four chosen features 4 × 4, deductions
//! of 3 per restart, human intervention or 10 s over time; a routine under
//! 90 s scores 0) and a panel of judges' sheets combined into a team's
//! performance score (the mean of the judges' totals).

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

/// One judge's sheet for one team.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JudgeSheet {
    /// The team.
    pub team: String,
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

impl JudgeSheet {
    /// Checks every mark is within its range.
    pub fn check(&self) -> Result<(), SheetError> {
        let fail = |message: String| SheetError { team: self.team.clone(), judge: self.judge.clone(), message };
        let within = |name: &str, value: f64, max: f64| {
            if (0.0..=max).contains(&value) { Ok(()) } else { Err(fail(format!("{name} is {value}: give 0 to {max}"))) }
        };
        within("visual impact", self.visual, VISUAL_MAX)?;
        within("robotic interaction", self.interaction, INTERACTION_MAX)?;
        for (i, f) in self.features.iter().enumerate() {
            within(&format!("feature {}", i + 1), *f, FEATURE_MAX)?;
        }
        if !(self.duration_secs >= 0.0 && self.duration_secs.is_finite()) {
            return Err(fail(format!("the routine's length is {}: give seconds", self.duration_secs)));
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

    /// This judge's performance total: marks minus deductions, at least 0; 0 for a routine under 90 s.
    pub fn total(&self) -> f64 {
        if self.duration_secs < 90.0 { 0.0 } else { (self.marks() - self.deductions()).max(0.0) }
    }
}

/// A team's performance score from its judges' sheets.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TeamResult {
    /// The team.
    pub team: String,
    /// Each judge's total, in the sheets' order.
    pub judges: Vec<(String, f64)>,
    /// The mean of the judges' totals, to two decimals.
    pub performance: f64,
}

/// Combines sheets into one result per team, best first (ties by name).
pub fn combine(sheets: &[JudgeSheet]) -> Result<Vec<TeamResult>, SheetError> {
    let mut teams: Vec<TeamResult> = Vec::new();
    for sheet in sheets {
        sheet.check()?;
        let entry = match teams.iter_mut().position(|t| t.team == sheet.team) {
            Some(i) => &mut teams[i],
            None => {
                teams.push(TeamResult { team: sheet.team.clone(), judges: Vec::new(), performance: 0.0 });
                teams.last_mut().ok_or_else(|| SheetError {
                    team: sheet.team.clone(),
                    judge: sheet.judge.clone(),
                    message: "internal".to_owned(),
                })?
            }
        };
        entry.judges.push((sheet.judge.clone(), sheet.total()));
    }
    for team in &mut teams {
        let sum: f64 = team.judges.iter().map(|(_, t)| t).sum();
        team.performance = (sum / team.judges.len().max(1) as f64 * 100.0).round() / 100.0;
    }
    teams.sort_by(|a, b| b.performance.total_cmp(&a.performance).then_with(|| a.team.cmp(&b.team)));
    Ok(teams)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sheet(team: &str, judge: &str, visual: f64, restarts: u32, duration_secs: f64) -> JudgeSheet {
        JudgeSheet {
            team: team.to_owned(),
            judge: judge.to_owned(),
            visual,
            interaction: 10.0,
            features: [3.0, 3.0, 4.0, 2.0],
            restarts,
            interventions: 0,
            overtime_10s: 0,
            duration_secs,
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
    fn a_mark_out_of_range_names_the_team_judge_and_mark() {
        let err = combine(&[sheet("Stars", "B", 13.0, 0, 120.0)]).expect_err("13 of 12 is refused");
        assert_eq!(err.to_string(), "team Stars, judge B: visual impact is 13: give 0 to 12");
    }
}
