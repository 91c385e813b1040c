//! A simulation session in the browser: the scenario and programs being edited,
//! the live world stepped at a chosen speed, and the history for the replay
//! timeline and plots. Pure Rust, so it is tested natively.

use std::collections::BTreeMap;

use sim_core::data::scenario::KitRef;
use sim_core::outcome::Outcome;
use sim_core::replay::Replay;
use sim_core::telemetry::RobotView;
use sim_core::{Program, Scenario, World, WorldError};

use crate::history::History;

/// Largest number of ticks one frame may run when playing at a fixed speed,
/// so a slow laptop drops simulated time instead of freezing.
const MAX_TICKS_PER_FRAME: u32 = 400;

/// How fast the simulation plays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// A multiple of real time (¼× … 16×).
    Times(f32),
    /// As many ticks per frame as fit in a few milliseconds.
    AsFastAsPossible,
}

/// The state behind the screen.
pub struct Session {
    scenario_name: String,
    scenario: Scenario,
    programs: BTreeMap<String, Program>,
    world: World,
    /// Plot and timeline history, one row per tick.
    history: History,
    playing: bool,
    speed: Speed,
    accumulator_secs: f64,
    /// Tick shown when scrubbing the timeline (`None` = the live world).
    scrub_tick: Option<u64>,
    /// Ticks already run when the last error appeared (for the editor's marker).
    last_build_error: Option<String>,
    /// The robot the editor programs (a lesson's keeper is `blue1`): the readings and the plot follow it.
    student_slot: Option<String>,
}

impl Session {
    /// A session on a built-in scenario with no programs.
    pub fn new(scenario_name: &str) -> Result<Self, String> {
        let scenario = load_builtin(scenario_name)?;
        let world = World::new(scenario.clone(), BTreeMap::new()).map_err(|e| e.to_string())?;
        let mut session = Self {
            scenario_name: scenario_name.to_owned(),
            scenario,
            programs: BTreeMap::new(),
            world,
            history: History::new(f64::from(sim_core::SimParams::STANDARD.dt_secs())),
            playing: false,
            speed: Speed::Times(1.0),
            accumulator_secs: 0.0,
            scrub_tick: None,
            student_slot: None,
            last_build_error: None,
        };
        session.record();
        Ok(session)
    }

    /// Switches to another built-in scenario. Programs are forgotten: each scenario's robots start with
    /// their own defaults until the page (or the JS API) gives them programs.
    pub fn load(&mut self, scenario_name: &str) -> Result<(), String> {
        let scenario = load_builtin(scenario_name)?;
        self.scenario_name = scenario_name.to_owned();
        self.programs.clear();
        self.scenario = scenario;
        self.reset()
    }

    /// Switches to a scenario that is not built in (a course from the course editor), named `name`.
    pub fn load_scenario(&mut self, name: &str, scenario: Scenario) -> Result<(), String> {
        self.scenario_name = name.to_owned();
        self.programs.clear();
        self.scenario = scenario;
        self.reset()
    }

    /// Dance: the song the loaded scenario is danced to (refused for a scenario that is not a dance); resets.
    pub fn set_music(&mut self, song: sim_core::data::music::Song) -> Result<(), String> {
        let sim_core::data::scenario::Scoring::Dance { music, .. } = &mut self.scenario.scoring else {
            return Err(format!("scenario '{}' is not a dance: it has no music", self.scenario_name));
        };
        *music = song;
        self.reset()
    }

    /// Says which robot the editor programs, so the readings and the plot show it first.
    pub fn set_student_slot(&mut self, slot: &str) {
        self.student_slot = Some(slot.to_owned());
    }

    /// The robot the editor programs, when the page said.
    pub fn student_slot(&self) -> Option<&str> {
        self.student_slot.as_deref()
    }

    /// Name of the loaded scenario.
    pub fn scenario_name(&self) -> &str {
        &self.scenario_name
    }

    /// The loaded scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Sets the Python program of `slot` (takes effect at the next reset).
    pub fn set_program(&mut self, slot: &str, source: &str) -> Result<(), String> {
        self.robot(slot)?;
        self.programs
            .insert(slot.to_owned(), Program::Python { file_name: format!("{slot}.py"), source: source.to_owned() });
        Ok(())
    }

    /// The kit `slot`'s robot has in the loaded scenario.
    pub fn kit_of(&self, slot: &str) -> Result<sim_core::data::kit::RobotKit, String> {
        self.robot(slot)?.kit.resolve().map_err(|e| e.to_string())
    }

    /// Gives `slot`'s robot `kit` (the kit builder's "Use in this run") and resets. A kit the scenario's rules
    /// refuse at inspection is not kept: the robot keeps its kit and the message says why.
    pub fn set_kit(&mut self, slot: &str, kit: sim_core::data::kit::RobotKit) -> Result<(), String> {
        let index = self.scenario.robots.iter().position(|r| r.slot == slot).ok_or_else(|| self.no_slot(slot))?;
        let before = std::mem::replace(&mut self.scenario.robots[index].kit, KitRef::Inline(Box::new(kit)));
        if let Err(message) = self.reset() {
            self.scenario.robots[index].kit = before;
            // The world as it was before (that scenario built, so this does too).
            let _ = self.reset();
            return Err(message);
        }
        Ok(())
    }

    fn robot(&self, slot: &str) -> Result<&sim_core::data::scenario::RobotPlacement, String> {
        self.scenario.robots.iter().find(|r| r.slot == slot).ok_or_else(|| self.no_slot(slot))
    }

    fn no_slot(&self, slot: &str) -> String {
        let known: Vec<&str> = self.scenario.robots.iter().map(|r| r.slot.as_str()).collect();
        format!("scenario '{}' has no robot slot '{slot}' (its slots: {})", self.scenario_name, known.join(", "))
    }

    /// Puts the built-in bot `name` (e.g. `line-pro`) in `slot` (takes effect at the next reset).
    pub fn set_bot(&mut self, slot: &str, name: &str) -> Result<(), String> {
        if !sim_core::brain::BUILTIN_BOTS.iter().any(|(bot, _)| *bot == name) {
            return Err(format!("there is no built-in bot '{name}'"));
        }
        self.set_program(slot, "")?;
        self.programs.insert(slot.to_owned(), Program::Builtin { name: name.to_owned() });
        Ok(())
    }

    /// Forgets what `slot` was given (a program, a bot or a drive): it gets the scenario's own default again
    /// (takes effect at the next reset).
    pub fn clear_program(&mut self, slot: &str) {
        self.programs.remove(slot);
    }

    /// Drives `slot` by hand (remote control) instead of a program (takes effect at the next reset).
    pub fn set_remote(&mut self, slot: &str) -> Result<(), String> {
        self.set_program(slot, "")?;
        self.programs.insert(slot.to_owned(), Program::Remote { inputs: Vec::new() });
        Ok(())
    }

    /// What the driver of `slot` holds now: it takes effect at the next tick and goes into the replay. Ignored
    /// (`Ok(false)`) while the timeline shows an earlier moment or once the run is over: the past is not driven.
    pub fn remote_input(&mut self, slot: &str, hold: sim_core::brain::remote::RemoteInput) -> Result<bool, String> {
        if self.scrub_tick.is_some() || self.world.is_finished() {
            return Ok(false);
        }
        self.world.remote_input(slot, hold)?;
        Ok(true)
    }

    /// Changes the loaded scenario's seed and/or duration (checked like `arena run --seed/--duration`), then resets.
    pub fn override_run(&mut self, seed: Option<u64>, duration_secs: Option<f32>) -> Result<(), String> {
        self.scenario.override_run(seed, duration_secs)?;
        self.reset()
    }

    /// Rebuilds the world from the scenario and programs, at tick 0, paused.
    pub fn reset(&mut self) -> Result<(), String> {
        self.playing = false;
        self.accumulator_secs = 0.0;
        self.scrub_tick = None;
        self.history.clear();
        match World::new(self.scenario.clone(), self.programs.clone()) {
            Ok(world) => {
                self.world = world;
                self.last_build_error = None;
                self.record();
                Ok(())
            }
            Err(err) => {
                let message = err.to_string();
                self.last_build_error = Some(message.clone());
                Err(message)
            }
        }
    }

    /// Starts or resumes playing. From a scrub position it plays the recording
    /// back first and carries on live when it reaches the end of what has run.
    pub fn play(&mut self) {
        if self.world.is_finished() && self.scrub_tick.is_none() {
            // Pressing Run after the end starts again.
            let _ = self.reset();
        }
        self.playing = true;
    }

    /// Pauses.
    pub fn pause(&mut self) {
        self.playing = false;
    }

    /// Whether it is playing.
    pub fn is_playing(&self) -> bool {
        self.playing
    }

    /// Runs exactly one tick (and pauses).
    pub fn step_once(&mut self) {
        self.playing = false;
        self.scrub_tick = None;
        self.tick();
    }

    /// Sets the playback speed.
    pub fn set_speed(&mut self, speed: Speed) {
        self.speed = speed;
    }

    /// The playback speed.
    pub fn speed(&self) -> Speed {
        self.speed
    }

    fn tick(&mut self) {
        if !self.world.is_finished() {
            self.world.step();
            self.record();
        }
    }

    /// Advances by `frame_secs` of wall time at the current speed.
    /// `budget_ticks` caps the work when playing as fast as possible.
    pub fn advance(&mut self, frame_secs: f64, budget_ticks: u32) {
        if !self.playing {
            return;
        }
        let ticks = match self.speed {
            Speed::AsFastAsPossible => budget_ticks,
            Speed::Times(factor) => {
                self.accumulator_secs += frame_secs * f64::from(factor);
                let tick_secs = sim_core::SimParams::STANDARD.dt_secs() as f64;
                let whole = (self.accumulator_secs / tick_secs).floor();
                self.accumulator_secs -= whole * tick_secs;
                let ticks = (whole as u32).min(MAX_TICKS_PER_FRAME);
                if ticks == MAX_TICKS_PER_FRAME {
                    self.accumulator_secs = 0.0;
                }
                ticks
            }
        };
        for _ in 0..ticks {
            match self.scrub_tick {
                // Playing back what has already been simulated.
                Some(tick) if tick + 1 < self.world.tick() => self.scrub_tick = Some(tick + 1),
                Some(_) => self.scrub_tick = None,
                None => self.tick(),
            }
        }
        if self.world.is_finished() && self.scrub_tick.is_none() {
            self.playing = false;
        }
    }

    fn record(&mut self) {
        self.history.push(&self.world);
    }

    /// The live world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Per-tick history of plotted values and readings (index = tick).
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Shows tick `tick` of the history (clamped); pauses.
    pub fn scrub_to(&mut self, tick: u64) {
        self.playing = false;
        self.accumulator_secs = 0.0;
        let last = self.world.tick();
        self.scrub_tick = if tick >= last { None } else { Some(tick) };
    }

    /// The tick on screen: the scrub position or the live tick.
    pub fn shown_tick(&self) -> u64 {
        self.scrub_tick.unwrap_or_else(|| self.world.tick())
    }

    /// Robot poses at the shown tick: `(x_cm, y_cm, angle_rad)` per robot, then per ball.
    pub fn poses_at_shown_tick(&self) -> Vec<(f32, f32, f32)> {
        let frames = self.world.recorder();
        let bodies = frames.bodies as usize;
        let start = self.shown_tick() as usize * 3 * bodies;
        frames
            .data
            .get(start..start + 3 * bodies)
            .map(|chunk| {
                chunk
                    .chunks(3)
                    .map(|p| (p[0] as f32 / 100.0, p[1] as f32 / 100.0, (p[2] as f32 / 100.0).to_radians()))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Views of the live robots (sensor readings are for the live tick).
    pub fn robot_views(&self) -> Vec<RobotView> {
        (0..self.world.robot_count()).filter_map(|i| self.world.robot_view(i)).collect()
    }

    /// A world-building error from the last reset (e.g. an unknown slot).
    pub fn build_error(&self) -> Option<&str> {
        self.last_build_error.as_deref()
    }

    /// The current outcome, as `arena run --json` prints it.
    pub fn outcome(&self) -> Outcome {
        self.world.outcome()
    }

    /// A replay of the run so far.
    pub fn replay(&self) -> Replay {
        Replay::from_world(&self.world)
    }

    /// Opens a replay file: its scenario and programs are re-simulated up to
    /// the recorded tick (which also rebuilds the plots), then shown from the start.
    /// Returns whether the re-simulation matched the recorded hash.
    pub fn load_replay(&mut self, file: &str, text: &str) -> Result<bool, String> {
        let replay = Replay::parse(file, text).map_err(|e| e.to_string())?;
        self.scenario_name = replay.scenario.name.clone();
        self.scenario = replay.scenario.clone();
        self.programs = replay.programs.clone();
        self.reset()?;
        while self.world.tick() < replay.ticks && !self.world.is_finished() {
            self.tick();
        }
        self.scrub_to(0);
        Ok(self.world.state_hash() == replay.state_hash)
    }

    /// Runs the scenario with the current programs to the end, away from the
    /// screen (the `run()` of the JS API): the same result as `arena run --json`.
    pub fn run_headless(&self, seed: Option<u64>, duration_secs: Option<f32>) -> Result<Outcome, String> {
        let mut scenario = self.scenario.clone();
        scenario.override_run(seed, duration_secs)?;
        let mut world = World::new(scenario, self.programs.clone()).map_err(|e: WorldError| e.to_string())?;
        world.run_to_end();
        Ok(world.outcome())
    }
}

fn load_builtin(name: &str) -> Result<Scenario, String> {
    match sim_core::builtin::scenario(name) {
        Some(result) => result.map_err(|e| e.to_string()),
        None => Err(format!(
            "there is no built-in scenario called '{name}' (built-in: {})",
            sim_core::builtin::scenario_names()
        )),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const FOLLOWER: &str = include_str!("../../examples/line_follower.py");

    /// A session on `line-oval` with the example line follower, playing from tick 0.
    fn playing_line_follower() -> Session {
        let mut session = Session::new("line-oval").unwrap();
        session.set_program("robot", FOLLOWER).unwrap();
        session.reset().unwrap();
        session.play();
        session
    }

    #[test]
    fn playing_at_1x_runs_one_tick_per_10_ms() {
        let mut session = playing_line_follower();
        for _ in 0..60 {
            session.advance(1.0 / 60.0, 0);
        }
        assert_eq!(session.world().tick(), 100);
        assert_eq!(session.history().len(), 101);
    }

    #[test]
    fn headless_run_matches_the_native_cli_result() {
        let mut session = Session::new("line-oval").unwrap();
        session.set_program("robot", FOLLOWER).unwrap();
        let outcome = session.run_headless(Some(1), Some(20.0)).unwrap();
        let golden: serde_json::Value = serde_json::from_str(include_str!("../../tests/wasm/golden.json")).unwrap();
        assert_eq!(outcome.state_hash, golden["cases"]["line-oval-python"]["state_hash"].as_str().unwrap());
    }

    #[test]
    fn scrubbing_shows_recorded_poses_and_pauses() {
        let mut session = playing_line_follower();
        session.advance(2.0, 0);
        let live = session.world().tick();
        session.scrub_to(0);
        assert!(!session.is_playing());
        assert_eq!(session.shown_tick(), 0);
        let start = session.poses_at_shown_tick()[0];
        assert!((start.0 - -20.0).abs() < 0.01 && (start.1 - -35.0).abs() < 0.01);
        session.scrub_to(live + 10);
        assert_eq!(session.shown_tick(), live);
    }

    #[test]
    fn playing_from_a_scrub_position_plays_the_recording_back_then_goes_live() {
        let mut session = playing_line_follower();
        session.advance(1.0, 0);
        assert_eq!(session.world().tick(), 100);
        session.scrub_to(20);
        session.play();
        session.advance(0.5, 0);
        assert_eq!(session.shown_tick(), 70);
        assert_eq!(session.world().tick(), 100, "playback does not simulate");
        session.advance(0.5, 0);
        assert!(session.world().tick() > 100, "then it goes live");
        let mut readings = session.history().readings_at(10);
        assert!(readings.any(|(slot, call, text)| slot == "robot" && call == "color(0)" && !text.is_empty()));
    }

    #[test]
    fn a_saved_replay_opens_and_matches() {
        let mut session = playing_line_follower();
        session.advance(3.0, 0);
        let text = serde_json::to_string(&session.replay()).unwrap();
        let mut other = Session::new("sandbox").unwrap();
        assert!(other.load_replay("run.json", &text).unwrap());
        assert_eq!(other.scenario_name(), "line-oval");
        assert_eq!(other.shown_tick(), 0);
        assert_eq!(other.world().tick(), 300);
        assert!(other.load_replay("bad.json", "{}").unwrap_err().contains("not a Junior Arena replay"));
    }

    #[test]
    fn a_drive_by_hand_is_saved_in_the_replay_and_opens_to_the_same_run() {
        let mut session = Session::new("rc-first-drive").unwrap();
        session.set_remote("robot").unwrap();
        session.reset().unwrap();
        session.play();
        let ahead = sim_core::brain::remote::RemoteInput { forward: 50, ..Default::default() };
        assert!(session.remote_input("robot", ahead).unwrap());
        session.advance(1.0, 0);
        let moved = session.robot_views()[0].position_cm;
        assert!((moved.y - 30.0).abs() > 10.0 || (moved.x + 45.0).abs() > 10.0, "the robot drove: {moved:?}");
        // Watching back an earlier moment does not drive the past.
        session.scrub_to(10);
        assert!(!session.remote_input("robot", Default::default()).unwrap());
        let text = serde_json::to_string(&session.replay()).unwrap();
        let mut other = Session::new("sandbox").unwrap();
        assert!(other.load_replay("drive.json", &text).unwrap(), "the driven run re-simulates to its hash");
        assert_eq!(other.world().tick(), 100);
        // A driven robot given back to its scenario: its default program (here none: it stands) again.
        session.clear_program("robot");
        session.reset().unwrap();
        assert_eq!(
            session.world().programs()["robot"],
            Program::Remote { inputs: Vec::new() },
            "rc-first-drive's default"
        );
        let mut soccer = Session::new("rc-soccer-1v1").unwrap();
        soccer.set_remote("blue1").unwrap();
        soccer.clear_program("blue1");
        soccer.reset().unwrap();
        assert_eq!(soccer.world().programs()["blue1"], Program::Builtin { name: "level1".to_owned() });
        session.set_remote("robot").unwrap();
        session.reset().unwrap();
        session.play();
        session.advance(0.5, 0);
        // Back at the live end: a slot that is not driven is refused by name.
        session.scrub_to(u64::MAX);
        let err = session.remote_input("nobody", ahead).unwrap_err();
        assert!(err.contains("nobody is not driven"), "{err}");
    }

    #[test]
    fn loading_another_scenario_forgets_the_programs() {
        let mut session = Session::new("soccer-2v2").unwrap();
        session.set_program("yellow2", "ball()").unwrap();
        session.load("soccer-open-2v2").unwrap();
        session.reset().unwrap();
        session.play();
        session.advance(0.5, 0);
        assert!(session.world().errors().is_empty(), "yellow2's IR program did not follow it to the camera robots");
    }

    #[test]
    fn an_unknown_slot_is_refused_with_the_known_slots() {
        let mut session = Session::new("sandbox").unwrap();
        let err = session.set_program("robt", "stop()").unwrap_err();
        assert!(err.contains("its slots: robot"), "{err}");
    }
}

#[cfg(test)]
mod i18n_tests {
    #![allow(clippy::unwrap_used)]

    fn keys(text: &str) -> std::collections::BTreeSet<String> {
        let map: serde_json::Map<String, serde_json::Value> = serde_json::from_str(text).unwrap();
        map.keys().cloned().collect()
    }

    #[test]
    fn every_language_has_every_ui_text() {
        let en = keys(include_str!("../../assets/i18n/en.json"));
        let ja = keys(include_str!("../../assets/i18n/ja.json"));
        let missing: Vec<_> = en.symmetric_difference(&ja).collect();
        assert!(missing.is_empty(), "keys in only one of en.json / ja.json: {missing:?}");
        let page = include_str!("../index.html");
        for attribute in ["data-i18n=\"", "data-i18n-label=\""] {
            for key in page.split(attribute).skip(1).filter_map(|rest| rest.split('"').next()) {
                assert!(en.contains(key), "index.html uses {key}, which assets/i18n/en.json lacks");
            }
        }
    }
}
