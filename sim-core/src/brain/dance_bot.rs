//! `bot:dancer`, the demo routine of the `dance-stage` scenario: a 32-beat
//! phrase of steps, spins and arcs, each started on the beat with a new LED
//! colour, repeated until the music ends; when the distance sensor sees
//! something close ahead it turns away first (a reaction to a sensor, which
//! the rules reward). (`examples/dance/solo.py` is a routine like it in Python.)

use super::builtin_bots::Controller;
use crate::api::{ApiError, RobotApi};

/// One step: motor powers, LED colour, beats.
const PHRASE: &[(f64, f64, &str, f64)] = &[
    (40.0, 40.0, "green", 2.0),
    (-40.0, -40.0, "blue", 2.0),
    (-50.0, 50.0, "red", 2.0),
    (50.0, -50.0, "yellow", 2.0),
    (20.0, 50.0, "purple", 4.0),
    (50.0, 20.0, "cyan", 4.0),
    (50.0, 20.0, "purple", 4.0),
    (20.0, 50.0, "cyan", 4.0),
    (-40.0, 40.0, "white", 1.0),
    (40.0, -40.0, "white", 1.0),
    (-40.0, 40.0, "white", 1.0),
    (40.0, -40.0, "white", 1.0),
    (0.0, 0.0, "red", 2.0),
];

pub(super) struct Dancer {
    step: usize,
}

impl Dancer {
    pub(super) fn new() -> Self {
        Self { step: 0 }
    }
}

impl Controller for Dancer {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        if self.step == 0 {
            api.wait_until_beat(1.0)?;
        }
        if api.distance(0)? < 35.0 {
            // Something close ahead: turn away for a beat, then carry on with the phrase on the next beat.
            api.led("orange")?;
            api.motors(-50.0, 50.0)?;
            api.wait_beats(1.0)?;
            let next = api.beat().floor() + 1.0;
            api.wait_until_beat(next)?;
        }
        let (left, right, led, beats) = PHRASE[self.step % PHRASE.len()];
        self.step += 1;
        api.led(led)?;
        api.motors(left, right)?;
        let start = api.beat().round();
        api.wait_until_beat(start + beats)
    }
}
