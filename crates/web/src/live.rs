//! Networked mode (spec `system.md` §2.8, thesis App. C and §1.7): the live stream over
//! WebSockets at `/ws`, with one authenticated remote controller and any number of read-only
//! spectators.
//!
//! * Every frame becomes a compact `robosoc.live.LiveFrame` (protobuf, `proto/robosoc/live.proto`)
//!   encoded once and fanned out through a bounded broadcast queue: a client that cannot keep up
//!   skips frames (the queue drops its oldest), and never delays the match loop or other clients.
//!   `?rate=N` decimates to about N frames per second for thin links.
//! * `?token=T` with the server's token makes the one controller; no token makes a spectator; a
//!   wrong token is refused before the upgrade. Only the controller's `ClientMessage`s are
//!   forwarded to the match loop, which applies each between two frames, answers with the frame
//!   from which it takes effect (an `Ack`) and logs it; a resent request id is acknowledged as a
//!   duplicate and not applied again (exactly once).
//! * Limits: clients, message size, messages per second per client.

use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::Query;
use axum::http::StatusCode;
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use prost::Message as _;
use robosoc_log::proto as log;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex, RwLock};
use std::time::{Duration, Instant};
use tokio::sync::{broadcast, oneshot};

use crate::data::{error, Params};

/// Generated live-stream messages (`proto/robosoc/live.proto`).
#[allow(missing_docs, clippy::all)]
pub mod proto {
    include!(concat!(env!("OUT_DIR"), "/robosoc.live.rs"));
}

use proto::client_message::Command;

/// Limits and credentials of the live server.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// The controller's token; `None` means nobody may control.
    pub token: Option<String>,
    /// Most simultaneous spectators (the controller's seat is kept apart: a full house of
    /// spectators never locks the coach out).
    pub max_clients: usize,
    /// Largest message a client may send (bytes).
    pub max_message_bytes: usize,
    /// Messages per second a client may send (burst of the same size).
    pub max_messages_per_s: f64,
    /// Frames a client may fall behind before it skips (the broadcast queue's length).
    pub queue_frames: usize,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            token: None,
            max_clients: 256,
            max_message_bytes: 16 * 1024,
            max_messages_per_s: 20.0,
            queue_frames: 120,
        }
    }
}

/// The values a controller panel shows; kept current by the match loop.
#[derive(Debug, Clone, Default)]
pub struct ControlState {
    /// Home team's behaviour parameters (TOML).
    pub home_params: String,
    /// Away team's behaviour parameters (TOML).
    pub away_params: String,
    /// Home team's strategy.
    pub home_strategy: String,
    /// Away team's strategy.
    pub away_strategy: String,
    /// Home team's motion parameters (TOML).
    pub home_motion: String,
    /// Away team's motion parameters (TOML).
    pub away_motion: String,
    /// The vision stage's colour thresholds (TOML, a table per class), empty without them.
    pub vision_thresholds: String,
    /// True while the match is paused.
    pub paused: bool,
}

/// A controller's message that is refused: its request id and the reason sent back to it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{reason}")]
pub struct Refusal {
    /// The client's request id (0 when the message did not decode).
    pub request_id: u64,
    /// Why, in words for the controller's screen.
    pub reason: String,
}

impl Refusal {
    fn new(request_id: u64, reason: impl Into<String>) -> Self {
        Refusal {
            request_id,
            reason: reason.into(),
        }
    }
}

/// What the match loop answers to a request: the frame from which it takes effect and whether
/// it was a resend, or why it was refused.
pub type ControlResult = Result<(u64, bool), Refusal>;

/// One controller command waiting for the match loop.
pub struct ControlRequest {
    /// The client's request id.
    pub request_id: u64,
    /// What to do.
    pub command: Command,
    reply: oneshot::Sender<ControlResult>,
}

/// An encoded frame on its way to every client.
#[derive(Clone)]
struct Encoded {
    frame_number: u64,
    notice: bool,
    bytes: Bytes,
}

/// The live server's shared state.
pub struct Hub {
    opts: LiveOptions,
    frames: broadcast::Sender<Encoded>,
    control: Mutex<mpsc::Sender<ControlRequest>>,
    state: RwLock<ControlState>,
    controller: AtomicBool,
    clients: AtomicUsize,
    /// Spectators connected (the limit applies to them only).
    spectators: AtomicUsize,
    /// Wrong-token answers are given one at a time, each after a pause, so guessing the token
    /// runs at a few tries a second, not thousands.
    wrong_token: tokio::sync::Mutex<()>,
    frame_rate: f64,
    metadata: log::Metadata,
}

/// How often clients are pinged.
const PING_EVERY: std::time::Duration = std::time::Duration::from_secs(3);
/// A client silent this long (no pong, no message), or whose sends stall this long, is closed.
const PONG_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// The pause before each wrong-token answer (at most 1 / this answers a second in all).
const WRONG_TOKEN_PAUSE: std::time::Duration = std::time::Duration::from_millis(200);

/// The match loop's end of the control channel.
pub struct ControlPort {
    rx: mpsc::Receiver<ControlRequest>,
    hub: Arc<Hub>,
    applied: HashMap<u64, u64>,
}

impl ControlPort {
    /// The next command to apply, if any (never blocks). Resent request ids are answered here
    /// and not returned.
    pub fn try_next(&mut self) -> Option<ControlRequest> {
        loop {
            let req = self.rx.try_recv().ok()?;
            match self.applied.get(&req.request_id) {
                Some(&frame) => {
                    let _ = req.reply.send(Ok((frame, true)));
                }
                None => return Some(req),
            }
        }
    }

    /// Answers a request: `Ok(frame)` records it as applied from that frame.
    pub fn answer(&mut self, req: ControlRequest, result: Result<u64, String>) {
        if let Ok(frame) = result {
            self.applied.insert(req.request_id, frame);
        }
        let id = req.request_id;
        let _ = req
            .reply
            .send(result.map(|f| (f, false)).map_err(|r| Refusal::new(id, r)));
    }

    /// Publishes the values a controller panel shows.
    pub fn set_state(&self, s: ControlState) {
        if let Ok(mut w) = self.hub.state.write() {
            *w = s;
        }
    }

    /// Sends a notice (changes made while paused) to every client at once.
    pub fn notice(&self, frame: u64, changes: Vec<log::ControlChange>, paused: bool) {
        let msg = proto::LiveFrame {
            frame_number: frame,
            changes,
            paused,
            notice: true,
            sent_unix_us: unix_us(),
            ..Default::default()
        };
        self.hub.publish(frame, true, msg);
    }
}

/// Wall-clock microseconds since the Unix epoch, as `LiveFrame.sent_unix_us` carries them.
pub fn unix_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

/// Creates the hub for a live match and the match loop's control port. `state` is what the
/// first clients are greeted with: a client may connect before the match loop's first frame,
/// so the hub never starts with an empty panel.
pub fn hub(
    metadata: log::Metadata,
    state: ControlState,
    opts: LiveOptions,
) -> (Arc<Hub>, ControlPort) {
    let (tx, rx) = mpsc::channel();
    let (frames, _) = broadcast::channel(opts.queue_frames.max(1));
    let frame_rate = if metadata.frame_rate > 0.0 {
        metadata.frame_rate
    } else {
        60.0
    };
    let hub = Arc::new(Hub {
        opts,
        frames,
        control: Mutex::new(tx),
        state: RwLock::new(state),
        controller: AtomicBool::new(false),
        clients: AtomicUsize::new(0),
        spectators: AtomicUsize::new(0),
        wrong_token: tokio::sync::Mutex::new(()),
        frame_rate,
        metadata,
    });
    let port = ControlPort {
        rx,
        hub: hub.clone(),
        applied: HashMap::new(),
    };
    (hub, port)
}

/// A log frame as the live stream carries it.
pub fn live_frame(f: &log::Frame) -> proto::LiveFrame {
    let state = |team: i32, id: u32| {
        f.commands
            .iter()
            .find(|c| c.team == team && c.id == id)
            .map(|c| c.state_path.clone())
            .unwrap_or_default()
    };
    proto::LiveFrame {
        frame_number: f.frame_number,
        parity: f.parity,
        time: f.sim_time,
        score_home: f.score_home,
        score_away: f.score_away,
        half: f.half,
        robots: f
            .tracked_robots
            .iter()
            .map(|r| proto::LiveRobot {
                team: r.team,
                id: r.id,
                x: r.x as f32,
                y: r.y as f32,
                theta: r.theta as f32,
                vx: r.vx as f32,
                vy: r.vy as f32,
                omega: r.omega as f32,
                visible: r.visible,
                state_path: state(r.team, r.id),
            })
            .collect(),
        ball: f.tracked_ball.as_ref().map(|b| proto::LiveBall {
            x: b.x as f32,
            y: b.y as f32,
            vx: b.vx as f32,
            vy: b.vy as f32,
            visible: b.visible,
        }),
        events: f.events.clone(),
        changes: f.changes.clone(),
        paused: false,
        sent_unix_us: 0,
        notice: false,
    }
}

/// The inverse of [`live_frame`]: a log frame from a live frame, as a remote station records it
/// (poses are the stream's f32 values).
pub fn log_frame(f: &proto::LiveFrame) -> log::Frame {
    log::Frame {
        frame_number: f.frame_number,
        sim_time: f.time,
        capture_time: f.time,
        parity: f.parity,
        tracked_robots: f
            .robots
            .iter()
            .map(|r| log::RobotState {
                team: r.team,
                id: r.id,
                x: r.x as f64,
                y: r.y as f64,
                theta: r.theta as f64,
                vx: r.vx as f64,
                vy: r.vy as f64,
                omega: r.omega as f64,
                visible: r.visible,
                ..Default::default()
            })
            .collect(),
        tracked_ball: f.ball.as_ref().map(|b| log::BallState {
            x: b.x as f64,
            y: b.y as f64,
            vx: b.vx as f64,
            vy: b.vy as f64,
            visible: b.visible,
            ..Default::default()
        }),
        commands: f
            .robots
            .iter()
            .map(|r| log::RobotCommand {
                team: r.team,
                id: r.id,
                state_path: r.state_path.clone(),
                ..Default::default()
            })
            .collect(),
        events: f.events.clone(),
        changes: f.changes.clone(),
        score_home: f.score_home,
        score_away: f.score_away,
        half: f.half,
        ..Default::default()
    }
}

impl Hub {
    /// Encodes and broadcasts one frame (called by the feeder thread, never blocks).
    pub fn send_frame(&self, f: &log::Frame) {
        let mut msg = live_frame(f);
        msg.sent_unix_us = unix_us();
        self.publish(f.frame_number, false, msg);
    }

    fn publish(&self, frame_number: u64, notice: bool, msg: proto::LiveFrame) {
        if self.frames.receiver_count() == 0 {
            return;
        }
        let out = proto::ServerMessage {
            body: Some(proto::server_message::Body::Frame(msg)),
        };
        let _ = self.frames.send(Encoded {
            frame_number,
            notice,
            bytes: Bytes::from(out.encode_to_vec()),
        });
    }

    /// Tells every client the match is over (a notice with a `match_over` change).
    pub fn end(&self, frame: u64) {
        let msg = proto::LiveFrame {
            frame_number: frame,
            changes: vec![log::ControlChange {
                frame,
                kind: "match_over".into(),
                ..Default::default()
            }],
            notice: true,
            sent_unix_us: unix_us(),
            ..Default::default()
        };
        self.publish(frame, true, msg);
    }

    /// The values a controller panel shows, as JSON (`/api/control`).
    pub fn control_json(&self) -> serde_json::Value {
        let s = self.state.read().map(|s| s.clone()).unwrap_or_default();
        serde_json::json!({
            "home_params": s.home_params, "away_params": s.away_params,
            "home_strategy": s.home_strategy, "away_strategy": s.away_strategy,
            "home_motion": s.home_motion, "away_motion": s.away_motion,
            "vision_thresholds": s.vision_thresholds, "paused": s.paused,
            "clients": self.clients(),
            "controller_connected": self.controller.load(Ordering::Acquire),
        })
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.clients.load(Ordering::Relaxed)
    }
}

/// Compares without an early exit, so the time taken does not reveal a prefix of the token.
fn same_token(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Role {
    Controller,
    Spectator,
}

/// Frees the client slot (and the controller seat) when a connection ends, however it ends.
struct Slot {
    hub: Arc<Hub>,
    role: Role,
}

impl Drop for Slot {
    fn drop(&mut self) {
        self.hub.clients.fetch_sub(1, Ordering::Relaxed);
        if self.role == Role::Controller {
            self.hub.controller.store(false, Ordering::Release);
        } else {
            self.hub.spectators.fetch_sub(1, Ordering::Relaxed);
        }
    }
}

/// `GET /ws`: the live stream.
pub(crate) async fn ws_handler(
    hub: Option<Arc<Hub>>,
    Query(q): Query<Params>,
    ws: WebSocketUpgrade,
) -> Response {
    let Some(hub) = hub else {
        return error(
            StatusCode::NOT_FOUND,
            "this server replays a log; the live stream needs a match (robosoc match --serve)"
                .into(),
        );
    };
    let role = match (q.get("token"), &hub.opts.token) {
        (None, _) => Role::Spectator,
        (Some(t), _) if t.is_empty() => Role::Spectator,
        (Some(t), Some(real)) if same_token(t, real) => Role::Controller,
        _ => {
            let _turn = hub.wrong_token.lock().await;
            tokio::time::sleep(WRONG_TOKEN_PAUSE).await;
            return error(
                StatusCode::UNAUTHORIZED,
                "wrong controller token (connect without one to watch)".into(),
            );
        }
    };
    let decimation = match q.get("rate") {
        None => 1,
        Some(r) => match r.parse::<f64>() {
            Ok(r) if r > 0.0 && r.is_finite() => ((hub.frame_rate / r).round() as u32).max(1),
            _ => {
                return error(
                    StatusCode::BAD_REQUEST,
                    format!("rate: '{r}' is not a positive number of frames per second"),
                )
            }
        },
    };
    match role {
        Role::Spectator => {
            if hub.spectators.fetch_add(1, Ordering::AcqRel) >= hub.opts.max_clients {
                hub.spectators.fetch_sub(1, Ordering::AcqRel);
                return error(
                    StatusCode::SERVICE_UNAVAILABLE,
                    format!("the server is full ({} spectators)", hub.opts.max_clients),
                );
            }
        }
        Role::Controller => {
            if hub.controller.swap(true, Ordering::AcqRel) {
                return error(
                    StatusCode::CONFLICT,
                    "a controller is already connected (only one at a time)".into(),
                );
            }
        }
    }
    hub.clients.fetch_add(1, Ordering::AcqRel);
    let slot = Slot {
        hub: hub.clone(),
        role,
    };
    ws.max_message_size(hub.opts.max_message_bytes)
        .max_frame_size(hub.opts.max_message_bytes)
        .on_upgrade(move |socket| client(socket, slot, decimation))
}

fn server_bytes(body: proto::server_message::Body) -> Message {
    Message::Binary(Bytes::from(
        proto::ServerMessage { body: Some(body) }.encode_to_vec(),
    ))
}

/// The greeting a client gets on connecting: its role, the stream's rate and the panel's values.
fn hello(hub: &Hub, role: Role, decimation: u32) -> proto::Hello {
    let s = hub.state.read().map(|s| s.clone()).unwrap_or_default();
    proto::Hello {
        role: if role == Role::Controller {
            "controller"
        } else {
            "spectator"
        }
        .into(),
        frame_rate: hub.frame_rate,
        decimation,
        metadata: Some(hub.metadata.clone()),
        home_params: s.home_params,
        away_params: s.away_params,
        home_strategy: s.home_strategy,
        away_strategy: s.away_strategy,
        paused: s.paused,
        home_motion: s.home_motion,
        away_motion: s.away_motion,
        vision_thresholds: s.vision_thresholds,
    }
}

async fn client(socket: WebSocket, slot: Slot, decimation: u32) {
    let hub = slot.hub.clone();
    let role = slot.role;
    let (mut tx, mut rx) = socket.split();
    let hello = hello(&hub, role, decimation);
    let mut frames = hub.frames.subscribe();
    if tx
        .send(server_bytes(proto::server_message::Body::Hello(hello)))
        .await
        .is_err()
    {
        return;
    }
    let (answers_tx, mut answers) = tokio::sync::mpsc::channel::<proto::server_message::Body>(64);
    // Token bucket: `max_messages_per_s` per second, bursts of the same size.
    let rate = hub.opts.max_messages_per_s.max(0.1);
    let mut bucket = rate;
    let mut refilled = Instant::now();
    // A client that stops reading keeps nobody's seat: it is pinged, and one that has sent
    // nothing (not even the pong) for PONG_TIMEOUT, or whose sends stall that long, is closed.
    let mut heard = Instant::now();
    let mut ping = tokio::time::interval(PING_EVERY);
    ping.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    macro_rules! send {
        ($m:expr) => {
            match tokio::time::timeout(PONG_TIMEOUT, tx.send($m)).await {
                Ok(Ok(())) => {}
                _ => break,
            }
        };
    }
    loop {
        tokio::select! {
            _ = ping.tick() => {
                if heard.elapsed() > PONG_TIMEOUT {
                    break;
                }
                send!(Message::Ping(Vec::new().into()));
            }
            f = frames.recv() => match f {
                Ok(f) => {
                    if !f.notice && f.frame_number % decimation as u64 != 0 {
                        continue;
                    }
                    send!(Message::Binary(f.bytes));
                }
                // Fell behind: the oldest frames were dropped for this client only.
                Err(broadcast::error::RecvError::Lagged(_)) => continue,
                Err(broadcast::error::RecvError::Closed) => break,
            },
            a = answers.recv() => {
                if let Some(body) = a {
                    send!(server_bytes(body));
                }
            }
            m = rx.next() => {
                heard = Instant::now();
                let data = match m {
                    Some(Ok(Message::Binary(b))) => b,
                    Some(Ok(Message::Text(_))) => {
                        let body = reject(0, "messages are binary protobuf (robosoc.live.ClientMessage)");
                        send!(server_bytes(body));
                        continue;
                    }
                    Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                    Some(Ok(_)) => continue, // ping / pong
                };
                let now = Instant::now();
                bucket = (bucket + now.duration_since(refilled).as_secs_f64() * rate).min(rate);
                refilled = now;
                let body = if bucket < 1.0 {
                    Some(reject(0, &format!("too many messages (at most {rate} per second)")))
                } else {
                    bucket -= 1.0;
                    handle(&hub, role, &data, &answers_tx)
                };
                if let Some(body) = body {
                    send!(server_bytes(body));
                }
            }
        }
    }
    drop(slot);
}

fn reject(request_id: u64, reason: &str) -> proto::server_message::Body {
    proto::server_message::Body::Reject(proto::Reject {
        request_id,
        reason: reason.into(),
    })
}

/// Decodes and checks a controller's message: its request id and command, or (request id,
/// reason) for a refusal. Never panics, whatever the bytes (fuzzed: `fuzz/`).
pub fn parse_client(data: &[u8]) -> Result<(u64, Command), Refusal> {
    let msg = proto::ClientMessage::decode(data)
        .map_err(|e| Refusal::new(0, format!("malformed message: {e}")))?;
    let id = msg.request_id;
    let command = msg
        .command
        .ok_or(Refusal::new(id, "the message has no command"))?;
    let text_ok = |s: &str, what: &str| {
        if s.len() > 4096 {
            Err(Refusal::new(
                id,
                format!("{what} is too long ({} bytes, at most 4096)", s.len()),
            ))
        } else {
            Ok(())
        }
    };
    match &command {
        Command::SetParam(p) => {
            text_ok(&p.name, "the parameter name")?;
            text_ok(&p.value, "the value")?;
            if p.name.is_empty() {
                return Err(Refusal::new(id, "the parameter name is empty"));
            }
        }
        Command::SetStrategy(s) => text_ok(&s.name, "the strategy name")?,
        Command::PlaceBall(b) => {
            if ![b.x, b.y, b.vx, b.vy].iter().all(|v| v.is_finite()) {
                return Err(Refusal::new(
                    id,
                    "ball position and speed must be finite numbers",
                ));
            }
        }
        Command::Pause(_) | Command::Resume(_) => {}
    }
    Ok((id, command))
}

/// Checks one client message; forwards a controller's command to the match loop, whose answer
/// arrives later on `answers`. Returns an immediate answer when there is one.
fn handle(
    hub: &Arc<Hub>,
    role: Role,
    data: &[u8],
    answers: &tokio::sync::mpsc::Sender<proto::server_message::Body>,
) -> Option<proto::server_message::Body> {
    if role == Role::Spectator {
        let id = proto::ClientMessage::decode(data).map_or(0, |m| m.request_id);
        return Some(reject(
            id,
            "spectators may only watch (connect with the controller token to change anything)",
        ));
    }
    let (id, command) = match parse_client(data) {
        Ok(x) => x,
        Err(r) => return Some(reject(r.request_id, &r.reason)),
    };
    let (reply, wait) = oneshot::channel();
    let req = ControlRequest {
        request_id: id,
        command,
        reply,
    };
    let sent = hub
        .control
        .lock()
        .map(|c| c.send(req).is_ok())
        .unwrap_or(false);
    if !sent {
        return Some(reject(id, "the match is over; nothing can be changed"));
    }
    let answers = answers.clone();
    tokio::spawn(async move {
        let body = match tokio::time::timeout(Duration::from_secs(5), wait).await {
            Ok(Ok(Ok((frame, duplicate)))) => proto::server_message::Body::Ack(proto::Ack {
                request_id: id,
                frame,
                duplicate,
            }),
            Ok(Ok(Err(r))) => reject(id, &r.reason),
            _ => reject(id, "the match did not answer (over, or stopped)"),
        };
        let _ = answers.send(body).await;
    });
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A client that connects before the match loop's first frame (a slow machine, a quick
    /// controller) is greeted with the match's panel, not an empty one: CI once saw camera
    /// vision's colour classes missing from the hello this way.
    #[test]
    fn a_client_greeted_before_the_first_frame_sees_the_panel() {
        let state = ControlState {
            home_strategy: "stbc".into(),
            vision_thresholds: "[ball]\nmin = [1, 2, 3]\nmax = [4, 5, 6]\n".into(),
            ..Default::default()
        };
        let (hub, _port) = hub(log::Metadata::default(), state, LiveOptions::default());
        let h = hello(&hub, Role::Controller, 1);
        assert_eq!(h.role, "controller");
        assert_eq!(h.home_strategy, "stbc");
        assert!(h.vision_thresholds.contains("[ball]"));
        assert_eq!(h.frame_rate, 60.0);
    }
}
