//! Criterion benchmark: one frame of each controller for ten robots (the target is
//! well under 20 µs for all ten).

use criterion::{criterion_group, criterion_main, Criterion};
use robosoc_geom::{Pose, RobotId, Side, Vec2};
use robosoc_motion::{make_controller, Intent, ProportionalParams, ThesisParams, CONTROLLER_NAMES};
use robosoc_types::TrackedRobot;
use std::hint::black_box;

fn robots(frame: u32) -> Vec<TrackedRobot> {
    (0..10u8)
        .map(|k| {
            let s = frame as f64 * 0.01 + k as f64;
            TrackedRobot {
                id: RobotId::new(if k < 5 { Side::Home } else { Side::Away }, k % 5),
                pose: Pose::new(0.6 * s.sin(), 0.5 * (1.3 * s).cos(), (0.7 * s).sin() * 3.0),
                vel: Vec2::new(0.3, -0.2),
                omega: 0.5,
                visible: true,
                missing_frames: 0,
                health: Default::default(),
            }
        })
        .collect()
}

fn controllers(c: &mut Criterion) {
    let frames: Vec<Vec<TrackedRobot>> = (0..100).map(robots).collect();
    let intent = Intent::GoToPose {
        target: Vec2::new(0.3, 0.1),
        heading: 0.4,
        final_speed: 0.0,
    };
    for name in CONTROLLER_NAMES {
        let mut ctl = make_controller(
            name,
            &ProportionalParams::default(),
            &ThesisParams::default(),
        )
        .unwrap();
        let mut i = 0usize;
        c.bench_function(&format!("{name}: one frame, 10 robots"), |b| {
            b.iter(|| {
                let f = &frames[i % frames.len()];
                i += 1;
                for r in f {
                    black_box(ctl.wheels(r, &intent));
                }
            })
        });
    }
}

criterion_group!(benches, controllers);
criterion_main!(benches);
