//! Byte-level golden tests: robosoc's encoders must produce exactly the bytes Google's protobuf
//! package produces from the public definitions (`tools/protocols/golden.py` wrote
//! `tests/golden/*.bin`), and decode those bytes back to the same values.

use prost::Message;
use robosoc_geom::{BallState, Pose, RobotId, RobotState, Side, Vec2, WheelSpeeds, WorldState};
use robosoc_league::ecosystem::{
    SslFieldCicularArc, SslFieldLineSegment, SslGeometryCameraCalibration, SslGeometryData,
    SslGeometryFieldSize, Vector2f,
};
use robosoc_league::fira::{self, Colour};
use robosoc_league::{ssl, vssref};
use robosoc_vision::{DetectionBall, DetectionFrame, DetectionRobot};

fn golden(name: &str) -> Vec<u8> {
    let path = format!("{}/tests/golden/{name}.bin", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn detection() -> DetectionFrame {
    DetectionFrame {
        frame_number: 42,
        t_capture: 1.5,
        t_sent: 1.5125,
        camera_id: 1,
        balls: vec![DetectionBall {
            confidence: 0.875,
            area: 37,
            x: 0.1235,
            y: -0.45625,
            z: 0.0215,
            pixel_x: 320.5,
            pixel_y: 240.25,
        }],
        robots_home: vec![
            DetectionRobot {
                confidence: 0.75,
                robot_id: Some(2),
                x: 0.010,
                y: 0.020,
                orientation: Some(-3.0),
                pixel_x: 1.0,
                pixel_y: 2.0,
                height: 0.075,
            },
            DetectionRobot {
                confidence: 0.5,
                robot_id: None,
                x: 0.005,
                y: 0.006,
                orientation: None,
                pixel_x: 7.0,
                pixel_y: 8.0,
                height: 0.0,
            },
        ],
        robots_away: vec![DetectionRobot {
            confidence: 1.0,
            robot_id: Some(0),
            x: -0.3,
            y: 0.2,
            orientation: Some(1.25),
            pixel_x: 100.0,
            pixel_y: 120.0,
            height: 0.075,
        }],
        pixels_processed: 0,
    }
}

#[test]
fn ssl_detection_bytes_are_ssl_visions() {
    let bytes = ssl::encode(Some(ssl::detection_to_ssl(&detection())), None);
    assert_eq!(bytes, golden("ssl_detection"));
    // And back: the same frame, to f32 precision.
    let p = ssl::decode(&golden("ssl_detection")).unwrap();
    let d = ssl::ssl_to_detection(p.detection.as_ref().unwrap(), ssl::HomeColour::Blue);
    let want = detection();
    assert_eq!(d.frame_number, 42);
    assert_eq!(d.camera_id, 1);
    assert_eq!(d.robots_home.len(), 2);
    assert_eq!(d.robots_away.len(), 1);
    assert!((d.balls[0].x - want.balls[0].x).abs() < 1e-6);
    assert!((d.robots_away[0].y - 0.2).abs() < 1e-6);
    assert_eq!(d.robots_home[0].robot_id, Some(2));
    assert_eq!(d.robots_home[1].orientation, None);
    // Read as a team in yellow, the colours swap.
    let y = ssl::ssl_to_detection(p.detection.as_ref().unwrap(), ssl::HomeColour::Yellow);
    assert_eq!(y.robots_home.len(), 1);
}

#[test]
fn ssl_geometry_bytes_are_ssl_visions() {
    let v = |x: f32, y: f32| Vector2f { x, y };
    let g = SslGeometryData {
        field: SslGeometryFieldSize {
            field_length: 1500,
            field_width: 1300,
            goal_width: 400,
            goal_depth: 100,
            boundary_width: 25,
            field_lines: vec![SslFieldLineSegment {
                name: "HalfwayLine".into(),
                p1: v(0.0, -650.0),
                p2: v(0.0, 650.0),
                thickness: 5.0,
            }],
            field_arcs: vec![SslFieldCicularArc {
                name: "CenterCircle".into(),
                center: v(0.0, 0.0),
                radius: 200.0,
                a1: 0.0,
                a2: 6.25,
                thickness: 5.0,
            }],
        },
        calib: vec![SslGeometryCameraCalibration {
            camera_id: 1,
            focal_length: 500.0,
            principal_point_x: 319.5,
            principal_point_y: 239.5,
            distortion: 0.0,
            q0: 1.0,
            q1: 0.0,
            q2: 0.0,
            q3: 0.0,
            tx: -375.0,
            ty: 0.0,
            tz: 2000.0,
            derived_camera_world_tx: Some(375.0),
            derived_camera_world_ty: Some(0.0),
            derived_camera_world_tz: Some(2000.0),
        }],
    };
    assert_eq!(ssl::encode(None, Some(g.clone())), golden("ssl_geometry"));
    let back = ssl::decode(&golden("ssl_geometry")).unwrap();
    assert_eq!(back.geometry, Some(g.clone()));
    let field =
        ssl::field_from_geometry(&g, &robosoc_geom::FieldPreset::Vsss3v3.geometry()).unwrap();
    assert_eq!(
        (field.length, field.width, field.goal_width),
        (1.5, 1.3, 0.4)
    );
    // Our own geometry of the VSSS field carries the touch, goal and halfway lines.
    let ours = ssl::geometry(&robosoc_geom::FieldPreset::Vsss3v3.geometry(), &[]);
    assert_eq!(ours.field.field_length, 1500);
    assert!(ours
        .field
        .field_lines
        .iter()
        .any(|l| l.name == "HalfwayLine"));
}

fn world() -> WorldState {
    WorldState {
        frame: 7,
        time: 7.0 / 60.0,
        robots: vec![
            RobotState {
                id: RobotId::new(Side::Home, 0),
                pose: Pose::new(-0.5, 0.0625, 1.5),
                vel: Vec2::new(0.25, 0.0),
                omega: -2.0,
            },
            RobotState {
                id: RobotId::new(Side::Away, 1),
                pose: Pose::new(0.375, -0.25, -0.75),
                vel: Vec2::ZERO,
                omega: 0.0,
            },
        ],
        ball: BallState {
            pos: Vec2::new(0.25, -0.125),
            vel: Vec2::new(1.5, -0.5),
        },
    }
}

#[test]
fn fira_environment_bytes_are_firasims() {
    let field = robosoc_geom::FieldPreset::Vsss3v3.geometry();
    // Seven 16 ms steps: FIRASim's `step` is its simulated time in ms.
    let env = fira::environment(fira::step_ms(7, 0.016), &world(), &field, 2, 1);
    assert_eq!(env.step, 112);
    assert_eq!(env.frame.as_ref().unwrap().ball.as_ref().unwrap().z, 0.0215);
    assert_eq!(env.encode_to_vec(), golden("fira_environment"));
    let back = fira::decode_environment(&golden("fira_environment")).unwrap();
    assert_eq!(back, env);
    // As the yellow team sees it: its robot is "home", blue is the opponent.
    let d = fira::environment_to_detection(&back, Colour::Yellow, 0.0);
    assert_eq!(d.robots_home.len(), 1);
    assert_eq!(d.robots_home[0].robot_id, Some(1));
    assert_eq!(d.robots_away[0].x, -0.5);
    let f = fira::field_geometry(back.field.as_ref().unwrap(), &field).unwrap();
    assert_eq!(f, field);
}

#[test]
fn fira_command_bytes_are_firasims() {
    let p = fira::commands_packet(
        Colour::Yellow,
        &[
            (0, WheelSpeeds::new(0.26, -0.13)),
            (2, WheelSpeeds::new(0.5, 0.5)),
        ],
        fira::WHEEL_RADIUS,
    );
    assert_eq!(p.encode_to_vec(), golden("fira_commands"));
    let back = fira::decode_packet(&golden("fira_commands")).unwrap();
    let w = fira::packet_wheels(&back, fira::WHEEL_RADIUS);
    assert_eq!(w[0].0, RobotId::new(Side::Away, 0));
    assert!((w[0].1.left - 0.26).abs() < 1e-12 && (w[0].1.right + 0.13).abs() < 1e-12);
    assert_eq!(w[1].0.number, 2);
}

#[test]
fn fira_replacement_bytes_are_firasims() {
    let p = fira::replacement_packet(
        &[
            (RobotId::new(Side::Home, 1), Pose::new(-0.3, 0.2, 0.5)),
            (RobotId::new(Side::Away, 0), Pose::new(0.7, 0.0, -1.0)),
        ],
        Some((Vec2::new(0.1, -0.2), Vec2::ZERO)),
    );
    assert_eq!(p.encode_to_vec(), golden("fira_replacement"));
    let back =
        fira::packet_placement(&fira::decode_packet(&golden("fira_replacement")).unwrap()).unwrap();
    assert_eq!(back.ball, Some((Vec2::new(0.1, -0.2), Vec2::ZERO)));
    assert_eq!(back.robots[1].0, RobotId::new(Side::Away, 0));
    assert!(
        (back.robots[0].1.theta - 0.5).abs() < 1e-12,
        "degrees on the wire, radians here"
    );
}

#[test]
fn vssref_bytes_are_vssreferees() {
    let c = vssref::command(
        vssref::Foul::FreeBall,
        Some(Colour::Blue),
        vssref::Quadrant::Quadrant3,
        vssref::Half::SecondHalf,
        12.5,
    );
    assert_eq!(c.encode_to_vec(), golden("vssref_command"));
    let back = vssref::decode_command(&golden("vssref_command")).unwrap();
    assert_eq!(back, c);
    assert_eq!(vssref::command_team(&back), Some(Colour::Blue));
    assert_eq!(vssref::foul_name(back.foul), "FREE_BALL");

    let p = vssref::placement(
        Colour::Yellow,
        &[
            (0, Pose::new(0.7, 0.0, 1.5)),
            (1, Pose::new(0.2, 0.1, -3.0)),
            (2, Pose::new(0.3, -0.35, 0.0)),
        ],
    );
    assert_eq!(p.encode_to_vec(), golden("vssref_placement"));
    let (team, robots) =
        vssref::placement_poses(&vssref::decode_placement(&golden("vssref_placement")).unwrap())
            .unwrap();
    assert_eq!(team, Colour::Yellow);
    assert_eq!(robots[2], (2, Pose::new(0.3, -0.35, 0.0)));
}

#[test]
fn quadrants_count_counter_clockwise_from_top_right() {
    use vssref::Quadrant::*;
    let mark = Vec2::new(0.375, 0.4);
    for (q, p) in [
        (Quadrant1, (1.0, 1.0)),
        (Quadrant2, (-1.0, 1.0)),
        (Quadrant3, (-1.0, -1.0)),
        (Quadrant4, (1.0, -1.0)),
    ] {
        assert_eq!(vssref::quadrant_of(Vec2::new(p.0, p.1)), q);
        let m = vssref::quadrant_mark(q, mark).unwrap();
        assert_eq!(vssref::quadrant_of(m), q);
    }
    assert_eq!(vssref::quadrant_mark(NoQuadrant, mark), None);
}

/// Truncated, bit-flipped and random datagrams decode to an error or to some message, never a
/// panic, and what decodes converts without panicking either.
#[test]
fn malformed_packets_never_panic() {
    let mut seeds: Vec<Vec<u8>> = [
        "ssl_detection",
        "ssl_geometry",
        "fira_environment",
        "fira_commands",
        "fira_replacement",
        "vssref_command",
        "vssref_placement",
    ]
    .iter()
    .map(|n| golden(n))
    .collect();
    seeds.push(vec![0xff; 64]);
    seeds.push(vec![0x0a, 0xff, 0xff, 0xff, 0xff, 0x0f]);
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let field = robosoc_geom::FieldPreset::Vsss3v3.geometry();
    let mut errors = 0;
    for seed in &seeds {
        for cut in 0..seed.len() {
            for data in [seed[..cut].to_vec(), {
                let mut d = seed.clone();
                let i = (rnd() as usize) % d.len().max(1);
                if !d.is_empty() {
                    d[i] ^= 1 << (rnd() % 8);
                }
                d
            }] {
                match ssl::decode(&data) {
                    Ok(p) => {
                        if let Some(d) = &p.detection {
                            let _ = ssl::ssl_to_detection(d, ssl::HomeColour::Blue);
                        }
                        if let Some(g) = &p.geometry {
                            let _ = ssl::field_from_geometry(g, &field);
                        }
                    }
                    Err(_) => errors += 1,
                }
                if let Ok(e) = fira::decode_environment(&data) {
                    let _ = fira::environment_to_detection(&e, Colour::Blue, 0.0);
                    if let Some(f) = &e.field {
                        let _ = fira::field_geometry(f, &field);
                    }
                }
                if let Ok(p) = fira::decode_packet(&data) {
                    let _ = fira::packet_wheels(&p, fira::WHEEL_RADIUS);
                    let _ = fira::packet_placement(&p);
                }
                if let Ok(c) = vssref::decode_command(&data) {
                    let _ = vssref::command_team(&c);
                    let _ = vssref::foul_name(c.foul);
                }
                if let Ok(p) = vssref::decode_placement(&data) {
                    let _ = vssref::placement_poses(&p);
                }
                if let Ok(f) = robosoc_league::node::decode_feed(&data) {
                    let _ = robosoc_league::node::world(&f);
                }
                let _ = robosoc_league::node::decode_control(&data);
            }
        }
    }
    assert!(errors > 0, "truncations must be reported as errors");
    let e = ssl::decode(&[0x0a, 0x05, 0x01]).unwrap_err();
    assert!(
        e.to_string().starts_with("malformed SSL_WrapperPacket"),
        "{e}"
    );
}

#[test]
fn vssref_placement_headings_are_degrees_both_ways() {
    // A competition team's keeper sent 90°: it is a quarter turn, not 90 rad (2.035 rad).
    let from_team = vssref::VssRefPlacement {
        world: Some(robosoc_league::ecosystem::vss_ref::Frame {
            team_color: vssref::Color::Blue as i32,
            robots: [(0, 90.0), (1, -15.0), (2, 20.0)]
                .iter()
                .map(|&(id, deg)| robosoc_league::ecosystem::vss_ref::Robot {
                    robot_id: id,
                    x: 0.1,
                    y: 0.0,
                    orientation: deg,
                })
                .collect(),
        }),
    };
    let (_, poses) = vssref::placement_poses(&from_team).unwrap();
    assert!((poses[0].1.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((poses[1].1.theta + 15f64.to_radians()).abs() < 1e-12);
    assert!((poses[2].1.theta - 20f64.to_radians()).abs() < 1e-12);
    // Ours go out in degrees: a heading of 1.6 rad reads as ~91.7 on the wire, not 1.6.
    let ours = vssref::placement(Colour::Yellow, &[(1, Pose::new(0.2, 0.0, 1.6))]);
    let o = ours.world.unwrap().robots[0].orientation;
    assert!((o - 1.6f64.to_degrees()).abs() < 1e-9, "{o}");
}

#[test]
fn a_ball_at_rest_on_the_centre_spot_is_not_an_empty_message() {
    // FIRASim reports the resting ball's height; with z = 0 every field of the ball was its
    // default and the ball encoded as nothing, which crashed an outside team's code.
    let mut w = world();
    w.ball = BallState {
        pos: Vec2::ZERO,
        vel: Vec2::ZERO,
    };
    let field = robosoc_geom::FieldPreset::Vsss3v3.geometry();
    let env = fira::environment(16, &w, &field, 0, 0);
    let ball = env.frame.unwrap().ball.unwrap();
    assert!(!ball.encode_to_vec().is_empty());
    assert_eq!(ball.z, fira::BALL_Z);
}

#[test]
fn step_is_milliseconds_truncated_as_firasim_computes_it() {
    assert_eq!(fira::step_ms(1, 0.016), 16);
    assert_eq!(fira::step_ms(625, 0.016), 10_000);
    // FIRASim's int(steps · 0.016 · 1000) reads one ms low at some steps.
    assert_eq!(
        fira::step_ms(4007, 0.016),
        (4007.0_f64 * 0.016 * 1000.0) as u32
    );
}

#[test]
fn firasim_wheels_are_twenty_millimetres() {
    // 1 m/s at the rim is 50 rad/s on FIRASim's 20 mm wheels (it was 38.5 with 26 mm, so our
    // robots drove at 0.77 of the speed we meant).
    assert_eq!(fira::WHEEL_RADIUS, 0.020);
    let p = fira::commands_packet(
        Colour::Blue,
        &[(0, WheelSpeeds::new(1.0, 1.0))],
        fira::WHEEL_RADIUS,
    );
    assert_eq!(p.cmd.unwrap().robot_commands[0].wheel_left, 50.0);
}
