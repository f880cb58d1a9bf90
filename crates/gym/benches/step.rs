//! One environment step from Rust (no Python): what the Python wrappers add is measured by
//! `bench/rsoccer_compare.py`.

use criterion::{criterion_group, criterion_main, Criterion};
use robosoc_gym::{Env, EnvConfig};

fn step(c: &mut Criterion) {
    for (name, opponent) in [("ou", "ou"), ("stbc", "stbc")] {
        let cfg = EnvConfig {
            opponent: opponent.into(),
            ..EnvConfig::default()
        };
        let mut env = Env::new(cfg).expect("env");
        env.reset(Some(0)).expect("reset");
        let mut k = 0u32;
        c.bench_function(&format!("gym step, opponents {name}"), |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                let a = [((k % 7) as f32 - 3.0) / 3.0, ((k % 5) as f32 - 2.0) / 2.0];
                let s = env.step(&a).expect("step");
                if s.terminated || s.truncated {
                    env.reset(None).expect("reset");
                }
            })
        });
    }
    let mut env = Env::new(EnvConfig::default()).expect("env");
    c.bench_function("gym reset (a new seeded match)", |b| {
        b.iter(|| env.reset(None).expect("reset"))
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
