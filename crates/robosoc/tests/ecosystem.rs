//! The ecosystem's protocols end to end, each party in its own process over UDP on loopback:
//! our FIRASim client against our FIRASim-compatible server (and two of our teams against each
//! other), VSSRef commands and placements, SSL-Vision packets out of and into a match, a fake
//! FIRASim driving the client with garbage first, and the two-camera vision with a node killed
//! and restarted mid-match.

mod common;

use prost::Message;
use robosoc_league::ecosystem::fira_message::sim_to_ref::{Environment, Packet};
use robosoc_league::ecosystem::fira_message::{Ball, Field, Frame, Robot};
use serde_json::Value;
use std::net::UdpSocket;
use std::process::{Child, Command, Stdio};
use std::thread;
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robosoc"))
}

/// A free UDP port on loopback (bound, read, released).
fn port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A child process, killed when dropped.
struct Kill(Option<Child>);
impl Drop for Kill {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn spawn(args: &[&str]) -> Kill {
    Kill(Some(
        bin()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    ))
}

/// Waits for a child and parses its JSON summary.
fn finish(mut k: Kill) -> (Value, String) {
    let child = k.0.take().unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "exit {:?}: {stderr}", out.status);
    let text = String::from_utf8_lossy(&out.stdout);
    let v = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}\n{stderr}"));
    (v, stderr)
}

fn addr(p: u16) -> String {
    format!("127.0.0.1:{p}")
}

/// Done means: `robosoc sim serve --fira` and `robosoc play --fira` play a match in two
/// processes, and our FIRASim client beats the chaser. Synchronous mode: every step waits for
/// the client's commands, so the result is the same on any machine.
#[test]
fn fira_client_beats_the_chaser_on_our_fira_server() {
    let (v, c) = (addr(port()), addr(port()));
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("fira.mcap");
    let log_arg = log.to_str().unwrap().to_string();
    let server = spawn(&[
        "sim",
        "serve",
        "--log",
        &log_arg,
        "--fira",
        "--sync",
        "--yellow",
        "chaser",
        "--duration",
        "120",
        "--seed",
        "1",
        "--vision-addr",
        &v,
        "--command-addr",
        &c,
        "--json",
    ]);
    thread::sleep(Duration::from_millis(200));
    let client = spawn(&[
        "play",
        "--fira",
        "--team",
        "blue",
        "--vision-addr",
        &v,
        "--command-addr",
        &c,
        "--quit-after-silence",
        "1",
        "--json",
    ]);
    let (s, _) = finish(server);
    let (p, _) = finish(client);
    let (blue, yellow) = (
        s["goals_blue"].as_u64().unwrap(),
        s["goals_yellow"].as_u64().unwrap(),
    );
    assert_eq!(s["steps"], 7500);
    assert!(
        blue > yellow,
        "our stbc team must beat the chaser: {blue}-{yellow}"
    );
    // One command packet per step, no step taken on the time-out.
    assert_eq!(s["packets"]["blue"], 7500);
    assert_eq!(s["sync_timeouts"].as_array().unwrap().len(), 0);
    assert_eq!(p["goals_for"].as_u64(), Some(blue));
    assert_eq!(p["goals_against"].as_u64(), Some(yellow));
    assert_eq!(p["field"], serde_json::json!([1.5, 1.3]));
    // The server's log: every step, the client's wheel commands, the goals; stats read it.
    let log = robosoc_log::read_log(&log).unwrap();
    assert_eq!(log.frames.len(), 7500);
    let last = log.frames.last().unwrap();
    assert_eq!(
        (last.score_home as u64, last.score_away as u64),
        (blue, yellow)
    );
    assert!(log.frames[600]
        .commands
        .iter()
        .any(|c| c.team == 1 && c.state_path == "External" && c.wheel_left != 0.0));
    let (code, _, err) = common::robosoc(&["stats", &log_arg, "--json"]);
    assert_eq!(code, 0, "{err}");
}

/// Another process's team against ours: two robosoc clients, both outside the server, and the
/// seed makes the noisy synchronous match reproducible.
#[test]
fn two_outside_teams_play_and_the_seed_reproduces_the_match() {
    let run = || {
        // Two receivers of one stream: a multicast group (unicast would reach one of them).
        let (v, c) = (format!("224.0.0.1:{}", port()), addr(port()));
        let server = spawn(&[
            "sim",
            "serve",
            "--fira",
            "--sync",
            "--duration",
            "20",
            "--seed",
            "5",
            "--noise-mm",
            "2",
            "--noise-deg",
            "1",
            "--kickoff-jitter-mm",
            "30",
            "--vision-addr",
            &v,
            "--command-addr",
            &c,
            "--json",
        ]);
        thread::sleep(Duration::from_millis(200));
        let blue = spawn(&[
            "play",
            "--fira",
            "--team",
            "blue",
            "--vision-addr",
            &v,
            "--command-addr",
            &c,
            "--quit-after-silence",
            "1",
            "--json",
        ]);
        let yellow = spawn(&[
            "play",
            "--fira",
            "--team",
            "yellow",
            "--strategy",
            "chaser",
            "--vision-addr",
            &v,
            "--command-addr",
            &c,
            "--quit-after-silence",
            "1",
            "--json",
        ]);
        let (s, _) = finish(server);
        let (b, _) = finish(blue);
        let (y, _) = finish(yellow);
        assert_eq!(s["steps"], 1250);
        assert_eq!(s["packets"]["blue"], 1250);
        assert_eq!(s["packets"]["yellow"], 1250);
        assert!(b["frames"].as_u64().unwrap() >= 1250);
        assert!(y["frames"].as_u64().unwrap() >= 1250);
        (
            s["goals_blue"].clone(),
            s["goals_yellow"].clone(),
            s["events"].clone(),
        )
    };
    let first = run();
    assert_eq!(first, run(), "same seed, same match");
}

/// Our referee publishes VSSRef commands; the client answers each stoppage with a placement
/// from its set-piece positions, the server applies it, and play resumes on GAME_ON.
#[test]
fn vssref_commands_are_answered_with_placements() {
    let (v, c, r, pl) = (addr(port()), addr(port()), addr(port()), addr(port()));
    let dir = tempfile::tempdir().unwrap();
    let client_log = dir.path().join("ours.mcap").to_str().unwrap().to_string();
    let server = spawn(&[
        "sim",
        "serve",
        "--fira",
        "--sync",
        "--yellow",
        "chaser",
        "--duration",
        "40",
        "--vision-addr",
        &v,
        "--command-addr",
        &c,
        "--vssref",
        &r,
        "--placement-addr",
        &pl,
        "--json",
    ]);
    thread::sleep(Duration::from_millis(200));
    // The thesis's team: its 40 s against the chaser hold a goal and so a second kick-off
    // (the protocol is the same for every strategy).
    let client = spawn(&[
        "play",
        "--fira",
        "--team",
        "blue",
        "--strategy",
        "stbc-thesis",
        "--vision-addr",
        &v,
        "--command-addr",
        &c,
        "--vssref",
        &r,
        "--placement-addr",
        &pl,
        "--quit-after-silence",
        "1",
        "--log",
        &client_log,
        "--json",
    ]);
    let (s, _) = finish(server);
    let (p, _) = finish(client);
    let fouls = &p["referee_commands"];
    assert!(fouls["KICKOFF"].as_u64().unwrap() >= 2, "{p}");
    assert!(fouls["GAME_ON"].as_u64().unwrap() >= 2, "{p}");
    assert!(p["placements_sent"].as_u64().unwrap() >= 2);
    assert_eq!(
        s["placements"].as_u64(),
        p["placements_sent"].as_u64(),
        "every placement arrives inside the stop window and is applied"
    );
    assert!(s["referee_commands"].as_u64().unwrap() >= 4);
    // Our side of the match as a log: every frame we played, our state paths, the score.
    let log = robosoc_log::read_log(std::path::Path::new(&client_log)).unwrap();
    assert_eq!(log.frames.len() as u64, p["frames"].as_u64().unwrap());
    let meta = log.metadata.unwrap();
    assert_eq!(
        (meta.home_team.as_str(), meta.vision.as_str()),
        ("stbc-thesis", "firasim")
    );
    assert!(log.frames[100]
        .commands
        .iter()
        .all(|c| !c.state_path.is_empty()));
    assert!(log.frames[100].tracked_ball.is_some());
    assert_eq!(
        log.frames.last().unwrap().score_home as u64,
        s["goals_blue"].as_u64().unwrap()
    );
}

fn env(step: u32, ball: (f64, f64)) -> Vec<u8> {
    let robot = |id: u32, x: f64, y: f64, o: f64| Robot {
        robot_id: id,
        x,
        y,
        orientation: o,
        ..Robot::default()
    };
    Environment {
        step,
        frame: Some(Frame {
            ball: Some(Ball {
                x: ball.0,
                y: ball.1,
                ..Ball::default()
            }),
            robots_yellow: vec![
                robot(0, 0.70, 0.0, std::f64::consts::PI),
                robot(1, 0.2, 0.1, 3.0),
                robot(2, 0.3, -0.3, 3.0),
            ],
            robots_blue: vec![
                robot(0, -0.70, 0.0, 1.57),
                robot(1, -0.2, 0.0, 0.0),
                robot(2, -0.3, 0.3, 0.0),
            ],
        }),
        field: Some(Field {
            width: 1.3,
            length: 1.5,
            goal_width: 0.4,
            goal_depth: 0.1,
            ..Field::default()
        }),
        goals_blue: 0,
        goals_yellow: 3,
    }
    .encode_to_vec()
}

/// The client against a fake FIRASim: garbage is dropped and counted, real frames get one
/// command packet each for our three yellow robots, in wheel rad/s within what the robots can
/// do; when the simulator falls silent the robots are told to stop.
#[test]
fn fira_client_against_a_fake_simulator() {
    let sim = UdpSocket::bind("127.0.0.1:0").unwrap();
    sim.set_read_timeout(Some(Duration::from_millis(3000)))
        .unwrap();
    let vision = port();
    let client = spawn(&[
        "play",
        "--fira",
        "--team",
        "yellow",
        "--strategy",
        "chaser",
        "--vision-addr",
        &addr(vision),
        "--command-addr",
        &sim.local_addr().unwrap().to_string(),
        "--quit-after-silence",
        "1.5",
        "--stop-after-ms",
        "600",
        "--json",
    ]);
    let to = addr(vision);
    let mut buf = [0u8; 2048];
    // Frames until the client answers (it may still be starting): one frame counted.
    sim.set_read_timeout(Some(Duration::from_millis(1000)))
        .unwrap();
    let mut first = 1000u32;
    loop {
        sim.send_to(&env(first, (0.0, 0.0)), &to).unwrap();
        if sim.recv_from(&mut buf).is_ok() {
            break;
        }
        first += 1;
        assert!(first < 1030, "the client never answered");
    }
    // Answers to frames queued while it started are dropped before counting.
    thread::sleep(Duration::from_millis(200));
    sim.set_nonblocking(true).unwrap();
    while sim.recv_from(&mut buf).is_ok() {}
    sim.set_nonblocking(false).unwrap();
    sim.set_read_timeout(Some(Duration::from_millis(3000)))
        .unwrap();
    for junk in [&b"\xff\xff\xff"[..], &[0x12, 0x80], &[0x0a; 40]] {
        sim.send_to(junk, &to).unwrap();
    }
    let mut packets = Vec::new();
    for step in 1..=30u32 {
        sim.send_to(&env(step, (0.01 * step as f64, 0.0)), &to)
            .unwrap();
        let (n, _) = sim.recv_from(&mut buf).expect("a command packet per frame");
        packets.push(Packet::decode(&buf[..n]).unwrap());
    }
    // Silence: the stop batch arrives.
    let (n, _) = sim.recv_from(&mut buf).expect("stop after silence");
    let stop = Packet::decode(&buf[..n]).unwrap();
    // ...and again while the silence lasts: FIRASim keeps a command in force, so one lost stop
    // datagram must not leave a robot driving.
    let (n, _) = sim.recv_from(&mut buf).expect("the stop repeated");
    let again = Packet::decode(&buf[..n]).unwrap();
    assert!(again
        .cmd
        .unwrap()
        .robot_commands
        .iter()
        .all(|c| (c.wheel_left, c.wheel_right) == (0.0, 0.0)));
    let (p, _) = finish(client);
    assert!(p["stops_repeated"].as_u64().unwrap() >= 3, "{p}");
    assert_eq!(p["bad_packets"], 3, "{p}");
    let frames = p["frames"].as_u64().unwrap();
    assert!((31..=32).contains(&frames), "{p}");
    assert_eq!(p["goals_for"], 3, "yellow's goals");
    for pk in &packets {
        let cmds = &pk.cmd.as_ref().unwrap().robot_commands;
        assert_eq!(cmds.iter().map(|c| c.id).collect::<Vec<_>>(), vec![0, 1, 2]);
        for c in cmds {
            assert!(c.yellowteam);
            // Rim speeds of at most ~2 m/s on FIRASim's 20 mm wheels.
            assert!(c.wheel_left.abs() <= 2.0 / 0.020 && c.wheel_right.abs() <= 2.0 / 0.020);
        }
    }
    assert!(
        packets.iter().any(|p| p
            .cmd
            .as_ref()
            .unwrap()
            .robot_commands
            .iter()
            .any(|c| c.wheel_left != 0.0)),
        "the team moves"
    );
    for c in &stop.cmd.unwrap().robot_commands {
        assert_eq!((c.wheel_left, c.wheel_right), (0.0, 0.0));
    }
}

/// `match --ssl-out`: every frame's detections leave as SSL_WrapperPackets a plain protobuf
/// decoder reads (mm, both colours, camera 0), with the geometry once a second.
#[test]
fn match_publishes_ssl_vision_packets() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let (code, out, err) = common::robosoc(&[
        "match",
        "--duration",
        "2",
        "--seed",
        "4",
        "--ssl-out",
        &to,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let summary: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["frames"], 120);
    let mut buf = [0u8; 65536];
    let mut frames = Vec::new();
    let mut geometry = 0;
    while let Ok((n, _)) = rx.recv_from(&mut buf) {
        let p = robosoc_league::ecosystem::SslWrapperPacket::decode(&buf[..n]).unwrap();
        if let Some(g) = &p.geometry {
            assert_eq!((g.field.field_length, g.field.field_width), (1500, 1300));
            geometry += 1;
        }
        frames.push(p.detection.unwrap());
        if frames.len() == 120 {
            break;
        }
    }
    assert_eq!(frames.len(), 120);
    assert_eq!(geometry, 2, "frames 0 and 60");
    assert!(frames
        .windows(2)
        .all(|w| w[1].frame_number == w[0].frame_number + 1));
    let f = &frames[30];
    assert_eq!(
        (f.robots_blue.len(), f.robots_yellow.len(), f.balls.len()),
        (3, 3, 1)
    );
    // Millimetres on the wire: the keeper stands near its goal line.
    assert!(f
        .robots_blue
        .iter()
        .any(|r| r.robot_id == Some(0) && r.x < -600.0));
}

/// `--vision ssl-vision:ADDR`: a stand-in SSL-Vision sends a ball rolling along x and the six
/// robots; the match tracks exactly that.
#[test]
fn match_runs_off_ssl_vision_packets() {
    let p = port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("ssl.mcap");
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s2 = stop.clone();
    let sender = thread::spawn(move || {
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        let start = Instant::now();
        let mut n = 0u32;
        while !s2.load(std::sync::atomic::Ordering::Relaxed) {
            let t = start.elapsed().as_secs_f64();
            let mut d = robosoc_vision::DetectionFrame {
                frame_number: n as u64,
                t_capture: t,
                t_sent: t,
                camera_id: 0,
                balls: vec![robosoc_vision::DetectionBall {
                    confidence: 1.0,
                    area: 40,
                    x: -0.3 + 0.2 * t.min(3.0),
                    y: 0.1,
                    z: 0.0,
                    pixel_x: 0.0,
                    pixel_y: 0.0,
                }],
                ..Default::default()
            };
            for k in 0..3u32 {
                let r = |x: f64| robosoc_vision::DetectionRobot {
                    confidence: 1.0,
                    robot_id: Some(k),
                    x,
                    y: -0.3 + 0.3 * k as f64,
                    orientation: Some(0.0),
                    pixel_x: 0.0,
                    pixel_y: 0.0,
                    height: 0.075,
                };
                d.robots_home.push(r(-0.5));
                d.robots_away.push(r(0.5));
            }
            let bytes =
                robosoc_league::ssl::encode(Some(robosoc_league::ssl::detection_to_ssl(&d)), None);
            let _ = tx.send_to(&bytes, ("127.0.0.1", p));
            // Plus some garbage the source must drop.
            if n.is_multiple_of(20) {
                let _ = tx.send_to(&[0x0a, 0xff, 0x01], ("127.0.0.1", p));
            }
            n += 1;
            thread::sleep(Duration::from_millis(16));
        }
    });
    let (code, out, err) = common::robosoc(&[
        "match",
        "--vision",
        &format!("ssl-vision:127.0.0.1:{p}"),
        "--home",
        "idle",
        "--away",
        "idle",
        "--duration",
        "1.5",
        "--realtime",
        "--log",
        log.to_str().unwrap(),
        "--json",
    ]);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    sender.join().unwrap();
    assert_eq!(code, 0, "{err}");
    let s: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(s["vision"], "ssl-vision");
    let log = robosoc_log::read_log(&log).unwrap();
    let last = log.frames.last().unwrap();
    let ball = last.tracked_ball.as_ref().unwrap();
    assert!((ball.y - 0.1).abs() < 0.01, "{ball:?}");
    assert!(ball.x > -0.25 && ball.x < 0.35, "{ball:?}");
    let blue = last
        .tracked_robots
        .iter()
        .filter(|r| r.team == 1 || r.team == 2)
        .count();
    assert_eq!(blue, 6, "every robot the stand-in reports is tracked");
    assert_eq!(last.detection.as_ref().unwrap().balls.len(), 1);
}

/// The two-camera match [§3.8]: two vision nodes in their own processes; node 1 is killed
/// mid-match and restarted. While it is down the left camera covers what it sees, the team
/// keeps playing and the gap is printed and recorded (camera mask 1); afterwards both cameras
/// contribute again.
#[test]
fn two_camera_match_survives_a_node_restart() {
    let dir = tempfile::tempdir().unwrap();
    let (srv, n0, n1) = (port(), port(), port());
    let cfg = dir.path().join("nodes.toml");
    std::fs::write(
        &cfg,
        format!(
            "[camera]\nwidth = 320\nheight = 240\n\n[vision.nodes]\nlisten = \"127.0.0.1:{srv}\"\nnodes = [\"127.0.0.1:{n0}\", \"127.0.0.1:{n1}\"]\nwait_ms = 100\n"
        ),
    )
    .unwrap();
    let c = cfg.to_str().unwrap().to_string();
    let node = |cam: &str| {
        spawn(&[
            "vision",
            "node",
            "--camera",
            cam,
            "--config",
            &c,
            "--quit-after-silence",
            "5",
        ])
    };
    let _left = node("0");
    let mut right = Some(node("1"));
    thread::sleep(Duration::from_millis(300));
    let log = dir.path().join("two.mcap");
    let m = bin()
        .args([
            "match",
            "--config",
            &c,
            "--vision",
            "nodes",
            "--duration",
            "9",
            "--realtime",
            "--seed",
            "2",
            "--log",
            log.to_str().unwrap(),
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    thread::sleep(Duration::from_secs(3));
    drop(right.take()); // kill -9 the right node
    thread::sleep(Duration::from_secs(3));
    right = Some(node("1"));
    let out = m.wait_with_output().unwrap();
    drop(right);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("vision node 1 lost at frame"), "{err}");
    assert!(err.contains("vision node 1 is back at frame"), "{err}");
    let log = robosoc_log::read_log(&log).unwrap();
    let masks: Vec<u32> = log
        .frames
        .iter()
        .map(|f| f.detection.as_ref().map_or(0, |d| d.camera_id))
        .collect();
    let both_before = masks[..150].iter().filter(|&&m| m == 3).count();
    let left_only = masks.iter().filter(|&&m| m == 1).count();
    let both_after = masks[masks.len() - 60..]
        .iter()
        .filter(|&&m| m == 3)
        .count();
    assert!(
        both_before > 120,
        "both cameras before the kill: {both_before}/150"
    );
    assert!(
        left_only > 60,
        "about 3 s on the left camera alone: {left_only} frames"
    );
    assert!(
        both_after > 45,
        "both cameras again at the end: {both_after}/60"
    );
    // The team keeps playing through the gap: commands move robots while only the left node
    // reports, and objects in the left half are still seen.
    let gap: Vec<&robosoc_log::proto::Frame> = log
        .frames
        .iter()
        .filter(|f| f.detection.as_ref().is_some_and(|d| d.camera_id == 1))
        .collect();
    assert!(gap.iter().any(|f| f
        .commands
        .iter()
        .any(|c| c.wheel_left != 0.0 || c.wheel_right != 0.0)));
    assert!(gap.iter().all(|f| {
        let d = f.detection.as_ref().unwrap();
        d.robots_blue
            .iter()
            .chain(&d.robots_yellow)
            .all(|r| r.x <= 0.12)
    }));
    assert!(gap
        .iter()
        .any(|f| !f.detection.as_ref().unwrap().robots_blue.is_empty()));
    // Detections agree with the truth to a few millimetres where both exist.
    let f = &log.frames[100];
    let d = f.detection.as_ref().unwrap();
    for r in &d.robots_blue {
        let t = f
            .truth_robots
            .iter()
            .find(|t| t.team == 1 && Some(t.id) == r.robot_id)
            .unwrap();
        assert!((t.x - r.x).hypot(t.y - r.y) < 0.01, "{r:?} vs {t:?}");
    }
}

/// Bad command lines get one clear message and exit code 2.
#[test]
fn ecosystem_commands_reject_bad_arguments() {
    for (args, needle) in [
        (vec!["play"], "no vision"),
        (
            vec!["play", "--fira", "--vision-addr", "nowhere"],
            "is not an IPv4 address",
        ),
        (vec!["play", "--fira", "--attack", "up"], "--attack"),
        (vec!["sim", "serve"], "give --fira"),
        (
            vec!["sim", "serve", "--fira", "--noise-mm=-1"],
            "--noise-mm",
        ),
        (
            vec!["match", "--vision", "ssl"],
            "is not ideal, camera, nodes or ssl-vision:ADDR",
        ),
        (
            vec![
                "vision",
                "node",
                "--camera",
                "2",
                "--listen",
                "127.0.0.1:0",
                "--server",
                "127.0.0.1:9",
            ],
            "--camera must be 0",
        ),
    ] {
        let (code, _, err) = common::robosoc(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// Real robots: `robosoc play` on an SSL-Vision stream sends radio packets to a UDP radio
/// bridge — one batch per frame for our three robots in the configured format — and when
/// vision stops, a stop batch (link loss).
#[test]
fn play_on_ssl_vision_drives_robots_by_radio() {
    let vision = port();
    let radio = UdpSocket::bind("127.0.0.1:0").unwrap();
    radio
        .set_read_timeout(Some(Duration::from_millis(1000)))
        .unwrap();
    let client = spawn(&[
        "play",
        "--vision",
        &format!("ssl-vision:127.0.0.1:{vision}"),
        "--team",
        "blue",
        "--strategy",
        "chaser",
        "--radio",
        &format!("udp:{}", radio.local_addr().unwrap()),
        "--radio-format",
        "start=0x7E,bytes=2,scale=2,checksum=sum",
        "--radio-rate",
        "1000",
        "--stop-after-ms",
        "600",
        "--quit-after-silence",
        "1.5",
        "--json",
    ]);
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let format =
        robosoc_radio::RadioFormat::parse("start=0x7E,bytes=2,scale=2,checksum=sum").unwrap();
    let mut batches = Vec::new();
    let mut buf = [0u8; 1024];
    let frame = |n: u64| {
        let mut d = robosoc_vision::DetectionFrame {
            frame_number: n,
            balls: vec![robosoc_vision::DetectionBall {
                confidence: 1.0,
                area: 30,
                x: 0.2,
                y: 0.1,
                z: 0.0,
                pixel_x: 0.0,
                pixel_y: 0.0,
            }],
            ..Default::default()
        };
        for k in 0..3u32 {
            d.robots_home.push(robosoc_vision::DetectionRobot {
                confidence: 1.0,
                robot_id: Some(k),
                x: -0.4,
                y: -0.3 + 0.3 * k as f64,
                orientation: Some(0.0),
                pixel_x: 0.0,
                pixel_y: 0.0,
                height: 0.075,
            });
        }
        robosoc_league::ssl::encode(Some(robosoc_league::ssl::detection_to_ssl(&d)), None)
    };
    // Frames until the client answers (it may still be starting): one frame counted.
    let mut first = 1000;
    loop {
        tx.send_to(&frame(first), ("127.0.0.1", vision)).unwrap();
        if radio.recv_from(&mut buf).is_ok() {
            break;
        }
        first += 1;
        assert!(first < 1030, "the client never answered");
    }
    // Answers to frames queued while it started are dropped before counting.
    thread::sleep(Duration::from_millis(200));
    radio.set_nonblocking(true).unwrap();
    while radio.recv_from(&mut buf).is_ok() {}
    radio.set_nonblocking(false).unwrap();
    for n in 0..20u64 {
        tx.send_to(&frame(n), ("127.0.0.1", vision)).unwrap();
        let (len, _) = radio.recv_from(&mut buf).expect("a radio batch per frame");
        batches.push(format.decode(&buf[..len]));
        thread::sleep(Duration::from_millis(16));
    }
    radio
        .set_read_timeout(Some(Duration::from_millis(3000)))
        .unwrap();
    let (len, _) = radio
        .recv_from(&mut buf)
        .expect("a stop batch on link loss");
    let stop = format.decode(&buf[..len]);
    let (p, err) = finish(client);
    // The frames sent while it started may count too.
    let frames = p["frames"].as_u64().unwrap();
    assert!((21..=22).contains(&frames), "{p}");
    assert!(p["link_losses"].as_u64().unwrap() >= 1, "{err}");
    for b in &batches {
        assert_eq!(
            b.iter().map(|(id, _)| *id).collect::<Vec<_>>(),
            vec![0, 1, 2]
        );
    }
    assert!(batches
        .iter()
        .flatten()
        .any(|(_, w)| w.left.abs() > 0.05 || w.right.abs() > 0.05));
    assert_eq!(stop.len(), 3);
    assert!(stop.iter().all(|(_, w)| w.left == 0.0 && w.right == 0.0));
}

/// Network namespaces for the two vision nodes, each with its own address on its own link to
/// the strategy server; removed when dropped.
struct Netns {
    names: Vec<String>,
}

impl Netns {
    fn ip(args: &[&str]) -> bool {
        Command::new("ip")
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    }

    /// Two namespaces `n0`, `n1`, with veth links 10.S.1.1 ↔ 10.S.1.2 and 10.S.2.1 ↔ 10.S.2.2;
    /// `None` where namespaces cannot be made (not root, no iproute2).
    fn make(subnet: u8) -> Option<Netns> {
        let tag = std::process::id();
        let mut ns = Netns { names: Vec::new() };
        for k in 1..=2u8 {
            let name = format!("rsoc{tag}n{k}");
            if !Netns::ip(&["netns", "add", &name]) {
                return None;
            }
            ns.names.push(name.clone());
            let (host, peer) = (format!("rsh{tag}{k}"), format!("rsp{tag}{k}"));
            let host_ip = format!("10.{subnet}.{k}.1/24");
            let peer_ip = format!("10.{subnet}.{k}.2/24");
            let ok = Netns::ip(&["link", "add", &host, "type", "veth", "peer", "name", &peer])
                && Netns::ip(&["link", "set", &peer, "netns", &name])
                && Netns::ip(&["addr", "add", &host_ip, "dev", &host])
                && Netns::ip(&["link", "set", &host, "up"])
                && Netns::ip(&[
                    "netns", "exec", &name, "ip", "addr", "add", &peer_ip, "dev", &peer,
                ])
                && Netns::ip(&["netns", "exec", &name, "ip", "link", "set", &peer, "up"])
                && Netns::ip(&["netns", "exec", &name, "ip", "link", "set", "lo", "up"])
                && Netns::ip(&[
                    "netns",
                    "exec",
                    &name,
                    "ip",
                    "route",
                    "add",
                    "default",
                    "via",
                    &format!("10.{subnet}.{k}.1"),
                ]);
            if !ok {
                return None;
            }
        }
        Some(ns)
    }
}

impl Drop for Netns {
    fn drop(&mut self) {
        for n in &self.names {
            // Deleting the namespace deletes its end of the veth pair, and so the pair.
            Netns::ip(&["netns", "del", n]);
        }
    }
}

/// The two-camera match with each vision node in its own network namespace, reached over its
/// own virtual link and address (root only; skipped with a message elsewhere — the loopback
/// test above covers the same behaviour).
#[test]
fn two_camera_match_with_nodes_in_network_namespaces() {
    let subnet = 100 + (std::process::id() % 100) as u8;
    let Some(ns) = Netns::make(subnet) else {
        eprintln!("skipping: cannot create network namespaces here (needs root and iproute2)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let srv = port();
    let cfg = dir.path().join("nodes.toml");
    std::fs::write(
        &cfg,
        format!(
            "[camera]\nwidth = 320\nheight = 240\n\n[vision.nodes]\nlisten = \"10.{subnet}.1.1:{srv}\"\nnodes = [\"10.{subnet}.1.2:10031\", \"10.{subnet}.2.2:10032\"]\nwait_ms = 100\n"
        ),
    )
    .unwrap();
    let c = cfg.to_str().unwrap().to_string();
    let node = |k: usize| {
        let listen = format!("10.{subnet}.{}.2:{}", k + 1, 10031 + k);
        // The server listens on one host-side address only, reached from both links.
        let server = format!("10.{subnet}.1.1:{srv}");
        Kill(Some(
            Command::new("ip")
                .args(["netns", "exec", &ns.names[k], env!("CARGO_BIN_EXE_robosoc")])
                .args([
                    "vision",
                    "node",
                    "--camera",
                    &k.to_string(),
                    "--config",
                    &c,
                    "--listen",
                    &listen,
                    "--server",
                    &server,
                    "--quit-after-silence",
                    "5",
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        ))
    };
    let _left = node(0);
    let mut right = Some(node(1));
    thread::sleep(Duration::from_millis(300));
    let log = dir.path().join("ns.mcap");
    let m = bin()
        .args([
            "match",
            "--config",
            &c,
            "--vision",
            "nodes",
            "--duration",
            "6",
            "--realtime",
            "--seed",
            "2",
            "--log",
            log.to_str().unwrap(),
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    thread::sleep(Duration::from_secs(2));
    drop(right.take());
    thread::sleep(Duration::from_secs(2));
    right = Some(node(1));
    let out = m.wait_with_output().unwrap();
    drop(right);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("vision node 1 lost at frame"), "{err}");
    assert!(err.contains("vision node 1 is back at frame"), "{err}");
    let log = robosoc_log::read_log(&log).unwrap();
    let masks: Vec<u32> = log
        .frames
        .iter()
        .map(|f| f.detection.as_ref().map_or(0, |d| d.camera_id))
        .collect();
    assert!(
        masks[..90].iter().filter(|&&m| m == 3).count() > 80,
        "{masks:?}"
    );
    assert!(masks.iter().filter(|&&m| m == 1).count() > 40);
    assert!(
        masks[masks.len() - 30..]
            .iter()
            .filter(|&&m| m == 3)
            .count()
            > 25
    );
}

/// A vision node on its own: it answers every camera feed with an SSL-Vision detection frame
/// carrying its camera id and only what lies in its half plus the band, and a full-scan
/// request from the server makes it scan whole images for the frames asked.
#[test]
fn vision_node_answers_feeds_and_full_scan_requests() {
    let server = UdpSocket::bind("127.0.0.1:0").unwrap();
    server
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let listen = port();
    let node = spawn(&[
        "vision",
        "node",
        "--camera",
        "1",
        "--listen",
        &addr(listen),
        "--server",
        &server.local_addr().unwrap().to_string(),
        "--frames",
        "12",
        "--json",
    ]);
    let mut world = robosoc_geom::WorldState {
        frame: 0,
        time: 0.0,
        robots: Vec::new(),
        ball: robosoc_geom::BallState {
            pos: robosoc_geom::Vec2::new(0.3, 0.2),
            vel: robosoc_geom::Vec2::ZERO,
        },
    };
    for (k, x) in [(0u8, -0.6), (1, 0.05), (2, 0.5)] {
        for side in [robosoc_geom::Side::Home, robosoc_geom::Side::Away] {
            let y = if side == robosoc_geom::Side::Home {
                0.3
            } else {
                -0.3
            };
            world.robots.push(robosoc_geom::RobotState {
                id: robosoc_geom::RobotId::new(side, k),
                pose: robosoc_geom::Pose::new(x, y, 0.0),
                vel: robosoc_geom::Vec2::ZERO,
                omega: 0.0,
            });
        }
    }
    let mut buf = [0u8; 65536];
    let mut got = Vec::new();
    // Frame 0 until the node answers (it may still be starting).
    server
        .set_read_timeout(Some(Duration::from_secs(1)))
        .unwrap();
    let feed0 = robosoc_league::node::encode(robosoc_league::node::Msg::Feed(
        robosoc_league::node::feed(&world),
    ));
    for attempt in 0.. {
        assert!(attempt < 30, "the node never answered");
        server.send_to(&feed0, ("127.0.0.1", listen)).unwrap();
        if let Ok((n, _)) = server.recv_from(&mut buf) {
            got.push(
                robosoc_league::ssl::decode(&buf[..n])
                    .unwrap()
                    .detection
                    .unwrap(),
            );
            break;
        }
    }
    server
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    for f in 1..12u64 {
        world.frame = f;
        world.time = f as f64 / 60.0;
        if f == 6 {
            let c = robosoc_runtime::node::control_bytes(1, 3, f);
            server.send_to(&c, ("127.0.0.1", listen)).unwrap();
            thread::sleep(Duration::from_millis(50));
        }
        let feed = robosoc_league::node::encode(robosoc_league::node::Msg::Feed(
            robosoc_league::node::feed(&world),
        ));
        server.send_to(&feed, ("127.0.0.1", listen)).unwrap();
        let (n, _) = server
            .recv_from(&mut buf)
            .expect("a detection frame per feed");
        let p = robosoc_league::ssl::decode(&buf[..n]).unwrap();
        got.push(p.detection.unwrap());
    }
    let (s, _) = finish(node);
    assert_eq!(s["frames"], 12);
    assert_eq!(s["scan_requests"], 1);
    // Start-up, then the three frames asked for.
    assert!(s["full_scans"].as_u64().unwrap() >= 4, "{s}");
    for (f, d) in got.iter().enumerate() {
        assert_eq!(d.camera_id, 1);
        assert_eq!(d.frame_number, f as u32);
        // The right camera reports the robots at x = 0.05 (in the band) and 0.5, not -0.6.
        let xs: Vec<f32> = d.robots_blue.iter().map(|r| r.x).collect();
        assert_eq!(xs.len(), 2, "{xs:?}");
        assert!(xs.iter().all(|&x| x > 0.0));
        assert_eq!(d.robots_yellow.len(), 2);
        // Ball candidates best first, as SSL-Vision lists them.
        assert!((d.balls[0].x - 300.0).abs() < 5.0, "{:?}", d.balls);
    }
}

/// Real video through two vision nodes: both nodes read the real VSS recording (as two
/// cameras would see their halves), each reports its region as SSL-Vision frames with its
/// camera id, and the match on `--vision ssl-vision:ADDR` merges them into every robot and the
/// ball. Skipped without ../shared or ffmpeg.
#[test]
fn real_video_nodes_merge_into_one_view() {
    let video = common::shared().join("data/video/vss-static-640x480.mp4");
    if !video.exists() || Command::new("ffprobe").arg("-version").output().is_err() {
        eprintln!("SKIPPED: the real VSS video (ROBOSOC_SHARED) or ffmpeg is missing");
        return;
    }
    let data =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/vss-static");
    let (th, lm) = (data.join("thresholds.toml"), data.join("landmarks.toml"));
    let to = port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("real.mcap");
    let log_arg = log.to_str().unwrap().to_string();
    let m = spawn(&[
        "match",
        "--vision",
        &format!("ssl-vision:127.0.0.1:{to}"),
        "--home",
        "idle",
        "--away",
        "idle",
        "--duration",
        "4",
        "--realtime",
        "--log",
        &log_arg,
        "--json",
    ]);
    thread::sleep(Duration::from_millis(300));
    let node = |cam: &str| {
        spawn(&[
            "vision",
            "node",
            "--camera",
            cam,
            "--listen",
            &addr(port()),
            "--server",
            &addr(to),
            "--source",
            video.to_str().unwrap(),
            "--thresholds",
            th.to_str().unwrap(),
            "--landmarks",
            lm.to_str().unwrap(),
            "--realtime",
            "--frames",
            "75",
            "--json",
        ])
    };
    let (n0, n1) = (node("0"), node("1"));
    let (a, _) = finish(n0);
    let (b, _) = finish(n1);
    let (s, _) = finish(m);
    assert_eq!(
        (a["frames"].as_u64(), b["frames"].as_u64()),
        (Some(75), Some(75))
    );
    assert_eq!(s["vision"], "ssl-vision");
    let log = robosoc_log::read_log(&log).unwrap();
    // Frames where both cameras contributed hold all seven objects, once each.
    let both: Vec<_> = log
        .frames
        .iter()
        .filter_map(|f| f.detection.as_ref())
        .filter(|d| d.camera_id == 3)
        .collect();
    assert!(both.len() > 30, "{} merged frames", both.len());
    let full = both
        .iter()
        .filter(|d| d.balls.len() == 1 && d.robots_blue.len() == 3 && d.robots_yellow.len() == 3)
        .count();
    assert!(
        full * 10 >= both.len() * 9,
        "{full} of {} merged frames complete",
        both.len()
    );
}

/// A command datagram's robot ids are checked against the team size, whatever the datagram's
/// length: a packet padded (with an unknown field, which decoders skip) to 256 or 257 bytes
/// drives robot 1. Before, the check compared ids with the datagram length (a shadowed `n`):
/// 256 bytes moved no robot, 257 only robot 0.
#[test]
fn sim_serve_checks_robot_ids_against_the_team_size_not_the_datagram_length() {
    use robosoc_geom::WheelSpeeds;
    use robosoc_league::fira::{commands_packet, Colour};
    for size in [256usize, 257] {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("serve.mcap");
        let vision = UdpSocket::bind("127.0.0.1:0").unwrap();
        vision
            .set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        let v = addr(vision.local_addr().unwrap().port());
        let c = addr(port());
        let server = spawn(&[
            "sim",
            "serve",
            "--fira",
            "--sync",
            "--duration",
            "1",
            // The thesis plant: robot 1 covers ground within the half second before half time.
            "--robot",
            "thesis",
            "--yellow",
            "idle",
            "--vision-addr",
            &v,
            "--command-addr",
            &c,
            "--log",
            log.to_str().unwrap(),
            "--json",
        ]);
        // Robot 1 drives straight ahead; the datagram is padded to exactly `size` bytes.
        let mut bytes = commands_packet(
            Colour::Blue,
            &[(1, WheelSpeeds::new(0.6, 0.6))],
            robosoc_league::fira::WHEEL_RADIUS,
        )
        .encode_to_vec();
        let base = bytes.len();
        let pad = (0..size)
            .find(|&l| base + 1 + prost::encoding::encoded_len_varint(l as u64) + l == size)
            .expect("a padding length");
        bytes.push((15 << 3) | 2);
        prost::encoding::encode_varint(pad as u64, &mut bytes);
        bytes.extend(std::iter::repeat_n(0u8, pad));
        assert_eq!(bytes.len(), size);
        assert!(Packet::decode(&bytes[..]).is_ok());
        let out = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut buf = [0u8; 65536];
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut answered = 0;
        while Instant::now() < deadline && answered < 60 {
            if vision.recv(&mut buf).is_ok() {
                out.send_to(&bytes, &c).unwrap();
                answered += 1;
            }
        }
        let (s, err) = finish(server);
        assert_eq!(s["steps"], 63, "{err}");
        let frames = robosoc_log::read_log(&log).unwrap().frames;
        let x = |f: &robosoc_log::proto::Frame| {
            f.truth_robots
                .iter()
                .find(|r| r.team == robosoc_log::proto::Team::Home as i32 && r.id == 1)
                .map(|r| (r.x, r.y))
                .unwrap()
        };
        // Every step applied robot 1's command (rim speeds back from FIRASim's rad/s), and it
        // drove forward (into the ball of the kick-off it takes).
        for f in &frames {
            let w = f
                .commands
                .iter()
                .find(|c| c.team == robosoc_log::proto::Team::Home as i32 && c.id == 1)
                .map(|c| (c.wheel_left, c.wheel_right))
                .unwrap();
            assert!(
                (w.0 - 0.6).abs() < 1e-9 && (w.1 - 0.6).abs() < 1e-9,
                "{size}-byte datagrams: frame {} applied {w:?}",
                f.frame_number
            );
        }
        let (a, b) = (x(&frames[0]), x(frames.last().unwrap()));
        assert!(
            b.0 - a.0 > 0.02,
            "{size}-byte datagrams: robot 1 from {a:?} to {b:?}"
        );
    }
}

/// Done means: `robosoc referee` runs a league match on a FIRASim-like server (no referee of
/// its own, FIRASim's start line) between two `play --fira --vssref` clients — the opening
/// kick-off, restarts by VSSReferee's rules with the teams' own placements, a second half,
/// the clock on game time, no stall longer than the stuck-ball rule, the score in its log.
#[test]
fn a_headless_referee_runs_a_league_match_on_a_firasim_like_server() {
    let v = format!("224.0.0.1:{}", port());
    let c = addr(port());
    let r = format!("224.5.23.2:{}", port());
    let pl = addr(port());
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("referee.mcap");
    let log_s = log.to_str().unwrap().to_string();
    let server = spawn(&[
        "sim",
        "serve",
        "--fira",
        "--no-referee",
        "--sync",
        "--duration",
        "600",
        "--vision-addr",
        &v,
        "--command-addr",
        &c,
        "--json",
    ]);
    thread::sleep(Duration::from_millis(200));
    let team = |colour: &str, strategy: &str| {
        spawn(&[
            "play",
            "--fira",
            "--team",
            colour,
            "--strategy",
            strategy,
            "--vision-addr",
            &v,
            "--command-addr",
            &c,
            "--vssref",
            &r,
            "--placement-addr",
            &pl,
            "--quit-after-silence",
            "1",
            "--json",
        ])
    };
    let blue = team("blue", "stbc");
    let yellow = team("yellow", "chaser");
    thread::sleep(Duration::from_millis(200));
    let referee = spawn(&[
        "referee",
        "--half",
        "15",
        "--halves",
        "2",
        "--transition",
        "1",
        "--goal-transition",
        "2",
        "--vision-addr",
        &v,
        "--command-addr",
        &c,
        "--referee-addr",
        &r,
        "--placement-addr",
        &pl,
        "--log",
        &log_s,
        "--json",
    ]);
    let (s, err) = finish(referee);
    drop(server);
    let (b, _) = finish(blue);
    let (y, _) = finish(yellow);
    assert_eq!(s["full_time"], true, "{err}");
    assert!((s["game_time_s"].as_f64().unwrap() - 30.0).abs() < 0.05);
    // The clock stood in every window and stop: more simulated than game time.
    assert!(s["sim_time_s"].as_f64().unwrap() > 30.0 + 2.0 * 2.0);
    let cmds = &s["commands"];
    assert!(cmds["KICKOFF"].as_u64().unwrap() >= 2, "{s}");
    assert_eq!(cmds["HALT"], 1);
    assert_eq!(cmds["GAME_ON"], cmds["STOP"]);
    // Both teams placed their own robots every time, never onto each other.
    let n_fouls = cmds["STOP"].as_u64().unwrap();
    assert_eq!(s["placements"]["blue"].as_u64(), Some(n_fouls));
    assert_eq!(s["placements"]["yellow"].as_u64(), Some(n_fouls));
    assert_eq!(s["collisions"], 0);
    // The stuck-ball rule bounds every stall.
    assert!(s["longest_stuck_s"].as_f64().unwrap() <= 5.0 + 0.05, "{s}");
    // The clients keep the referee's score (FIRASim's stays 0).
    let (gb, gy) = (s["goals_blue"].as_u64(), s["goals_yellow"].as_u64());
    assert_eq!(
        (b["goals_for"].as_u64(), b["goals_against"].as_u64()),
        (gb, gy)
    );
    assert_eq!(
        (y["goals_for"].as_u64(), y["goals_against"].as_u64()),
        (gy, gb)
    );
    // The referee's log: both teams, events, the score, placements marked; stats reads it.
    let l = robosoc_log::read_log(&log).unwrap();
    let last = l.frames.last().unwrap();
    assert_eq!(
        (Some(last.score_home as u64), Some(last.score_away as u64)),
        (gb, gy)
    );
    let kinds: Vec<&str> = l
        .frames
        .iter()
        .flat_map(|f| f.events.iter().map(|e| e.kind.as_str()))
        .collect();
    assert_eq!(kinds.iter().filter(|k| **k == "half_start").count(), 2);
    assert!(kinds.contains(&"kick_off") && kinds.contains(&"full_time"));
    assert!(l.frames.iter().any(|f| f.repositioned));
    assert_eq!(last.truth_robots.len(), 6);
    let (code, out, e) = common::robosoc(&["stats", &log_s, "--json"]);
    assert_eq!(code, 0, "{e}");
    assert!(out.contains("distance_m"));
}

/// `Environment.step` is FIRASim's simulated time in milliseconds (+16 a packet): `--seconds`
/// counts it from the first frame. Read as a frame count at 60 Hz, `--seconds 0.32` stopped
/// after 2 packets (and `--seconds 120` after 4.7 s of a real match).
#[test]
fn play_counts_seconds_in_firasims_milliseconds() {
    let sim = UdpSocket::bind("127.0.0.1:0").unwrap();
    let vision = port();
    let client = spawn(&[
        "play",
        "--fira",
        "--team",
        "blue",
        "--vision-addr",
        &addr(vision),
        "--command-addr",
        &addr(sim.local_addr().unwrap().port()),
        "--seconds",
        "0.32",
        "--quit-after-silence",
        "2",
        "--json",
    ]);
    sim.set_read_timeout(Some(Duration::from_millis(300)))
        .unwrap();
    let to = addr(vision);
    let mut buf = [0u8; 2048];
    // Wait until the client answers, starting the clock far from 0 as a running FIRASim does.
    let mut step = 500_000u32;
    loop {
        sim.send_to(&env(step, (0.0, 0.0)), &to).unwrap();
        if sim.recv_from(&mut buf).is_ok() {
            break;
        }
        step += 16;
        assert!(step < 500_000 + 16 * 60, "the client never answered");
    }
    for _ in 0..40 {
        step += 16;
        sim.send_to(&env(step, (0.0, 0.0)), &to).unwrap();
        if sim.recv_from(&mut buf).is_err() {
            break;
        }
    }
    let (p, _) = finish(client);
    let frames = p["frames"].as_u64().unwrap();
    assert!((20..=22).contains(&frames), "0.32 s of 16 ms steps: {p}");
}

/// A robot whose wheels drive but which does not move (FIRASim lets robots lock against a wall
/// ball and each other) backs off after 0.8 s of the simulator's clock, then drives again;
/// `--no-stall-escape` pushes on for ever, as the client did before.
#[test]
fn a_robot_that_pushes_without_moving_backs_off() {
    let run = |extra: &[&str]| {
        let sim = UdpSocket::bind("127.0.0.1:0").unwrap();
        let vision = port();
        let mut args = vec![
            "play",
            "--fira",
            "--team",
            "yellow",
            "--strategy",
            "chaser",
            "--vision-addr",
        ];
        let v = addr(vision);
        let c = sim.local_addr().unwrap().to_string();
        args.push(&v);
        args.extend(["--command-addr", &c, "--quit-after-silence", "1", "--json"]);
        args.extend(extra);
        let client = spawn(&args);
        sim.set_read_timeout(Some(Duration::from_millis(1000)))
            .unwrap();
        let mut buf = [0u8; 2048];
        // Until the client answers; then 2 s of FIRASim steps (16 ms) with nothing moving.
        let mut k = 0u32;
        loop {
            sim.send_to(&env(16 * k, (-0.4, 0.0)), &v).unwrap();
            k += 1;
            if sim.recv_from(&mut buf).is_ok() {
                break;
            }
            assert!(k < 30, "the client never answered");
        }
        let mut wheels = Vec::new();
        for _ in 0..125 {
            sim.send_to(&env(16 * k, (-0.4, 0.0)), &v).unwrap();
            k += 1;
            let (n, _) = sim.recv_from(&mut buf).expect("a command packet per frame");
            let p = Packet::decode(&buf[..n]).unwrap();
            let c = p.cmd.unwrap().robot_commands;
            let r1 = c.iter().find(|c| c.id == 1).unwrap();
            wheels.push((r1.wheel_left, r1.wheel_right));
        }
        let (summary, _) = finish(client);
        (wheels, summary)
    };
    let (wheels, summary) = run(&[]);
    // The chaser drives robot 1 straight at the ball ahead of it.
    assert!(
        wheels[..20].iter().all(|w| w.0 > 0.0 && w.1 > 0.0),
        "{wheels:?}"
    );
    let back = wheels
        .iter()
        .position(|w| w.0 < 0.0 && w.1 < 0.0)
        .expect("the stalled robot backs off");
    // 0.8 s of simulated time is 50 steps of 16 ms (plus the frames before counting began).
    assert!((45..=56).contains(&back), "backed off at frame {back}");
    let forward_again = wheels[back..].iter().position(|w| w.0 > 0.0 && w.1 > 0.0);
    assert!(
        forward_again.is_some_and(|k| (20..=30).contains(&k)),
        "back-off of 0.4 s, then it drives again: {forward_again:?}"
    );
    assert!(summary["stall_escapes"].as_u64().unwrap() >= 2, "{summary}");
    let (wheels, summary) = run(&["--no-stall-escape"]);
    assert!(wheels.iter().all(|w| w.0 > 0.0 && w.1 > 0.0));
    assert_eq!(summary["stall_escapes"], 0);
}
