//! The egui app: the simulator view with its HUD, the sensor plot and the replay timeline.
//! Controls and editors live in the page's DOM and talk to the same [`Session`].
//! Plain egui (no eframe), so the frame cost is also measured natively (`cargo bench -p arena-web`).

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::rc::Rc;

use egui::{Color32, RichText};
use egui_plot::{Line, Plot};

use crate::session::Session;
use crate::view::{Camera, HudSpot, ROBOT_COLOURS, ViewOptions, simulator_ui};

/// Ticks one frame may run when playing "as fast as possible" (about 4 ms of work natively).
const FAST_TICKS_PER_FRAME: u32 = 300;

/// Points drawn per plotted line at most (the history is thinned evenly beyond that).
const MAX_PLOT_POINTS: usize = 1000;

/// How many recent frames [`FrameStats`] averages over.
const STATS_FRAMES: usize = 120;

/// Times of recent frames, for benchmarks.
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    /// eframe's CPU seconds per frame (our update, tessellation and the wgpu/WebGL submission), newest last.
    pub recent_secs: Vec<f32>,
    /// Seconds of our own update per frame (simulation steps + egui layout), newest last.
    pub recent_update_secs: Vec<f32>,
    /// Seconds of simulation steps per frame (part of the update), newest last.
    pub recent_sim_secs: Vec<f32>,
}

impl FrameStats {
    /// Median milliseconds per frame of eframe's whole frame (robust to the odd slow frame).
    pub fn median_ms(&self) -> f32 {
        median_ms(&self.recent_secs)
    }

    /// Median milliseconds per frame of our update alone.
    pub fn median_update_ms(&self) -> f32 {
        median_ms(&self.recent_update_secs)
    }

    /// Median milliseconds per frame of the simulation steps alone.
    pub fn median_sim_ms(&self) -> f32 {
        median_ms(&self.recent_sim_secs)
    }

    /// Forgets the recorded frames (to measure from now on).
    pub fn clear(&mut self) {
        self.recent_secs.clear();
        self.recent_update_secs.clear();
        self.recent_sim_secs.clear();
    }

    /// Adds a frame's update time.
    pub fn push_update(&mut self, secs: f32) {
        push_recent(&mut self.recent_update_secs, secs);
    }
}

fn push_recent(recent: &mut Vec<f32>, secs: f32) {
    recent.push(secs);
    if recent.len() > STATS_FRAMES {
        recent.remove(0);
    }
}

fn median_ms(recent: &[f32]) -> f32 {
    let mut sorted = recent.to_vec();
    sorted.sort_by(f32::total_cmp);
    sorted.get(sorted.len() / 2).map_or(0.0, |secs| secs * 1000.0)
}

/// The app state that is not the simulation itself.
pub struct ArenaApp {
    session: Rc<RefCell<Session>>,
    camera: Camera,
    /// Shared with the page: which overlays are on.
    options: Rc<RefCell<ViewOptions>>,
    /// Plotted series, as `slot · call` titles.
    plotted: BTreeSet<String>,
    /// The robot whose readings the HUD shows and whose values the plot offers, when the student picked one (else
    /// the robot the editor programs).
    focus: Option<String>,
    /// The robot the editor programmed when `focus` was chosen: the choice lasts until the editor moves on.
    focus_chosen_beside: Option<String>,
    /// `scenario/slot` the default plot series were last chosen for.
    defaults_for: String,
    /// Shared with the page: frame CPU times.
    stats: Rc<RefCell<FrameStats>>,
    /// A millisecond clock for [`FrameStats`] (the page's `performance.now`), if any.
    clock_ms: Option<fn() -> f64>,
}

impl ArenaApp {
    /// An app showing `session`.
    pub fn new(
        session: Rc<RefCell<Session>>,
        options: Rc<RefCell<ViewOptions>>,
        stats: Rc<RefCell<FrameStats>>,
    ) -> Self {
        Self {
            session,
            camera: Camera::default(),
            options,
            plotted: BTreeSet::new(),
            focus: None,
            focus_chosen_beside: None,
            defaults_for: String::new(),
            stats,
            clock_ms: None,
        }
    }

    /// Times the simulation steps of each frame with `clock_ms` (milliseconds).
    pub fn with_clock(mut self, clock_ms: fn() -> f64) -> Self {
        self.clock_ms = Some(clock_ms);
        self
    }

    /// The frame times shared with the page.
    pub fn stats(&self) -> &Rc<RefCell<FrameStats>> {
        &self.stats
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
            if ui.add_enabled(last > 0, slider).changed() {
                session.scrub_to(shown);
            }
            ui.label(RichText::new(format!("{:.0} s", total as f64 / 100.0)).monospace());
        });
    }

    /// The focused robot's slot: the one chosen, if it is still in the scenario, else the robot the editor
    /// programs, else the first.
    fn focus_slot(&self, session: &Session) -> String {
        let slots: Vec<&str> = session.scenario().robots.iter().map(|r| r.slot.as_str()).collect();
        let student = session.student_slot().filter(|slot| slots.contains(slot));
        match &self.focus {
            Some(slot)
                if slots.contains(&slot.as_str()) && self.focus_chosen_beside.as_deref() == session.student_slot() =>
            {
                slot.clone()
            }
            _ => student.or_else(|| slots.first().copied()).map_or_else(String::new, ToOwned::to_owned),
        }
    }

    fn plot_ui(&mut self, ui: &mut egui::Ui) {
        let session = self.session.borrow();
        let history = session.history();
        let focus = self.focus_slot(&session);
        // For each scenario and robot, start by plotting its first sensor and first motor.
        let key = format!("{}/{focus}", session.scenario_name());
        if self.defaults_for != key && !history.channels().is_empty() {
            self.defaults_for = key;
            self.plotted.clear();
            let own = history.channels().iter().filter(|c| c.slot == focus);
            let first_sensor = own.clone().find(|c| !c.label.starts_with("motor"));
            let first_motor = own.clone().find(|c| c.label.starts_with("motor"));
            self.plotted.extend(first_sensor.into_iter().chain(first_motor).map(|c| c.title()));
        }
        ui.horizontal_wrapped(|ui| {
            let slots: Vec<String> = session.scenario().robots.iter().map(|r| r.slot.clone()).collect();
            if slots.len() > 1 {
                let mut chosen = focus.clone();
                egui::ComboBox::from_id_salt("focus-robot").selected_text(chosen.as_str()).show_ui(ui, |ui| {
                    for slot in &slots {
                        ui.selectable_value(&mut chosen, slot.clone(), slot.as_str());
                    }
                });
                if chosen != focus {
                    self.focus = Some(chosen);
                    self.focus_chosen_beside = session.student_slot().map(ToOwned::to_owned);
                }
            }
            // A plotted value's button starts with a dot in its line's colour: the key to the plot, so the plot
            // needs no legend over its lines.
            let font = egui::TextStyle::Button.resolve(ui.style());
            for channel in history.channels().iter().filter(|c| c.slot == focus) {
                let title = channel.title();
                let mut on = self.plotted.contains(&title);
                let mut label = egui::text::LayoutJob::default();
                if let Some(i) = self.plotted.iter().position(|t| *t == title) {
                    label.append("● ", 0.0, egui::TextFormat::simple(font.clone(), plot_colour(i)));
                }
                // The placeholder colour is the button's own text colour.
                label.append(&channel.label, 0.0, egui::TextFormat::simple(font.clone(), Color32::PLACEHOLDER));
                if ui.toggle_value(&mut on, label).changed() {
                    if on {
                        self.plotted.insert(title);
                    } else {
                        self.plotted.remove(&title);
                    }
                }
            }
        });
        let shown = session.shown_tick() as f64 / 100.0;
        // At most ~MAX_PLOT_POINTS points per line keep the plot cheap however long the run.
        let step = history.len().div_ceil(MAX_PLOT_POINTS).max(1);
        Plot::new("sensor-plot").height(ui.available_height().max(60.0)).show(ui, |plot| {
            for (i, title) in self.plotted.iter().enumerate() {
                let Some(channel) = history.channel_index(title) else { continue };
                let points: Vec<[f64; 2]> = (0..history.len())
                    .step_by(step)
                    .filter_map(|tick| history.value(tick, channel).map(|v| [history.secs_at(tick), f64::from(v)]))
                    .collect();
                plot.line(Line::new(title.clone(), points).color(plot_colour(i)));
            }
            plot.vline(egui_plot::VLine::new("now", shown).color(Color32::GRAY));
        });
    }

    /// The clock and the focused robot's sensor readings at the tick on screen, as text (colours by name, not
    /// only by hue). Only numbers and code (`light(0) 48`) are drawn in the canvas, so it needs no fonts beyond
    /// Latin; the translated texts (status, score) are the page's DOM.
    fn hud_text(&self) -> String {
        let session = self.session.borrow();
        let world = session.world();
        let shown = session.shown_tick();
        let mut text = format!("{:.2} s", shown as f64 / 100.0);
        if shown != world.tick() {
            text.push_str(&format!(" / {:.2} s", world.sim_secs()));
        }
        let focus = self.focus_slot(&session);
        text.push_str(&format!("\n{focus}:"));
        for (_, call, reading) in session.history().readings_at(shown as usize).filter(|(slot, _, _)| *slot == focus) {
            text.push_str(&format!(" {call} {reading}"));
        }
        text
    }
}

/// The colour of the `i`th plotted line (and of its button's text).
fn plot_colour(i: usize) -> Color32 {
    ROBOT_COLOURS[i % ROBOT_COLOURS.len()]
}

/// Inner margin of the readings box, in points.
const HUD_MARGIN_PX: f32 = 6.0;

/// The readings box's text, laid out to wrap at `wrap_width` (the box's outer width).
fn hud_galley(
    painter: &egui::Painter,
    font: &egui::FontId,
    text: &str,
    wrap_width: f32,
) -> std::sync::Arc<egui::Galley> {
    painter.layout(text.to_owned(), font.clone(), Color32::WHITE, (wrap_width - 2.0 * HUD_MARGIN_PX).max(40.0))
}

/// Draws the readings box where the view put it, wrapped as it was measured.
fn hud_ui(painter: &egui::Painter, font: &egui::FontId, text: &str, spot: HudSpot) {
    let galley = hud_galley(painter, font, text, spot.wrap_width);
    painter.rect_filled(spot.rect, 4.0, Color32::from_black_alpha(170));
    painter.galley(spot.rect.min + egui::Vec2::splat(HUD_MARGIN_PX), galley, Color32::WHITE);
}

impl ArenaApp {
    /// Builds one frame: advances the simulation by the frame's time, then lays out the
    /// timeline, plot, view and HUD. `cpu_secs` is the previous frame's CPU time, if known.
    pub fn frame(&mut self, ui: &mut egui::Ui, cpu_secs: Option<f32>) {
        if let Some(cpu_secs) = cpu_secs {
            push_recent(&mut self.stats.borrow_mut().recent_secs, cpu_secs);
        }
        let dt = ui.input(|i| f64::from(i.stable_dt));
        let started = self.clock_ms.map(|now| now());
        self.advance(dt);
        if let (Some(now), Some(started)) = (self.clock_ms, started) {
            push_recent(&mut self.stats.borrow_mut().recent_sim_secs, ((now() - started) / 1000.0) as f32);
        }
        egui::Panel::bottom("timeline-and-plot").resizable(true).default_size(190.0).show(ui, |ui| {
            self.timeline_ui(ui);
            ui.separator();
            self.plot_ui(ui);
        });
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
            let options = *self.options.borrow();
            let text = self.hud_text();
            let (painter, font) = (ui.painter().clone(), egui::TextStyle::Monospace.resolve(ui.style()));
            // The box as wide as its longest line (up to the width offered), as tall as its wrapped text.
            let hud_size =
                |width: f32| hud_galley(&painter, &font, &text, width).size() + egui::Vec2::splat(2.0 * HUD_MARGIN_PX);
            let spot = simulator_ui(ui, &self.session.borrow(), &mut self.camera, options, &hud_size);
            hud_ui(&painter, &font, &text, spot);
        });
        if self.session.borrow().is_playing() {
            ui.ctx().request_repaint();
        }
    }
}
