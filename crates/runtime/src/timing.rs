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

/// Collects frame timings.
#[derive(Debug, Clone, Default)]
pub struct TimingStats {
    per_stage: Vec<Vec<f32>>,
}

impl TimingStats {
    /// Empty statistics.
    pub fn new() -> Self {
        TimingStats {
            per_stage: vec![Vec::new(); STAGES.len() + 1],
        }
    }

    /// Adds one frame.
    pub fn add(&mut self, t: &FrameTimings) {
        for (i, v) in t.stages.iter().enumerate() {
            self.per_stage[i].push(*v as f32);
        }
        self.per_stage[STAGES.len()].push(t.total as f32);
    }

    /// Summarises everything added.
    pub fn summary(&self, wall_s: f64, simulated_s: f64) -> TimingSummary {
        let budget = 1000.0 / robosoc_geom::FRAME_RATE;
        let mut stages = Vec::new();
        let names = STAGES.iter().copied().chain(std::iter::once("total"));
        for (name, values) in names.zip(&self.per_stage) {
            let mut v: Vec<f32> = values.clone();
            v.sort_by(|a, b| a.total_cmp(b));
            let n = v.len().max(1);
            let mean = v.iter().map(|&x| x as f64).sum::<f64>() / n as f64;
            let p99 = v
                .get(((v.len() as f64 * 0.99) as usize).min(v.len().saturating_sub(1)))
                .copied()
                .unwrap_or(0.0);
            stages.push(StageSummary {
                stage: name.to_string(),
                mean_ms: mean * 1e3,
                p99_ms: p99 as f64 * 1e3,
                max_ms: v.last().copied().unwrap_or(0.0) as f64 * 1e3,
            });
        }
        let over = self.per_stage[STAGES.len()]
            .iter()
            .filter(|&&t| t as f64 * 1e3 > budget)
            .count() as u64;
        TimingSummary {
            frames: self.per_stage[0].len() as u64,
            stages,
            budget_ms: budget,
            over_budget: over,
            wall_s,
            speed: if wall_s > 0.0 {
                simulated_s / wall_s
            } else {
                0.0
            },
        }
    }
}
