//! Knockouts on the worker pool: a bracket's later rounds cannot be queued when it is made, so after every match a
//! worker stores, it works out the bracket from the stored results ([`competition::knockout::progress`]) and adds
//! the fixtures it needs next. Adding is idempotent (a fixture id is unique in its competition), so two workers
//! finishing the last two matches of a round at once add the next round once; the later of the two always sees
//! both results, because each looks after its own result is committed. A worker that stops between storing a
//! result and adding the next round leaves a stalled bracket, which idle workers pick up.

use crate::store::{NewMatch, Store};
use crate::tables;

/// Adds the next fixtures of knockout `competition_id`, or marks it finished when it has a champion; how many
/// matches were added (0 for other formats).
pub async fn advance(store: &Store, competition_id: i64) -> Result<usize, sqlx::Error> {
    let Some(competition) = store.competition(competition_id).await? else { return Ok(0) };
    if competition.format != "knockout" {
        return Ok(0);
    }
    let entries = store.entries(competition_id).await?;
    let matches = store.matches(competition_id).await?;
    let progress = tables::bracket(&competition, &entries, &matches);
    if progress.champion.is_some() {
        store.finish_competition(competition_id).await?;
        return Ok(0);
    }
    let next: Vec<NewMatch> = progress.next.into_iter().map(NewMatch::from).collect();
    store.add_matches(competition_id, &next).await
}

/// Advances every stalled knockout; how many matches were added.
pub async fn advance_stalled(store: &Store) -> Result<usize, sqlx::Error> {
    let mut added = 0;
    for id in store.stalled_knockouts().await? {
        added += advance(store, id).await?;
    }
    Ok(added)
}
