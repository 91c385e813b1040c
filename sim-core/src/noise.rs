//! Seeded Gaussian sensor noise: every random number comes from a robot's own
//! PCG stream, seeded from the scenario seed and the robot's slot index.

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

/// A robot's private random stream.
#[derive(Clone, Debug)]
pub struct NoiseSource {
    rng: Pcg32,
}

impl NoiseSource {
    /// The stream for robot number `robot_index` in a scenario seeded with `seed`.
    pub fn new(seed: u64, robot_index: u32) -> Self {
        Self { rng: Pcg32::seed_from_u64(seed ^ (u64::from(robot_index) + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)) }
    }

    /// `value` plus Gaussian noise with standard deviation `sigma` (exact when `sigma` is 0).
    pub fn perturb(&mut self, value: f32, sigma: f32) -> f32 {
        if sigma <= 0.0 {
            return value;
        }
        value + sigma * self.standard_normal()
    }

    /// One draw from [0, 1).
    pub fn uniform(&mut self) -> f32 {
        (self.rng.next_u32() >> 8) as f32 / 16_777_216.0
    }

    /// One of `0..n`, each as likely (`n` ≥ 1).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f32) as usize).min(n.saturating_sub(1))
    }

    /// One draw from N(0, 1) by the Box–Muller transform (libm only, so the same everywhere).
    fn standard_normal(&mut self) -> f32 {
        let u1 = ((self.rng.next_u32() >> 8) as f32 + 1.0) / 16_777_217.0;
        let u2 = (self.rng.next_u32() >> 8) as f32 / 16_777_216.0;
        libm::sqrtf(-2.0 * libm::logf(u1)) * libm::cosf(std::f32::consts::TAU * u2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_noise_and_zero_sigma_is_exact() {
        let mut a = NoiseSource::new(7, 0);
        let mut b = NoiseSource::new(7, 0);
        for _ in 0..100 {
            assert_eq!(a.perturb(50.0, 2.0).to_bits(), b.perturb(50.0, 2.0).to_bits());
        }
        assert_eq!(a.perturb(50.0, 0.0), 50.0);
        let mut other = NoiseSource::new(7, 1);
        assert_ne!(a.perturb(50.0, 2.0).to_bits(), other.perturb(50.0, 2.0).to_bits());
    }

    #[test]
    fn noise_has_about_the_right_spread() {
        let mut source = NoiseSource::new(1, 0);
        let samples: Vec<f32> = (0..10_000).map(|_| source.perturb(0.0, 1.0)).collect();
        let mean = samples.iter().sum::<f32>() / samples.len() as f32;
        let var = samples.iter().map(|s| (s - mean) * (s - mean)).sum::<f32>() / samples.len() as f32;
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!((var - 1.0).abs() < 0.1, "variance {var}");
    }
}
