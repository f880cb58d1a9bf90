//! Criterion benchmarks of the simulator's two hot paths: one 60 Hz physics frame and one
//! rendered camera frame. `robosoc bench` measures whole matches; these isolate the parts.

use criterion::{criterion_group, criterion_main, Criterion};
use robosoc_geom::{FieldPreset, RobotId, Side, Vec2, WheelSpeeds};
use robosoc_sim::{Camera, CameraConfig, PhysicsParams, Referee, RefereeConfig, Simulator};
use std::hint::black_box;

fn world(preset: FieldPreset) -> Simulator {
    let n = preset.robots_per_team() as u8;
    let ids: Vec<_> = [Side::Home, Side::Away]
        .iter()
        .flat_map(|&s| (0..n).map(move |k| RobotId::new(s, k)))
        .collect();
    let mut sim = Simulator::new(preset.geometry(), PhysicsParams::default(), &ids);
    Referee::new(RefereeConfig::default()).start(&mut sim);
    for (k, id) in ids.iter().enumerate() {
        sim.set_command(*id, WheelSpeeds::new(0.5 + 0.1 * k as f64, 0.8));
    }
    sim.place_ball(Vec2::ZERO, Vec2::new(1.0, 0.3));
    sim
}

fn physics(c: &mut Criterion) {
    for preset in [FieldPreset::Vsss3v3, FieldPreset::Vsss5v5] {
        let mut sim = world(preset);
        c.bench_function(&format!("physics frame {}", preset.name()), |b| {
            b.iter(|| {
                sim.step();
                black_box(sim.ball_state());
            })
        });
    }
}

fn render(c: &mut Criterion) {
    let sim = world(FieldPreset::Vsss3v3);
    let state = sim.state();
    for (w, h) in [(320, 240), (640, 480)] {
        let cfg = CameraConfig {
            width: w,
            height: h,
            ..CameraConfig::default()
        };
        let mut cam = Camera::new(cfg, sim.field(), 0.075, 0.02135, 1).unwrap();
        let mut img = image::RgbImage::new(w, h);
        c.bench_function(&format!("render {w}x{h}"), |b| {
            b.iter(|| black_box(cam.render_into(&state, None, &mut img)))
        });
    }
}

criterion_group!(benches, physics, render);
criterion_main!(benches);
