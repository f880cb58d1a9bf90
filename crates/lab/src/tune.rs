//! Tuning the `stbc` team by batch simulation: CMA-ES (the `cmaes` crate) over the behaviour
//! and play parameters, each candidate scored by the mean goal difference of seeded matches
//! against the chosen opponents (the same seeds for every candidate, so candidates are compared
//! on the same matches), then the best set and the hand-set defaults played again on held-out
//! seeds that the search never saw, to show whether the gain is real or fitted to the seeds.

use crate::strength::{play_seeds, MatchResult};
use cmaes::{CMAESOptions, DVector};
use robosoc_geom::Side;
use robosoc_play::StbcParams;
use robosoc_runtime::config::{MatchConfig, TeamConfig};
use serde::Serialize;
use std::cell::{Cell, RefCell};

/// One tunable: its TOML name, its range, and how to read and write it.
pub struct Tunable {
    /// Dotted TOML name (`plays.unstick_s`).
    pub name: &'static str,
    /// Least value searched.
    pub lo: f64,
    /// Greatest value searched.
    pub hi: f64,
    get: fn(&StbcParams) -> f64,
    set: fn(&mut StbcParams, f64),
}

/// Every parameter the search moves, with its range.
pub const TUNABLES: [Tunable; 9] = [
    Tunable {
        name: "roles.attack_line_pct",
        lo: 40.0,
        hi: 80.0,
        get: |p| p.roles.attack_line_pct,
        set: |p, v| p.roles.attack_line_pct = v,
    },
    Tunable {
        name: "roles.swap_hysteresis_cm",
        lo: 0.0,
        hi: 20.0,
        get: |p| p.roles.swap_hysteresis_cm,
        set: |p, v| p.roles.swap_hysteresis_cm = v,
    },
    Tunable {
        name: "roles.min_role_s",
        lo: 0.0,
        hi: 6.0,
        get: |p| p.roles.min_role_s,
        set: |p, v| p.roles.min_role_s = v,
    },
    Tunable {
        name: "defence.back_off_cm",
        lo: 8.0,
        hi: 40.0,
        get: |p| p.defence.back_off_cm.unwrap_or(20.0),
        set: |p, v| p.defence.back_off_cm = Some(v),
    },
    Tunable {
        name: "offence.back_off_cm",
        lo: 8.0,
        hi: 40.0,
        get: |p| p.offence.back_off_cm.unwrap_or(20.0),
        set: |p, v| p.offence.back_off_cm = Some(v),
    },
    Tunable {
        name: "plays.unstick_s",
        lo: 0.3,
        hi: 4.0,
        get: |p| p.plays.unstick_s,
        set: |p, v| p.plays.unstick_s = v,
    },
    Tunable {
        name: "plays.spin_reach_cm",
        lo: 6.0,
        hi: 20.0,
        get: |p| p.plays.spin_reach_cm,
        set: |p, v| p.plays.spin_reach_cm = v,
    },
    Tunable {
        name: "plays.wall_margin_cm",
        lo: 4.0,
        hi: 12.0,
        get: |p| p.plays.wall_margin_cm,
        set: |p, v| p.plays.wall_margin_cm = v,
    },
    Tunable {
        name: "plays.spin_speed",
        lo: 0.5,
        hi: 1.6,
        get: |p| p.plays.spin_speed,
        set: |p, v| p.plays.spin_speed = v,
    },
];

/// What to tune against.
#[derive(Debug, Clone)]
pub struct TuneSetup {
    /// The match every candidate plays (robot profile, rules, noise, length); the home team is
    /// replaced by the candidate.
    pub base: MatchConfig,
    /// Opponents (registered team names).
    pub opponents: Vec<String>,
    /// Seeds per opponent each candidate plays.
    pub seeds: u64,
    /// First training seed.
    pub first_seed: u64,
    /// Held-out seeds per opponent for the final comparison.
    pub holdout_seeds: u64,
    /// First held-out seed (keep it clear of the training seeds).
    pub holdout_first: u64,
    /// CMA-ES generations.
    pub generations: usize,
    /// Candidates per generation (0: CMA-ES's default, 4 + 3 ln n).
    pub population: usize,
    /// Seed of the search itself.
    pub search_seed: u64,
    /// Threads playing matches at once (0: every core).
    pub jobs: usize,
}

/// One generation of the search.
#[derive(Debug, Clone, Serialize)]
pub struct Generation {
    /// 1-based.
    pub generation: usize,
    /// Best mean goal difference seen so far on the training seeds.
    pub best: f64,
    /// CMA-ES's step size.
    pub sigma: f64,
}

/// A parameter set's score on a set of seeds.
#[derive(Debug, Clone, Serialize)]
pub struct Score {
    /// Mean goal difference per match over every opponent and seed.
    pub goal_difference: f64,
    /// Its standard error.
    pub se: f64,
    /// Per opponent: (name, mean goal difference).
    pub per_opponent: Vec<(String, f64)>,
    /// Mean stuck-ball share of the clock.
    pub stuck_share: f64,
}

/// The tuning report.
#[derive(Debug, Clone, Serialize)]
pub struct TuneReport {
    /// Opponents.
    pub opponents: Vec<String>,
    /// Training seeds per opponent.
    pub seeds: u64,
    /// Held-out seeds per opponent.
    pub holdout_seeds: u64,
    /// Matches played in all.
    pub matches: u64,
    /// Per generation.
    pub generations: Vec<Generation>,
    /// Each tuned parameter: (name, default, tuned).
    pub parameters: Vec<(String, f64, f64)>,
    /// The defaults on the training seeds.
    pub default_train: Score,
    /// The tuned set on the training seeds.
    pub tuned_train: Score,
    /// The defaults on the held-out seeds.
    pub default_holdout: Score,
    /// The tuned set on the held-out seeds.
    pub tuned_holdout: Score,
    /// The tuned set as TOML.
    pub tuned_toml: String,
}

/// Maps a point of the unit cube onto the parameter ranges (clamped), on top of `base`.
pub fn params_at(base: &StbcParams, x: &[f64]) -> StbcParams {
    let mut p = base.clone();
    for (t, &u) in TUNABLES.iter().zip(x) {
        (t.set)(&mut p, t.lo + u.clamp(0.0, 1.0) * (t.hi - t.lo));
    }
    p
}

/// `base`'s place in the unit cube.
pub fn point_of(base: &StbcParams) -> Vec<f64> {
    TUNABLES
        .iter()
        .map(|t| (((t.get)(base) - t.lo) / (t.hi - t.lo)).clamp(0.0, 1.0))
        .collect()
}

fn score(
    setup: &TuneSetup,
    params: &StbcParams,
    first: u64,
    seeds: u64,
    played: &mut u64,
) -> crate::Result<Score> {
    let mut all: Vec<f64> = Vec::new();
    let mut per_opponent = Vec::new();
    let mut stuck = 0.0;
    for opp in &setup.opponents {
        let mut cfg = setup.base.clone();
        *cfg.team_mut(Side::Home) = TeamConfig {
            params: Some(params.clone()),
            ..TeamConfig::new("stbc")
        };
        *cfg.team_mut(Side::Away) = TeamConfig::new(opp);
        let r: Vec<MatchResult> = play_seeds(&cfg, first..first + seeds, setup.jobs)?;
        *played += r.len() as u64;
        let gd: Vec<f64> = r.iter().map(|m| m.home as f64 - m.away as f64).collect();
        stuck += r.iter().map(|m| m.stuck_share).sum::<f64>();
        per_opponent.push((opp.clone(), gd.iter().sum::<f64>() / gd.len().max(1) as f64));
        all.extend(gd);
    }
    let (mean, se) = crate::strength::mean_se(&all);
    Ok(Score {
        goal_difference: mean,
        se,
        per_opponent,
        stuck_share: stuck / all.len().max(1) as f64,
    })
}

/// `base` with the named tunables set to the given values (dotted TOML names of
/// [`TUNABLES`], each inside its range): how an outside search (Ray Tune) writes a candidate.
pub fn params_with(base: &StbcParams, values: &[(String, f64)]) -> crate::Result<StbcParams> {
    let mut p = base.clone();
    for (name, v) in values {
        let Some(t) = TUNABLES.iter().find(|t| t.name == name) else {
            let names: Vec<&str> = TUNABLES.iter().map(|t| t.name).collect();
            return Err(format!(
                "unknown tunable '{name}' (expected one of: {})",
                names.join(", ")
            )
            .into());
        };
        if !(v.is_finite() && (t.lo..=t.hi).contains(v)) {
            return Err(format!("{name} must be in {}..={}, got {v}", t.lo, t.hi).into());
        }
        (t.set)(&mut p, *v);
    }
    p.validate()
        .map_err(|e| crate::Error::Invalid(format!("parameters: {e}")))?;
    Ok(p)
}

/// The objective `experiment tune` scores each candidate by: the mean goal difference of
/// `params`'s home team over whole seeded matches from `first` (`seeds` per opponent) against
/// each opponent, with `setup.base`'s robot, rules and noise.
pub fn evaluate(
    setup: &TuneSetup,
    params: &StbcParams,
    first: u64,
    seeds: u64,
) -> crate::Result<Score> {
    if setup.opponents.is_empty() || seeds == 0 {
        return Err("name at least one opponent and at least one seed".into());
    }
    let setup = whole_matches(setup);
    score(&setup, params, first, seeds, &mut 0)
}

/// `setup` with its matches played whole (both halves, the change of ends).
fn whole_matches(setup: &TuneSetup) -> TuneSetup {
    let mut base = setup.base.clone();
    base.duration = Some(crate::strength::whole_match_cap(&base));
    TuneSetup {
        base,
        ..setup.clone()
    }
}

/// Runs the search from the `stbc` defaults and compares the result on held-out seeds.
/// `progress` hears about every generation.
pub fn tune(setup: &TuneSetup, mut progress: impl FnMut(&Generation)) -> crate::Result<TuneReport> {
    if setup.opponents.is_empty() {
        return Err("name at least one opponent".into());
    }
    if setup.seeds == 0 || setup.holdout_seeds == 0 || setup.generations == 0 {
        return Err("--seeds, --holdout-seeds and --generations must be at least 1".into());
    }
    let holdout = setup.holdout_first..setup.holdout_first + setup.holdout_seeds;
    let train = setup.first_seed..setup.first_seed + setup.seeds;
    if holdout.start < train.end && train.start < holdout.end {
        return Err("the held-out seeds overlap the training seeds".into());
    }
    let setup = whole_matches(setup);
    let defaults = StbcParams::default();
    let mut played = 0u64;
    let start = point_of(&defaults);
    let mut opts = CMAESOptions::new(start.clone(), 0.2)
        .max_generations(setup.generations)
        .seed(setup.search_seed);
    if setup.population > 0 {
        opts = opts.population_size(setup.population.max(2));
    }
    let default_train = score(
        &setup,
        &defaults,
        setup.first_seed,
        setup.seeds,
        &mut played,
    )?;
    // The search's own state, shared with the objective CMA-ES holds.
    let best = RefCell::new((default_train.goal_difference, start.clone()));
    let failure: RefCell<Option<crate::Error>> = RefCell::new(None);
    let counted = Cell::new(played);
    let mut generations = Vec::new();
    {
        let objective = |x: &DVector<f64>| -> f64 {
            if failure.borrow().is_some() {
                return f64::INFINITY;
            }
            let u: Vec<f64> = x.iter().copied().collect();
            // Leaving the cube costs in proportion, so the search stays inside it.
            let outside: f64 = u.iter().map(|v| (v - v.clamp(0.0, 1.0)).abs()).sum();
            let p = params_at(&defaults, &u);
            if p.validate().is_err() {
                return 100.0 + outside;
            }
            let mut n = counted.get();
            let r = score(&setup, &p, setup.first_seed, setup.seeds, &mut n);
            counted.set(n);
            match r {
                Ok(s) => {
                    let mut b = best.borrow_mut();
                    if s.goal_difference > b.0 {
                        *b = (
                            s.goal_difference,
                            u.iter().map(|v| v.clamp(0.0, 1.0)).collect(),
                        );
                    }
                    -s.goal_difference + outside
                }
                Err(e) => {
                    *failure.borrow_mut() = Some(e);
                    f64::INFINITY
                }
            }
        };
        let mut cmaes = opts
            .build(objective)
            .map_err(|e| crate::Error::Invalid(format!("CMA-ES options: {e:?}")))?;
        for g in 1..=setup.generations {
            let done = cmaes.next();
            let gen = Generation {
                generation: g,
                best: best.borrow().0,
                sigma: cmaes.sigma(),
            };
            progress(&gen);
            generations.push(gen);
            if done.is_some() {
                break;
            }
        }
    }
    if let Some(e) = failure.into_inner() {
        return Err(e);
    }
    played = counted.get();
    let (_, x) = best.into_inner();
    let mut tuned = params_at(&defaults, &x);
    tuned.name = "tuned".into();
    let tuned_train = score(&setup, &tuned, setup.first_seed, setup.seeds, &mut played)?;
    let default_holdout = score(
        &setup,
        &defaults,
        holdout.start,
        setup.holdout_seeds,
        &mut played,
    )?;
    let tuned_holdout = score(
        &setup,
        &tuned,
        holdout.start,
        setup.holdout_seeds,
        &mut played,
    )?;
    let parameters = TUNABLES
        .iter()
        .map(|t| (t.name.to_string(), (t.get)(&defaults), (t.get)(&tuned)))
        .collect();
    Ok(TuneReport {
        opponents: setup.opponents.clone(),
        seeds: setup.seeds,
        holdout_seeds: setup.holdout_seeds,
        matches: played,
        generations,
        parameters,
        default_train,
        tuned_train,
        default_holdout,
        tuned_holdout,
        tuned_toml: tuned.to_toml(),
    })
}

/// The tuning report as text.
pub fn tune_text(r: &TuneReport) -> String {
    let mut s = format!(
        "stbc tuned by CMA-ES against {} ({} training seeds, {} held-out seeds each; {} matches)\n",
        r.opponents.join(", "),
        r.seeds,
        r.holdout_seeds,
        r.matches
    );
    for g in &r.generations {
        s.push_str(&format!(
            "  generation {:>2}: best {:+.2} goals a match, step {:.3}\n",
            g.generation, g.best, g.sigma
        ));
    }
    s.push_str("  parameter                     default     tuned\n");
    for (n, d, t) in &r.parameters {
        s.push_str(&format!("  {n:<28}  {d:>7.2}  {t:>8.2}\n"));
    }
    let line = |name: &str, sc: &Score| {
        let per: Vec<String> = sc
            .per_opponent
            .iter()
            .map(|(o, g)| format!("{o} {g:+.2}"))
            .collect();
        format!(
            "  {name:<22} {:+.2} ± {:.2} goals a match ({}), stuck ball {:.1} %\n",
            sc.goal_difference,
            sc.se,
            per.join(", "),
            sc.stuck_share * 100.0
        )
    };
    s.push_str(&line("defaults, training", &r.default_train));
    s.push_str(&line("tuned, training", &r.tuned_train));
    s.push_str(&line("defaults, held out", &r.default_holdout));
    s.push_str(&line("tuned, held out", &r.tuned_holdout));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_cube_maps_onto_the_ranges_and_back() {
        let d = StbcParams::default();
        let x = point_of(&d);
        let p = params_at(&d, &x);
        for t in &TUNABLES {
            assert!(((t.get)(&p) - (t.get)(&d)).abs() < 1e-9, "{}", t.name);
        }
        let lo = params_at(&d, &vec![-1.0; TUNABLES.len()]);
        let hi = params_at(&d, &vec![2.0; TUNABLES.len()]);
        for t in &TUNABLES {
            assert_eq!(((t.get)(&lo), (t.get)(&hi)), (t.lo, t.hi), "{}", t.name);
        }
    }

    #[test]
    fn a_small_search_runs_and_compares_on_held_out_seeds() {
        let mut base = MatchConfig::default();
        base.referee.half_duration = 5.0;
        let setup = TuneSetup {
            base,
            opponents: vec!["chaser".into()],
            seeds: 1,
            first_seed: 1,
            holdout_seeds: 1,
            holdout_first: 100,
            generations: 2,
            population: 3,
            search_seed: 7,
            jobs: 2,
        };
        let mut seen = 0;
        let r = tune(&setup, |_| seen += 1).unwrap();
        assert_eq!((seen, r.generations.len()), (2, 2));
        // Defaults once, 2 × 3 candidates, the tuned set on training, both on held-out seeds.
        assert_eq!(r.matches, 1 + 6 + 1 + 2);
        // The tuned set is never worse than the defaults on the seeds it was chosen on.
        assert!(r.tuned_train.goal_difference >= r.default_train.goal_difference);
        let back = StbcParams::from_toml(&r.tuned_toml).unwrap();
        assert_eq!(back.name, "tuned");
        let overlap = TuneSetup {
            holdout_first: 1,
            ..setup
        };
        assert!(tune(&overlap, |_| {}).is_err());
    }
}
