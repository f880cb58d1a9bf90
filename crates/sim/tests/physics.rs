//! Physics invariants of the simulator (issue: foundation, item 9).

use robosoc_geom::{FieldPreset, Pose, RobotId, Side, Vec2, WheelSpeeds};
use robosoc_sim::{PhysicsParams, Simulator};

fn one_robot(params: PhysicsParams) -> (Simulator, RobotId) {
    let id = RobotId::new(Side::Home, 0);
    let mut sim = Simulator::new(FieldPreset::Vsss3v3.geometry(), params, &[id]);
    sim.place_robot(id, Pose::new(-0.4, 0.0, 0.0));
    sim.place_ball(Vec2::new(0.5, 0.5), Vec2::ZERO);
    (sim, id)
}

#[test]
fn equal_wheel_speeds_drive_straight() {
    let (mut sim, id) = one_robot(PhysicsParams::default());
    sim.set_command(id, WheelSpeeds::new(0.8, 0.8));
    for _ in 0..60 {
        sim.step();
    }
    let s = sim.robot_state(id).unwrap();
    assert!(s.pose.y.abs() < 1e-4, "drifted sideways: {}", s.pose.y);
    assert!(s.pose.theta.abs() < 1e-4, "turned: {}", s.pose.theta);
    // First-order motor with τ = 40 ms: distance after 1 s is v (t − τ (1 − e^{−t/τ})) = 0.768 m.
    let travelled = s.pose.x + 0.4;
    assert!((travelled - 0.768).abs() < 0.01, "travelled {travelled}");
    assert!((s.vel.x - 0.8).abs() < 1e-3);
}

#[test]
fn opposite_wheel_speeds_turn_on_the_spot() {
    let (mut sim, id) = one_robot(PhysicsParams::default());
    sim.set_command(id, WheelSpeeds::new(-0.3, 0.3));
    let mut max_offset: f64 = 0.0;
    for _ in 0..120 {
        sim.step();
        let p = sim.robot_state(id).unwrap().pose.position();
        max_offset = max_offset.max(p.distance(Vec2::new(-0.4, 0.0)));
    }
    let s = sim.robot_state(id).unwrap();
    assert!(max_offset < 1e-3, "centre moved {max_offset} m");
    let expected = 0.6 / PhysicsParams::default().robot.wheel_base;
    assert!(
        (s.omega - expected).abs() / expected < 0.01,
        "ω = {}",
        s.omega
    );
}

#[test]
fn saturation_limits_top_speed() {
    let (mut sim, id) = one_robot(PhysicsParams::default());
    sim.set_command(id, WheelSpeeds::new(5.0, 5.0));
    for _ in 0..30 {
        sim.step();
    }
    let v = sim.robot_state(id).unwrap().vel.norm();
    assert!(v <= 1.6 + 1e-6 && v > 1.5, "v = {v}");
}

#[test]
fn traction_limits_acceleration() {
    let mut params = PhysicsParams::default();
    params.robot.motor_time_constant = 0.0; // an instant motor: only the tyres limit
    let (mut sim, id) = one_robot(params.clone());
    sim.set_command(id, WheelSpeeds::new(1.5, 1.5));
    sim.step();
    let v = sim.robot_state(id).unwrap().vel.x;
    let limit = params.robot.traction_mu * 9.81 / 60.0;
    assert!(
        (v - limit).abs() < 1e-3,
        "v after one frame {v}, traction limit {limit}"
    );
}

#[test]
fn free_ball_decelerates_at_configured_rate() {
    let (mut sim, _) = one_robot(PhysicsParams::default());
    sim.place_ball(Vec2::new(-0.3, 0.3), Vec2::new(1.0, 0.0));
    for _ in 0..60 {
        sim.step();
    }
    let b = sim.ball_state();
    assert!(
        (b.vel.norm() - 0.7).abs() < 2e-3,
        "speed after 1 s {}",
        b.vel.norm()
    );
    // s = v t − a t²/2 = 0.85 m.
    assert!((b.pos.x - (-0.3 + 0.85)).abs() < 5e-3, "x = {}", b.pos.x);
    assert!((b.pos.y - 0.3).abs() < 1e-4);
    // And it stops, rather than reversing.
    for _ in 0..300 {
        sim.step();
    }
    assert_eq!(sim.ball_state().vel.norm(), 0.0);
}

#[test]
fn ball_bounces_off_wall_with_configured_restitution() {
    let mut params = PhysicsParams::default();
    params.ball.rolling_deceleration = 0.0;
    let (mut sim, _) = one_robot(params);
    sim.place_ball(Vec2::new(0.2, 0.4), Vec2::new(0.0, 1.2));
    let mut before = 0.0;
    let mut after = None;
    for _ in 0..60 {
        let v = sim.ball_state().vel.y;
        sim.step();
        let v2 = sim.ball_state().vel.y;
        if v > 0.0 && v2 < 0.0 {
            before = v;
            after = Some(v2);
            break;
        }
    }
    let after = after.expect("ball never bounced");
    let e = -after / before;
    assert!((e - 0.7).abs() < 0.03, "restitution {e}");
}

#[test]
fn energy_does_not_grow_without_commands() {
    let ids: Vec<_> = (0..3)
        .flat_map(|n| [RobotId::new(Side::Home, n), RobotId::new(Side::Away, n)])
        .collect();
    let mut sim = Simulator::new(
        FieldPreset::Vsss3v3.geometry(),
        PhysicsParams::default(),
        &ids,
    );
    for (k, &id) in ids.iter().enumerate() {
        sim.place_robot(
            id,
            Pose::new(-0.5 + 0.2 * k as f64, 0.1 * k as f64 - 0.2, k as f64),
        );
        sim.set_robot_velocity(id, Vec2::new(0.8 - 0.3 * k as f64, 0.2), 3.0);
    }
    sim.place_ball(Vec2::new(0.0, 0.0), Vec2::new(2.0, 1.3));
    let mut e = sim.kinetic_energy();
    for frame in 0..600 {
        sim.step();
        let e2 = sim.kinetic_energy();
        assert!(e2 <= e + 1e-6, "energy grew at frame {frame}: {e} → {e2}");
        e = e2;
    }
}

#[test]
fn same_inputs_give_identical_trajectories() {
    let run = || {
        let ids: Vec<_> = (0..3)
            .flat_map(|n| [RobotId::new(Side::Home, n), RobotId::new(Side::Away, n)])
            .collect();
        let mut sim = Simulator::new(
            FieldPreset::Vsss3v3.geometry(),
            PhysicsParams::default(),
            &ids,
        );
        sim.place_ball(Vec2::new(0.1, 0.05), Vec2::new(-1.0, 0.4));
        let mut out = Vec::new();
        for f in 0..300u32 {
            for (k, &id) in ids.iter().enumerate() {
                let a = ((f as usize * 7 + k * 13) % 17) as f64 / 17.0;
                sim.set_command(id, WheelSpeeds::new(1.4 * a - 0.3, 1.0 - a));
            }
            sim.step();
            let s = sim.state();
            for r in &s.robots {
                out.push(r.pose.x.to_bits() ^ r.pose.y.to_bits() ^ r.pose.theta.to_bits());
            }
            out.push(s.ball.pos.x.to_bits() ^ s.ball.pos.y.to_bits());
        }
        out
    };
    assert_eq!(run(), run());
}

#[test]
fn firasim_profile_ramps_at_its_fitted_rate_and_turns_right_on_the_left_wheel() {
    use robosoc_sim::RobotProfile;
    let p = RobotProfile::firasim();
    let id = RobotId::new(Side::Home, 0);
    let mk = || {
        let mut sim =
            Simulator::with_step(FieldPreset::Vsss3v3.geometry(), p.physics(8), &[id], 0.016);
        sim.place_robot(id, Pose::new(0.0, 0.0, 0.0));
        sim
    };
    // Both wheels at 0.8 m/s: one step of dead time, then +1.257 m/s² (FIRASim: 1.25-1.26).
    let mut sim = mk();
    sim.set_command(id, WheelSpeeds::new(0.8, 0.8));
    sim.step();
    assert!(sim.robot_state(id).unwrap().vel.norm() < 1e-6, "dead time");
    for _ in 0..10 {
        sim.step();
    }
    let v = sim.robot_state(id).unwrap().vel.x;
    assert!((v - 10.0 * 0.016 * 1.2572).abs() < 0.01, "{v}");
    // Left wheel only: clockwise (theta decreasing), as FIRASim's recordings show.
    let mut sim = mk();
    sim.set_command(id, WheelSpeeds::new(0.4, 0.0));
    for _ in 0..40 {
        sim.step();
    }
    let s = sim.robot_state(id).unwrap();
    assert!(s.omega < -4.0 && s.pose.theta < 0.0, "{s:?}");
}
