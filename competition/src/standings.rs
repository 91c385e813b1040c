//! Standings: 3 points for a win, 1 for a draw; ties broken by goal difference,
//! goals for, then the points between the tied teams, then the name.

use serde::Serialize;

use crate::fixture::Played;

/// One team's line in a table.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Row {
    /// Place, from 1.
    pub rank: usize,
    /// Team name.
    pub team: String,
    /// Matches played.
    pub played: u32,
    /// Won, drawn, lost.
    pub won: u32,
    /// Drawn.
    pub drawn: u32,
    /// Lost.
    pub lost: u32,
    /// Goals for.
    pub goals_for: u32,
    /// Goals against.
    pub goals_against: u32,
    /// Goals for minus goals against.
    pub goal_difference: i64,
    /// 3 per win, 1 per draw.
    pub points: u32,
    /// The team's index in the competition's list.
    #[serde(skip)]
    pub index: usize,
}

impl Row {
    /// Played, won, drawn, lost, goals for, goals against, goal difference, points: the columns every
    /// table shows after the rank and the name.
    pub fn figures(&self) -> [i64; 8] {
        [
            i64::from(self.played),
            i64::from(self.won),
            i64::from(self.drawn),
            i64::from(self.lost),
            i64::from(self.goals_for),
            i64::from(self.goals_against),
            self.goal_difference,
            i64::from(self.points),
        ]
    }
}

impl Row {
    /// Counts one match this team scored `scored` and conceded `conceded` in.
    pub fn add(&mut self, scored: u32, conceded: u32) {
        self.played += 1;
        self.goals_for += scored;
        self.goals_against += conceded;
        match scored.cmp(&conceded) {
            std::cmp::Ordering::Greater => self.won += 1,
            std::cmp::Ordering::Equal => self.drawn += 1,
            std::cmp::Ordering::Less => self.lost += 1,
        }
        self.points = 3 * self.won + self.drawn;
        self.goal_difference = i64::from(self.goals_for) - i64::from(self.goals_against);
    }
}

/// Sorts `rows` by points, goal difference, goals for, then `tie_break` (less is better), then the name, and
/// numbers their places.
pub fn rank(rows: &mut [Row], tie_break: impl Fn(&Row, &Row) -> std::cmp::Ordering) {
    rows.sort_by(|a, b| {
        b.points
            .cmp(&a.points)
            .then(b.goal_difference.cmp(&a.goal_difference))
            .then(b.goals_for.cmp(&a.goals_for))
            .then(tie_break(a, b))
            .then(a.team.cmp(&b.team))
    });
    for (place, row) in rows.iter_mut().enumerate() {
        row.rank = place + 1;
    }
}

/// The table of `members` (team indices) from `matches` between them.
pub fn table(members: &[usize], names: &[String], matches: &[Played]) -> Vec<Row> {
    let mut rows: Vec<Row> =
        members.iter().map(|&i| Row { team: names[i].clone(), index: i, ..Row::default() }).collect();
    let among = |m: &&Played| members.contains(&m.yellow_index) && members.contains(&m.blue_index);
    for m in matches.iter().filter(among) {
        for (team, scored, conceded) in
            [(m.yellow_index, m.yellow_goals, m.blue_goals), (m.blue_index, m.blue_goals, m.yellow_goals)]
        {
            if let Some(row) = rows.iter_mut().find(|r| r.index == team) {
                row.add(scored, conceded);
            }
        }
    }
    let head_to_head = |a: usize, b: usize| -> i64 {
        matches
            .iter()
            .filter(|m| (m.yellow_index == a && m.blue_index == b) || (m.yellow_index == b && m.blue_index == a))
            .map(|m| {
                let (mine, theirs) =
                    if m.yellow_index == a { (m.yellow_goals, m.blue_goals) } else { (m.blue_goals, m.yellow_goals) };
                match mine.cmp(&theirs) {
                    std::cmp::Ordering::Greater => 3,
                    std::cmp::Ordering::Equal => 1,
                    std::cmp::Ordering::Less => 0,
                }
            })
            .sum()
    };
    rank(&mut rows, |a, b| head_to_head(b.index, a.index).cmp(&head_to_head(a.index, b.index)));
    rows
}
