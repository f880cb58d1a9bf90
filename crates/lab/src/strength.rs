//! Team strength over seeded matches: every match played whole (both halves, the change of
//! ends), on all cores, with the figures issue 18 judges a team by — win/draw/loss, goals for
//! and against with the standard error of the goal difference, the share of the match clock
//! lost to a stuck ball, who touched each goal last, and how often field robots flip roles.

use robosoc_geom::Side;
use robosoc_runtime::config::MatchConfig;
use robosoc_runtime::match_loop::Match;
use robosoc_sim::RefereeEventKind;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// One goal of a match.
#[derive(Debug, Clone, Serialize)]
pub struct GoalRecord {
    /// Simulated time (s).
    pub time: f64,
    /// `home` or `away`.
    pub scorer: String,
    /// `shot`, `deflection`, `own_goal`, `untouched` (or `unknown`).
    pub credit: String,
    /// The robot that touched the ball last (`home1`, `away0`), if any.
    pub last_touch: Option<String>,
}

/// One match of the strength experiment.
#[derive(Debug, Clone, Serialize)]
pub struct MatchResult {
    /// Seed.
    pub seed: u64,
    /// Home goals.
    pub home: u32,
    /// Away goals.
    pub away: u32,
    /// Game time (s) played.
    pub play_s: f64,
    /// Share of the game clock in stuck-ball spells the stuck-ball rule ended.
    pub stuck_share: f64,
    /// Share of the game clock with the ball at or below the stuck-ball speed.
    pub slow_share: f64,
    /// Free balls called.
    pub free_balls: u32,
    /// Penalties awarded.
    pub penalties: u32,
    /// Penalties converted by (home, away): a goal by the kicking team within 10 s of the
    /// award, before any other set piece.
    pub penalty_goals: (u32, u32),
    /// Penalties awarded to (home, away).
    pub penalties_for: (u32, u32),
    /// Every goal.
    pub goals: Vec<GoalRecord>,
    /// The most role flips per minute of one home field robot.
    pub home_role_flips_per_min: f64,
    /// The same for the away team.
    pub away_role_flips_per_min: f64,
}

/// Goals of one team by who touched them last.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct GoalCredits {
    /// Goals from the team's own last touch.
    pub shots: u32,
    /// Goals deflected in off an opponent after the team's touch.
    pub deflections: u32,
    /// Goals the opponents put into their own goal.
    pub own_goals_for: u32,
    /// Goals nobody touched after a placement.
    pub untouched: u32,
    /// Own goals by the team's keeper (robot 0): it touched the ball last with no opponent
    /// touch in the second before.
    pub keeper_own_goals: u32,
    /// Opponents' shots deflected in off the team's keeper.
    pub keeper_deflections: u32,
    /// Own goals and deflections off the team's field robots.
    pub field_own_goals_against: u32,
}

/// Team strength over seeded matches.
#[derive(Debug, Clone, Serialize)]
pub struct StrengthReport {
    /// Home team.
    pub home: String,
    /// Away team.
    pub away: String,
    /// Field preset.
    pub field: String,
    /// Robot profile name.
    pub robot: String,
    /// Rule set.
    pub rules: String,
    /// Vision position noise σ (m) and heading noise σ (rad).
    pub noise: (f64, f64),
    /// Game seconds per match (both halves).
    pub duration_s: f64,
    /// Every match.
    pub matches: Vec<MatchResult>,
    /// Home wins.
    pub wins: u32,
    /// Draws.
    pub draws: u32,
    /// Losses.
    pub losses: u32,
    /// Home win rate (%).
    pub win_rate_pct: f64,
    /// Mean home goals per match.
    pub goals_for: f64,
    /// Mean away goals per match.
    pub goals_against: f64,
    /// Mean goal difference per match.
    pub goal_difference: f64,
    /// Standard error of the mean goal difference.
    pub goal_difference_se: f64,
    /// Mean stuck-ball share of the clock.
    pub stuck_share: f64,
    /// Mean slow-ball share of the clock.
    pub slow_share: f64,
    /// Home goals by last touch.
    pub home_credits: GoalCredits,
    /// Away goals by last touch.
    pub away_credits: GoalCredits,
    /// Penalties (awarded, converted) for the home team, all matches.
    pub home_penalties: (u32, u32),
    /// The same for the away team.
    pub away_penalties: (u32, u32),
    /// The most role flips per minute of any home field robot in any match.
    pub home_max_role_flips_per_min: f64,
    /// The same for the away team.
    pub away_max_role_flips_per_min: f64,
}

/// The role a field robot plays, from its behaviour state path: stbc's zone machines
/// (`Defender`, `Attacker`) and the baseline's (`Striker`, `Support`).
fn role_of(path: &str) -> Option<u8> {
    const ROLES: [&str; 4] = ["/Attacker", "/Defender", "/Striker", "/Support"];
    ROLES.iter().position(|r| path.contains(r)).map(|i| i as u8)
}

/// The frame cap for a whole match of `cfg`: twice its playing time and a minute. The
/// referee's full time ends the match; the cap only guards against a clock that stops for good.
pub fn whole_match_cap(cfg: &MatchConfig) -> f64 {
    cfg.referee.half_duration * cfg.referee.halves as f64 * 2.0 + 60.0
}

/// Plays one whole match of `cfg` and measures it.
pub fn play_one(cfg: MatchConfig) -> crate::Result<MatchResult> {
    let seed = cfg.seed;
    let mut m = Match::new(cfg)?;
    let mut roles: HashMap<(i32, u32), (u8, u32)> = HashMap::new();
    let mut frames = 0u64;
    while !m.finished() {
        let f = m.step();
        frames += 1;
        for c in &f.commands {
            let Some(r) = role_of(&c.state_path) else {
                continue;
            };
            let e = roles.entry((c.team, c.id)).or_insert((r, 0));
            if e.0 != r {
                e.0 = r;
                e.1 += 1;
            }
        }
    }
    let minutes = (frames as f64 * m.simulator().step_dt() / 60.0).max(1e-9);
    let home_team = robosoc_log::record::team(Side::Home);
    let flips = |home: bool| {
        roles
            .iter()
            .filter(|((t, _), _)| (*t == home_team) == home)
            .map(|(_, (_, n))| *n as f64 / minutes)
            .fold(0.0, f64::max)
    };
    let mut goals = Vec::new();
    let (mut free_balls, mut penalties) = (0, 0);
    let (mut penalty_goals, mut penalties_for) = ((0, 0), (0, 0));
    let mut pending: Option<(Side, f64)> = None;
    let bump = |t: &mut (u32, u32), s: Side| match s {
        Side::Home => t.0 += 1,
        Side::Away => t.1 += 1,
    };
    for e in m.events() {
        match e.kind {
            RefereeEventKind::Penalty { kicker } => {
                bump(&mut penalties_for, kicker);
                pending = Some((kicker, e.time));
            }
            RefereeEventKind::Goal { scorer, .. } => {
                if let Some((k, t)) = pending.take() {
                    if k == scorer && e.time - t <= 10.0 {
                        bump(&mut penalty_goals, scorer);
                    }
                }
            }
            ref k if k.is_set_piece() => pending = None,
            _ => {}
        }
        match e.kind {
            RefereeEventKind::Goal { scorer, credit } => goals.push(GoalRecord {
                time: e.time,
                scorer: scorer.name().into(),
                credit: credit.name().into(),
                last_touch: credit
                    .last_robot()
                    .map(|r| format!("{}{}", r.side.name(), r.number)),
            }),
            RefereeEventKind::FreeBall { .. } => free_balls += 1,
            RefereeEventKind::Penalty { .. } => penalties += 1,
            _ => {}
        }
    }
    let c = m.clock_stats();
    let s = m.score();
    let play = c.play_s.max(1e-9);
    Ok(MatchResult {
        seed,
        home: s.home,
        away: s.away,
        play_s: c.play_s,
        stuck_share: c.stuck_s / play,
        slow_share: c.slow_s / play,
        free_balls,
        penalties,
        penalty_goals,
        penalties_for,
        goals,
        home_role_flips_per_min: flips(true),
        away_role_flips_per_min: flips(false),
    })
}

/// Plays `seeds` matches from seed `first` on `jobs` threads (0: every core). Each match is
/// played whole — `base.duration` is ignored; the referee's halves decide the length — and
/// depends only on its seed, so the report is the same for any `jobs`.
pub fn strength(
    base: &MatchConfig,
    robot: &str,
    seeds: u64,
    first: u64,
    jobs: usize,
) -> crate::Result<StrengthReport> {
    if seeds == 0 {
        return Err("--seeds must be at least 1".into());
    }
    let mut base = base.clone();
    base.duration = Some(whole_match_cap(&base));
    let matches = play_seeds(&base, first..first + seeds, jobs)?;
    Ok(report(&base, robot, matches))
}

/// Plays one match per seed of `seeds` on `jobs` threads (0: every core), in seed order.
pub fn play_seeds(
    base: &MatchConfig,
    seeds: std::ops::Range<u64>,
    jobs: usize,
) -> crate::Result<Vec<MatchResult>> {
    let jobs = if jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        jobs
    };
    let list: Vec<u64> = seeds.collect();
    let next = AtomicU64::new(0);
    let out: Mutex<Vec<crate::Result<MatchResult>>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.min(list.len()).max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed) as usize;
                let Some(&seed) = list.get(i) else { break };
                let mut cfg = base.clone();
                cfg.seed = seed;
                let r = play_one(cfg);
                out.lock().unwrap_or_else(|e| e.into_inner()).push(r);
            });
        }
    });
    let mut v = out
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .collect::<crate::Result<Vec<_>>>()?;
    v.sort_by_key(|m| m.seed);
    Ok(v)
}

fn credits(matches: &[MatchResult], side: &str) -> GoalCredits {
    let mut c = GoalCredits::default();
    for g in matches.iter().flat_map(|m| &m.goals) {
        let last_ours = g.last_touch.as_deref().is_some_and(|r| r.starts_with(side));
        if g.scorer == side {
            match g.credit.as_str() {
                "shot" => c.shots += 1,
                "deflection" => c.deflections += 1,
                "own_goal" => c.own_goals_for += 1,
                _ => c.untouched += 1,
            }
        } else if last_ours {
            if g.last_touch.as_deref() == Some(&format!("{side}0")) {
                if g.credit == "own_goal" {
                    c.keeper_own_goals += 1;
                } else {
                    c.keeper_deflections += 1;
                }
            } else {
                c.field_own_goals_against += 1;
            }
        }
    }
    c
}

/// The mean of `values` and its standard error (sample variance over n − 1).
pub fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, (var / n).sqrt())
}

/// Sums up matches into a report.
pub fn report(base: &MatchConfig, robot: &str, matches: Vec<MatchResult>) -> StrengthReport {
    let n = matches.len().max(1) as f64;
    let wins = matches.iter().filter(|r| r.home > r.away).count() as u32;
    let draws = matches.iter().filter(|r| r.home == r.away).count() as u32;
    let gf = matches.iter().map(|r| r.home as f64).sum::<f64>() / n;
    let ga = matches.iter().map(|r| r.away as f64).sum::<f64>() / n;
    let diffs: Vec<f64> = matches
        .iter()
        .map(|r| r.home as f64 - r.away as f64)
        .collect();
    let (gd, gd_se) = mean_se(&diffs);
    let mean = |f: fn(&MatchResult) -> f64| matches.iter().map(f).sum::<f64>() / n;
    let max = |f: fn(&MatchResult) -> f64| matches.iter().map(f).fold(0.0, f64::max);
    let ideal = &base.vision.ideal;
    StrengthReport {
        home: base.team(Side::Home).strategy.clone(),
        away: base.team(Side::Away).strategy.clone(),
        field: base.field_preset.clone(),
        robot: robot.into(),
        rules: base.referee.rules.name().into(),
        noise: (ideal.position_sigma, ideal.angle_sigma),
        duration_s: base.referee.half_duration * base.referee.halves as f64,
        wins,
        draws,
        losses: matches.len() as u32 - wins - draws,
        win_rate_pct: 100.0 * wins as f64 / n,
        goals_for: gf,
        goals_against: ga,
        goal_difference: gd,
        goal_difference_se: gd_se,
        stuck_share: mean(|m| m.stuck_share),
        slow_share: mean(|m| m.slow_share),
        home_penalties: (
            matches.iter().map(|m| m.penalties_for.0).sum(),
            matches.iter().map(|m| m.penalty_goals.0).sum(),
        ),
        away_penalties: (
            matches.iter().map(|m| m.penalties_for.1).sum(),
            matches.iter().map(|m| m.penalty_goals.1).sum(),
        ),
        home_credits: credits(&matches, "home"),
        away_credits: credits(&matches, "away"),
        home_max_role_flips_per_min: max(|m| m.home_role_flips_per_min),
        away_max_role_flips_per_min: max(|m| m.away_role_flips_per_min),
        matches,
    }
}

/// The strength report as text.
pub fn strength_text(r: &StrengthReport) -> String {
    let mut s = format!(
        "{} vs {} on {}, robot {}, {} rules, noise {:.1} mm / {:.1}°, {} matches of {:.0} s\n",
        r.home,
        r.away,
        r.field,
        r.robot,
        r.rules,
        r.noise.0 * 1000.0,
        r.noise.1.to_degrees(),
        r.matches.len(),
        r.duration_s
    );
    s.push_str(
        "  seed  score  stuck %  slow %  free balls  penalties  role flips/min (home, away)\n",
    );
    for m in &r.matches {
        s.push_str(&format!(
            "  {:>4}  {:>2}-{:<2}  {:>7.1}  {:>6.1}  {:>10}  {:>9}  {:>5.1}, {:.1}\n",
            m.seed,
            m.home,
            m.away,
            m.stuck_share * 100.0,
            m.slow_share * 100.0,
            m.free_balls,
            m.penalties,
            m.home_role_flips_per_min,
            m.away_role_flips_per_min
        ));
    }
    s.push_str(&format!(
        "won {} drawn {} lost {} (win rate {:.0} %); goals per match {:.2} for, {:.2} against, difference {:+.2} ± {:.2} (standard error)\n",
        r.wins, r.draws, r.losses, r.win_rate_pct, r.goals_for, r.goals_against, r.goal_difference, r.goal_difference_se
    ));
    s.push_str(&format!(
        "stuck-ball share of the clock {:.1} % (ball slow {:.1} %); most role flips per minute of one robot: home {:.1}, away {:.1}\n",
        r.stuck_share * 100.0,
        r.slow_share * 100.0,
        r.home_max_role_flips_per_min,
        r.away_max_role_flips_per_min
    ));
    s.push_str(&format!(
        "penalties converted: {} {} of {}, {} {} of {}\n",
        r.home,
        r.home_penalties.1,
        r.home_penalties.0,
        r.away,
        r.away_penalties.1,
        r.away_penalties.0
    ));
    for (name, c) in [(&r.home, r.home_credits), (&r.away, r.away_credits)] {
        s.push_str(&format!(
            "{name}'s goals: {} own shots, {} deflected in, {} opponents' own goals, {} untouched; conceded: {} own goals by its keeper, {} deflected in off its keeper, {} off its field robots\n",
            c.shots, c.deflections, c.own_goals_for, c.untouched, c.keeper_own_goals, c.keeper_deflections, c.field_own_goals_against
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_runtime::config::TeamConfig;

    fn short() -> MatchConfig {
        let mut base = MatchConfig {
            teams: [TeamConfig::new("stbc"), TeamConfig::new("chaser")],
            ..MatchConfig::default()
        };
        base.referee.half_duration = 15.0;
        base
    }

    #[test]
    fn strength_plays_both_halves_and_adds_up() {
        let r = strength(&short(), "thesis", 3, 1, 2).unwrap();
        assert_eq!(r.matches.len(), 3);
        assert_eq!(r.wins + r.draws + r.losses, 3);
        assert_eq!(r.duration_s, 30.0);
        for m in &r.matches {
            // Both halves of game time are played, whatever the stoppages.
            assert!((m.play_s - 30.0).abs() < 0.05, "{}", m.play_s);
            assert_eq!(m.goals.len() as u32, m.home + m.away);
            assert!(m.stuck_share <= m.slow_share + 1e-9 && m.slow_share <= 1.0);
        }
        let gf: u32 = r.matches.iter().map(|m| m.home).sum();
        assert!((r.goals_for - gf as f64 / 3.0).abs() < 1e-12);
        let c = r.home_credits;
        assert_eq!(c.shots + c.deflections + c.own_goals_for + c.untouched, gf);
    }

    #[test]
    fn the_report_does_not_depend_on_the_number_of_threads() {
        let a = strength(&short(), "thesis", 2, 5, 1).unwrap();
        let b = strength(&short(), "thesis", 2, 5, 2).unwrap();
        let score = |r: &StrengthReport| {
            r.matches
                .iter()
                .map(|m| (m.seed, m.home, m.away))
                .collect::<Vec<_>>()
        };
        assert_eq!(score(&a), score(&b));
        assert_eq!(a.stuck_share, b.stuck_share);
    }

    #[test]
    fn the_standard_error_is_that_of_the_mean_difference() {
        let mk = |seed, home, away| MatchResult {
            seed,
            home,
            away,
            play_s: 600.0,
            stuck_share: 0.0,
            slow_share: 0.0,
            free_balls: 0,
            penalties: 0,
            penalty_goals: (0, 0),
            penalties_for: (0, 0),
            goals: Vec::new(),
            home_role_flips_per_min: 0.0,
            away_role_flips_per_min: 0.0,
        };
        // Differences 1, 3, 5: mean 3, sample variance 4, SE 2/√3.
        let r = report(
            &short(),
            "thesis",
            vec![mk(1, 1, 0), mk(2, 3, 0), mk(3, 6, 1)],
        );
        assert!((r.goal_difference - 3.0).abs() < 1e-12);
        assert!((r.goal_difference_se - 2.0 / 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn zero_seeds_are_refused() {
        assert!(strength(&short(), "thesis", 0, 1, 1).is_err());
    }
}
