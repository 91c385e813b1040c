//! The per-tick history behind the plots, the HUD's readings when scrubbing and the
//! replay timeline, stored by column so a ten-minute, four-robot match stays a few
//! megabytes: each plotted value is one `f32` per tick, and each reading's text is
//! an index into a table of the distinct texts seen (`"black"`, `"12.5"`, …).

use std::collections::BTreeMap;

use sim_core::World;

/// One plottable value: a sensor (`light(0)`) or a motor output (`motor 0 %`) of one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Robot slot.
    pub slot: String,
    /// What is measured, as a program would call it.
    pub label: String,
}

impl Channel {
    /// `slot · label`: the name of its line in the plot.
    pub fn title(&self) -> String {
        format!("{} · {}", self.slot, self.label)
    }
}

/// Everything recorded per tick, from tick 0 to the live tick.
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Seconds per tick.
    tick_secs: f64,
    /// What each value column is (the same for every tick of a run).
    channels: Vec<Channel>,
    /// `ticks × channels` values; `NaN` where a sensor has no number (no ball seen).
    values: Vec<f32>,
    /// `(slot, call)` of each reading column.
    reading_names: Vec<(String, String)>,
    /// `ticks × readings` indices into `texts`.
    reading_ids: Vec<u32>,
    texts: Vec<String>,
    text_ids: BTreeMap<String, u32>,
    ticks: usize,
}

impl History {
    /// An empty history for ticks of `tick_secs`.
    pub fn new(tick_secs: f64) -> Self {
        Self { tick_secs, ..Self::default() }
    }

    /// Forgets everything (a reset).
    pub fn clear(&mut self) {
        *self = Self::new(self.tick_secs);
    }

    /// Records the world's current tick (which must be the next one).
    pub fn push(&mut self, world: &World) {
        let first = self.ticks == 0;
        let mut value_column = 0;
        let mut reading_column = 0;
        for index in 0..world.robot_count() {
            let Some(view) = world.robot_view(index) else { continue };
            let max = view.kit.drive.motor().max_wheel_speed_cm_per_s.max(1e-3);
            let motors = view.motor_speeds_cm_per_s.iter().enumerate().map(|(i, speed)| {
                let percent = f64::from(speed / max * 100.0);
                (format!("motor {i} %"), Some(percent))
            });
            let sensors = view.sensors.iter().filter(|s| s.numeric).map(|s| (s.call.clone(), s.value));
            for (label, value) in sensors.chain(motors) {
                if first {
                    self.channels.push(Channel { slot: view.slot.clone(), label });
                }
                // A kit cannot change during a run, so the columns line up tick after tick.
                if value_column < self.channels.len() {
                    self.values.push(value.map_or(f32::NAN, |v| v as f32));
                    value_column += 1;
                }
            }
            for sensor in &view.sensors {
                if first {
                    self.reading_names.push((view.slot.clone(), sensor.call.clone()));
                }
                if reading_column < self.reading_names.len() {
                    let id = self.intern_for(reading_column, &sensor.text);
                    self.reading_ids.push(id);
                    reading_column += 1;
                }
            }
        }
        // Pad if a robot view was missing, so every tick has every column.
        self.values.resize((self.ticks + 1) * self.channels.len(), f32::NAN);
        self.reading_ids.resize((self.ticks + 1) * self.reading_names.len(), 0);
        if self.texts.is_empty() {
            self.intern("");
        }
        self.ticks += 1;
    }

    /// The text's id, checking first whether column `column` read the same last tick (usual).
    fn intern_for(&mut self, column: usize, text: &str) -> u32 {
        let width = self.reading_names.len();
        if self.ticks > 0
            && let Some(&previous) = self.reading_ids.get((self.ticks - 1) * width + column)
            && self.texts.get(previous as usize).is_some_and(|t| t == text)
        {
            return previous;
        }
        self.intern(text)
    }

    fn intern(&mut self, text: &str) -> u32 {
        if let Some(&id) = self.text_ids.get(text) {
            return id;
        }
        let id = self.texts.len() as u32;
        self.texts.push(text.to_owned());
        self.text_ids.insert(text.to_owned(), id);
        id
    }

    /// Number of recorded ticks.
    pub fn len(&self) -> usize {
        self.ticks
    }

    /// Whether nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.ticks == 0
    }

    /// The plottable values.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The column of the channel titled `title` (`slot · label`).
    pub fn channel_index(&self, title: &str) -> Option<usize> {
        self.channels.iter().position(|c| {
            title.strip_prefix(c.slot.as_str()).and_then(|rest| rest.strip_prefix(" · ")) == Some(c.label.as_str())
        })
    }

    /// Channel `channel` at `tick`, if both exist and the value is a number.
    pub fn value(&self, tick: usize, channel: usize) -> Option<f32> {
        if channel >= self.channels.len() {
            return None;
        }
        self.values.get(tick * self.channels.len() + channel).copied().filter(|v| !v.is_nan())
    }

    /// Seconds of simulated time at `tick`.
    pub fn secs_at(&self, tick: usize) -> f64 {
        tick as f64 * self.tick_secs
    }

    /// `(slot, call, text)` of every sensor at `tick`, in kit order, robot after robot.
    pub fn readings_at(&self, tick: usize) -> impl Iterator<Item = (&str, &str, &str)> {
        let width = self.reading_names.len();
        let row = if tick < self.ticks { &self.reading_ids[tick * width..(tick + 1) * width] } else { &[] };
        self.reading_names.iter().zip(row).map(|((slot, call), &id)| {
            (slot.as_str(), call.as_str(), self.texts.get(id as usize).map_or("", String::as_str))
        })
    }

    /// Approximate heap bytes used, for the performance notes.
    pub fn heap_bytes(&self) -> usize {
        self.values.capacity() * 4
            + self.reading_ids.capacity() * 4
            + self.texts.iter().map(|t| t.capacity() * 2 + 48).sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use std::collections::BTreeMap;

    use sim_core::{Program, World};

    use super::*;

    fn follower_world() -> World {
        let scenario = sim_core::builtin::scenario("line-oval").unwrap().unwrap();
        let programs = BTreeMap::from([("robot".to_owned(), Program::Builtin { name: "line-follower".to_owned() })]);
        World::new(scenario, programs).unwrap()
    }

    #[test]
    fn every_tick_has_every_value_and_reading_in_the_same_columns() {
        let mut world = follower_world();
        let mut history = History::new(0.01);
        history.push(&world);
        for _ in 0..300 {
            world.step();
            history.push(&world);
        }
        assert_eq!(history.len(), 301);
        let titles: Vec<String> = history.channels().iter().map(Channel::title).collect();
        assert!(titles.contains(&"robot · light(0)".to_owned()), "{titles:?}");
        assert!(titles.contains(&"robot · motor 1 %".to_owned()), "{titles:?}");
        assert!(!titles.iter().any(|t| t.contains("color")), "colours are text, not plotted: {titles:?}");
        let light = history.channel_index("robot · light(0)").unwrap();
        let live = world.robot_view(0).unwrap();
        let live_light = live.sensors.iter().find(|s| s.call == "light(0)").unwrap().value.unwrap();
        assert_eq!(history.value(300, light), Some(live_light as f32));
        assert_eq!(history.value(301, light), None, "no tick beyond the live one");
        let colours: Vec<&str> =
            history.readings_at(300).filter(|(_, call, _)| call.starts_with("color")).map(|(_, _, t)| t).collect();
        assert!(colours.iter().all(|c| ["white", "black"].contains(c)), "{colours:?}");
        assert_eq!(history.readings_at(301).count(), 0);
        assert!((history.secs_at(300) - 3.0).abs() < 1e-9);
    }

    #[test]
    fn a_long_run_stays_small() {
        let mut world = follower_world();
        let mut history = History::new(0.01);
        for _ in 0..6000 {
            world.step();
            history.push(&world);
        }
        // 60 s of one robot; the old layout (a row of strings per tick) took well over 1 KB per tick.
        let per_tick = history.heap_bytes() / history.len();
        assert!(per_tick < 200, "{per_tick} bytes per tick");
    }
}
