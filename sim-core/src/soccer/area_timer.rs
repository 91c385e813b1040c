//! The Soccer Simulation league's penalty-area timer (rcj-soccersim's `referee/penalty_area_checker.py`), one per
//! robot: judged on the robot's centre, it starts when the robot enters a penalty area; a robot that leaves and comes
//! back within the grace (2 s) keeps its first entry time, one that stays out longer starts afresh. It is violating
//! once inside for longer than the allowed time (15 s) since that first entry.
//!
//! rcj-soccersim counts the match clock down; here time counts up in seconds since the start, so "earlier" is
//! smaller.

/// One robot's penalty-area timer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct AreaTimer {
    /// When it entered (and has not been out for longer than the grace since), in seconds.
    entered: Option<f64>,
    /// When it left, if it is outside now after having entered.
    left: Option<f64>,
}

impl AreaTimer {
    /// Forgets everything (the robot was placed by the referee, or at a kick-off).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Tracks the robot at time `now_secs`: `inside` either penalty area (by its centre) or not.
    pub fn track(&mut self, inside: bool, now_secs: f64, grace_secs: f64) {
        if inside {
            if self.entered.is_none() {
                self.entered = Some(now_secs);
            } else if self.left.is_some() {
                // Back within the grace: the first entry time stands.
                self.left = None;
            }
        } else if let Some(_entered) = self.entered {
            match self.left {
                None => self.left = Some(now_secs),
                Some(left) if now_secs - left > grace_secs => self.reset(),
                Some(_) => {}
            }
        }
    }

    /// Whether the robot is inside and has been for longer than `allowed_secs` since it entered.
    pub fn is_violating(&self, now_secs: f64, allowed_secs: f64) -> bool {
        match (self.entered, self.left) {
            (Some(entered), None) => now_secs - entered > allowed_secs,
            _ => false,
        }
    }

    /// Whether the timer runs (the robot entered and has not been out for longer than the grace).
    #[cfg(test)]
    fn has_entered(&self) -> bool {
        self.entered.is_some()
    }

    #[cfg(test)]
    fn has_left(&self) -> bool {
        self.left.is_some()
    }
}

/// rcj-soccersim's own tests (`referee/tests/test_penalty_area_checker.py`) on the same times: its clock counts
/// down from 60, so its 60, 59, 56 are 0, 1, 4 s here.
#[cfg(test)]
mod tests {
    use super::*;

    const GRACE: f64 = 2.0;
    const ALLOWED: f64 = 15.0;

    #[test]
    fn outside_penalty_area() {
        let mut t = AreaTimer::default();
        t.track(false, 0.0, GRACE);
        assert!(!t.has_entered() && !t.has_left());
        assert!(!t.is_violating(0.0, ALLOWED));
    }

    #[test]
    fn enter_penalty_area() {
        let mut t = AreaTimer::default();
        t.track(true, 0.0, GRACE);
        assert!(t.has_entered() && !t.has_left());
        assert_eq!(t.entered, Some(0.0));
    }

    #[test]
    fn left_penalty_area() {
        let mut t = AreaTimer::default();
        t.track(true, 0.0, GRACE);
        t.track(false, 1.0, GRACE);
        assert!(t.has_entered() && t.has_left());
        assert_eq!(t.left, Some(1.0));
    }

    #[test]
    fn left_penalty_area_for_longer() {
        let mut t = AreaTimer::default();
        t.track(true, 0.0, GRACE);
        t.track(false, 1.0, GRACE);
        t.track(false, 4.0, GRACE);
        assert!(!t.has_entered() && !t.has_left());
    }

    #[test]
    fn reenter_penalty_area() {
        let mut t = AreaTimer::default();
        t.track(true, 0.0, GRACE);
        t.track(false, 1.0, GRACE);
        t.track(true, 2.0, GRACE);
        assert_eq!(t.entered, Some(0.0), "the first entry time stands");
        assert!(!t.has_left());
        assert!(!t.is_violating(2.0, ALLOWED));
    }

    #[test]
    fn violating() {
        let mut t = AreaTimer::default();
        t.track(true, 0.0, GRACE);
        t.track(false, 1.0, GRACE);
        t.track(true, 3.0, GRACE);
        t.track(true, 20.0, GRACE);
        assert!(t.is_violating(20.0, ALLOWED), "inside since 0 s, with one second out: over 15 s at 20 s");
    }

    #[test]
    fn exactly_the_allowed_time_is_not_yet_violating() {
        let mut t = AreaTimer::default();
        t.track(true, 0.0, GRACE);
        assert!(!t.is_violating(15.0, ALLOWED));
        assert!(t.is_violating(15.001, ALLOWED));
    }
}
