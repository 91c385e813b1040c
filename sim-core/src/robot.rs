//! A robot during a run: its kit, body handle, motors, clock and outputs.

use rapier2d::prelude::RigidBodyHandle;

use crate::data::kit::RobotKit;
use crate::drive::DriveTrain;
use crate::noise::NoiseSource;

/// Everything the simulator tracks about one robot (its brain lives beside it in the world).
#[derive(Clone)]
pub struct Robot {
    /// Program slot, e.g. `robot`.
    pub slot: String,
    /// Position of the robot in the scenario's list (also its noise stream).
    pub index: u32,
    /// The kit it is built from.
    pub kit: RobotKit,
    /// Its rapier body.
    pub body: RigidBodyHandle,
    /// Motors and wheels.
    pub drive: DriveTrain,
    /// The robot's own clock in µs: how far its program has got.
    pub clock_us: u64,
    /// Sensor noise stream.
    pub noise: NoiseSource,
    /// LED colour, `None` when off.
    pub led: Option<String>,
    /// A kick asked for since the last physics step.
    pub kick_requested: bool,
    /// Robot time of the last kick, in µs.
    pub last_kick_us: Option<u64>,
    /// What the gripper was told since the last physics step: catch ball number `n`, or let go (`None`).
    pub grip_request: Option<Option<usize>>,
    /// The ball (index) the gripper holds.
    pub holding: Option<usize>,
    /// Path length so far, in cm.
    pub distance_travelled_cm: f64,
    /// Robot time (µs) when the program last read a distance sensor or bumper: Dance counts a new move made just
    /// after, off the beat, as a reaction to what the robot sensed.
    pub last_sensor_read_us: Option<u64>,
    /// Robot API calls made so far (for benchmarks and statistics).
    pub api_calls: u64,
    /// Whether the program has stopped (finished or failed); a stopped robot's motors are off.
    pub halted: bool,
    /// The field heading (compass degrees) that `heading()` reads as 0: north unless a referee calibrates it
    /// (soccer robots read 0 when facing the goal they attack).
    pub compass_zero_deg: f32,
    /// Whether the body touched a wall or block at the last physics step.
    pub touching_wall: bool,
    /// How many times it has bumped into a wall or block (each new touch counts once).
    pub wall_hits: u32,
    /// The newest message `send()` gave during this tick: it goes out at the end of the tick.
    pub radio_sent: Option<crate::radio::RadioMessage>,
    /// The newest message from a team-mate not yet read by `receive()`.
    pub radio_inbox: Option<crate::radio::RadioMessage>,
    /// Sensors frozen for this run (the scenario's what-if).
    pub frozen_sensors: Vec<crate::data::scenario::FrozenSensor>,
}

impl Robot {
    /// Index of the `i`-th sensor of the kind `matches` accepts, in kit order.
    pub fn sensor_index(&self, i: usize, matches: impl Fn(&crate::data::kit::SensorKind) -> bool) -> Option<usize> {
        self.kit.sensors.iter().enumerate().filter(|(_, s)| matches(&s.kind)).nth(i).map(|(index, _)| index)
    }

    /// How many sensors of the kind `matches` accepts the kit has.
    pub fn sensor_count(&self, matches: impl Fn(&crate::data::kit::SensorKind) -> bool) -> usize {
        self.kit.sensors.iter().filter(|s| matches(&s.kind)).count()
    }
}
