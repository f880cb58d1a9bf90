//! rSoccer's random opponents: an Ornstein–Uhlenbeck process per wheel.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Ornstein–Uhlenbeck noise on two wheel actions, as rSoccer drives the robots it does not
/// control: x ← x + θ (μ − x) dt + σ √dt N(0, 1), with μ = 0 and σ = 0.5 (half of the action
/// range's upper half), θ = 0.17.
#[derive(Debug, Clone, PartialEq)]
pub struct OrnsteinUhlenbeck {
    /// Mean reversion rate (1/s).
    pub theta: f64,
    /// Noise scale.
    pub sigma: f64,
    /// Step (s).
    pub dt: f64,
    x: [f64; 2],
}

impl OrnsteinUhlenbeck {
    /// rSoccer's process for steps of `dt` seconds, starting at rest.
    pub fn new(dt: f64) -> Self {
        OrnsteinUhlenbeck {
            theta: 0.17,
            sigma: 0.5,
            dt,
            x: [0.0; 2],
        }
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.x = [0.0; 2];
    }

    /// The next action (unclipped; the wheels clip it to [-1, 1]).
    pub fn sample<R: Rng + ?Sized>(&mut self, rng: &mut R) -> [f64; 2] {
        for x in &mut self.x {
            let n: f64 = StandardNormal.sample(rng);
            *x += self.theta * (0.0 - *x) * self.dt + self.sigma * self.dt.sqrt() * n;
        }
        self.x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_process_reverts_to_zero_with_the_stationary_spread() {
        // Stationary variance of an OU process: σ² / (2θ) (for θ dt ≪ 1).
        let mut ou = OrnsteinUhlenbeck::new(1.0 / 60.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut sum, mut sq, mut n) = (0.0, 0.0, 0.0);
        for k in 0..2_000_000 {
            let x = ou.sample(&mut rng)[0];
            if k > 100_000 {
                sum += x;
                sq += x * x;
                n += 1.0;
            }
        }
        let mean = sum / n;
        let var = sq / n - mean * mean;
        let want = 0.5f64.powi(2) / (2.0 * 0.17);
        assert!(mean.abs() < 0.15, "mean {mean}");
        assert!(
            (var - want).abs() / want < 0.25,
            "variance {var}, want {want}"
        );
    }
}
