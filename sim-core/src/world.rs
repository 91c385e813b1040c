//! The world: builds a scenario, steps it one fixed tick at a time and reports the outcome.
//!
//! One tick: every robot's brain runs until its clock reaches the end of the
//! tick (its API calls read sensors from the current state and set motor
//! targets) → motors and kickers act → rapier steps → scorers observe → the
//! recorder stores a frame.

use std::collections::BTreeMap;

use crate::api::{BallInfo, RobotApi};
use crate::brain::{Brain, BrainStatus, IdleBrain, Program, PythonBrain, PythonLimits, builtin_bot};
use crate::builtin;
use crate::data::DataError;
use crate::data::scenario::{KitRef, Scenario};
use crate::drive::{DriveTrain, traction_dv_m_per_s};
use crate::events::{ConsoleLine, Event, EventKind, ProgramError};
use crate::floor::FloorMap;
use crate::geometry::{CM_PER_M, Vec2, compass_heading_deg, round1};
use crate::hash::StateHasher;
use crate::incline;
use crate::judge::Pitch;
use crate::noise::NoiseSource;
use crate::outcome::{Outcome, RobotSummary};
use crate::physics::{BodyPose, Physics, SimParams};
use crate::replay::FrameRecorder;
use crate::robot::Robot;
use crate::scoring::Scorer;

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A kit name or kit is wrong.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A program was given for a slot the scenario does not have.
    #[error("scenario '{scenario}' has no robot slot '{slot}' (its slots: {known})")]
    UnknownSlot {
        /// Scenario name.
        scenario: String,
        /// The slot asked for.
        slot: String,
        /// Slots that exist.
        known: String,
    },
    /// A soccer robot's kit fails the rule set's inspection (size, weight).
    #[error("{slot} fails the inspection before kick-off: {message}")]
    Inspection {
        /// The slot.
        slot: String,
        /// What is wrong, with the limit.
        message: String,
    },
    /// A driven robot's inputs are out of range or order (an edited replay).
    #[error("{slot}'s remote-control inputs: {message}")]
    BadRemoteInputs {
        /// The slot.
        slot: String,
        /// What is wrong, naming the input.
        message: String,
    },
    /// `bot:NAME` with an unknown name.
    #[error("there is no built-in bot called '{name}' (built-in bots: {known})")]
    UnknownBot {
        /// The unknown name.
        name: String,
        /// Names that exist.
        known: String,
    },
}

/// State of a robot's program, for summaries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProgramState {
    None,
    Running,
    Finished,
    Failed,
}

impl ProgramState {
    /// The name summaries use: `none`, `running`, `finished` or `error`.
    fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Running => "running",
            Self::Finished => "finished",
            Self::Failed => "error",
        }
    }
}

/// A running simulation.
pub struct World {
    params: SimParams,
    scenario: Scenario,
    programs: BTreeMap<String, Program>,
    physics: Physics,
    floor: FloorMap,
    robots: Vec<Robot>,
    brains: Vec<Box<dyn Brain>>,
    program_states: Vec<ProgramState>,
    balls: Vec<BallInfo>,
    /// Performers and boxes on a stage.
    props: crate::props::StageProps,
    /// The evacuation points of a Rescue Line course with a zone.
    evacuation: Vec<crate::rescue::zone::EvacuationTriangle>,
    /// The music robots hear beats from (a 120 bpm metronome when the scenario has none).
    song: crate::data::music::Song,
    scorer: Scorer,
    tick: u64,
    total_ticks: u64,
    events: Vec<Event>,
    console: Vec<ConsoleLine>,
    errors: Vec<ProgramError>,
    recorder: FrameRecorder,
}

impl World {
    /// Builds the world for `scenario` with `programs` by slot. Slots without a
    /// program use the scenario's `default_program`, or stand still.
    pub fn new(scenario: Scenario, programs: BTreeMap<String, Program>) -> Result<Self, WorldError> {
        Self::with_limits(scenario, programs, PythonLimits::default())
    }

    /// Like [`World::new`] with explicit Python limits.
    pub fn with_limits(
        scenario: Scenario,
        mut programs: BTreeMap<String, Program>,
        limits: PythonLimits,
    ) -> Result<Self, WorldError> {
        let params = SimParams::STANDARD;
        let known_slots = || scenario.robots.iter().map(|r| r.slot.as_str()).collect::<Vec<_>>().join(", ");
        if let Some(slot) = programs.keys().find(|slot| !scenario.robots.iter().any(|r| &r.slot == *slot)) {
            return Err(WorldError::UnknownSlot {
                scenario: scenario.name.clone(),
                slot: slot.clone(),
                known: known_slots(),
            });
        }
        // Optional robots (a dance stage's extra places) take part only when given a program.
        let mut scenario = scenario;
        scenario.robots.retain(|r| !r.optional || programs.contains_key(&r.slot));
        for placement in &scenario.robots {
            if !programs.contains_key(&placement.slot)
                && let Some(default) = placement.default_program.as_deref().and_then(Program::from_default)
            {
                programs.insert(placement.slot.clone(), default);
            }
        }

        let song = scenario.song();
        let mut evacuation = Vec::new();
        if let Some(course) = scenario.arena.rescue.as_deref() {
            // Victims start where the seed puts them, unless the scenario places balls itself.
            if scenario.balls.is_empty() {
                scenario.balls = crate::rescue::zone::victim_placements(course, scenario.seed);
            }
            evacuation = crate::rescue::zone::evacuation_points(course);
        }
        let mut physics = Physics::new(params);
        physics.add_walls(&scenario.arena);
        let mut robots = Vec::new();
        let mut brains: Vec<Box<dyn Brain>> = Vec::new();
        let mut program_states = Vec::new();
        for (index, placement) in scenario.robots.iter().enumerate() {
            let index = u32::try_from(index).unwrap_or(u32::MAX);
            let kit = match &placement.kit {
                KitRef::Named(name) => builtin::kit(name).map_err(|err| match err {
                    DataError::UnknownName { what, name, known, .. } => DataError::UnknownName {
                        file: format!("scenario '{}'", scenario.name),
                        path: format!("robots[{index}].kit"),
                        what,
                        name,
                        known,
                    },
                    other => other,
                })?,
                KitRef::Inline(kit) => (**kit).clone(),
            };
            // A costume's weight is the only thing about it the physics feels.
            let mut kit = kit;
            kit.mass_g += placement.costume.as_ref().map_or(0.0, |c| c.mass_g);
            if let crate::data::scenario::Scoring::Soccer { rules, .. } = &scenario.scoring
                && let Some(message) = crate::soccer::RuleParams::of(*rules).inspect(&kit)
            {
                return Err(WorldError::Inspection { slot: placement.slot.clone(), message });
            }
            let pose = BodyPose {
                position_cm: Vec2::new(placement.x_cm, placement.y_cm),
                angle_rad: (placement.heading_deg + 90.0).to_radians(),
            };
            let body = physics.add_robot(&kit, pose);
            let (brain, state): (Box<dyn Brain>, _) = match programs.get(&placement.slot) {
                None => (Box::new(IdleBrain), ProgramState::None),
                Some(Program::Python { file_name, source }) => (
                    Box::new(PythonBrain::new(file_name, source, scenario.seed, index, limits.clone())),
                    ProgramState::Running,
                ),
                Some(Program::Builtin { name }) => {
                    let brain = builtin_bot(name, &placement.slot).ok_or_else(|| WorldError::UnknownBot {
                        name: name.clone(),
                        known: crate::brain::BUILTIN_BOTS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
                    })?;
                    (brain, ProgramState::Running)
                }
                Some(Program::Remote { inputs }) => {
                    crate::brain::remote::check_inputs(inputs)
                        .map_err(|message| WorldError::BadRemoteInputs { slot: placement.slot.clone(), message })?;
                    (Box::new(crate::brain::remote::RemoteBrain::new(inputs.clone())), ProgramState::Running)
                }
            };
            robots.push(Robot {
                slot: placement.slot.clone(),
                index,
                drive: DriveTrain::new(&kit),
                kit,
                body,
                clock_us: 0,
                noise: NoiseSource::new(scenario.seed, index),
                led: None,
                kick_requested: false,
                grip_request: None,
                holding: None,
                last_kick_us: None,
                distance_travelled_cm: 0.0,
                api_calls: 0,
                last_sensor_read_us: None,
                halted: false,
                compass_zero_deg: 0.0,
                touching_wall: false,
                wall_hits: 0,
                radio_sent: None,
                radio_inbox: None,
                frozen_sensors: placement.frozen_sensors.clone(),
            });
            brains.push(brain);
            program_states.push(state);
        }
        let balls = scenario
            .balls
            .iter()
            .map(|ball| BallInfo { body: physics.add_ball(ball), diameter_cm: ball.diameter_cm, kind: ball.kind })
            .collect();
        let props = crate::props::StageProps::new(&scenario.props, &song, &mut physics);
        physics.prepare();
        let total_ticks = (f64::from(scenario.duration_secs) * 1e6 / params.tick_us as f64).round() as u64;
        let scorer = Scorer::new(&scenario, params.tick_us);
        let floor = FloorMap::new(scenario.arena.floor.clone());
        let mut world = Self {
            params,
            recorder: FrameRecorder::new(robots.len() + scenario.balls.len() + props.len()),
            scenario,
            programs,
            physics,
            floor,
            robots,
            brains,
            program_states,
            balls,
            props,
            evacuation,
            song,
            scorer,
            tick: 0,
            total_ticks,
            events: Vec::new(),
            console: Vec::new(),
            errors: Vec::new(),
        };
        world.judge(true);
        world.record_frame();
        Ok(world)
    }

    /// Runs the challenge's judge (soccer referee, Rescue Line scorer) on the pitch: `start` before the first
    /// tick, else after a physics step.
    fn judge(&mut self, start: bool) {
        if !matches!(self.scorer, Scorer::Soccer(_) | Scorer::Rescue(_) | Scorer::Sumo(_) | Scorer::Dance(_)) {
            return;
        }
        let crashed: Vec<bool> = self.program_states.iter().map(|s| *s == ProgramState::Failed).collect();
        let mut pitch = Pitch {
            physics: &mut self.physics,
            robots: &mut self.robots,
            balls: &self.balls,
            events: &mut self.events,
            tick: self.tick,
            total_ticks: self.total_ticks,
            tick_secs: self.params.tick_us as f64 / 1e6,
            tick_us: self.params.tick_us,
            crashed: &crashed,
            half_arena_cm: [self.scenario.arena.width_cm / 2.0, self.scenario.arena.height_cm / 2.0],
        };
        match &mut self.scorer {
            Scorer::Soccer(referee) if start => referee.start(&mut pitch),
            Scorer::Soccer(referee) => referee.judge(&mut pitch),
            Scorer::Rescue(judge) if !start => judge.judge(&mut pitch),
            Scorer::Sumo(judge) if !start => judge.judge(&mut pitch),
            Scorer::Dance(judge) if !start => judge.judge(&mut pitch),
            _ => {}
        }
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// A driver's hold for the robot in `slot` from the next tick on (remote control): kept in the robot's
    /// [`Program::Remote`], so the replay drives it the same way. Nothing is stored when the hold is what it was.
    /// Refused for a slot that is not driven by hand, or once a robot has [`MAX_REMOTE_INPUTS`] inputs.
    ///
    /// [`MAX_REMOTE_INPUTS`]: crate::brain::remote::MAX_REMOTE_INPUTS
    pub fn remote_input(&mut self, slot: &str, hold: crate::brain::remote::RemoteInput) -> Result<(), String> {
        let Some(Program::Remote { inputs }) = self.programs.get_mut(slot) else {
            return Err(format!("{slot} is not driven by remote control in this run"));
        };
        let input = crate::brain::remote::RemoteInput { at_us: self.tick * self.params.tick_us, ..hold };
        let held = inputs.last().map_or(crate::brain::remote::RemoteInput::default(), |last| *last);
        if input.same_hold(&held) {
            return Ok(());
        }
        crate::brain::remote::check_input(inputs.len(), &input, inputs.last())?;
        if inputs.len() >= crate::brain::remote::MAX_REMOTE_INPUTS {
            return Err(format!(
                "{slot} has had {} remote-control changes in this run, the most one run keeps: press Reset to drive again",
                inputs.len()
            ));
        }
        let Some(index) = self.robots.iter().position(|r| r.slot == slot) else {
            return Err(format!("{slot} is not in this run"));
        };
        inputs.push(input);
        if !self.brains[index].accept_remote(input) {
            return Err(format!("{slot} is not driven by remote control in this run"));
        }
        Ok(())
    }

    /// The programs by slot (including defaults filled in from the scenario).
    pub fn programs(&self) -> &BTreeMap<String, Program> {
        &self.programs
    }

    /// Ticks run so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Ticks in the whole run.
    pub fn total_ticks(&self) -> u64 {
        self.total_ticks
    }

    /// Whether the run has reached its duration (or a referee ended the match).
    pub fn is_finished(&self) -> bool {
        self.tick >= self.total_ticks
            || match &self.scorer {
                Scorer::Soccer(referee) => referee.has_ended(),
                Scorer::Rescue(judge) => judge.has_ended(),
                Scorer::Dance(judge) => judge.has_ended(),
                _ => false,
            }
    }

    /// Simulated seconds so far.
    pub fn sim_secs(&self) -> f64 {
        self.tick as f64 * self.params.tick_us as f64 / 1e6
    }

    /// Runs one tick (does nothing once the run is finished).
    pub fn step(&mut self) {
        if self.is_finished() {
            return;
        }
        let tick_end_us = (self.tick + 1) * self.params.tick_us;
        self.run_brains(tick_end_us);
        crate::radio::deliver(&mut self.robots);
        self.actuate();
        self.props.walk(&mut self.physics, tick_end_us as f64 / 1e6, self.params.dt_secs());
        self.roll_balls_off_wedges();
        self.physics.step();
        self.count_wall_hits();
        self.carry_held_balls();
        self.tick += 1;
        self.observe();
        self.record_frame();
    }

    /// A soccer field's wedges at the foot of the walls roll a ball that rests against a wall back into play.
    fn roll_balls_off_wedges(&mut self) {
        let Some(marks) = &self.scenario.arena.soccer else { return };
        if marks.wall_wedge_cm.is_none() {
            return;
        }
        let half = [self.scenario.arena.width_cm / 2.0, self.scenario.arena.height_cm / 2.0];
        let dt = self.params.dt_secs();
        for ball in &self.balls {
            let at = self.physics.pose(ball.body).position_cm;
            let [ax, ay] = marks.wedge_push(half, [at.x, at.y]);
            if ax != 0.0 || ay != 0.0 {
                let (velocity, _) = self.physics.velocity(ball.body);
                self.physics.set_velocity(ball.body, velocity + Vec2::new(ax * dt, ay * dt));
            }
        }
    }

    /// Runs all remaining ticks.
    pub fn run_to_end(&mut self) {
        while !self.is_finished() {
            self.step();
        }
    }

    fn run_brains(&mut self, tick_end_us: u64) {
        for i in 0..self.robots.len() {
            if self.robots[i].halted {
                continue;
            }
            let mut api = RobotApi {
                robot: &mut self.robots[i],
                physics: &self.physics,
                floor: &self.floor,
                balls: &self.balls,
                soccer: self.scenario.arena.soccer.as_ref(),
                inclines: &self.scenario.arena.inclines,
                evacuation: &self.evacuation,
                song: &self.song,
                noise: &self.scenario.sensor_noise,
                events: &mut self.events,
                console: &mut self.console,
            };
            let result = self.brains[i].run_until(&mut api, tick_end_us);
            let robot = &mut self.robots[i];
            let t_secs = robot.clock_us.min(tick_end_us) as f64 / 1e6;
            match result {
                Ok(BrainStatus::Running) => {}
                Ok(BrainStatus::Finished) => {
                    robot.halted = true;
                    robot.drive.stop();
                    if self.program_states[i] == ProgramState::Running {
                        self.program_states[i] = ProgramState::Finished;
                        self.events
                            .push(Event { t_secs, kind: EventKind::ProgramFinished { slot: robot.slot.clone() } });
                    }
                }
                Err(failure) => {
                    robot.halted = true;
                    robot.drive.stop();
                    self.program_states[i] = ProgramState::Failed;
                    self.events.push(Event {
                        t_secs,
                        kind: EventKind::ProgramError {
                            slot: robot.slot.clone(),
                            line: failure.line,
                            message: failure.message.clone(),
                        },
                    });
                    self.errors.push(ProgramError {
                        slot: robot.slot.clone(),
                        t_secs,
                        line: failure.line,
                        code: failure.code,
                        message: failure.message,
                        detail: failure.detail,
                    });
                }
            }
        }
    }

    /// Motors push the bodies toward the wheels' velocity within the tyres' grip; kickers fire.
    fn actuate(&mut self) {
        let dt = self.params.dt_secs();
        for robot in &mut self.robots {
            let (local_cm_per_s, omega_target) = robot.drive.update(dt);
            let pose = self.physics.pose(robot.body);
            let mut target = local_cm_per_s.rotated(pose.angle_rad) * (1.0 / CM_PER_M);
            let mut grip = traction_dv_m_per_s(robot.kit.traction, dt);
            let mut pull = Vec2::default();
            if let Some(slope) = incline::slope_at(&self.scenario.arena.inclines, pose.position_cm) {
                target = match robot.kit.drive.motor().stall_push_n {
                    Some(push) => {
                        let weight_n = robot.kit.mass_g / 1000.0 * crate::drive::GRAVITY_M_PER_S2;
                        let free_speed = robot.drive.max_speed_cm_per_s() / CM_PER_M;
                        incline::dc_motor_velocity(
                            target,
                            &slope,
                            incline::DcMotors { free_speed, load: weight_n / push },
                        )
                    }
                    None => incline::loaded_velocity(target, &slope),
                };
                grip *= incline::grip_share(&slope);
                pull = incline::gravity_dv_m_per_s(&slope, dt);
            }
            let radius_m = robot.kit.body.enclosing_diameter_cm() / 2.0 / CM_PER_M;
            if let Some(body) = self.physics.world.bodies.get_mut(robot.body) {
                let v = body.linvel() + rapier2d::prelude::Vector::new(pull.x, pull.y);
                let dv = Vec2::new(target.x - v.x, target.y - v.y);
                let len = dv.length();
                let dv = if len > grip { dv * (grip / len) } else { dv };
                body.set_linvel(rapier2d::prelude::Vector::new(v.x + dv.x, v.y + dv.y), true);
                let w = body.angvel();
                let max_dw = grip / radius_m.max(0.01) * 2.0;
                body.set_angvel(w + (omega_target - w).clamp(-max_dw, max_dw), true);
            }
            if let Some(request) = robot.grip_request.take() {
                use_gripper(&mut self.physics, robot, pose, &self.balls, request);
            }
            if std::mem::take(&mut robot.kick_requested) {
                let hit_ball = kick(&mut self.physics, robot, pose, &self.balls);
                self.events.push(Event {
                    t_secs: self.tick as f64 * self.params.tick_us as f64 / 1e6,
                    kind: EventKind::Kick { slot: robot.slot.clone(), hit_ball },
                });
            }
        }
    }

    /// Counts each robot's new touches of walls and blocks (for lesson checks such as "no bumping into walls").
    fn count_wall_hits(&mut self) {
        for robot in &mut self.robots {
            let touching = self.physics.touches_fixed(robot.body);
            if touching && !robot.touching_wall {
                robot.wall_hits += 1;
            }
            robot.touching_wall = touching;
        }
    }

    /// A ball in a gripper goes where the robot goes, just in front of it (out of play: nothing else touches it).
    fn carry_held_balls(&mut self) {
        for robot in &self.robots {
            let Some(ball) = robot.holding.and_then(|i| self.balls.get(i)) else { continue };
            let pose = self.physics.pose(robot.body);
            let ahead = robot.kit.body.front_cm() + ball.diameter_cm / 2.0;
            let position_cm = pose.to_world(Vec2::new(ahead, 0.0));
            self.physics.place(ball.body, BodyPose { position_cm, angle_rad: 0.0 });
        }
    }

    fn observe(&mut self) {
        let t_secs = self.sim_secs();
        for (index, robot) in self.robots.iter_mut().enumerate() {
            let position = self.physics.pose(robot.body).position_cm;
            let (velocity, _) = self.physics.velocity(robot.body);
            // A robot waiting off the field (soccer) keeps its wheels turning but goes nowhere.
            if self.physics.is_in_play(robot.body) {
                robot.distance_travelled_cm += f64::from(velocity.length() * self.params.dt_secs());
            }
            self.scorer.observe(robot, index, position, &self.floor, t_secs, &mut self.events);
        }
        self.judge(false);
    }

    fn record_frame(&mut self) {
        let poses: Vec<BodyPose> = self
            .robots
            .iter()
            .map(|r| r.body)
            .chain(self.balls.iter().map(|b| b.body))
            .chain(self.props.bodies())
            .map(|body| self.physics.pose(body))
            .collect();
        self.recorder.push(&poses);
    }

    /// Digest of the world: tick, every body's pose and velocity, motor state, clocks and event count.
    pub fn state_hash(&self) -> String {
        let mut h = StateHasher::new();
        h.u64(self.tick);
        for robot in &self.robots {
            self.hash_body(&mut h, robot.body);
            for speed in robot.drive.speeds_cm_per_s() {
                h.f32(*speed);
            }
            for i in 0..robot.drive.wheel_count() {
                h.f64(robot.drive.encoder_deg(i).unwrap_or_default());
            }
            h.u64(robot.clock_us);
            h.bytes(robot.led.as_deref().unwrap_or("").as_bytes());
            // Only a robot with an unread message adds to the digest, so runs without the radio keep their hashes.
            if let Some(message) = &robot.radio_inbox {
                h.bytes(&message.hash_bytes());
            }
        }
        for ball in &self.balls {
            self.hash_body(&mut h, ball.body);
        }
        for body in self.props.bodies() {
            self.hash_body(&mut h, body);
        }
        h.u64(self.events.len() as u64);
        h.u64(self.console.len() as u64);
        h.finish()
    }

    fn hash_body(&self, h: &mut StateHasher, handle: rapier2d::prelude::RigidBodyHandle) {
        if let Some(body) = self.physics.world.bodies.get(handle) {
            let t = body.translation();
            let r = body.rotation();
            let v = body.linvel();
            for value in [t.x, t.y, r.cos(), r.sin(), v.x, v.y, body.angvel()] {
                h.f32(value);
            }
        }
    }

    /// What a viewer needs to draw robot `index` and its sensors now (exact readings, no noise,
    /// no robot time used: looking does not change the run).
    pub fn robot_view(&self, index: usize) -> Option<crate::telemetry::RobotView> {
        let robot = self.robots.get(index)?;
        let pose = self.physics.pose(robot.body);
        let mut probe = robot.clone();
        let sensors = self.quiet_api(&mut probe, |api| crate::telemetry::read_all(api, &robot.kit.sensors, pose));
        Some(crate::telemetry::RobotView {
            slot: robot.slot.clone(),
            kit: robot.kit.clone(),
            position_cm: pose.position_cm,
            angle_rad: pose.angle_rad,
            led: robot.led.clone(),
            motor_speeds_cm_per_s: robot.drive.speeds_cm_per_s().to_vec(),
            sensors,
            program: self.program_states[index].as_str(),
            in_play: self.physics.is_in_play(robot.body),
            costume: self.scenario.robots.get(index).and_then(|r| r.costume.clone()),
        })
    }

    /// Runs `read` with an API over `robot` that sees the world without sensor noise and writes into throwaway
    /// logs: what viewers and tests use, leaving the run itself untouched.
    fn quiet_api<R>(&self, robot: &mut Robot, read: impl FnOnce(&mut RobotApi<'_>) -> R) -> R {
        let quiet = crate::data::scenario::SensorNoise::default();
        let (mut events, mut console) = (Vec::new(), Vec::new());
        let mut api = RobotApi {
            robot,
            physics: &self.physics,
            floor: &self.floor,
            balls: &self.balls,
            soccer: self.scenario.arena.soccer.as_ref(),
            inclines: &self.scenario.arena.inclines,
            evacuation: &self.evacuation,
            song: &self.song,
            noise: &quiet,
            events: &mut events,
            console: &mut console,
        };
        read(&mut api)
    }

    /// The score so far (what [`World::outcome`] reports, without copying the logs).
    pub fn score(&self) -> serde_json::Value {
        self.scorer.score(&self.robots, self.tick)
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Ball centres in cm and diameters.
    pub fn ball_views(&self) -> Vec<(Vec2, f32)> {
        self.balls.iter().map(|b| (self.physics.pose(b.body).position_cm, b.diameter_cm)).collect()
    }

    /// What each ball is (an IR or orange soccer ball, a live or dead victim), in [`World::ball_views`] order.
    pub fn ball_kinds(&self) -> Vec<crate::data::scenario::BallKind> {
        self.balls.iter().map(|b| b.kind).collect()
    }

    /// Program errors so far.
    pub fn errors(&self) -> &[ProgramError] {
        &self.errors
    }

    /// Robot API calls made so far by all robots together.
    pub fn api_calls(&self) -> u64 {
        self.robots.iter().map(|r| r.api_calls).sum()
    }

    /// Events so far.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Console lines so far.
    pub fn console(&self) -> &[ConsoleLine] {
        &self.console
    }

    /// The recorded frames so far.
    pub fn recorder(&self) -> &FrameRecorder {
        &self.recorder
    }

    /// The outcome so far (complete once [`World::is_finished`]).
    pub fn outcome(&self) -> Outcome {
        let robots = self
            .robots
            .iter()
            .zip(&self.program_states)
            .map(|(robot, state)| {
                let pose = self.physics.pose(robot.body);
                RobotSummary {
                    slot: robot.slot.clone(),
                    kit: robot.kit.name.clone(),
                    x_cm: round1(pose.position_cm.x),
                    y_cm: round1(pose.position_cm.y),
                    heading_deg: round1(compass_heading_deg(pose.angle_rad)),
                    distance_travelled_cm: round1(robot.distance_travelled_cm as f32),
                    program: state.as_str().to_owned(),
                    on_field: self.physics.is_in_play(robot.body),
                    wall_hits: robot.wall_hits,
                }
            })
            .collect();
        Outcome {
            scenario: self.scenario.name.clone(),
            seed: self.scenario.seed,
            sim_secs: self.sim_secs(),
            ticks: self.tick,
            state_hash: self.state_hash(),
            score: self.scorer.score(&self.robots, self.tick),
            events: self.events.clone(),
            robots,
            console: self.console.clone(),
            errors: self.errors.clone(),
        }
    }
}

/// Carries out a gripper command: catch ball `Some(i)` (it leaves play while held) or let go (`None`: the ball
/// drops just in front of the robot, at rest).
fn use_gripper(physics: &mut Physics, robot: &mut Robot, pose: BodyPose, balls: &[BallInfo], request: Option<usize>) {
    match request {
        Some(i) if robot.holding.is_none() => {
            if let Some(ball) = balls.get(i).filter(|b| physics.is_in_play(b.body)) {
                physics.set_in_play(ball.body, false);
                robot.holding = Some(i);
            }
        }
        Some(_) => {}
        None => {
            let Some(ball) = robot.holding.take().and_then(|i| balls.get(i)) else { return };
            let ahead = robot.kit.body.front_cm() + ball.diameter_cm / 2.0 + 0.5;
            physics.place(ball.body, BodyPose { position_cm: pose.to_world(Vec2::new(ahead, 0.0)), angle_rad: 0.0 });
            physics.set_in_play(ball.body, true);
        }
    }
}

/// Fires `robot`'s kicker at the balls in reach; returns whether one was hit.
fn kick(physics: &mut Physics, robot: &Robot, pose: BodyPose, balls: &[BallInfo]) -> bool {
    let Some(kicker) = &robot.kit.kicker else {
        return false;
    };
    let front_cm = robot.kit.body.front_cm();
    // The kicker pushes the ball at its speed relative to the robot, so a robot driving forward kicks harder.
    let (robot_velocity_cm, _) = physics.velocity(robot.body);
    let mut hit = false;
    for ball in balls {
        let centre = physics.pose(ball.body).position_cm;
        let local = pose.to_local(centre);
        let radius = ball.diameter_cm / 2.0;
        let in_reach =
            local.x > 0.0 && local.x - radius - front_cm <= kicker.reach_cm && local.y.abs() <= radius.max(4.0);
        if in_reach {
            physics.set_velocity(
                ball.body,
                Vec2::from_angle(pose.angle_rad) * kicker.ball_speed_cm_per_s + robot_velocity_cm,
            );
            hit = true;
        }
    }
    hit
}

#[cfg(test)]
impl World {
    /// Puts robot `index` at `(x, y)` facing `heading_deg` (compass degrees), at rest.
    pub(crate) fn place_robot_for_test(&mut self, index: usize, x: f32, y: f32, heading_deg: f32) {
        let pose = BodyPose { position_cm: Vec2::new(x, y), angle_rad: (heading_deg + 90.0).to_radians() };
        self.physics.place(self.robots[index].body, pose);
    }

    /// Asks robot `index`'s kicker to fire on the next step.
    pub(crate) fn request_kick_for_test(&mut self, index: usize) {
        self.robots[index].kick_requested = true;
    }

    /// How far robot `index`'s front is from its centre, in cm.
    pub(crate) fn robot_front_cm_for_test(&self, index: usize) -> f32 {
        self.robots[index].kit.body.front_cm()
    }

    /// Puts the first ball at `(x, y)`, at rest.
    pub(crate) fn place_ball_for_test(&mut self, x: f32, y: f32) {
        let pose = BodyPose { position_cm: Vec2::new(x, y), angle_rad: 0.0 };
        self.physics.place(self.balls[0].body, pose);
    }

    /// Sets the first ball's velocity, in cm/s.
    pub(crate) fn push_ball_for_test(&mut self, vx: f32, vy: f32) {
        self.physics.set_velocity(self.balls[0].body, Vec2::new(vx, vy));
    }

    /// Whether robot `index` is on the field.
    pub(crate) fn robot_in_play_for_test(&self, index: usize) -> bool {
        self.physics.is_in_play(self.robots[index].body)
    }

    /// Robot `index`'s centre in cm.
    pub(crate) fn robot_position_for_test(&self, index: usize) -> Vec2 {
        self.physics.pose(self.robots[index].body).position_cm
    }

    /// The first ball's centre in cm.
    pub(crate) fn ball_position_for_test(&self) -> Vec2 {
        self.physics.pose(self.balls[0].body).position_cm
    }

    /// The soccer referee, if the scenario has one.
    pub(crate) fn referee_for_test(&mut self) -> Option<&mut crate::soccer::Referee> {
        match &mut self.scorer {
            Scorer::Soccer(referee) => Some(referee),
            _ => None,
        }
    }

    /// Robot `index`'s compass reading now.
    pub(crate) fn heading_for_test(&self, index: usize) -> f64 {
        let mut probe = self.robots[index].clone();
        self.quiet_api(&mut probe, |api| api.heading().unwrap_or(f64::NAN))
    }
}
