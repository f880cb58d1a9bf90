//! A log as the `mcap` crate's reader and Foxglove's message types see it: the summary indexes
//! every chunk and counts every message, the Foxglove channels carry Foxglove's own schemas,
//! and their messages draw the field and move the robots and the ball with the match.

use foxglove::messages::{FrameTransforms, Log, SceneUpdate};
use prost::Message;
use robosoc_log::proto::{BallState, Frame, Metadata, RefereeEvent, RobotInfo, RobotState, Team};
use robosoc_log::{read_log, LogWriter};
use std::collections::BTreeMap;

fn frame(n: u64) -> Frame {
    Frame {
        frame_number: n,
        sim_time: n as f64 / 60.0,
        tracked_robots: (0..4)
            .map(|k| RobotState {
                team: if k < 2 {
                    Team::Home as i32
                } else {
                    Team::Away as i32
                },
                id: k % 2,
                x: -0.5 + 0.25 * k as f64 + n as f64 * 1e-3,
                y: 0.1 * k as f64,
                theta: 0.3 * k as f64,
                visible: true,
                ..Default::default()
            })
            .collect(),
        tracked_ball: Some(BallState {
            x: 0.2,
            y: -0.1 + n as f64 * 1e-3,
            visible: true,
            ..Default::default()
        }),
        events: if n == 30 {
            vec![RefereeEvent {
                frame: n,
                time: 0.5,
                kind: "goal".into(),
                description: "goal for home".into(),
                ..Default::default()
            }]
        } else {
            Vec::new()
        },
        ..Default::default()
    }
}

fn meta() -> Metadata {
    Metadata {
        frame_rate: 60.0,
        home_colour: "blue".into(),
        away_colour: "yellow".into(),
        robots: (0..4)
            .map(|k| RobotInfo {
                team: if k < 2 {
                    Team::Home as i32
                } else {
                    Team::Away as i32
                },
                id: k % 2,
                size: 0.075,
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    }
}

#[test]
fn the_mcap_reader_and_foxglove_types_read_the_scene_transforms_and_events() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let n = 200u64;
    let mut w = LogWriter::create(&path, &meta()).unwrap();
    for k in 0..n {
        w.write_frame(&frame(k)).unwrap();
    }
    w.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();

    // The summary, as the mcap crate reads it (it checks the footer's CRC of the summary).
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert_eq!(
        summary.chunk_indexes.len() as u64,
        n + 1,
        "one chunk per frame"
    );
    let stats = summary.stats.as_ref().unwrap();
    let by_topic: BTreeMap<String, u64> = stats
        .channel_message_counts
        .iter()
        .map(|(c, k)| (summary.channels[c].topic.clone(), *k))
        .collect();
    // Scenes: the first frame, then every 60 frames.
    let expect: BTreeMap<String, u64> = [
        ("/robosoc/metadata", 1),
        ("/robosoc/frame", n),
        ("/foxglove/transforms", n),
        ("/foxglove/scene", 4),
        ("/foxglove/referee", 1),
    ]
    .into_iter()
    .map(|(t, k)| (t.to_string(), k))
    .collect();
    assert_eq!(by_topic, expect);
    assert_eq!(stats.message_count, expect.values().sum::<u64>());
    assert_eq!(
        stats.message_end_time,
        ((n - 1) as f64 / 60.0 * 1e9).round() as u64
    );
    for (topic, name) in [
        ("/foxglove/transforms", "foxglove.FrameTransforms"),
        ("/foxglove/scene", "foxglove.SceneUpdate"),
        ("/foxglove/referee", "foxglove.Log"),
    ] {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        let s = c.schema.as_ref().unwrap();
        assert_eq!((s.name.as_str(), s.encoding.as_str()), (name, "protobuf"));
        assert!(!s.data.is_empty(), "{topic} carries its descriptor");
    }

    // Every message through the mcap crate's streaming reader, which checks each chunk's CRC.
    let mut transforms = Vec::new();
    let mut scenes = Vec::new();
    let mut logs = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/foxglove/transforms" => {
                transforms.push((m.log_time, FrameTransforms::decode(&m.data[..]).unwrap()))
            }
            "/foxglove/scene" => scenes.push(SceneUpdate::decode(&m.data[..]).unwrap()),
            "/foxglove/referee" => logs.push(Log::decode(&m.data[..]).unwrap()),
            _ => {}
        }
    }
    // Each frame's transforms are its tracked poses, in the field's frame.
    for (k, (t, tf)) in transforms.iter().enumerate() {
        let f = frame(k as u64);
        assert_eq!(*t, (f.sim_time * 1e9).round() as u64);
        assert_eq!(tf.transforms.len(), 5);
        for (r, x) in f.tracked_robots.iter().zip(&tf.transforms) {
            assert_eq!(x.parent_frame_id, "field");
            let team = if r.team == Team::Away as i32 {
                "away"
            } else {
                "home"
            };
            assert_eq!(x.child_frame_id, format!("{team}_{}", r.id));
            let p = x.translation.as_ref().unwrap();
            assert_eq!((p.x, p.y, p.z), (r.x, r.y, 0.0));
            let q = x.rotation.as_ref().unwrap();
            let yaw = 2.0 * q.z.atan2(q.w);
            assert!((yaw - r.theta).abs() < 1e-12, "{yaw} {}", r.theta);
        }
        let b = tf.transforms[4].translation.as_ref().unwrap();
        assert_eq!((b.x, b.y), (0.2, -0.1 + k as f64 * 1e-3));
    }
    // The scene: the field and every object, each locked to its own frame.
    let ids: Vec<&str> = scenes[0].entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(
        ids,
        ["field", "home_0", "home_1", "away_0", "away_1", "ball"]
    );
    let field = &scenes[0].entities[0];
    assert_eq!(field.frame_id, "field");
    assert!(
        field.lines.len() >= 3,
        "boundary, halfway line, centre circle"
    );
    for e in &scenes[0].entities[1..] {
        assert!(e.frame_locked);
        assert_eq!(e.frame_id, e.id);
    }
    let home = &scenes[0].entities[1].cubes[0];
    assert_eq!(home.color.as_ref().unwrap().b, 0.95, "home is blue");
    assert_eq!(logs.len(), 1);
    assert_eq!(logs[0].message, "goal for home");
    assert_eq!(logs[0].name, "referee/goal");
    let ts = logs[0].timestamp.unwrap();
    assert_eq!((ts.sec(), ts.nsec()), (0, 500_000_000));

    // Our own reader still sees exactly the frames.
    let log = read_log(&path).unwrap();
    assert!(log.recovery.clean(), "{:?}", log.recovery);
    assert_eq!(log.frames.len() as u64, n);
}

#[test]
fn without_the_declaring_chunk_the_foxglove_messages_are_not_taken_for_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let mut w = LogWriter::create(&path, &meta()).unwrap();
    for k in 0..100 {
        w.write_frame(&frame(k)).unwrap();
    }
    w.finish().unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    // The first chunk (schemas, channels, metadata) starts after the magic and the header.
    let header_len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    let first = 8 + 9 + header_len;
    assert_eq!(bytes[first], 0x06, "a chunk");
    bytes[first + 9 + 30] ^= 0xff;
    let damaged = dir.path().join("d.mcap");
    std::fs::write(&damaged, &bytes).unwrap();
    let log = read_log(&damaged).unwrap();
    let numbers: Vec<u64> = log.frames.iter().map(|f| f.frame_number).collect();
    assert_eq!(numbers, (0..100).collect::<Vec<_>>());
    assert_eq!(log.frames[7], frame(7));
}
