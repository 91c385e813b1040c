//! Songs for Dance (`assets/music/*.json`): a tempo map that turns time into
//! beats and back, bars, named sections, and a melody/drum score the browser
//! plays with WebAudio. The simulator only needs the beats; the same beat map
//! is used natively, in the browser and by the grader, so a routine is judged
//! against the beats it was written for.
//!
//! Beat 0 is the start of the music (`offset_ms` after the run starts); beat
//! 4.5 is half a beat after beat 4. Bars count from 1.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A song: its beats and, for the browser, its notes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Song {
    /// Short machine name, e.g. `march`.
    pub name: String,
    /// The title shown to students.
    pub title: String,
    /// One line on its style and feel.
    #[serde(default)]
    pub description: String,
    /// Beats in a bar (4 for a march or a pop beat, 3 for a waltz).
    pub beats_per_bar: u32,
    /// When beat 0 falls after the run starts, in ms (a count-in, or the silence before a recording's first beat).
    #[serde(default)]
    pub offset_ms: f64,
    /// The tempo, from beat 0 on; later entries change it from their beat on.
    pub tempo: Vec<TempoChange>,
    /// How many beats the song lasts.
    pub length_beats: f64,
    /// Named parts (intro, verse, chorus …) by the bar they start on.
    #[serde(default)]
    pub sections: Vec<Section>,
    /// What the browser plays; empty for a song given as a beat map of a team's own recording.
    #[serde(default)]
    pub tracks: Vec<Track>,
}

/// A tempo from `beat` on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TempoChange {
    /// The beat it starts on.
    pub beat: f64,
    /// Beats per minute.
    pub bpm: f64,
}

/// A named part of the song.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// E.g. `intro`, `A`, `chorus`.
    pub name: String,
    /// The bar it starts on (bars count from 1).
    pub bar: u32,
}

/// One instrument's part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Track {
    /// `melody`, `bass`, `chords` (pitched) or `drums`.
    pub instrument: String,
    /// The notes, in any order.
    pub notes: Vec<Note>,
}

/// One note: a pitch (MIDI number, 60 = middle C) or a drum sound, at a beat, for some beats.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Note {
    /// The beat it starts on.
    pub beat: f64,
    /// How long it sounds, in beats.
    #[serde(default = "one_beat")]
    pub beats: f64,
    /// MIDI pitch (pitched tracks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch: Option<u8>,
    /// `kick`, `snare`, `hat`, `taiko`, `clap` … (drum tracks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drum: Option<String>,
}

/// A song by name or written out, as a scenario gives it (for the JSON Schema).
#[derive(JsonSchema)]
#[serde(untagged)]
#[allow(dead_code)]
pub(crate) enum SongOrName {
    /// The name of a built-in song, e.g. `march`.
    Name(String),
    /// A song written out.
    Song(Box<Song>),
}

/// Reads a scenario's `music`: a built-in song's name or a song object.
pub(crate) fn song_or_name<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Song, D::Error> {
    struct SongVisitor;

    impl<'de> serde::de::Visitor<'de> for SongVisitor {
        type Value = Song;

        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("the name of a built-in song such as \"march\", or a song object")
        }

        fn visit_str<E: serde::de::Error>(self, name: &str) -> Result<Song, E> {
            crate::data::builtin::song(name).map_err(|err| E::custom(err.message()))
        }

        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Song, A::Error> {
            Song::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }

    deserializer.deserialize_any(SongVisitor)
}

fn one_beat() -> f64 {
    1.0
}

/// A note placed in time (see [`Song::timed_notes`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimedNote {
    /// The track's instrument.
    pub instrument: String,
    /// When it starts, in seconds after the run starts.
    pub t_secs: f64,
    /// How long it sounds, in seconds.
    pub secs: f64,
    /// MIDI pitch, for pitched tracks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch: Option<u8>,
    /// Drum sound, for drum tracks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drum: Option<String>,
}

/// The default beat when a robot asks for beats and the scenario has no music: 120 beats per minute in 4/4.
pub fn default_song() -> Song {
    Song {
        name: "metronome".to_owned(),
        title: "Metronome (120 bpm)".to_owned(),
        description: "No music: a steady 120 beats per minute.".to_owned(),
        beats_per_bar: 4,
        offset_ms: 0.0,
        tempo: vec![TempoChange { beat: 0.0, bpm: 120.0 }],
        length_beats: 7200.0,
        sections: Vec::new(),
        tracks: Vec::new(),
    }
}

impl Song {
    /// The tempo changes in beat order, each with the time (s after beat 0) it starts.
    fn segments(&self) -> impl Iterator<Item = (f64, TempoChange)> + '_ {
        let mut start_secs = 0.0;
        let mut previous: Option<TempoChange> = None;
        self.tempo.iter().map(move |change| {
            if let Some(p) = previous {
                start_secs += (change.beat - p.beat) * 60.0 / p.bpm;
            }
            previous = Some(*change);
            (start_secs, *change)
        })
    }

    /// The tempo segment a position falls in: the last one starting at or before it (the first before beat 0).
    fn segment(&self, starts_before: impl Fn(f64, &TempoChange) -> bool) -> (f64, TempoChange) {
        let mut found = (0.0, self.tempo.first().copied().unwrap_or(TempoChange { beat: 0.0, bpm: 120.0 }));
        for (start, change) in self.segments() {
            if starts_before(start, &change) {
                found = (start, change);
            }
        }
        found
    }

    /// The beat at `secs` after the run started (negative during the offset before beat 0).
    pub fn beat_at(&self, secs: f64) -> f64 {
        let since_zero = secs - self.offset_ms / 1000.0;
        let (start, change) = self.segment(|start, _| start <= since_zero);
        change.beat + (since_zero - start) * change.bpm / 60.0
    }

    /// The time in seconds after the run started when `beat` falls.
    pub fn secs_at(&self, beat: f64) -> f64 {
        let (start, change) = self.segment(|_, change| change.beat <= beat);
        self.offset_ms / 1000.0 + start + (beat - change.beat) * 60.0 / change.bpm
    }

    /// The tempo at `secs`, in beats per minute.
    pub fn bpm_at(&self, secs: f64) -> f64 {
        let beat = self.beat_at(secs);
        self.tempo.iter().rev().find(|c| c.beat <= beat).or(self.tempo.first()).map_or(120.0, |c| c.bpm)
    }

    /// The bar at `secs` (from 1; 0 during the offset).
    pub fn bar_at(&self, secs: f64) -> i64 {
        let beat = self.beat_at(secs);
        if beat < 0.0 { 0 } else { (beat / f64::from(self.beats_per_bar.max(1))).floor() as i64 + 1 }
    }

    /// How long the song lasts from the start of the run, in seconds.
    pub fn duration_secs(&self) -> f64 {
        self.secs_at(self.length_beats)
    }

    /// Every note with its start and length in seconds after the run starts, in time order: what the browser
    /// schedules with WebAudio.
    pub fn timed_notes(&self) -> Vec<TimedNote> {
        let mut notes: Vec<TimedNote> = self
            .tracks
            .iter()
            .flat_map(|track| {
                track.notes.iter().map(|note| {
                    let start = self.secs_at(note.beat);
                    TimedNote {
                        instrument: track.instrument.clone(),
                        t_secs: start,
                        secs: self.secs_at(note.beat + note.beats) - start,
                        pitch: note.pitch,
                        drum: note.drum.clone(),
                    }
                })
            })
            .collect();
        notes.sort_by(|a, b| a.t_secs.total_cmp(&b.t_secs));
        notes
    }

    /// How far `secs` is from the nearest whole beat, in seconds (0 on a beat).
    pub fn off_beat_secs(&self, secs: f64) -> f64 {
        let nearest = self.beat_at(secs).round();
        (secs - self.secs_at(nearest)).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn song(tempo: Vec<TempoChange>) -> Song {
        Song { tempo, offset_ms: 500.0, ..default_song() }
    }

    #[test]
    fn beats_and_times_convert_both_ways_with_a_tempo_change() {
        let s = song(vec![TempoChange { beat: 0.0, bpm: 120.0 }, TempoChange { beat: 8.0, bpm: 60.0 }]);
        assert_eq!(s.beat_at(0.5), 0.0);
        assert_eq!(s.beat_at(1.0), 1.0);
        // 8 beats at 120 bpm = 4 s, then one beat per second.
        assert_eq!(s.secs_at(8.0), 4.5);
        assert_eq!(s.secs_at(10.0), 6.5);
        assert_eq!(s.beat_at(6.5), 10.0);
        assert_eq!(s.bpm_at(2.0), 120.0);
        assert_eq!(s.bpm_at(6.0), 60.0);
        assert_eq!(s.beat_at(0.0), -1.0, "before the offset the beat is negative");
    }

    #[test]
    fn notes_are_placed_in_time_in_order() {
        let mut s = song(vec![TempoChange { beat: 0.0, bpm: 60.0 }]);
        s.tracks = vec![Track {
            instrument: "melody".to_owned(),
            notes: vec![
                Note { beat: 2.0, beats: 0.5, pitch: Some(60), drum: None },
                Note { beat: 1.0, beats: 1.0, pitch: Some(62), drum: None },
            ],
        }];
        let notes = s.timed_notes();
        assert_eq!((notes[0].t_secs, notes[0].secs, notes[0].pitch), (1.5, 1.0, Some(62)));
        assert_eq!((notes[1].t_secs, notes[1].secs), (2.5, 0.5));
    }

    #[test]
    fn bars_count_from_one_and_the_off_beat_distance_is_symmetric() {
        let s = song(vec![TempoChange { beat: 0.0, bpm: 120.0 }]);
        assert_eq!(s.bar_at(0.5), 1);
        assert_eq!(s.bar_at(0.5 + 2.0), 2, "beat 4 starts bar 2 in 4/4");
        assert_eq!(s.bar_at(0.1), 0);
        assert!((s.off_beat_secs(1.1) - 0.1).abs() < 1e-9);
        assert!((s.off_beat_secs(0.9) - 0.1).abs() < 1e-9);
        assert!(s.off_beat_secs(1.0) < 1e-9);
    }
}
