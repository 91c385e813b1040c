//! Progress measured as the Soccer Simulation league's referee measures it (rcj-soccersim's
//! `referee/progress_checker.py`): the length of the path an object (the ball, a robot) travelled over the last
//! `window` samples. Fewer samples than a window since the last reset count as progress ("benefit of doubt"); a full
//! window whose path is shorter than the threshold is no progress. A ball shuffled to and fro along a wall travels a
//! long path, so it is progress; one pinned between robots is not.
//!
//! rcj-soccersim samples every 32 ms (its `TIME_STEP`), with windows of 10 s for the ball and 15 s for robots and a
//! threshold of 0.5 m; here a sample is taken every [`SAMPLE_US`] of simulated time, so the windows hold the same
//! number of samples (313 and 469).

use crate::geometry::Vec2;

/// How often the path is sampled, in µs of simulated time (rcj-soccersim's `TIME_STEP`).
pub(crate) const SAMPLE_US: u64 = 32_000;

/// The path an object travelled over its last `window` samples.
#[derive(Clone, Debug)]
pub(crate) struct PathProgress {
    /// Distance moved between consecutive samples, a ring of `window` entries.
    samples: Vec<f32>,
    /// Samples taken since the last reset (the ring's write position is `taken % window`).
    taken: usize,
    /// The last sampled position.
    previous: Option<Vec2>,
    /// The shortest path over a full window that still counts as progress, in cm.
    threshold_cm: f32,
}

impl PathProgress {
    /// A checker over `window` samples that needs `threshold_cm` of path.
    pub fn new(window: usize, threshold_cm: f32) -> Self {
        Self { samples: vec![0.0; window.max(1)], taken: 0, previous: None, threshold_cm }
    }

    /// The checker for a window of `window_secs` sampled every [`SAMPLE_US`] (`ceil`, as rcj-soccersim rounds).
    pub fn over_secs(window_secs: f32, threshold_cm: f32) -> Self {
        let samples = (f64::from(window_secs) * 1e6 / SAMPLE_US as f64).ceil() as usize;
        Self::new(samples, threshold_cm)
    }

    /// Forgets the path (after the object was placed somewhere by the referee, or at a kick-off).
    pub fn reset(&mut self) {
        self.samples.iter_mut().for_each(|s| *s = 0.0);
        self.taken = 0;
        self.previous = None;
    }

    /// Takes a sample at `position`. The first sample after a reset only remembers where the object is.
    pub fn track(&mut self, position: Vec2) {
        let Some(previous) = self.previous.replace(position) else { return };
        let window = self.samples.len();
        self.samples[self.taken % window] = previous.distance(position);
        self.taken += 1;
    }

    /// Whether the object has made progress: fewer samples than a window so far, or a path of at least the
    /// threshold over the last window.
    pub fn is_progress(&self) -> bool {
        if self.taken < self.samples.len() {
            return true;
        }
        self.path_cm() >= self.threshold_cm
    }

    /// The path over the samples in the ring, in cm.
    pub fn path_cm(&self) -> f32 {
        self.samples.iter().sum()
    }
}

/// rcj-soccersim's own tests (`referee/tests/test_progress_checker.py`), each on the same numbers (metres there,
/// centimetres here: 0.01 m is 1 cm).
#[cfg(test)]
mod tests {
    #![allow(clippy::float_cmp)]

    use super::*;

    fn checker() -> PathProgress {
        PathProgress::new(235, 50.0)
    }

    fn at(x: f32) -> Vec2 {
        Vec2::new(x, 0.0)
    }

    #[test]
    fn initialize() {
        let c = checker();
        assert_eq!(c.samples.len(), 235);
        assert_eq!(c.taken, 0);
        assert!(c.previous.is_none());
    }

    #[test]
    fn first_track() {
        let mut c = checker();
        c.track(at(0.0));
        assert_eq!(c.previous, Some(at(0.0)));
        assert_eq!(c.samples[0], 0.0);
    }

    #[test]
    fn track_multiple_times() {
        let mut c = checker();
        c.track(at(0.0));
        c.track(at(1.0));
        c.track(at(2.0));
        assert_eq!(c.taken, 2);
        assert_eq!(c.samples[0], 1.0);
        assert_eq!(c.samples[1], 1.0);
        assert_eq!(c.samples[2], 0.0);
        assert_eq!(c.previous, Some(at(2.0)));
    }

    #[test]
    fn progress_after_initialize() {
        assert!(checker().is_progress());
    }

    #[test]
    fn progress_not_enough_steps() {
        let mut c = checker();
        c.taken = 234;
        assert!(c.is_progress());
    }

    #[test]
    fn progress_enough_steps() {
        let mut c = checker();
        c.taken = 235;
        assert!(!c.is_progress());
    }

    #[test]
    fn no_progress() {
        let mut c = checker();
        let mut x = 0.0;
        c.track(at(x));
        for _ in 0..234 {
            x += 0.2;
            c.track(at(x));
            assert!(c.is_progress());
        }
        c.track(at(x + 0.2));
        assert!(!c.is_progress(), "235 samples of 0.2 cm: 47 cm, short of 50");
    }

    #[test]
    fn progress_ok() {
        let mut c = checker();
        for _ in 0..235 {
            c.track(at(0.0));
            assert!(c.is_progress());
        }
        c.track(at(50.0));
        assert!(c.is_progress());
    }

    #[test]
    fn windows_hold_as_many_samples_as_rcj_soccersims() {
        assert_eq!(PathProgress::over_secs(10.0, 50.0).samples.len(), 313);
        assert_eq!(PathProgress::over_secs(15.0, 50.0).samples.len(), 469);
    }

    #[test]
    fn a_reset_forgets_the_path() {
        let mut c = checker();
        for i in 0..300 {
            c.track(at(i as f32 * 0.01));
        }
        assert!(!c.is_progress());
        c.reset();
        assert!(c.is_progress());
        assert_eq!(c.path_cm(), 0.0);
    }
}
