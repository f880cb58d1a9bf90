//! Criterion benchmarks of the tracking stage: one scalar g-h update, and a whole frame of the
//! g-h tracker and the raw baseline with 5 v 5 robots and a ball (11 objects).

use criterion::{criterion_group, criterion_main, Criterion};
use robosoc_geom::FRAME_DT;
use robosoc_track::{
    FilterParams, GhFilter, GhTracker, GhkFilter, RawTracker, TrackConfig, Tracker,
};
use robosoc_types::{DetectionBall, DetectionFrame, DetectionRobot};
use std::hint::black_box;

fn frame(n: u64) -> DetectionFrame {
    let t = n as f64 * FRAME_DT;
    let robot = |k: usize, id: bool| DetectionRobot {
        confidence: 1.0,
        robot_id: id.then_some(k as u32),
        x: -0.6 + 0.25 * k as f64 + 0.3 * t.sin(),
        y: 0.4 * (t + k as f64).cos(),
        orientation: id.then_some((t + k as f64).sin()),
        pixel_x: 0.0,
        pixel_y: 0.0,
        height: 0.075,
    };
    DetectionFrame {
        frame_number: n,
        t_capture: t,
        robots_home: (0..5).map(|k| robot(k, true)).collect(),
        // Opponents without id patches: the tracker associates them by position.
        robots_away: (0..5).map(|k| robot(k, false)).collect(),
        balls: vec![DetectionBall {
            confidence: 1.0,
            area: 40,
            x: 0.5 * t.cos(),
            y: 0.3 * t.sin(),
            z: 0.02,
            pixel_x: 0.0,
            pixel_y: 0.0,
        }],
        ..Default::default()
    }
}

fn filters(c: &mut Criterion) {
    let mut f = GhFilter::new(0.8, 0.2, FRAME_DT);
    let mut y = 0.0;
    c.bench_function("g-h update (scalar)", |b| {
        b.iter(|| {
            y += 0.001;
            black_box(f.update(black_box(y)))
        })
    });
    let mut k = GhkFilter::new(FilterParams::ghk(0.8, 0.5, 0.05), FRAME_DT);
    c.bench_function("g-h-k update (scalar)", |b| {
        b.iter(|| {
            y += 0.001;
            black_box(k.update(black_box(y)))
        })
    });
}

fn trackers(c: &mut Criterion) {
    let frames: Vec<DetectionFrame> = (0..600).map(frame).collect();
    let mut gh = GhTracker::new(TrackConfig::default());
    let mut raw = RawTracker::new();
    let mut i = 0usize;
    c.bench_function("gh tracker frame (11 objects)", |b| {
        b.iter(|| {
            let mut f = frames[i % frames.len()].clone();
            f.frame_number = i as u64;
            i += 1;
            black_box(gh.update(&f))
        })
    });
    let mut i = 0usize;
    c.bench_function("raw tracker frame (11 objects)", |b| {
        b.iter(|| {
            let mut f = frames[i % frames.len()].clone();
            f.frame_number = i as u64;
            i += 1;
            black_box(raw.update(&f))
        })
    });
}

criterion_group!(benches, filters, trackers);
criterion_main!(benches);
