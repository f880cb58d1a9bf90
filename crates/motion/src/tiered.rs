//! Gain scheduling [eqs 6.6, 6.7, 6.12; Table 6.1]: a piecewise-linear, continuous control
//! output whose slope (the gain) depends on the tier the error falls in, with BaseAngle and
//! Offset computed from the tier set actually used (spec `motion.md` §3.4).

use serde::{Deserialize, Serialize};

use crate::Error;

/// A tiered gain: `gains[k]` applies on `[bounds[k], bounds[k + 1])`; `bounds[0]` must be 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TieredGain {
    /// Tier start points (error units), strictly increasing from 0.
    pub bounds: Vec<f64>,
    /// Gain of each tier.
    pub gains: Vec<f64>,
}

impl TieredGain {
    /// Table 6.1: tiers 0, 2, 5, 10, 30, 50, 70 degrees with Ka0 … Ka70.
    pub fn table_6_1() -> Self {
        TieredGain {
            bounds: vec![0.0, 2.0, 5.0, 10.0, 30.0, 50.0, 70.0],
            gains: vec![0.1000, 0.1500, 0.2857, 0.4570, 0.4000, 0.3429, 0.2857],
        }
    }

    /// The position-gain tiers of [eq 6.12]: [0, 2.5) → Kd0, [2.5, 20) → Kd1, ≥ 20 → Kd2 (cm).
    pub fn distance(kd0: f64, kd1: f64, kd2: f64) -> Self {
        TieredGain {
            bounds: vec![0.0, 2.5, 20.0],
            gains: vec![kd0, kd1, kd2],
        }
    }

    /// Checks the tier set.
    pub fn validate(&self, what: &str) -> Result<(), Error> {
        let ok = !self.bounds.is_empty()
            && self.bounds.len() == self.gains.len()
            && self.bounds[0] == 0.0
            && self.bounds.windows(2).all(|w| w[1] > w[0])
            && self.gains.iter().chain(&self.bounds).all(|v| v.is_finite())
            && self.gains.iter().all(|g| *g >= 0.0);
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidTiers {
                what: what.to_string(),
            })
        }
    }

    /// Offset_k of every tier: Σ_{j<k} G_j·(b_{j+1} − b_j) (spec §3.4).
    pub fn offsets(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.bounds.len());
        let mut acc = 0.0;
        for k in 0..self.bounds.len() {
            out.push(acc);
            if k + 1 < self.bounds.len() {
                acc += self.gains[k] * (self.bounds[k + 1] - self.bounds[k]);
            }
        }
        out
    }

    /// The tier index of |x|.
    pub fn tier(&self, x: f64) -> usize {
        let a = x.abs();
        self.bounds.iter().rposition(|b| a >= *b).unwrap_or(0)
    }

    /// u(x) = sign(x)·[G_k·(|x| − b_k) + Offset_k] [eq 6.6, odd extension]: continuous, with
    /// slope G_k inside tier k.
    pub fn output(&self, x: f64) -> f64 {
        let k = self.tier(x);
        let offset: f64 = (0..k)
            .map(|j| self.gains[j] * (self.bounds[j + 1] - self.bounds[j]))
            .sum();
        let u = self.gains[k] * (x.abs() - self.bounds[k]) + offset;
        u.copysign(x)
    }

    /// Every gain scaled by `s` [eq 6.7].
    pub fn scaled(&self, s: f64) -> Self {
        TieredGain {
            bounds: self.bounds.clone(),
            gains: self.gains.iter().map(|g| g * s).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn tc_1_table_6_1_outputs() {
        let t = TieredGain::table_6_1();
        let cases = [
            (1.0, 0.1000),
            (5.0, 0.6500),
            (10.0, 2.0785),
            (30.0, 11.2185),
            (40.0, 15.2185),
            (50.0, 19.2185),
            (70.0, 26.0765),
            (90.0, 31.7905),
            (-40.0, -15.2185),
        ];
        for (x, u) in cases {
            assert!((t.output(x) - u).abs() < 1e-9, "{x}: {}", t.output(x));
            assert!((t.scaled(0.85).output(x) - 0.85 * u).abs() < 1e-9);
        }
        let o = t.offsets();
        let expect = [0.0, 0.2, 0.65, 2.0785, 11.2185, 19.2185, 26.0765];
        for (a, b) in o.iter().zip(expect) {
            assert!((a - b).abs() < 1e-9);
        }
    }

    #[test]
    fn tc_3_tweaked_gains_and_tc_5_distance_tiers() {
        let mut t = TieredGain::table_6_1();
        t.gains[6] = 0.35;
        t.gains[2] = 0.30;
        assert!((t.output(10.0) - 2.15).abs() < 1e-9);
        assert!((t.output(40.0) - 15.29).abs() < 1e-9);
        assert!((t.output(90.0) - 33.148).abs() < 1e-9);
        let d = TieredGain::distance(3.0, 4.0, 1.0);
        for (x, u) in [
            (1.0, 3.0),
            (2.5, 7.5),
            (10.0, 37.5),
            (20.0, 77.5),
            (50.0, 107.5),
            (115.0, 172.5),
            (200.0, 257.5),
        ] {
            assert!((d.output(x) - u).abs() < 1e-9, "{x}");
        }
        assert!(TieredGain::distance(1.0, 2.0, 3.0).validate("kd").is_ok());
        let bad = TieredGain {
            bounds: vec![0.0, 5.0, 2.0],
            gains: vec![1.0; 3],
        };
        assert!(bad.validate("ka").is_err());
    }

    proptest! {
        #[test]
        fn continuous_at_every_tier_edge_and_odd(edge in 1usize..7, s in 0.5f64..1.5) {
            let t = TieredGain::table_6_1().scaled(s);
            let b = t.bounds[edge];
            let left = t.output(b - 1e-9);
            let right = t.output(b);
            prop_assert!((left - right).abs() < 1e-7);
            prop_assert!((t.output(-b) + right).abs() < 1e-12);
        }

        #[test]
        fn monotone_and_bounded(x in -90.0f64..90.0, y in -90.0f64..90.0) {
            let t = TieredGain::table_6_1();
            if x < y {
                prop_assert!(t.output(x) <= t.output(y));
            }
            prop_assert!(t.output(x).abs() <= t.output(90.0) + 1e-12);
        }
    }
}
