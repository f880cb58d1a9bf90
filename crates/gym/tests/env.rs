//! The environments from Rust: seeded determinism, the vector environment against single
//! ones on any number of threads, auto-reset, the team frame of the away agents, errors.

use robosoc_gym::{Controlled, Env, EnvConfig, VecEnv};

fn actions(step: usize, k: usize, n: usize) -> Vec<f32> {
    // A fixed, varied action sequence (no RNG needed to repeat it).
    (0..n)
        .map(|i| (((step * 7 + k * 13 + i * 5) % 21) as f32 - 10.0) / 10.0)
        .collect()
}

fn play(env: &mut Env, seed: u64, steps: usize) -> Vec<f32> {
    let mut out = env.reset(Some(seed)).unwrap();
    for s in 0..steps {
        let a = actions(s, 0, env.action_len());
        let st = env.step(&a).unwrap();
        out.extend(&st.obs);
        out.extend(&st.rewards);
        if st.terminated || st.truncated {
            out.extend(env.reset(None).unwrap());
        }
    }
    out
}

#[test]
fn the_same_seed_plays_the_same_episode_and_another_does_not() {
    let cfg = EnvConfig {
        opponent: "chaser".into(),
        ..EnvConfig::default()
    };
    let mut e = Env::new(cfg).unwrap();
    let a = play(&mut e, 5, 400);
    let b = play(&mut e, 5, 400);
    let c = play(&mut e, 6, 400);
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(e.obs_len(), 40);
    assert_eq!(e.action_len(), 2);
}

#[test]
fn a_vector_environment_plays_what_single_ones_play_on_any_number_of_threads() {
    let cfg = EnvConfig {
        max_steps: 50,
        ..EnvConfig::default()
    };
    let seeds = [1u64, 2, 3, 4, 5];
    let mut singles: Vec<Env> = seeds
        .iter()
        .map(|_| Env::new(cfg.clone()).unwrap())
        .collect();
    let mut want_first = Vec::new();
    for (e, &s) in singles.iter_mut().zip(&seeds) {
        want_first.extend(e.reset(Some(s)).unwrap());
    }
    let mut runs = Vec::new();
    for threads in [1, 2, 3] {
        let mut v = VecEnv::new(&cfg, seeds.len(), threads).unwrap();
        assert_eq!(v.reset(&seeds).unwrap(), want_first);
        let mut trace = Vec::new();
        let mut ends = 0;
        for step in 0..120 {
            let a: Vec<f32> = (0..seeds.len()).flat_map(|k| actions(step, k, 2)).collect();
            let s = v.step(&a).unwrap();
            ends += s
                .terminated
                .iter()
                .zip(&s.truncated)
                .filter(|(a, b)| **a || **b)
                .count();
            trace.push(s);
        }
        // 120 steps with a limit of 50: every environment ended at least twice.
        assert!(ends >= 2 * seeds.len(), "{ends} episode ends");
        runs.push(trace);
    }
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
    // And each column of the vector run is the single environment's own run.
    for (k, e) in singles.iter_mut().enumerate() {
        for (step, s) in runs[0].iter().enumerate() {
            let st = e.step(&actions(step, k, 2)).unwrap();
            let obs = &s.obs[k * 40..(k + 1) * 40];
            if st.terminated || st.truncated {
                assert_eq!(&s.final_obs[k * 40..(k + 1) * 40], &st.obs[..]);
                assert_eq!(obs, &e.reset(None).unwrap()[..]);
            } else {
                assert_eq!(obs, &st.obs[..]);
            }
            assert_eq!(s.rewards[k], st.rewards[0]);
        }
    }
}

#[test]
fn every_robot_an_agent_each_in_its_own_team_frame() {
    let cfg = EnvConfig {
        controlled: Controlled::All,
        ..EnvConfig::default()
    };
    let mut e = Env::new(cfg).unwrap();
    assert_eq!(e.agents(), 6);
    assert_eq!(e.action_len(), 12);
    assert_eq!(e.agent_names()[3], "away_0");
    let obs = e.reset(Some(9)).unwrap();
    assert_eq!(obs.len(), 6 * 40);
    let (home0, away0) = (&obs[..40], &obs[3 * 40..4 * 40]);
    for i in 0..4 {
        assert!((home0[i] + away0[i]).abs() < 1e-6, "ball value {i}");
    }
    let st = e.step(&[0.3; 12]).unwrap();
    assert_eq!(st.rewards.len(), 6);
}

#[test]
fn bad_settings_and_calls_are_errors_that_say_what() {
    let bad = |cfg: EnvConfig| {
        Env::new(cfg)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    assert!(bad(EnvConfig {
        rules: "fifa".into(),
        ..EnvConfig::default()
    })
    .contains("unknown rules"));
    assert!(bad(EnvConfig {
        opponent: "nobody".into(),
        ..EnvConfig::default()
    })
    .contains("unknown team"));
    assert!(bad(EnvConfig {
        frame_skip: 0,
        ..EnvConfig::default()
    })
    .contains("frame_skip"));
    assert!(bad(EnvConfig {
        deadzone: f64::NAN,
        ..EnvConfig::default()
    })
    .contains("deadzone"));
    assert!(EnvConfig::from_json(r#"{"opponnent": "chaser"}"#)
        .unwrap_err()
        .to_string()
        .contains("unknown field `opponnent`"));
    let mut e = Env::new(EnvConfig::default()).unwrap();
    assert!(e
        .step(&[0.0, 0.0])
        .unwrap_err()
        .to_string()
        .contains("reset"));
    e.reset(Some(0)).unwrap();
    assert!(e
        .step(&[0.0])
        .unwrap_err()
        .to_string()
        .contains("expected 2"));
    assert!(e
        .step(&[f32::NAN, 0.0])
        .unwrap_err()
        .to_string()
        .contains("finite"));
    assert!(VecEnv::new(&EnvConfig::default(), 0, 1).is_err());
}
