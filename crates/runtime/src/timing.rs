//! Per-stage wall-clock timing of the 60 Hz loop against the thesis's 16.67 ms budget.

use serde::Serialize;

/// The stages the loop times, in frame order.
pub const STAGES: [&str; 7] = [
    "render", "vision", "tracking", "strategy", "motion", "physics", "referee",
];

/// Wall-clock seconds each stage took in one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameTimings {
    /// Seconds per stage, in [`STAGES`] order.
    pub stages: [f64; 7],
    /// Whole frame, including logging.
    pub total: f64,
}

/// Summary of one stage over a match.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StageSummary {
    /// Stage name.
    pub stage: String,
    /// Mean per frame (ms).
    pub mean_ms: f64,
    /// 99th percentile per frame (ms).
    pub p99_ms: f64,
    /// Worst frame (ms).
    pub max_ms: f64,
}

/// Timing summary of a match.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TimingSummary {
    /// Frames timed.
    pub frames: u64,
    /// Per stage, then `total`.
    pub stages: Vec<StageSummary>,
    /// Frame budget (ms): one field at 60 Hz.
    pub budget_ms: f64,
    /// Frames whose total exceeded the budget.
    pub over_budget: u64,
    /// Wall-clock seconds of the whole run.
    pub wall_s: f64,
    /// Simulated seconds per wall-clock second.
    pub speed: f64,
}

/// Histogram bins per decade: a bin spans a factor of 10^(1/200) (1.2 %), so a percentile is
/// known to 0.6 % of its value.
const BINS_PER_DECADE: f64 = 200.0;
/// The histogram spans 10 ns to 100 s (10 decades); shorter or longer times go to its ends.
const LOWEST_S: f64 = 1e-8;
const BINS: usize = 2000;

/// One stage's times: exact count, sum and maximum, and a log-spaced histogram for the
/// percentile. Fixed size, so a match of any length is timed in constant memory (the samples
/// themselves cost 32 bytes a frame, 6.6 MB an hour, in the one-hour soak).
#[derive(Debug, Clone)]
struct Series {
    count: u64,
    sum: f64,
    max: f64,
    bins: Vec<u32>,
}

impl Series {
    fn new() -> Self {
        Series {
            count: 0,
            sum: 0.0,
            max: 0.0,
            bins: vec![0; BINS],
        }
    }

    fn bin(v: f64) -> usize {
        if v > LOWEST_S {
            ((v / LOWEST_S).log10() * BINS_PER_DECADE).clamp(0.0, (BINS - 1) as f64) as usize
        } else {
            0
        }
    }

    fn add(&mut self, v: f64) {
        let v = if v.is_finite() { v.max(0.0) } else { 0.0 };
        self.count += 1;
        self.sum += v;
        self.max = self.max.max(v);
        let b = &mut self.bins[Self::bin(v)];
        *b = b.saturating_add(1);
    }

    /// The `q` quantile: the geometric middle of its bin, never above the maximum.
    fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = ((self.count as f64 * q) as u64).min(self.count - 1);
        let mut seen = 0u64;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += n as u64;
            if seen > rank {
                let mid = LOWEST_S * 10f64.powf((i as f64 + 0.5) / BINS_PER_DECADE);
                return mid.min(self.max);
            }
        }
        self.max
    }
}

/// Collects frame timings.
#[derive(Debug, Clone)]
pub struct TimingStats {
    per_stage: Vec<Series>,
    over_budget: u64,
}

impl Default for TimingStats {
    fn default() -> Self {
        Self::new()
    }
}

impl TimingStats {
    /// Empty statistics.
    pub fn new() -> Self {
        TimingStats {
            per_stage: vec![Series::new(); STAGES.len() + 1],
            over_budget: 0,
        }
    }

    /// Adds one frame.
    pub fn add(&mut self, t: &FrameTimings) {
        for (i, v) in t.stages.iter().enumerate() {
            self.per_stage[i].add(*v);
        }
        self.per_stage[STAGES.len()].add(t.total);
        if t.total * 1e3 > 1000.0 / robosoc_geom::FRAME_RATE {
            self.over_budget += 1;
        }
    }

    /// Summarises everything added.
    pub fn summary(&self, wall_s: f64, simulated_s: f64) -> TimingSummary {
        let budget = 1000.0 / robosoc_geom::FRAME_RATE;
        let names = STAGES.iter().copied().chain(std::iter::once("total"));
        let stages = names
            .zip(&self.per_stage)
            .map(|(name, s)| StageSummary {
                stage: name.to_string(),
                mean_ms: s.sum / s.count.max(1) as f64 * 1e3,
                p99_ms: s.quantile(0.99) * 1e3,
                max_ms: s.max * 1e3,
            })
            .collect();
        TimingSummary {
            frames: self.per_stage[0].count,
            stages,
            budget_ms: budget,
            over_budget: self.over_budget,
            wall_s,
            speed: if wall_s > 0.0 {
                simulated_s / wall_s
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(total: f64) -> FrameTimings {
        FrameTimings {
            stages: [total / 7.0; 7],
            total,
        }
    }

    #[test]
    fn the_summary_is_exact_in_mean_max_and_budget_and_close_in_p99() {
        let mut t = TimingStats::new();
        // 1 000 frames of 1..=1000 µs, and two over the 16.67 ms budget.
        for k in 1..=1000 {
            t.add(&frame(k as f64 * 1e-6));
        }
        t.add(&frame(0.020));
        t.add(&frame(0.017));
        let s = t.summary(2.0, 1.0);
        let total = &s.stages[STAGES.len()];
        assert_eq!(s.frames, 1002);
        assert_eq!(s.over_budget, 2);
        assert!((total.max_ms - 20.0).abs() < 1e-12);
        let mean = (500_500e-6 + 0.037) / 1002.0 * 1e3;
        assert!((total.mean_ms - mean).abs() < 1e-9, "{}", total.mean_ms);
        // The 99th percentile of the 1 002 values is the 991st smallest, 0.992 ms.
        assert!(
            (total.p99_ms / 0.992 - 1.0).abs() < 0.006,
            "{}",
            total.p99_ms
        );
        assert_eq!(s.speed, 0.5);
    }

    #[test]
    fn a_long_match_is_timed_in_constant_memory() {
        let mut t = TimingStats::new();
        let before = t.per_stage.iter().map(|s| s.bins.capacity()).sum::<usize>();
        for k in 0..200_000u64 {
            t.add(&frame((k % 977) as f64 * 1e-5));
        }
        let after = t.per_stage.iter().map(|s| s.bins.capacity()).sum::<usize>();
        assert_eq!(before, after);
        assert_eq!(t.summary(1.0, 1.0).frames, 200_000);
        // Degenerate times land at the histogram's ends, not outside it.
        t.add(&frame(f64::NAN));
        t.add(&frame(1e6));
        assert_eq!(t.summary(1.0, 1.0).frames, 200_002);
    }
}
