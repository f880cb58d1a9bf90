//! Networked mode over real WebSockets (spec `system.md` §2.8, §2.10 #13): roles and tokens,
//! exactly-once changes that reach the match, the spectators and the log, decimation, pause,
//! ball placement, malformed and oversized messages, clients vanishing mid-stream.

mod common;
use common::start;

use futures_util::{SinkExt, StreamExt};
use prost::Message as _;
use robosoc_log::proto as log;
use robosoc_web::live::proto::{
    client_message::Command, server_message::Body, ClientMessage, Pause, PlaceBall, Resume,
    ServerMessage, SetParam, SetStrategy,
};
use std::time::Duration;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{connect_async, MaybeTlsStream, WebSocketStream};

type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;
const TOKEN: &str = "test-token-1234";

async fn connect(addr: &str, query: &str) -> Result<Ws, String> {
    connect_async(format!("ws://{addr}/ws{query}"))
        .await
        .map(|(ws, _)| ws)
        .map_err(|e| e.to_string())
}

/// The next server message (skipping nothing), within 10 s.
async fn next(ws: &mut Ws) -> Option<Body> {
    loop {
        let m = tokio::time::timeout(Duration::from_secs(10), ws.next())
            .await
            .ok()??
            .ok()?;
        match m {
            Message::Binary(b) => return ServerMessage::decode(&b[..]).ok()?.body,
            Message::Close(_) => return None,
            _ => continue,
        }
    }
}

/// The next Ack or Reject, skipping frames.
async fn answer(ws: &mut Ws) -> Body {
    loop {
        match next(ws).await.expect("the server answers") {
            b @ (Body::Ack(_) | Body::Reject(_)) => return b,
            _ => continue,
        }
    }
}

async fn send(ws: &mut Ws, id: u64, command: Command) {
    let m = ClientMessage {
        request_id: id,
        command: Some(command),
    };
    ws.send(Message::Binary(m.encode_to_vec().into()))
        .await
        .unwrap();
}

fn set(name: &str, value: &str) -> Command {
    Command::SetParam(SetParam {
        team: log::Team::Home as i32,
        name: name.into(),
        value: value.into(),
    })
}

fn rejected(b: &Body, want: &str) {
    match b {
        Body::Reject(r) => assert!(r.reason.contains(want), "{}", r.reason),
        other => panic!("expected a refusal with '{want}', got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn roles_tokens_and_exactly_once_changes() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("live.mcap");
    let srv = start(&[
        "match",
        "--home",
        "stbc",
        "--away",
        "chaser",
        "--duration",
        "12",
        "--log",
        log_path.to_str().unwrap(),
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
    ]);
    let a = srv.addr.clone();
    assert!(
        srv.lines
            .iter()
            .any(|l| l.contains(&format!("?token={TOKEN}"))),
        "{:?}",
        srv.lines
    );

    // A spectator: no credentials, receives frames, may not change anything.
    let mut spec = connect(&a, "").await.unwrap();
    match next(&mut spec).await.unwrap() {
        Body::Hello(h) => {
            assert_eq!(h.role, "spectator");
            assert_eq!(h.frame_rate, 60.0);
            assert!(
                h.home_params.contains("attack_line_pct"),
                "{}",
                h.home_params
            );
            assert_eq!(h.home_strategy, "stbc");
        }
        other => panic!("{other:?}"),
    }
    let mut numbers = Vec::new();
    while numbers.len() < 5 {
        if let Some(Body::Frame(f)) = next(&mut spec).await {
            assert_eq!(f.robots.len(), 6);
            numbers.push(f.frame_number);
        }
    }
    assert!(numbers.windows(2).all(|w| w[1] > w[0]), "{numbers:?}");
    send(&mut spec, 1, set("roles.attack_line_pct", "75")).await;
    rejected(&answer(&mut spec).await, "spectators may only watch");

    // Wrong token: refused before the upgrade.
    let e = connect(&a, "?token=wrong-token-00").await.unwrap_err();
    assert!(e.contains("401"), "{e}");

    // The controller.
    let mut ctl = connect(&a, &format!("?token={TOKEN}")).await.unwrap();
    match next(&mut ctl).await.unwrap() {
        Body::Hello(h) => assert_eq!(h.role, "controller"),
        other => panic!("{other:?}"),
    }
    // Only one controller at a time.
    let e = connect(&a, &format!("?token={TOKEN}")).await.unwrap_err();
    assert!(e.contains("409"), "{e}");

    send(&mut ctl, 1, set("roles.attack_line_pct", "75")).await;
    let frame = match answer(&mut ctl).await {
        Body::Ack(k) => {
            assert!(!k.duplicate);
            k.frame
        }
        other => panic!("{other:?}"),
    };
    // A resend of the same request is acknowledged, not applied again.
    send(&mut ctl, 1, set("roles.attack_line_pct", "75")).await;
    match answer(&mut ctl).await {
        Body::Ack(k) => {
            assert!(k.duplicate);
            assert_eq!(k.frame, frame);
        }
        other => panic!("{other:?}"),
    }
    send(&mut ctl, 2, set("roles.no_such_thing", "1")).await;
    rejected(&answer(&mut ctl).await, "unknown");
    send(&mut ctl, 3, set("roles.attack_line_pct", "500")).await;
    rejected(&answer(&mut ctl).await, "attack");
    send(&mut ctl, 4, set("roles.attack_line_pct", "seventy")).await;
    rejected(&answer(&mut ctl).await, "not a value");
    send(&mut ctl, 5, set("motion.profile.no_such", "1")).await;
    rejected(&answer(&mut ctl).await, "unknown parameter");
    send(&mut ctl, 5, set("vision.ball.min", "[0, 0, 0]")).await;
    rejected(&answer(&mut ctl).await, "no colour thresholds");
    let mut strategy = Command::SetStrategy(SetStrategy {
        team: log::Team::Away as i32,
        name: "nonsense".into(),
    });
    send(&mut ctl, 6, strategy.clone()).await;
    rejected(&answer(&mut ctl).await, "nonsense");
    if let Command::SetStrategy(s) = &mut strategy {
        s.name = "idle".into();
    }
    send(&mut ctl, 7, strategy).await;
    assert!(matches!(answer(&mut ctl).await, Body::Ack(_)));
    send(
        &mut ctl,
        8,
        Command::PlaceBall(PlaceBall {
            x: 5.0,
            y: 0.0,
            vx: 0.0,
            vy: 0.0,
        }),
    )
    .await;
    rejected(&answer(&mut ctl).await, "off the field");
    send(
        &mut ctl,
        9,
        Command::PlaceBall(PlaceBall {
            x: 0.3,
            y: 0.2,
            vx: 0.0,
            vy: 0.0,
        }),
    )
    .await;
    assert!(matches!(answer(&mut ctl).await, Body::Ack(_)));
    // Malformed bytes and a message with no command.
    ctl.send(Message::Binary(vec![0xff, 0xff, 0xff].into()))
        .await
        .unwrap();
    rejected(&answer(&mut ctl).await, "malformed");
    ctl.send(Message::Binary(
        ClientMessage {
            request_id: 10,
            command: None,
        }
        .encode_to_vec()
        .into(),
    ))
    .await
    .unwrap();
    rejected(&answer(&mut ctl).await, "no command");

    // The spectator sees the change on the frame it took effect.
    let mut seen = None;
    for _ in 0..600 {
        if let Some(Body::Frame(f)) = next(&mut spec).await {
            if let Some(c) = f.changes.iter().find(|c| c.request_id == 1) {
                seen = Some((f.frame_number, c.clone()));
                break;
            }
        }
    }
    let (at, c) = seen.expect("the spectator is told of the change");
    assert_eq!(at, frame);
    assert_eq!(c.name, "roles.attack_line_pct");
    assert_eq!(c.value, "75");

    // Pause: frames stop (a notice says so); resume: they continue.
    send(&mut ctl, 11, Command::Pause(Pause {})).await;
    let paused_at = match answer(&mut ctl).await {
        Body::Ack(k) => k.frame,
        other => panic!("{other:?}"),
    };
    let mut notice = false;
    let mut last = 0;
    let t = std::time::Instant::now();
    while t.elapsed() < Duration::from_millis(600) {
        match tokio::time::timeout(Duration::from_millis(100), next(&mut spec)).await {
            Ok(Some(Body::Frame(f))) if f.notice => notice |= f.paused,
            Ok(Some(Body::Frame(f))) => last = f.frame_number,
            _ => {}
        }
    }
    assert!(notice, "spectators are told of the pause");
    assert!(
        last <= paused_at,
        "no frame after the pause: {last} > {paused_at}"
    );
    send(&mut ctl, 12, Command::Resume(Resume {})).await;
    assert!(matches!(answer(&mut ctl).await, Body::Ack(_)));
    let mut resumed = false;
    for _ in 0..200 {
        if let Some(Body::Frame(f)) = next(&mut spec).await {
            if !f.notice && f.frame_number > paused_at {
                resumed = true;
                break;
            }
        }
    }
    assert!(resumed, "frames continue after resume");

    // An oversized message closes that connection only.
    ctl.send(Message::Binary(vec![0u8; 64 * 1024].into()))
        .await
        .ok();
    let mut closed = false;
    for _ in 0..100 {
        match tokio::time::timeout(Duration::from_secs(5), ctl.next()).await {
            Ok(None) | Ok(Some(Err(_))) | Ok(Some(Ok(Message::Close(_)))) | Err(_) => {
                closed = true;
                break;
            }
            _ => continue,
        }
    }
    assert!(closed, "the oversized sender is disconnected");
    // A spectator that decimates to 20 frames per second gets every third frame.
    let mut thin = connect(&a, "?rate=20").await.unwrap();
    match next(&mut thin).await.unwrap() {
        Body::Hello(h) => assert_eq!(h.decimation, 3),
        other => panic!("{other:?}"),
    }
    let mut nums = Vec::new();
    while nums.len() < 4 {
        if let Some(Body::Frame(f)) = next(&mut thin).await {
            nums.push(f.frame_number);
        }
    }
    assert!(nums.iter().all(|n| n % 3 == 0), "{nums:?}");
    // A client that vanishes mid-stream (no close handshake) harms nobody.
    let raw = connect(&a, "").await.unwrap();
    drop(raw.into_inner());
    // The controller's seat is free again after its connection ended.
    let mut ctl2 = connect(&a, &format!("?token={TOKEN}")).await.unwrap();
    assert!(matches!(next(&mut ctl2).await.unwrap(), Body::Hello(_)));
    assert!(matches!(next(&mut spec).await.unwrap(), Body::Frame(_)));
    drop((spec, thin, ctl2));

    // The log holds each accepted change exactly once, on the frame it took effect.
    let mut child = srv;
    let t0 = std::time::Instant::now();
    loop {
        let info = std::process::Command::new(env!("CARGO_BIN_EXE_robosoc"))
            .args(["log", "info", log_path.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        let done = info.status.success()
            && String::from_utf8_lossy(&info.stdout).contains("\"integrity\":\"complete\"");
        if done {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "the match ends");
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    let _ = child.child.kill();
    let contents = robosoc_log::read_log(&log_path).unwrap();
    let changes: Vec<(u64, log::ControlChange)> = contents
        .frames
        .iter()
        .flat_map(|f| f.changes.iter().map(move |c| (f.frame_number, c.clone())))
        .collect();
    let ids: Vec<u64> = changes.iter().map(|c| c.1.request_id).collect();
    assert_eq!(ids, vec![1, 7, 9, 11, 12], "{changes:?}");
    assert_eq!(changes[0].0, frame);
    assert_eq!(changes[0].1.frame, frame);
    assert_eq!(changes[1].1.kind, "set_strategy");
}

#[test]
fn a_remote_station_records_the_stream_frame_for_frame() {
    // Spec §2.10 #13: over a lossless link the remote copy matches the server's log frame for
    // frame (poses to the stream's f32 precision), and robosoc stats reads it.
    let dir = tempfile::tempdir().unwrap();
    let server_log = dir.path().join("server.mcap");
    let remote_log = dir.path().join("remote.mcap");
    let srv = start(&[
        "match",
        "--home",
        "stbc",
        "--duration",
        "5",
        "--log",
        server_log.to_str().unwrap(),
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
    ]);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_robosoc"))
        .args([
            "watch",
            &format!("ws://{}", srv.addr),
            "--token",
            TOKEN,
            "--set",
            "home:roles.overlap_pct=8",
            "--record",
            remote_log.to_str().unwrap(),
            "--quiet",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["acked"].as_array().unwrap().len(), 1, "{summary}");
    assert_eq!(summary["last"], 299);
    drop(srv);
    let server = robosoc_log::read_log(&server_log).unwrap();
    let remote = robosoc_log::read_log(&remote_log).unwrap();
    assert!(remote.recovery.clean());
    let first = remote.frames[0].frame_number as usize;
    assert_eq!(remote.frames.len(), 300 - first);
    for (r, s) in remote.frames.iter().zip(&server.frames[first..]) {
        assert_eq!(r.frame_number, s.frame_number);
        assert_eq!(r.changes, s.changes);
        assert_eq!(r.tracked_robots.len(), s.tracked_robots.len());
        for (a, b) in r.tracked_robots.iter().zip(&s.tracked_robots) {
            assert_eq!((a.team, a.id, a.visible), (b.team, b.id, b.visible));
            assert!((a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6);
        }
    }
    let applied: Vec<_> = server
        .frames
        .iter()
        .flat_map(|f| f.changes.iter())
        .collect();
    assert_eq!(applied.len(), 1);
    assert_eq!(applied[0].name, "roles.overlap_pct");
    let (c, _, e) = common::robosoc(&["stats", remote_log.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn colour_thresholds_are_tuned_live_with_camera_vision() {
    let srv = start(&[
        "match",
        "--vision",
        "camera",
        "--duration",
        "4",
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
    ]);
    let mut ctl = connect(&srv.addr, &format!("?token={TOKEN}"))
        .await
        .unwrap();
    let thresholds = match next(&mut ctl).await.unwrap() {
        Body::Hello(h) => h.vision_thresholds,
        other => panic!("{other:?}"),
    };
    let table: toml::Table = toml::from_str(&thresholds).unwrap();
    let (class, entry) = table
        .iter()
        .next()
        .expect("camera vision has colour classes");
    let min: Vec<i64> = entry["min"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_integer().unwrap())
        .collect();
    let max: Vec<i64> = entry["max"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_integer().unwrap())
        .collect();
    // Narrow the class by one step: accepted, the tables re-posted between two frames.
    let narrower = format!("[{}, {}, {}]", min[0] + 1, min[1], min[2]);
    send(&mut ctl, 1, set(&format!("vision.{class}.min"), &narrower)).await;
    assert!(matches!(answer(&mut ctl).await, Body::Ack(_)));
    // A minimum above its maximum, an unknown class, a malformed triple: refused.
    let above = format!("[{}, {}, {}]", max[0] + 1, max[1] + 1, max[2] + 1);
    send(&mut ctl, 2, set(&format!("vision.{class}.min"), &above)).await;
    rejected(&answer(&mut ctl).await, "at most");
    send(&mut ctl, 3, set("vision.no_class.min", "[0, 0, 0]")).await;
    rejected(&answer(&mut ctl).await, "unknown parameter");
    send(&mut ctl, 4, set(&format!("vision.{class}.max"), "[1, 2]")).await;
    rejected(&answer(&mut ctl).await, "three");
}

/// The home field robots' role-region states in the next stream frame after frame `after`.
async fn regions_after(ws: &mut Ws, after: u64) -> Vec<String> {
    loop {
        if let Some(Body::Frame(f)) = next(ws).await {
            if f.notice || f.frame_number <= after {
                continue;
            }
            return f
                .robots
                .iter()
                .filter(|r| r.team == log::Team::Home as i32)
                .filter_map(|r| {
                    r.state_path
                        .split("Roles/")
                        .nth(1)
                        .map(|s| s.split('/').next().unwrap_or("").to_string())
                })
                .collect();
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn moving_the_attack_line_changes_role_selection() {
    // Ball on the centre spot (75 cm from the home goal line): with the thesis's attack line
    // at 60 % (90 cm) the ball is in the middle regions; at 30 % (45 cm) it is in AA (Table
    // 4.5). (robosoc's tuned stbc has its line at 48.6 %, already behind the centre spot.)
    let srv = start(&[
        "match",
        "--home",
        "stbc-thesis",
        "--away",
        "idle",
        "--duration",
        "20",
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
    ]);
    let mut ctl = connect(&srv.addr, &format!("?token={TOKEN}"))
        .await
        .unwrap();
    let mut spec = connect(&srv.addr, "").await.unwrap();
    let centre = || {
        Command::PlaceBall(PlaceBall {
            x: 0.0,
            y: 0.0,
            vx: 0.0,
            vy: 0.0,
        })
    };
    let ack = |b: Body| match b {
        Body::Ack(k) => k.frame,
        other => panic!("{other:?}"),
    };
    send(&mut ctl, 1, Command::Pause(Pause {})).await;
    ack(answer(&mut ctl).await);
    send(&mut ctl, 2, centre()).await;
    ack(answer(&mut ctl).await);
    send(&mut ctl, 3, Command::Resume(Resume {})).await;
    let f = ack(answer(&mut ctl).await);
    let before = regions_after(&mut spec, f + 3).await;
    assert!(!before.is_empty(), "stbc state paths name the role region");
    assert!(before.iter().all(|r| r != "AA"), "{before:?}");
    send(&mut ctl, 4, Command::Pause(Pause {})).await;
    ack(answer(&mut ctl).await);
    send(&mut ctl, 5, centre()).await;
    ack(answer(&mut ctl).await);
    send(&mut ctl, 6, set("roles.attack_line_pct", "30")).await;
    ack(answer(&mut ctl).await);
    send(&mut ctl, 7, Command::Resume(Resume {})).await;
    let f = ack(answer(&mut ctl).await);
    let after = regions_after(&mut spec, f + 3).await;
    assert!(after.iter().all(|r| r == "AA"), "{after:?}");
}

#[test]
fn over_a_delayed_lossy_cut_link_the_stream_recovers_and_changes_apply_once() {
    // Issue item 5 in miniature: 100 ms each way, 2 % retransmissions, the link cut once.
    let (c, out, e) = common::robosoc(&[
        "bench",
        "wan",
        "--delay-ms",
        "100",
        "--loss",
        "2",
        "--seconds",
        "8",
        "--json",
    ]);
    assert_eq!(c, 0, "{e}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(r["changes_in_log"], serde_json::json!([1, 1, 1]), "{r}");
    assert_eq!(r["changes_acked"], 3, "{r}");
    assert!(r["reconnections"].as_u64().unwrap() >= 1, "{r}");
    // Most frames arrive despite the cut; latency is about the link's delay.
    assert!(r["spectator_frames"].as_u64().unwrap() > 300, "{r}");
    let p50 = r["latency_p50_ms"].as_f64().unwrap();
    assert!((95.0..200.0).contains(&p50), "{r}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flooding_controller_is_rate_limited() {
    let srv = start(&[
        "match",
        "--home",
        "stbc",
        "--duration",
        "6",
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
    ]);
    let mut ctl = connect(&srv.addr, &format!("?token={TOKEN}"))
        .await
        .unwrap();
    for id in 0..60 {
        send(&mut ctl, 100 + id, set("roles.overlap_pct", "6")).await;
    }
    let (mut acks, mut limited) = (0, 0);
    for _ in 0..60 {
        match answer(&mut ctl).await {
            Body::Ack(_) => acks += 1,
            Body::Reject(r) if r.reason.contains("too many messages") => limited += 1,
            other => panic!("{other:?}"),
        }
    }
    assert!(
        (15..=25).contains(&acks),
        "a burst of about 20 is accepted: {acks}"
    );
    assert_eq!(acks + limited, 60);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_client_limit_refuses_one_more_and_frees_a_slot_on_leaving() {
    let srv = start(&[
        "match",
        "--duration",
        "6",
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
        "--max-clients",
        "2",
    ]);
    let a = connect(&srv.addr, "").await.unwrap();
    let _b = connect(&srv.addr, "").await.unwrap();
    let e = connect(&srv.addr, "").await.unwrap_err();
    assert!(e.contains("503"), "{e}");
    drop(a);
    // The slot frees when the server notices the connection is gone.
    let mut ok = false;
    for _ in 0..50 {
        tokio::time::sleep(Duration::from_millis(100)).await;
        if connect(&srv.addr, "").await.is_ok() {
            ok = true;
            break;
        }
    }
    assert!(ok, "a slot frees after a client leaves");
}

/// Issue 19's D6: a full house of spectators locked the controller out ("server is full");
/// the controller's seat is kept apart. Wrong tokens are answered one at a time after a pause
/// (about 4 800 a second were answered before).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_house_keeps_the_controllers_seat_and_token_guessing_is_slow() {
    let srv = start(&[
        "match",
        "--duration",
        "8",
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
        "--max-clients",
        "2",
    ]);
    let _a = connect(&srv.addr, "").await.unwrap();
    let _b = connect(&srv.addr, "").await.unwrap();
    let e = connect(&srv.addr, "").await.unwrap_err();
    assert!(e.contains("503"), "{e}");
    let mut ctl = connect(&srv.addr, &format!("?token={TOKEN}"))
        .await
        .unwrap();
    match next(&mut ctl).await.unwrap() {
        Body::Hello(h) => assert_eq!(h.role, "controller"),
        other => panic!("{other:?}"),
    }
    let t0 = std::time::Instant::now();
    let guesses = (0..5).map(|k| {
        let addr = srv.addr.clone();
        tokio::spawn(async move { connect(&addr, &format!("?token=guess-{k:08}")).await })
    });
    for g in guesses {
        let e = g.await.unwrap().unwrap_err();
        assert!(e.contains("401"), "{e}");
    }
    // Five guesses at once still take five pauses of 0.2 s.
    assert!(
        t0.elapsed() >= Duration::from_millis(900),
        "{:?}",
        t0.elapsed()
    );
}

/// Issue 19's D7: a controller that stopped reading kept the seat for ever (the coach got 409).
/// It is pinged; silent past the timeout (10 s), it is closed and the seat is free again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_controller_that_stops_reading_loses_the_seat() {
    let srv = start(&[
        "match",
        "--duration",
        "40",
        "--serve",
        "127.0.0.1:0",
        "--token",
        TOKEN,
    ]);
    // Connected, then never read again: no pong goes back.
    let _stuck = connect(&srv.addr, &format!("?token={TOKEN}"))
        .await
        .unwrap();
    let e = connect(&srv.addr, &format!("?token={TOKEN}"))
        .await
        .unwrap_err();
    assert!(e.contains("409"), "{e}");
    let mut freed = None;
    for k in 0..60 {
        tokio::time::sleep(Duration::from_millis(500)).await;
        if let Ok(ws) = connect(&srv.addr, &format!("?token={TOKEN}")).await {
            freed = Some((k, ws));
            break;
        }
    }
    let (k, mut ws) = freed.expect("the seat frees within 30 s");
    assert!(k >= 10, "not before the timeout: {k}");
    match next(&mut ws).await.unwrap() {
        Body::Hello(h) => assert_eq!(h.role, "controller"),
        other => panic!("{other:?}"),
    }
}
