//! The CPU cost of one browser frame without the browser: the simulation steps plus
//! egui layout (`run_ui`) and tessellation, for `sandbox-four` (four Python robots)
//! at 1× and 8×, early in a run and after minutes of trail and plot history.
//! The page measures the same work with eframe's `cpu_usage` (docs/PERFORMANCE.md).
//!
//! Run with `cargo bench -p arena-web`.

#![allow(clippy::unwrap_used, missing_docs)]

use std::cell::RefCell;
use std::rc::Rc;
use std::time::{Duration, Instant};

use arena_web::app::{ArenaApp, FrameStats};
use arena_web::session::{Session, Speed};
use arena_web::view::ViewOptions;

const WANDERER: &str = include_str!("../../examples/wanderer.py");
/// The simulator canvas on a 1366 × 768 laptop, in points.
const CANVAS: egui::Vec2 = egui::vec2(880.0, 640.0);
const FRAME_SECS: f32 = 1.0 / 60.0;

struct Bench {
    ctx: egui::Context,
    app: ArenaApp,
    session: Rc<RefCell<Session>>,
    time: f64,
}

impl Bench {
    fn new(speed: f32) -> Self {
        let mut session = Session::new("sandbox-four").unwrap();
        for slot in ["robot1", "robot2", "robot3", "robot4"] {
            session.set_program(slot, WANDERER).unwrap();
        }
        session.override_run(None, Some(600.0)).unwrap();
        session.set_speed(Speed::Times(speed));
        session.play();
        let session = Rc::new(RefCell::new(session));
        let app = ArenaApp::new(
            Rc::clone(&session),
            Rc::new(RefCell::new(ViewOptions::default())),
            Rc::new(RefCell::new(FrameStats::default())),
        );
        Self { ctx: egui::Context::default(), app, session, time: 0.0 }
    }

    /// One frame; returns (layout, tessellation) time.
    fn frame(&mut self) -> (Duration, Duration) {
        self.time += f64::from(FRAME_SECS);
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, CANVAS)),
            predicted_dt: FRAME_SECS,
            time: Some(self.time),
            ..Default::default()
        };
        let start = Instant::now();
        let output = self.ctx.run_ui(input, |ui| self.app.frame(ui, None));
        let laid_out = Instant::now();
        let primitives = self.ctx.tessellate(output.shapes, output.pixels_per_point);
        std::hint::black_box(primitives);
        (laid_out - start, laid_out.elapsed())
    }

    /// Fast-forwards the simulation (not measured) to `secs` of simulated time.
    fn skip_to(&mut self, secs: f64) {
        let mut session = self.session.borrow_mut();
        let speed = session.speed();
        session.set_speed(Speed::AsFastAsPossible);
        while session.world().sim_secs() < secs && session.is_playing() {
            session.advance(0.0, 1000);
        }
        session.set_speed(speed);
    }
}

fn measure(speed: f32, from_secs: f64, frames: u32) {
    let mut bench = Bench::new(speed);
    bench.skip_to(from_secs);
    for _ in 0..30 {
        bench.frame(); // warm up fonts and caches
    }
    let (mut layout, mut tessellate) = (Duration::ZERO, Duration::ZERO);
    for _ in 0..frames {
        let (l, t) = bench.frame();
        layout += l;
        tessellate += t;
    }
    let per = |d: Duration| d.as_secs_f64() * 1000.0 / f64::from(frames);
    println!(
        "{speed:>4}×  from {from_secs:>4.0} s   {:>6.2} ms/frame  (simulate + layout {:>5.2}, tessellate {:>5.2})",
        per(layout + tessellate),
        per(layout),
        per(tessellate),
    );
}

fn main() {
    println!("sandbox-four, four Python wanderers, canvas {} × {} points, native", CANVAS.x, CANVAS.y);
    for (speed, from) in [(1.0, 0.0), (8.0, 0.0), (1.0, 120.0), (8.0, 120.0), (8.0, 590.0)] {
        measure(speed, from, 240);
    }
}
