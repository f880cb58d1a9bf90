//! The strategy issue's evaluations (all seeded): the `stbc` keeper's save rate against shots
//! at 0.5–2.0 m/s with the whole camera → vision → tracking → strategy → motion loop (and with
//! the tracker's filtering and prediction off, the thesis's Fig 5.43 failure case) and the cost
//! of the strategy stage per frame (team strength is in [`crate::strength`]).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robosoc_geom::{Pose, RobotId, Side, Vec2};
use serde::Serialize;

use robosoc_runtime::config::{MatchConfig, TeamConfig, VisionKind};
use robosoc_runtime::match_loop::Match;

/// Save rate at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct SaveBand {
    /// Shot speed (m/s).
    pub speed: f64,
    /// Shots taken.
    pub shots: u32,
    /// Shots kept out.
    pub saves: u32,
    /// saves / shots (%).
    pub save_rate_pct: f64,
}

/// The save-rate experiment.
#[derive(Debug, Clone, Serialize)]
pub struct SavesReport {
    /// Seed of the shot positions.
    pub seed: u64,
    /// Tracking stage (`gh` or `raw`).
    pub tracking: String,
    /// Vision stage.
    pub vision: String,
    /// The keeper used the ball's velocity (look-ahead and interception).
    pub prediction: bool,
    /// Parameter set name.
    pub params: String,
    /// Per speed.
    pub bands: Vec<SaveBand>,
}

/// Shoots `shots` balls at the home goal per speed in `speeds`, each from a random point of
/// the home half that a ball of that speed can reach (rolling deceleration), aimed at a random
/// point of the goal mouth, with the `stbc` keeper in goal.
pub fn saves(
    speeds: &[f64],
    shots: u32,
    seed: u64,
    tracking: &str,
    vision: VisionKind,
    params: Option<robosoc_play::StbcParams>,
) -> crate::Result<SavesReport> {
    if speeds.is_empty()
        || speeds
            .iter()
            .any(|s| !(s.is_finite() && *s > 0.0 && *s <= 5.0))
    {
        return Err("speeds must be between 0 and 5 m/s".into());
    }
    if shots == 0 {
        return Err("--shots must be at least 1".into());
    }
    let mut cfg = MatchConfig {
        seed,
        teams: [
            TeamConfig {
                params: params.clone(),
                ..TeamConfig::new("stbc")
            },
            TeamConfig::new("idle"),
        ],
        robots_per_team: Some(1),
        tracking: tracking.into(),
        ..MatchConfig::default()
    };
    cfg.vision.kind = vision;
    cfg.referee.half_duration = robosoc_runtime::config::MAX_MATCH_S;
    cfg.referee.halves = 1;
    // The shots are stepped here, not played to full time.
    cfg.duration = Some(robosoc_runtime::config::MAX_MATCH_S);
    cfg.referee.stuck_time = 1.0e5;
    let mut m = Match::new(cfg)?;
    let field = m.simulator().field().clone();
    let phys = m.simulator().params().clone();
    let hl = field.half_length();
    let mouth = field.goal_width / 2.0 - phys.ball.radius - 0.005;
    let decel = phys.ball.rolling_deceleration.max(1e-6);
    let keeper = RobotId::new(Side::Home, 0);
    let away = RobotId::new(Side::Away, 0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut bands = Vec::with_capacity(speeds.len());
    for &speed in speeds {
        let mut saves = 0;
        for _ in 0..shots {
            let aim = Vec2::new(-hl, rng.random_range(-mouth..mouth));
            // Far enough for a real shot, near enough that the ball still arrives at ≥ 40 %
            // of its speed: v² = v0² − 2 a d.
            let reach = speed * speed * (1.0 - 0.16) / (2.0 * decel);
            let d = rng.random_range(0.25..(0.25f64).max(reach.min(hl)));
            let ang = rng.random_range(-1.0..1.0f64);
            let mut start = aim + Vec2::new(ang.cos(), ang.sin()) * d;
            start.y = start
                .y
                .clamp(-field.width / 2.0 + 0.05, field.width / 2.0 - 0.05);
            start.x = start.x.clamp(-hl + 0.2, 0.0);
            let dir = (aim - start).normalized();
            let sim = m.simulator();
            sim.place_robot(
                keeper,
                Pose::new(-hl + 0.045, 0.0, std::f64::consts::FRAC_PI_2),
            );
            // The idle opponent waits in a far corner: standing on its own goal line it was
            // taken for the ball by the colour vision (a false positive noted, not fixed here).
            sim.place_robot(away, Pose::new(hl - 0.05, field.width / 2.0 - 0.05, 0.0));
            sim.place_ball(start, Vec2::ZERO);
            m.reset_tracking();
            // Let the tracker settle on the still ball and the keeper take its position.
            for _ in 0..45 {
                m.step();
                m.simulator().place_ball(start, Vec2::ZERO);
            }
            let before = m.score().away;
            m.simulator().place_ball(start, dir * speed);
            let mut scored = false;
            for _ in 0..(4.0 * 60.0) as usize {
                m.step();
                if m.score().away > before {
                    scored = true;
                    break;
                }
                let b = m.simulator().ball_state();
                // Kept out: the ball is going away from the goal, or has stopped.
                if b.vel.x > 0.05 || b.vel.norm() < 0.02 {
                    break;
                }
            }
            if !scored {
                saves += 1;
            }
        }
        bands.push(SaveBand {
            speed,
            shots,
            saves,
            save_rate_pct: 100.0 * saves as f64 / shots as f64,
        });
    }
    Ok(SavesReport {
        seed,
        tracking: tracking.into(),
        vision: vision.name().into(),
        prediction: params.as_ref().is_none_or(|p| p.goalie.prediction),
        params: params.map_or_else(|| "default".into(), |p| p.name),
        bands,
    })
}

/// The save-rate report as text.
pub fn saves_text(r: &SavesReport) -> String {
    let mut s = format!(
        "keeper saves (vision {}, tracking {}, prediction {}, parameters {}, seed {})\n  speed m/s  shots  saves  rate %\n",
        r.vision,
        r.tracking,
        if r.prediction { "on" } else { "off" },
        r.params,
        r.seed
    );
    for b in &r.bands {
        s.push_str(&format!(
            "  {:>9.2}  {:>5}  {:>5}  {:>6.1}\n",
            b.speed, b.shots, b.saves, b.save_rate_pct
        ));
    }
    s
}

/// Strategy cost on one field.
#[derive(Debug, Clone, Serialize)]
pub struct StrategyTiming {
    /// Field preset.
    pub field: String,
    /// Robots per team.
    pub robots_per_team: usize,
    /// Frames timed.
    pub frames: u64,
    /// Mean strategy time per frame for the whole team (µs).
    pub mean_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// Worst frame (µs).
    pub max_us: f64,
}

/// Times the `stbc` team's decisions (against `idle`, whose cost is nil) for `secs` simulated
/// seconds on each field.
pub fn timing(fields: &[&str], secs: f64, seed: u64) -> crate::Result<Vec<StrategyTiming>> {
    let mut out = Vec::new();
    for &f in fields {
        let cfg = MatchConfig {
            seed,
            field_preset: f.into(),
            teams: [TeamConfig::new("stbc"), TeamConfig::new("idle")],
            duration: Some(secs),
            ..MatchConfig::default()
        };
        let n = cfg.team_size();
        let mut m = Match::new(cfg)?;
        while !m.finished() {
            m.step();
        }
        let t = m.summary().timing;
        let st = t
            .stages
            .iter()
            .find(|s| s.stage == "strategy")
            .ok_or("no strategy timing")?;
        out.push(StrategyTiming {
            field: f.into(),
            robots_per_team: n,
            frames: t.frames,
            mean_us: st.mean_ms * 1000.0,
            p99_us: st.p99_ms * 1000.0,
            max_us: st.max_ms * 1000.0,
        });
    }
    Ok(out)
}

/// The timing report as text.
pub fn timing_text(r: &Vec<StrategyTiming>) -> String {
    let mut s = String::from(
        "stbc strategy time per frame, whole team\n  field     robots  frames   mean µs   p99 µs   max µs\n",
    );
    for t in r {
        s.push_str(&format!(
            "  {:<8}  {:>6}  {:>6}  {:>8.2}  {:>7.2}  {:>7.1}\n",
            t.field, t.robots_per_team, t.frames, t.mean_us, t.p99_us, t.max_us
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slow_shots_are_saved_by_the_keeper() {
        let r = saves(&[0.5], 10, 3, "gh", VisionKind::Ideal, None).unwrap();
        assert_eq!(r.bands[0].shots, 10);
        assert!(r.bands[0].saves >= 9, "{}", saves_text(&r));
    }

    #[test]
    fn bad_arguments_are_refused() {
        assert!(saves(&[], 1, 0, "gh", VisionKind::Ideal, None).is_err());
        assert!(saves(&[9.0], 1, 0, "gh", VisionKind::Ideal, None).is_err());
        assert!(saves(&[1.0], 0, 0, "gh", VisionKind::Ideal, None).is_err());
    }
}
