//! Who plays whom: every pairing over N seeds with sides swapped (round robin,
//! groups), and the knockout bracket with its seeding order.

use crate::fixture::Fixture;

/// Both matches (each team once yellow) of `a` against `b` for every seed in `seeds`.
pub fn pairing(id: &str, stage: &str, a: usize, b: usize, seeds: impl Iterator<Item = u64>) -> Vec<Fixture> {
    let mut fixtures = Vec::new();
    for seed in seeds {
        fixtures.push(Fixture { id: format!("{id}-seed{seed}-a"), stage: stage.to_owned(), yellow: a, blue: b, seed });
        fixtures.push(Fixture { id: format!("{id}-seed{seed}-b"), stage: stage.to_owned(), yellow: b, blue: a, seed });
    }
    fixtures
}

/// Every pairing of `members` (in order), `seeds` seeds each.
pub fn round_robin(prefix: &str, stage: &str, members: &[usize], seeds: u64) -> Vec<Fixture> {
    let mut fixtures = Vec::new();
    let mut n = 0;
    for (i, &a) in members.iter().enumerate() {
        for &b in &members[i + 1..] {
            n += 1;
            fixtures.extend(pairing(&format!("{prefix}{n:03}"), stage, a, b, 1..=seeds));
        }
    }
    fixtures
}

/// Bracket positions for `size` (a power of two) seeds so that seeds 1 and 2 can only meet in the final:
/// `[1, 8, 4, 5, 2, 7, 3, 6]` for 8 (1-based seeds).
pub fn bracket_order(size: usize) -> Vec<usize> {
    let mut order = vec![1];
    while order.len() < size {
        let n = order.len() * 2;
        order = order.iter().flat_map(|&s| [s, n + 1 - s]).collect();
    }
    order
}

/// Splits `teams` (in seeding order) into `count` groups, snake-wise so groups are even.
pub fn groups(teams: &[usize], count: usize) -> Vec<Vec<usize>> {
    let mut groups = vec![Vec::new(); count.max(1)];
    for (i, &team) in teams.iter().enumerate() {
        let round = i / count.max(1);
        let pos = i % count.max(1);
        let group = if round.is_multiple_of(2) { pos } else { count.max(1) - 1 - pos };
        groups[group].push(team);
    }
    groups
}

/// The name of a knockout round with `teams` teams left.
pub fn round_name(teams: usize) -> String {
    match teams {
        2 => "final".to_owned(),
        4 => "semi-final".to_owned(),
        8 => "quarter-final".to_owned(),
        n => format!("round of {n}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pair_meets_once_per_seed_and_side() {
        let fixtures = round_robin("rr", "round-robin", &[0, 1, 2, 3], 2);
        assert_eq!(fixtures.len(), 6 * 2 * 2);
        assert!(fixtures.iter().filter(|f| f.yellow == 0 && f.blue == 1).count() == 2);
        assert!(fixtures.iter().filter(|f| f.yellow == 1 && f.blue == 0).count() == 2);
    }

    #[test]
    fn top_seeds_are_apart_in_the_bracket() {
        assert_eq!(bracket_order(8), [1, 8, 4, 5, 2, 7, 3, 6]);
        assert_eq!(bracket_order(2), [1, 2]);
    }

    #[test]
    fn groups_are_filled_snake_wise() {
        assert_eq!(groups(&[0, 1, 2, 3, 4, 5, 6, 7], 2), [vec![0, 3, 4, 7], vec![1, 2, 5, 6]]);
    }
}
