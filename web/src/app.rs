//! The egui app: the simulator view with its HUD, the sensor plot and the replay timeline.
//! Controls and editors live in the page's DOM and talk to the same [`Session`].

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::rc::Rc;

use egui::{Color32, RichText};
use egui_plot::{Legend, Line, Plot};

use crate::session::Session;
use crate::view::{Camera, ROBOT_COLOURS, ViewOptions, simulator_ui};

/// Ticks one frame may run when playing "as fast as possible" (about 4 ms of work natively).
const FAST_TICKS_PER_FRAME: u32 = 300;

/// CPU time of recent frames (simulation steps + egui layout and tessellation), for benchmarks.
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    /// CPU seconds of the last frames, newest last (at most 120).
    pub recent_secs: Vec<f32>,
}

impl FrameStats {
    /// Mean CPU milliseconds per frame over the recent frames.
    pub fn mean_ms(&self) -> f32 {
        if self.recent_secs.is_empty() {
            return 0.0;
        }
        self.recent_secs.iter().sum::<f32>() / self.recent_secs.len() as f32 * 1000.0
    }
}

/// The app state that is not the simulation itself.
pub struct ArenaApp {
    session: Rc<RefCell<Session>>,
    camera: Camera,
    /// Shared with the page: which overlays are on.
    options: Rc<RefCell<ViewOptions>>,
    /// Plotted series, as `slot · call` labels.
    plotted: BTreeSet<String>,
    /// Shared with the page: frame CPU times.
    stats: Rc<RefCell<FrameStats>>,
}

impl ArenaApp {
    /// An app showing `session`.
    pub fn new(
        session: Rc<RefCell<Session>>,
        options: Rc<RefCell<ViewOptions>>,
        stats: Rc<RefCell<FrameStats>>,
    ) -> Self {
        let plotted = BTreeSet::from(["robot · light(0)".to_owned(), "robot · motor 0 %".to_owned()]);
        Self { session, camera: Camera::default(), options, plotted, stats }
    }

    /// Advances the simulation by one display frame of `dt_secs`.
    pub fn advance(&self, dt_secs: f64) {
        self.session.borrow_mut().advance(dt_secs.min(0.1), FAST_TICKS_PER_FRAME);
    }

    fn timeline_ui(&self, ui: &mut egui::Ui) {
        let mut session = self.session.borrow_mut();
        let last = session.world().tick();
        let total = session.world().total_ticks().max(1);
        let mut shown = session.shown_tick();
        ui.horizontal(|ui| {
            let t = shown as f64 / 100.0;
            ui.label(RichText::new(format!("{t:7.2} s")).monospace());
            let width = ui.available_width() - 90.0;
            ui.spacing_mut().slider_width = width.max(100.0);
            let slider = egui::Slider::new(&mut shown, 0..=last).show_value(false);
            if ui.add_enabled(last > 0, slider).on_hover_text("Drag to see any moment of the run").changed() {
                session.scrub_to(shown);
            }
            ui.label(RichText::new(format!("{:.0} s", total as f64 / 100.0)).monospace());
        });
    }

    fn plot_ui(&mut self, ui: &mut egui::Ui) {
        let session = self.session.borrow();
        let history = session.history();
        let mut labels: BTreeSet<String> = BTreeSet::new();
        if let Some(sample) = history.last() {
            for (slot, label, _) in &sample.values {
                labels.insert(format!("{slot} · {label}"));
            }
        }
        ui.horizontal_wrapped(|ui| {
            for label in &labels {
                let mut on = self.plotted.contains(label);
                if ui.toggle_value(&mut on, label.as_str()).changed() {
                    if on {
                        self.plotted.insert(label.clone());
                    } else {
                        self.plotted.remove(label);
                    }
                }
            }
        });
        let shown = session.shown_tick() as f64 / 100.0;
        // Every sample lists the same values in the same order, so find each plotted
        // series' position once and read that slot from each sample; at most ~1500
        // points per line keep the plot cheap however long the run.
        let positions: Vec<(String, usize)> = history
            .last()
            .map(|sample| {
                self.plotted
                    .iter()
                    .filter_map(|label| {
                        sample
                            .values
                            .iter()
                            .position(|(slot, l, _)| {
                                label.strip_prefix(slot.as_str()).and_then(|r| r.strip_prefix(" · ")) == Some(l)
                            })
                            .map(|p| (label.clone(), p))
                    })
                    .collect()
            })
            .unwrap_or_default();
        let step = (history.len() / 1500).max(1);
        Plot::new("sensor-plot").height(ui.available_height().max(60.0)).legend(Legend::default()).show(ui, |plot| {
            for (i, (label, position)) in positions.iter().enumerate() {
                let points: Vec<[f64; 2]> = history
                    .iter()
                    .step_by(step)
                    .filter_map(|sample| sample.values.get(*position).map(|(_, _, v)| [sample.t_secs, *v]))
                    .collect();
                plot.line(Line::new(label.clone(), points).color(ROBOT_COLOURS[i % ROBOT_COLOURS.len()]));
            }
            plot.vline(egui_plot::VLine::new("now", shown).color(Color32::GRAY));
        });
    }

    fn hud_ui(&self, ui: &mut egui::Ui) {
        let session = self.session.borrow();
        let world = session.world();
        let outcome_score = world.score();
        let status = if session.is_playing() {
            "▶"
        } else if world.is_finished() {
            "■"
        } else {
            "||"
        };
        let shown = session.shown_tick();
        let mut text = format!("{status} {:.2} s · tick {shown}", shown as f64 / 100.0);
        if shown != world.tick() {
            text.push_str(&format!(" (replay; live {:.2} s)", world.sim_secs()));
        }
        for line in sim_core::outcome::describe_score(&outcome_score) {
            text.push('\n');
            text.push_str(&line);
        }
        // Sensor readings at the tick on screen, as text (colours by name, not only by hue).
        if let Some(sample) = session.history().get(shown as usize) {
            let mut current_slot = "";
            for (slot, call, reading) in &sample.readings {
                if slot != current_slot {
                    text.push_str(&format!("\n{slot}:"));
                    current_slot = slot;
                }
                text.push_str(&format!(" {call} {reading}"));
            }
        }
        egui::Frame::new().fill(Color32::from_black_alpha(170)).inner_margin(6.0).corner_radius(4.0).show(ui, |ui| {
            ui.label(RichText::new(text).color(Color32::WHITE).monospace());
        });
    }
}

impl eframe::App for ArenaApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        if let Some(cpu_secs) = frame.info().cpu_usage {
            let mut stats = self.stats.borrow_mut();
            stats.recent_secs.push(cpu_secs);
            if stats.recent_secs.len() > 120 {
                stats.recent_secs.remove(0);
            }
        }
        let dt = ui.input(|i| f64::from(i.stable_dt));
        self.advance(dt);
        egui::Panel::bottom("timeline-and-plot").resizable(true).default_size(190.0).show(ui, |ui| {
            self.timeline_ui(ui);
            ui.separator();
            self.plot_ui(ui);
        });
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
            let options = *self.options.borrow();
            let rect = ui.max_rect();
            simulator_ui(ui, &self.session.borrow(), &mut self.camera, options);
            let mut hud = ui.new_child(egui::UiBuilder::new().max_rect(rect.shrink(8.0)));
            self.hud_ui(&mut hud);
        });
        if self.session.borrow().is_playing() {
            ui.ctx().request_repaint();
        }
    }
}
