//! The wasm entry point: `WebHandle`, called from `web/src-js/main.js`.

use std::cell::RefCell;
use std::rc::Rc;

use wasm_bindgen::prelude::*;

mod kit_api;
mod lesson_api;

use crate::app::{ArenaApp, FrameStats};
use crate::session::{Session, Speed};
use crate::view::ViewOptions;

/// The running app, as JavaScript sees it.
#[wasm_bindgen]
pub struct WebHandle {
    runner: eframe::WebRunner,
    session: Rc<RefCell<Session>>,
    options: Rc<RefCell<ViewOptions>>,
    /// Frame CPU times, for benchmarks.
    stats: Rc<RefCell<FrameStats>>,
    /// The egui context, once started (to ask for a repaint after a change from JS).
    ctx: Rc<RefCell<Option<egui::Context>>>,
}

/// The scenario name a course from the course editor runs under.
const CUSTOM_COURSE: &str = "my-course";

fn js_error(message: impl Into<String>) -> JsValue {
    js_sys::Error::new(&message.into()).into()
}

fn to_json<T: serde::Serialize>(value: &T) -> Result<String, JsValue> {
    serde_json::to_string(value).map_err(|e| js_error(e.to_string()))
}

#[wasm_bindgen]
impl WebHandle {
    /// Creates the app on the `line-oval` scenario.
    #[wasm_bindgen(constructor)]
    #[allow(clippy::new_without_default)]
    pub fn new() -> Result<WebHandle, JsValue> {
        eframe::WebLogger::init(log::LevelFilter::Warn).ok();
        let session = Session::new("line-oval").map_err(js_error)?;
        Ok(Self {
            runner: eframe::WebRunner::new(),
            session: Rc::new(RefCell::new(session)),
            options: Rc::new(RefCell::new(ViewOptions::default())),
            ctx: Rc::new(RefCell::new(None)),
            stats: Rc::new(RefCell::new(FrameStats::default())),
        })
    }

    /// Starts drawing into `canvas`.
    pub async fn start(&self, canvas: web_sys::HtmlCanvasElement) -> Result<(), JsValue> {
        let session = Rc::clone(&self.session);
        let options = Rc::clone(&self.options);
        let ctx = Rc::clone(&self.ctx);
        let stats = Rc::clone(&self.stats);
        let creator: eframe::AppCreator<'static> = Box::new(move |cc| {
            *ctx.borrow_mut() = Some(cc.egui_ctx.clone());
            Ok(Box::new(EframeApp(ArenaApp::new(session, options, stats).with_clock(now_ms))))
        });
        self.runner.start(canvas, eframe::WebOptions::default(), creator).await
    }

    /// Stops the app.
    pub fn destroy(&self) {
        self.runner.destroy();
    }

    /// Whether the app has crashed.
    pub fn has_panicked(&self) -> bool {
        self.runner.has_panicked()
    }

    /// The crash message, if any.
    pub fn panic_message(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.message())
    }

    /// The robot API as JSON `[{name, signature, returns, doc}]`, for completion and hover docs.
    #[wasm_bindgen(js_name = apiFunctions)]
    pub fn api_functions(&self) -> Result<String, JsValue> {
        let list: Vec<serde_json::Value> = sim_core::api::FUNCTIONS
            .iter()
            .map(
                |f| serde_json::json!({ "name": f.name, "signature": f.signature, "returns": f.returns, "doc": f.doc }),
            )
            .collect();
        to_json(&list)
    }

    /// The built-in scenarios as JSON: `[{name, description, slots, driven}]`.
    pub fn scenarios(&self) -> Result<String, JsValue> {
        let list: Vec<serde_json::Value> = sim_core::builtin::SCENARIOS
            .iter()
            .filter_map(|(_, file, text)| sim_core::data::parse_scenario(file, text).ok())
            .map(|s| {
                let slots: Vec<&str> = s.robots.iter().map(|r| r.slot.as_str()).collect();
                // Robots driven by hand unless given a program: the page turns the drive pad on for them.
                let driven: Vec<&str> = s
                    .robots
                    .iter()
                    .filter(|r| r.default_program.as_deref() == Some("remote"))
                    .map(|r| r.slot.as_str())
                    .collect();
                serde_json::json!({ "name": s.name, "description": s.description, "slots": slots, "driven": driven })
            })
            .collect();
        to_json(&list)
    }

    /// Loads a built-in scenario.
    pub fn load(&self, name: &str) -> Result<(), JsValue> {
        self.session.borrow_mut().load(name).map_err(js_error)?;
        self.repaint();
        Ok(())
    }

    /// The course editor's palette as JSON: `[{tile, group, sides}]` (see `sim_core::rescue::palette`).
    #[wasm_bindgen(js_name = tilePalette)]
    pub fn tile_palette(&self) -> Result<String, JsValue> {
        to_json(&sim_core::rescue::palette::palette())
    }

    /// The built-in courses' names, sorted, for the editor's "open a built-in course" list.
    #[wasm_bindgen(js_name = builtinCourseNames)]
    pub fn builtin_course_names(&self) -> Vec<String> {
        sim_core::builtin::COURSES.iter().map(|(name, _, _)| (*name).to_owned()).collect()
    }

    /// A built-in course's JSON text, to start a design from.
    #[wasm_bindgen(js_name = builtinCourse)]
    pub fn builtin_course(&self, name: &str) -> Result<String, JsValue> {
        sim_core::builtin::COURSES
            .iter()
            .find(|(n, _, _)| *n == name)
            .map(|(_, _, text)| (*text).to_owned())
            .ok_or_else(|| {
                js_error(format!(
                    "there is no built-in course '{name}' (built-in: {})",
                    sim_core::builtin::course_names()
                ))
            })
    }

    /// Checks a course's JSON text: `{problems: [{path, message, at}], path: [[column, row]…], checkpoints}`.
    #[wasm_bindgen(js_name = checkCourse)]
    pub fn check_course(&self, text: &str) -> Result<String, JsValue> {
        to_json(&sim_core::data::course_report("course.json", text))
    }

    /// Reads a course file (ours or a CMS map export) and returns it as our course JSON, ready for the editor.
    #[wasm_bindgen(js_name = importCourse)]
    pub fn import_course(&self, file: &str, text: &str) -> Result<String, JsValue> {
        if !sim_core::rescue::convert::looks_like_cms_map(text) {
            // Our own format is opened as it is, problems and all: the editor shows them.
            serde_json::from_str::<sim_core::data::course::Course>(text)
                .map_err(|e| js_error(format!("{file}: not a course ({e})")))?;
            return Ok(text.to_owned());
        }
        let course = sim_core::rescue::convert::course_from_text(file, text).map_err(js_error)?;
        serde_json::to_string_pretty(&course).map_err(|e| js_error(e.to_string()))
    }

    /// Loads a course (JSON text) into the simulator with the `rescue-championship` scenario's robot and rules;
    /// refused with the course check's first problem.
    #[wasm_bindgen(js_name = loadCourse)]
    pub fn load_course(&self, text: &str) -> Result<(), JsValue> {
        let course = sim_core::data::parse_course("course.json", text).map_err(|e| js_error(e.to_string()))?;
        let scenario = sim_core::builtin::course_scenario(&course).map_err(js_error)?;
        self.session.borrow_mut().load_scenario(CUSTOM_COURSE, scenario).map_err(js_error)?;
        self.repaint();
        Ok(())
    }

    /// The loaded scenario's music for the page to play, as JSON `{name, title, beats_per_bar, bpm, tempo: [{beat, bpm}],
    /// duration_secs, notes: [{instrument, t_secs, secs, pitch?, drum?}]}`, or `null` when the scenario has none.
    pub fn music(&self) -> Result<String, JsValue> {
        let session = self.session.borrow();
        let sim_core::data::scenario::Scoring::Dance { music, .. } = &session.scenario().scoring else {
            return Ok("null".to_owned());
        };
        to_json(&serde_json::json!({
            "name": music.name,
            "title": music.title,
            "beats_per_bar": music.beats_per_bar,
            "bpm": music.tempo.first().map_or(120.0, |t| t.bpm),
            "tempo": music.tempo,
            "duration_secs": music.duration_secs(),
            "notes": music.timed_notes(),
        }))
    }

    /// The built-in songs as JSON `[{name, title, description}]`.
    pub fn songs(&self) -> Result<String, JsValue> {
        let list: Vec<serde_json::Value> = sim_core::builtin::MUSIC
            .iter()
            .filter_map(|(_, file, text)| sim_core::data::parse_song(file, text).ok())
            .map(|s| serde_json::json!({ "name": s.name, "title": s.title, "description": s.description }))
            .collect();
        to_json(&list)
    }

    /// Dance: dances the loaded scenario to the built-in song `name` (and resets).
    #[wasm_bindgen(js_name = setMusic)]
    pub fn set_music(&self, name: &str) -> Result<(), JsValue> {
        let song = sim_core::builtin::song(name).map_err(|e| js_error(e.to_string()))?;
        self.session.borrow_mut().set_music(song).map_err(js_error)?;
        self.repaint();
        Ok(())
    }

    /// Dance: runs the loaded routine with the current programs to the end and returns the judges' sheets page
    /// (HTML with fields that add up, print and download as CSV) for `team` with `judges` sheets.
    #[wasm_bindgen(js_name = judgesSheets)]
    pub fn judges_sheets(&self, team: &str, judges: u32) -> Result<String, JsValue> {
        let session = self.session.borrow();
        if !matches!(session.scenario().scoring, sim_core::data::scenario::Scoring::Dance { .. }) {
            return Err(js_error("judges' sheets are for dance scenarios"));
        }
        let outcome = session.run_headless(None, None).map_err(js_error)?;
        Ok(sim_core::dance::sheet_html::sheets_html(team, session.scenario(), &outcome, judges))
    }

    /// Dance: dances the loaded scenario to a song given as JSON (a team's own recording's beat map); resets.
    /// Refused with the field that is wrong.
    #[wasm_bindgen(js_name = setSongJson)]
    pub fn set_song_json(&self, text: &str) -> Result<(), JsValue> {
        let song = sim_core::data::parse_song("my-music.json", text).map_err(|e| js_error(e.to_string()))?;
        self.session.borrow_mut().set_music(song).map_err(js_error)?;
        self.repaint();
        Ok(())
    }

    /// Puts the built-in bot `name` (e.g. `line-pro`, without `bot:`) in `slot` and resets the world so it takes
    /// effect (a course lesson shows the robots its check uses on the student's course).
    #[wasm_bindgen(js_name = setBot)]
    pub fn set_bot(&self, slot: &str, name: &str) -> Result<(), JsValue> {
        let mut session = self.session.borrow_mut();
        session.set_bot(slot, name).map_err(js_error)?;
        session.reset().map_err(js_error)?;
        drop(session);
        self.repaint();
        Ok(())
    }

    /// Gives `slot` back its scenario's default (a bot, a drive, or nothing) and resets the world.
    #[wasm_bindgen(js_name = clearProgram)]
    pub fn clear_program(&self, slot: &str) -> Result<(), JsValue> {
        let mut session = self.session.borrow_mut();
        session.clear_program(slot);
        session.reset().map_err(js_error)?;
        drop(session);
        self.repaint();
        Ok(())
    }

    /// Drives `slot` by hand (remote control) and resets the world so it takes effect.
    #[wasm_bindgen(js_name = setRemote)]
    pub fn set_remote(&self, slot: &str) -> Result<(), JsValue> {
        let mut session = self.session.borrow_mut();
        session.set_remote(slot).map_err(js_error)?;
        session.reset().map_err(js_error)?;
        drop(session);
        self.repaint();
        Ok(())
    }

    /// What the driver of `slot` holds (powers −100 … 100 %; `kick`: the kick button went down): recorded for the
    /// next tick. Returns false when ignored (the timeline shows the past, or the run is over).
    pub fn remote(&self, slot: &str, forward: i32, strafe: i32, turn: i32, kick: bool) -> Result<bool, JsValue> {
        let hold = sim_core::brain::remote::RemoteInput { at_us: 0, forward, strafe, turn, kick };
        self.session.borrow_mut().remote_input(slot, hold).map_err(js_error)
    }

    /// What a driver of each robot can do, as JSON `[{slot, omni, kicker}]`: omni robots also move sideways, and
    /// only robots with a kicker kick (the drive pad shows those buttons).
    pub fn drivers(&self) -> Result<String, JsValue> {
        let session = self.session.borrow();
        let list: Vec<serde_json::Value> = session
            .robot_views()
            .iter()
            .map(|view| {
                let omni = matches!(view.kit.drive, sim_core::data::kit::Drive::Omni { .. });
                serde_json::json!({ "slot": view.slot, "omni": omni, "kicker": view.kit.kicker.is_some() })
            })
            .collect();
        to_json(&list)
    }

    /// Sets the Python program of `slot` and resets the world so it takes effect.
    #[wasm_bindgen(js_name = setProgram)]
    pub fn set_program(&self, slot: &str, source: &str) -> Result<(), JsValue> {
        let mut session = self.session.borrow_mut();
        session.set_program(slot, source).map_err(js_error)?;
        session.reset().map_err(js_error)?;
        drop(session);
        self.repaint();
        Ok(())
    }

    /// Says which robot the editor programs (its slot): the sensor readings and the plot show that robot
    /// until the student picks another.
    #[wasm_bindgen(js_name = setStudentSlot)]
    pub fn set_student_slot(&self, slot: &str) {
        self.session.borrow_mut().set_student_slot(slot);
        self.repaint();
    }

    /// Runs the loaded scenario again from the start with another seed (like `arena run --seed`): another random
    /// Rescue course, other sensor noise, another kick-off draw.
    #[wasm_bindgen(js_name = setSeed)]
    pub fn set_seed(&self, seed: f64) -> Result<(), JsValue> {
        let seed = if seed.is_finite() { seed.clamp(0.0, 1e15) as u64 } else { 1 };
        self.session.borrow_mut().override_run(Some(seed), None).map_err(js_error)?;
        self.repaint();
        Ok(())
    }

    /// Runs to the end away from the screen; returns the `arena run --json` object as JSON text.
    #[wasm_bindgen(js_name = runHeadless)]
    pub fn run_headless(&self, seed: Option<f64>, duration_secs: Option<f32>) -> Result<String, JsValue> {
        let seed = seed.map(|s| s.max(0.0) as u64);
        let outcome = self.session.borrow().run_headless(seed, duration_secs).map_err(js_error)?;
        to_json(&outcome)
    }

    /// The live state as JSON: scenario, tick, playing, outcome so far.
    pub fn state(&self) -> Result<String, JsValue> {
        let session = self.session.borrow();
        let world = session.world();
        let state = serde_json::json!({
            "scenario": session.scenario_name(),
            "seed": session.scenario().seed,
            "random_course": session.scenario().arena.rescue.as_ref().is_some_and(|c| c.random.is_some()),
            "tick": world.tick(),
            "shown_tick": session.shown_tick(),
            "total_ticks": world.total_ticks(),
            "playing": session.is_playing(),
            "finished": world.is_finished(),
            "outcome": world.outcome(),
        });
        to_json(&state)
    }

    /// The blocks `python` is made of, for the Blocks tab: JSON `{"blocks": workspace}` (Blockly's saved
    /// workspace), or `{"no_block": {"line", "code", "syntax"}}` naming the first line that has no block.
    #[wasm_bindgen(js_name = blocksFromPython)]
    pub fn blocks_from_python(&self, python: &str) -> Result<String, JsValue> {
        let answer = match lessons::python_blocks::blocks_of(python) {
            Ok(blocks) => serde_json::json!({ "blocks": blocks }),
            Err(no_block) => serde_json::json!({ "no_block": no_block }),
        };
        to_json(&answer)
    }

    /// Every robot's sensor readings at the tick on screen, as JSON `[{slot, call, text}]` (what the readout beside
    /// the arena shows): the page's spoken summary for screen readers reads them.
    pub fn readings(&self) -> Result<String, JsValue> {
        let session = self.session.borrow();
        let readings: Vec<_> = session
            .history()
            .readings_at(session.shown_tick() as usize)
            .map(|(slot, call, text)| serde_json::json!({ "slot": slot, "call": call, "text": text }))
            .collect();
        to_json(&readings)
    }

    /// Plays from the live end.
    pub fn play(&self) {
        self.session.borrow_mut().play();
        self.repaint();
    }

    /// Pauses.
    pub fn pause(&self) {
        self.session.borrow_mut().pause();
    }

    /// Runs one tick.
    pub fn step(&self) {
        self.session.borrow_mut().step_once();
        self.repaint();
    }

    /// Back to tick 0.
    pub fn reset(&self) -> Result<(), JsValue> {
        self.session.borrow_mut().reset().map_err(js_error)?;
        self.repaint();
        Ok(())
    }

    /// Sets the speed: a factor (0.25 … 16), or 0 for "as fast as possible".
    #[wasm_bindgen(js_name = setSpeed)]
    pub fn set_speed(&self, factor: f32) {
        let speed = if factor <= 0.0 { Speed::AsFastAsPossible } else { Speed::Times(factor.clamp(0.25, 16.0)) };
        self.session.borrow_mut().set_speed(speed);
    }

    /// Shows or hides the sensor overlays and the path trail.
    #[wasm_bindgen(js_name = setOverlays)]
    pub fn set_overlays(&self, sensors: bool, trail: bool) {
        *self.options.borrow_mut() = ViewOptions { sensors, trail };
        self.repaint();
    }

    /// The replay of the run so far, as JSON (the `arena replay` format).
    pub fn replay(&self) -> Result<String, JsValue> {
        to_json(&self.session.borrow().replay())
    }

    /// Median CPU milliseconds of the last 120 frames as eframe measures them
    /// (our update, tessellation and the wgpu/WebGL submission).
    #[wasm_bindgen(js_name = frameCpuMs)]
    pub fn frame_cpu_ms(&self) -> f32 {
        self.stats.borrow().median_ms()
    }

    /// Median milliseconds of simulation steps in the last 120 frames.
    #[wasm_bindgen(js_name = frameSimMs)]
    pub fn frame_sim_ms(&self) -> f32 {
        self.stats.borrow().median_sim_ms()
    }

    /// Forgets the recorded frame times, to measure from now on.
    #[wasm_bindgen(js_name = clearFrameStats)]
    pub fn clear_frame_stats(&self) {
        self.stats.borrow_mut().clear();
    }

    /// Median milliseconds of our own update in the last 120 frames (simulation steps + egui layout).
    #[wasm_bindgen(js_name = frameUpdateMs)]
    pub fn frame_update_ms(&self) -> f32 {
        self.stats.borrow().median_update_ms()
    }

    /// Opens a replay file's text; returns whether it re-simulated to the recorded hash.
    #[wasm_bindgen(js_name = loadReplay)]
    pub fn load_replay(&self, file: &str, text: &str) -> Result<bool, JsValue> {
        let matched = self.session.borrow_mut().load_replay(file, text).map_err(js_error)?;
        self.repaint();
        Ok(matched)
    }

    fn repaint(&self) {
        if let Some(ctx) = self.ctx.borrow().as_ref() {
            ctx.request_repaint();
        }
    }
}

/// eframe's side of the app: hands each frame to [`ArenaApp::frame`] with eframe's CPU time.
struct EframeApp(ArenaApp);

impl eframe::App for EframeApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let started = now_ms();
        self.0.frame(ui, frame.info().cpu_usage);
        self.0.stats().borrow_mut().push_update(((now_ms() - started) / 1000.0) as f32);
    }
}

/// The page's `performance.now()` in milliseconds (0 where there is none).
fn now_ms() -> f64 {
    web_sys::window().and_then(|w| w.performance()).map_or(0.0, |p| p.now())
}
