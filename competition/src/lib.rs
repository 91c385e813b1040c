//! Competitions of Junior Arena robots, as pure functions: who plays whom ([`schedule`]: round robin, groups;
//! [`friendship`]: two students a side, partners changing every round), one match played ([`fixture`]: a seeded run with two teams' programs), the bracket
//! ([`knockout`]: what comes next from what has been played) and the table ([`standings`]: 3/1/0 points, goal
//! difference, goals for, head-to-head). No files, threads or clock, so `arena tournament` (threads, files, a
//! progress bar) and the classroom server (jobs for its workers) schedule and rank the same way.

pub mod fixture;
pub mod friendship;
pub mod knockout;
pub mod schedule;
pub mod standings;

pub use fixture::{Crash, Fixture, Played, play};
pub use standings::{Row, table};
