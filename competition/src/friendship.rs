//! Friendship games: two robots a side from different students, partners and opponents changing every round (as
//! at RoboCupJunior events, where teams from different countries play together). In each round the entries are
//! shuffled by a seeded generator and dealt into matches of two against two; when the class does not divide into
//! fours, house robots fill the empty places, spread over both sides. A student's table counts their side's
//! results.

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use serde::Serialize;

use crate::standings::{Row, rank};

/// One friendship match: the entries on each side (`None`: a house robot) and the seed it is played with.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct FriendshipMatch {
    /// Readable id, e.g. `fr-r2-03`.
    pub id: String,
    /// `round 2`.
    pub stage: String,
    /// Yellow's two robots: entry indices, or `None` for a house robot.
    pub yellow: [Option<usize>; 2],
    /// Blue's two robots.
    pub blue: [Option<usize>; 2],
    /// The scenario seed (the round's number).
    pub seed: u64,
}

/// The matches of `rounds` friendship rounds among `entries` entries.
pub fn schedule(entries: usize, rounds: u64) -> Vec<FriendshipMatch> {
    let mut all = Vec::new();
    for round in 1..=rounds {
        let mut order: Vec<usize> = (0..entries).collect();
        let mut rng = Pcg32::seed_from_u64(round.wrapping_mul(0xF12E_4D51_1B00_0001));
        for i in (1..order.len()).rev() {
            let j = (rng.next_u32() as usize) % (i + 1);
            order.swap(i, j);
        }
        // As even as possible: every match has ⌊n/m⌋ or ⌈n/m⌉ students, m = ⌈n/4⌉ matches.
        let matches = entries.div_ceil(4);
        let mut next = order.into_iter();
        for k in 0..matches {
            let size = entries / matches + usize::from(k < entries % matches);
            // Places in the order yellow1, blue1, yellow2, blue2, so house robots are shared out.
            let places: Vec<Option<usize>> = (0..4).map(|p| if p < size { next.next() } else { None }).collect();
            all.push(FriendshipMatch {
                id: format!("fr-r{round}-{:02}", k + 1),
                stage: format!("round {round}"),
                yellow: [places[0], places[2]],
                blue: [places[1], places[3]],
                seed: round,
            });
        }
    }
    all
}

/// One played friendship match: who was on each side and the goals.
#[derive(Clone, Debug)]
pub struct FriendshipResult {
    /// Entries on yellow (house robots left out).
    pub yellow: Vec<usize>,
    /// Entries on blue.
    pub blue: Vec<usize>,
    /// Yellow's goals.
    pub yellow_goals: u32,
    /// Blue's goals.
    pub blue_goals: u32,
}

/// Each entry's table line from their sides' results: 3/1/0 points, then goal difference, goals for, the name.
pub fn table(names: &[String], results: &[FriendshipResult]) -> Vec<Row> {
    let mut rows: Vec<Row> =
        names.iter().enumerate().map(|(i, name)| Row { team: name.clone(), index: i, ..Row::default() }).collect();
    for result in results {
        for (side, scored, conceded) in [
            (&result.yellow, result.yellow_goals, result.blue_goals),
            (&result.blue, result.blue_goals, result.yellow_goals),
        ] {
            for &entry in side {
                if let Some(row) = rows.get_mut(entry) {
                    row.add(scored, conceded);
                }
            }
        }
    }
    rank(&mut rows, |_, _| std::cmp::Ordering::Equal);
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn everyone_plays_once_a_round_and_house_robots_fill_in() {
        for entries in 2..=13 {
            let rounds = schedule(entries, 3);
            for round in 1..=3 {
                let mut seen: Vec<usize> = rounds
                    .iter()
                    .filter(|m| m.seed == round)
                    .flat_map(|m| m.yellow.iter().chain(&m.blue).flatten().copied())
                    .collect();
                seen.sort_unstable();
                assert_eq!(seen, (0..entries).collect::<Vec<_>>(), "{entries} entries, round {round}");
            }
            // Nobody plays a side of two house robots while a match has four students.
            for m in &rounds {
                assert!(m.yellow.iter().any(Option::is_some) && m.blue.iter().any(Option::is_some), "{m:?}");
            }
        }
        assert_eq!(schedule(5, 1).len(), 2, "five students: a 3 and a 2");
        assert_eq!(schedule(8, 1).len(), 2);
        assert_eq!(schedule(9, 1).len(), 3);
    }

    #[test]
    fn partners_change_between_rounds_and_the_schedule_is_the_same_every_time() {
        let a = schedule(8, 2);
        assert_eq!(a, schedule(8, 2));
        let partners = |m: &FriendshipMatch| m.yellow;
        assert_ne!(a[..2].iter().map(partners).collect::<Vec<_>>(), a[2..].iter().map(partners).collect::<Vec<_>>());
    }

    #[test]
    fn the_table_counts_each_side_for_both_partners() {
        let names: Vec<String> = ["ann", "bob", "cy"].map(String::from).to_vec();
        let results = [FriendshipResult { yellow: vec![0, 1], blue: vec![2], yellow_goals: 2, blue_goals: 1 }];
        let rows = table(&names, &results);
        assert_eq!(
            rows.iter().map(|r| (r.team.as_str(), r.points)).collect::<Vec<_>>(),
            [("ann", 3), ("bob", 3), ("cy", 0)]
        );
    }
}
