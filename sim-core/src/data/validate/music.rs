//! Checks on songs: a tempo from beat 0 on, in order, at a danceable speed; a
//! sensible bar and length; notes inside the song.

use crate::data::music::Song;

use super::{Checker, Problem};

/// Every problem with a song; empty when it is fine.
pub(crate) fn validate_song(song: &Song) -> Vec<Problem> {
    let mut check = Checker::default();
    if !(1..=12).contains(&song.beats_per_bar) {
        check.fail(
            "beats_per_bar",
            format!("{} beats in a bar: use 1 to 12 (4 for most music, 3 for a waltz)", song.beats_per_bar),
        );
    }
    check.range("offset_ms", song.offset_ms as f32, 0.0, 60_000.0, "ms");
    check.range("length_beats", song.length_beats as f32, 1.0, 10_000.0, "beats");
    match song.tempo.first() {
        None => check.fail("tempo", "a song needs a tempo: \"tempo\": [{ \"beat\": 0, \"bpm\": 120 }]"),
        Some(first) if first.beat != 0.0 => {
            check.fail("tempo[0].beat", format!("the first tempo must start at beat 0, not {}", first.beat));
        }
        Some(_) => {}
    }
    for (i, change) in song.tempo.iter().enumerate() {
        check.range(format!("tempo[{i}].bpm"), change.bpm as f32, 20.0, 300.0, "beats per minute");
        if i > 0 && change.beat <= song.tempo[i - 1].beat {
            check.fail(format!("tempo[{i}].beat"), "tempo changes must be in beat order, each after the one before");
        }
    }
    for (t, track) in song.tracks.iter().enumerate() {
        if let Some((n, note)) =
            track.notes.iter().enumerate().find(|(_, note)| note.beat < 0.0 || note.beat > song.length_beats)
        {
            check.fail(
                format!("tracks[{t}].notes[{n}].beat"),
                format!("beat {} is outside the song (0 to {})", note.beat, song.length_beats),
            );
        }
    }
    check.problems
}
