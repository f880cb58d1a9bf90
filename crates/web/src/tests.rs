use super::*;
use robosoc_log::proto;
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::net::SocketAddr;
use std::sync::{Arc, RwLock};

fn robot(team: proto::Team, id: u32, x: f64, visible: bool) -> proto::RobotState {
    proto::RobotState {
        team: team as i32,
        id,
        x,
        y: 0.1,
        theta: 0.5,
        vx: 1.0,
        visible,
        ..Default::default()
    }
}

fn data(numbers: &[u64]) -> ReplayData {
    let frames = numbers
        .iter()
        .map(|&n| proto::Frame {
            frame_number: n,
            tracked_robots: vec![robot(
                proto::Team::Home,
                1,
                n as f64 * 0.01,
                n % 10 != 5, // unseen on frames ending in 5
            )],
            tracked_ball: Some(proto::BallState {
                x: 0.0,
                y: 0.0,
                visible: true,
                ..Default::default()
            }),
            ..Default::default()
        })
        .collect();
    let meta = proto::Metadata {
        frame_rate: 60.0,
        robots: vec![proto::RobotInfo {
            team: proto::Team::Home as i32,
            id: 1,
            size: 0.075,
            ..Default::default()
        }],
        ..Default::default()
    };
    ReplayData::recorded("test", meta, frames)
}

fn q(pairs: &[(&str, &str)]) -> Params {
    pairs
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

#[test]
fn runs_split_at_gaps() {
    let d = data(&[0, 1, 2, 5, 6, 9]);
    assert_eq!(d.frames.runs(), vec![[0, 2], [5, 6], [9, 9]]);
    assert_eq!(d.frames.index_of(3), 3);
}

#[test]
fn frames_carry_an_unseen_object_at_its_last_valid_pose() {
    let d = data(&(0..20).collect::<Vec<_>>());
    let v = view_frames(&d, &q(&[("from", "4"), ("to", "7")])).unwrap();
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    let home = |f: &Value| f["objects"][0].clone();
    assert_eq!(home(&frames[0])["key"], "home:1");
    assert_eq!(home(&frames[0])["valid"], true);
    // Frame 5 is unseen: drawn at frame 4's position, flagged invalid.
    assert_eq!(home(&frames[1])["valid"], false);
    assert!((home(&frames[1])["x"].as_f64().unwrap() - 0.04).abs() < 1e-12);
    assert_eq!(home(&frames[2])["valid"], true);
    assert_eq!(frames[0]["objects"][1]["key"], "ball");
}

#[test]
fn bad_frame_requests_are_refused_with_a_reason() {
    let d = data(&[0, 1]);
    for (query, want) in [
        (vec![("source", "video")], "source"),
        (vec![("from", "x")], "not a frame number"),
        (vec![("from", "5"), ("to", "5")], "empty"),
        (vec![("from", "0"), ("to", "100000")], "at most"),
        // Issue 19's D12: a misspelt parameter was ignored; a huge `from` wrapped `from + 300`.
        (vec![("form", "3")], "unknown parameter 'form'"),
        (vec![("from", "18446744073709551615")], "is empty"),
    ] {
        let e = view_frames(&d, &q(&query)).unwrap_err();
        assert!(e.to_string().contains(want), "{e}");
    }
}

struct NoAnalysis;
impl Analyst for NoAnalysis {
    fn stats(&self, d: &ReplayData, _: &Params) -> Result<Value, Error> {
        Ok(json!({ "frames": d.frames.len() }))
    }
    fn chart(&self, _: &ReplayData, p: &Params) -> Result<String, Error> {
        match p.get("chart") {
            Some(c) => Ok(format!("<svg>{c}</svg>")),
            None => Err("chart: missing".to_string().into()),
        }
    }
}

fn get(addr: SocketAddr, path: &str) -> (u16, String) {
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let code = out[9..12].parse().unwrap();
    let body = out.split_once("\r\n\r\n").map_or("", |b| b.1).to_string();
    (code, body)
}

#[test]
fn the_server_answers_pages_and_api_and_a_live_feed_grows_the_match() {
    // A live match in progress: `recorded` data is finished, which let the wait below end
    // before the feeder had appended anything (it failed under load, issue 19's D15).
    let shared: Shared = Arc::new(RwLock::new(ReplayData {
        live: true,
        finished: false,
        ..data(&[0, 1, 2])
    }));
    let srv = start("127.0.0.1:0", shared.clone(), Arc::new(NoAnalysis), None).unwrap();
    let a = srv.addr();
    let (code, page) = get(a, "/");
    assert_eq!(code, 200);
    assert!(page.contains("<canvas id=\"field\""));
    assert_eq!(get(a, "/app.js").0, 200);
    assert_eq!(get(a, "/nothing").0, 404);
    let (code, meta) = get(a, "/api/meta");
    assert_eq!(code, 200);
    let m: Value = serde_json::from_str(&meta).unwrap();
    assert_eq!(m["last"], 2);
    assert_eq!(m["live"], true);
    assert_eq!(m["finished"], false);
    assert_eq!(get(a, "/api/frames?from=zz").0, 400);
    assert_eq!(get(a, "/api/chart").0, 400);
    assert_eq!(get(a, "/api/chart?chart=pie").1, "<svg>pie</svg>");
    // Frames fed live appear without the feeder ever waiting.
    let feed = live_feed(&shared, None);
    for n in 3..10 {
        feed.send(&data(&[n]).frames.get(0).unwrap());
    }
    feed.finish();
    // The feeder runs at a low priority (spec §2.8): on a busy machine it may take a while.
    let t0 = std::time::Instant::now();
    while !shared.read().unwrap().finished {
        assert!(t0.elapsed().as_secs() < 60, "the feeder appends the frames");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let m: Value = serde_json::from_str(&get(a, "/api/meta").1).unwrap();
    assert_eq!(m["last"], 9);
    assert_eq!(m["finished"], true);
    assert_eq!(m["live"], false);
    let s: Value = serde_json::from_str(&get(a, "/api/stats").1).unwrap();
    assert_eq!(s["frames"], 10);
}

/// A live match's frames beyond the in-memory window are served from the spill file as if
/// they were in memory (issue 19: the served match kept every frame, 10.4 MiB a minute).
#[test]
fn a_live_match_serves_its_old_frames_from_disk() {
    let shared: Shared = Arc::new(RwLock::new(ReplayData {
        meta: data(&[0]).meta,
        live: true,
        frames: crate::FrameStore::spilling(20),
        ..Default::default()
    }));
    let srv = start("127.0.0.1:0", shared.clone(), Arc::new(NoAnalysis), None).unwrap();
    let feed = live_feed(&shared, None);
    let numbers: Vec<u64> = (0..300).collect();
    let all = data(&numbers);
    for f in all.frames.iter() {
        feed.send(&f);
    }
    feed.finish();
    let t0 = std::time::Instant::now();
    while !shared.read().unwrap().finished {
        assert!(t0.elapsed().as_secs() < 60, "the feeder appends the frames");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(shared.read().unwrap().frames.in_memory_len(), 20);
    let a = srv.addr();
    let m: Value = serde_json::from_str(&get(a, "/api/meta").1).unwrap();
    assert_eq!(
        (m["first"].clone(), m["last"].clone()),
        (json!(0), json!(299))
    );
    assert_eq!(m["count"], 300);
    assert_eq!(m["sources"], json!(["tracked"]));
    // Frames 10..20 are long gone from memory; each robot pose is the frame's own.
    let v: Value = serde_json::from_str(&get(a, "/api/frames?from=10&to=20").1).unwrap();
    let got: Vec<(u64, f64)> = v["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["n"].as_u64().unwrap(),
                f["objects"][0]["x"].as_f64().unwrap(),
            )
        })
        .collect();
    let want: Vec<(u64, f64)> = (10..20)
        .map(|n| (n, if n == 15 { 0.14 } else { n as f64 * 0.01 }))
        .collect();
    assert_eq!(
        got, want,
        "frame 15's robot is unseen: its last pose is carried"
    );
    assert_eq!(get(a, "/api/stats").1, r#"{"frames":300}"#);
}

#[test]
fn a_taken_or_malformed_address_is_one_clear_error() {
    let shared: Shared = Arc::new(RwLock::new(data(&[0])));
    let e = start("localhost", shared.clone(), Arc::new(NoAnalysis), None)
        .err()
        .unwrap();
    assert!(e.to_string().contains("not an address"), "{e}");
    let a = start("127.0.0.1:0", shared.clone(), Arc::new(NoAnalysis), None).unwrap();
    let e = start(&a.addr().to_string(), shared, Arc::new(NoAnalysis), None)
        .err()
        .unwrap();
    assert!(e.to_string().contains("cannot listen"), "{e}");
}

/// Issue 19's D8: a client that sends half a request, goes idle, or stops reading used to
/// hold its connection for ever (300 half-sent requests stayed open), and nothing limited how
/// many connections were open at once.
mod limits {
    use super::*;
    use std::net::TcpStream;
    use std::time::{Duration, Instant};

    fn server(limits: Limits) -> RunningServer {
        let shared: Shared = Arc::new(RwLock::new(data(&[0, 1, 2])));
        start_with("127.0.0.1:0", shared, Arc::new(NoAnalysis), None, limits).unwrap()
    }

    /// Reads until the server closes the connection (true) or `wait` passes (false).
    fn closed_within(s: &mut TcpStream, wait: Duration) -> bool {
        let t0 = Instant::now();
        let mut buf = [0u8; 65536];
        while t0.elapsed() < wait {
            s.set_read_timeout(Some(Duration::from_millis(100)))
                .unwrap();
            match s.read(&mut buf) {
                Ok(0) => return true,
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(_) => return true,
            }
        }
        false
    }

    #[test]
    fn half_sent_requests_and_idle_connections_are_closed_after_the_header_timeout() {
        let srv = server(Limits {
            header_timeout: Duration::from_millis(300),
            ..Limits::default()
        });
        let a = srv.addr();
        let mut half: Vec<TcpStream> = (0..50)
            .map(|_| {
                let mut s = TcpStream::connect(a).unwrap();
                s.write_all(b"GET /api/meta HTTP/1.1\r\nHost: x\r\n")
                    .unwrap();
                s
            })
            .collect();
        let mut silent = TcpStream::connect(a).unwrap();
        // A finished request on a keep-alive connection, then nothing.
        let mut idle = TcpStream::connect(a).unwrap();
        idle.write_all(b"GET /api/meta HTTP/1.1\r\nHost: x\r\n\r\n")
            .unwrap();
        let mut head = [0u8; 12];
        idle.read_exact(&mut head).unwrap();
        assert_eq!(&head, b"HTTP/1.1 200");
        let t0 = Instant::now();
        for s in half.iter_mut().chain([&mut silent, &mut idle]) {
            assert!(closed_within(s, Duration::from_secs(10)), "still open");
        }
        assert!(
            t0.elapsed() >= Duration::from_millis(200),
            "{:?}",
            t0.elapsed()
        );
        // And the server still answers.
        assert_eq!(get(a, "/api/meta").0, 200);
    }

    #[test]
    fn connections_past_the_limit_get_503_and_a_freed_slot_is_reused() {
        let srv = server(Limits {
            max_connections: 3,
            ..Limits::default()
        });
        let a = srv.addr();
        let held: Vec<TcpStream> = (0..3).map(|_| TcpStream::connect(a).unwrap()).collect();
        // The accept loop takes them in order; give it a moment to take all three.
        std::thread::sleep(Duration::from_millis(200));
        let (code, body) = get(a, "/api/meta");
        assert_eq!(code, 503, "{body}");
        assert!(body.contains("too many connections"), "{body}");
        drop(held);
        let t0 = Instant::now();
        loop {
            let (code, _) = get(a, "/api/meta");
            if code == 200 {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(10), "no slot came free");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// A refused client that sends its request in pieces still reads the 503: closed with the
    /// request unread, the socket answered the next piece with a reset (a broken pipe).
    #[test]
    fn a_refused_client_reads_its_503_after_sending_its_request() {
        let srv = server(Limits {
            max_connections: 1,
            ..Limits::default()
        });
        let a = srv.addr();
        let _held = TcpStream::connect(a).unwrap();
        std::thread::sleep(Duration::from_millis(200));
        let mut s = TcpStream::connect(a).unwrap();
        // In two writes, as `write!` makes them: the second used to meet the reset.
        s.write_all(b"GET /api/meta").unwrap();
        std::thread::sleep(Duration::from_millis(300));
        s.write_all(b" HTTP/1.1\r\nHost: x\r\n\r\n")
            .expect("the server still reads");
        let mut out = String::new();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.read_to_string(&mut out).expect("the answer, not a reset");
        assert!(out.starts_with("HTTP/1.1 503"), "{out}");
    }

    #[test]
    fn a_client_that_stops_reading_is_closed_after_the_write_stall() {
        let srv = server(Limits {
            write_stall: Duration::from_millis(300),
            ..Limits::default()
        });
        let a = srv.addr();
        let mut s = TcpStream::connect(a).unwrap();
        // 2 000 pipelined requests for a 25 kB script (50 MB of answers), none read: the
        // server's writes fill the socket buffers and wait on us.
        let one = b"GET /app.js HTTP/1.1\r\nHost: x\r\n\r\n";
        let mut many = Vec::new();
        for _ in 0..2000 {
            many.extend_from_slice(one);
        }
        s.write_all(&many).unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        let t0 = Instant::now();
        let mut got = 0usize;
        let mut buf = vec![0u8; 1 << 16];
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let closed = loop {
            match s.read(&mut buf) {
                Ok(0) => break true,
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => break true,
                Err(_) => break false,
            }
            if t0.elapsed() > Duration::from_secs(20) {
                break false;
            }
        };
        assert!(
            closed,
            "the stalled connection is still open after {got} bytes"
        );
        assert!(got < 2000 * APP_JS.len(), "{got}: it was never stalled");
        assert_eq!(get(a, "/api/meta").0, 200);
    }
}

mod decoder {
    use crate::live::parse_client;
    use crate::live::proto::{client_message::Command, ClientMessage, PlaceBall, SetParam};
    use proptest::prelude::*;
    use prost::Message;

    fn valid() -> Vec<u8> {
        ClientMessage {
            request_id: 42,
            command: Some(Command::SetParam(SetParam {
                team: 1,
                name: "roles.attack_line_pct".into(),
                value: "70".into(),
            })),
        }
        .encode_to_vec()
    }

    #[test]
    fn a_valid_message_decodes_and_bad_ones_are_refused_with_a_reason() {
        let (id, c) = parse_client(&valid()).unwrap();
        assert_eq!(id, 42);
        assert!(matches!(c, Command::SetParam(_)));
        assert!(parse_client(&[0xff, 0xff])
            .unwrap_err()
            .reason
            .contains("malformed"));
        let nan = ClientMessage {
            request_id: 3,
            command: Some(Command::PlaceBall(PlaceBall {
                x: f64::NAN,
                ..Default::default()
            })),
        };
        let e = parse_client(&nan.encode_to_vec()).unwrap_err();
        assert_eq!(e.request_id, 3);
        assert!(e.reason.contains("finite"), "{e}");
    }

    proptest! {
        // The decoder's robustness (the cargo-fuzz target in fuzz/ explores further).
        #[test]
        fn any_bytes_are_decoded_or_refused_never_a_panic(data in proptest::collection::vec(any::<u8>(), 0..512)) {
            let _ = parse_client(&data);
        }

        #[test]
        fn a_mutated_valid_message_never_panics(flips in proptest::collection::vec((0usize..64, any::<u8>()), 1..8), cut in 0usize..64) {
            let mut b = valid();
            for (i, v) in flips {
                let n = b.len();
                b[i % n] ^= v;
            }
            b.truncate(cut.min(b.len()));
            let _ = parse_client(&b);
        }
    }
}
