//! `match --foxglove ADDR`: the live match over Foxglove's WebSocket protocol, read by a client
//! speaking that protocol (subprotocol `foxglove.sdk.v1`): the server advertises the scene,
//! transforms, referee and frame channels with their schemas, and a subscriber receives the
//! match as it is played, decoded with Foxglove's message types and robosoc's frame.

use foxglove::messages::{FrameTransforms, SceneUpdate};
use futures_util::{SinkExt, StreamExt};
use prost::Message as _;
use robosoc_log::proto::Frame;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_foxglove_client_sees_the_live_match() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_robosoc"))
        .args(["match", "--seed", "3", "--duration", "6"])
        .args(["--foxglove", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(url) = line.strip_prefix("Foxglove: ") {
                let _ = tx.send(url.to_string());
            }
        }
    });
    let url = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the match says where Foxglove connects");
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let mut req = url.as_str().into_client_request().unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, resp) = tokio_tungstenite::connect_async(req).await.unwrap();
    assert_eq!(
        resp.headers()["Sec-WebSocket-Protocol"].to_str().unwrap(),
        "foxglove.sdk.v1"
    );

    // serverInfo, then the channels.
    let mut channels: Vec<Value> = Vec::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
    while channels.len() < 4 && tokio::time::Instant::now() < deadline {
        let m = tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .unwrap()
            .unwrap()
            .unwrap();
        if let Message::Text(t) = m {
            let v: Value = serde_json::from_str(&t).unwrap();
            if v["op"] == "advertise" {
                channels.extend(v["channels"].as_array().unwrap().iter().cloned());
            }
        }
    }
    let find = |topic: &str| {
        channels
            .iter()
            .find(|c| c["topic"] == topic)
            .unwrap_or_else(|| panic!("{topic} advertised: {channels:?}"))
            .clone()
    };
    let tf = find("/foxglove/transforms");
    assert_eq!(tf["schemaName"], "foxglove.FrameTransforms");
    assert_eq!(tf["encoding"], "protobuf");
    let scene = find("/foxglove/scene");
    assert_eq!(scene["schemaName"], "foxglove.SceneUpdate");
    assert_eq!(find("/foxglove/referee")["schemaName"], "foxglove.Log");
    let frame = find("/robosoc/frame");
    assert_eq!(frame["schemaName"], "robosoc.log.Frame");
    let subs = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": tf["id"]},
        {"id": 2, "channelId": scene["id"]},
        {"id": 3, "channelId": frame["id"]},
    ]});
    ws.send(Message::Text(subs.to_string().into()))
        .await
        .unwrap();

    let (mut transforms, mut scenes, mut frames) = (Vec::new(), 0, Vec::new());
    while (transforms.len() < 90 || scenes == 0 || frames.len() < 90)
        && tokio::time::Instant::now() < deadline
    {
        let Ok(Some(Ok(m))) = tokio::time::timeout(Duration::from_secs(20), ws.next()).await else {
            break;
        };
        let Message::Binary(b) = m else { continue };
        // opcode 1 (message data), subscription id u32, log time u64, payload.
        assert_eq!(b[0], 1);
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
        let t = u64::from_le_bytes(b[5..13].try_into().unwrap());
        let body = &b[13..];
        match sub {
            1 => transforms.push((t, FrameTransforms::decode(body).unwrap())),
            2 => {
                let s = SceneUpdate::decode(body).unwrap();
                assert!(s.entities.iter().any(|e| e.id == "field"));
                assert!(s.entities.iter().any(|e| e.id == "ball"));
                scenes += 1;
            }
            3 => frames.push(Frame::decode(body).unwrap()),
            _ => panic!("subscription {sub}"),
        }
    }
    assert!(transforms.len() >= 90, "{} transforms", transforms.len());
    assert!(frames.len() >= 90, "{} frames", frames.len());
    assert!(scenes >= 1);
    // The match moves, stamped with simulated time.
    assert!(transforms.windows(2).all(|w| w[1].0 > w[0].0));
    assert!(frames
        .windows(2)
        .all(|w| w[1].frame_number > w[0].frame_number));
    let ball = |tf: &FrameTransforms| {
        tf.transforms
            .iter()
            .find(|x| x.child_frame_id == "ball")
            .map(|x| x.translation.unwrap())
    };
    let robots = transforms[0].1.transforms.len() - 1;
    assert_eq!(robots, 6, "the 3 v 3 match's robots and the ball");
    assert!(ball(&transforms[0].1).is_some());
    drop(ws);
    let status = tokio::task::spawn_blocking(move || child.wait().unwrap())
        .await
        .unwrap();
    assert!(status.success(), "the match ends normally: {status:?}");
}

#[test]
fn a_bad_foxglove_address_is_a_usage_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_robosoc"))
        .args(["match", "--duration", "1", "--foxglove", "nowhere"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("is not HOST:PORT"), "{err}");
}
