//! `robosoc watch ws://HOST:PORT`: the thesis's remote station in a terminal (spec `system.md`
//! §2.8). It prints the live score, events, changes and each robot's state, keeps its own copy
//! of the stream as a match log (`--record`), reconnects after a broken link, and, with the
//! controller token, sends parameter changes (`--set`) exactly once.

use crate::failure::Failure;
use clap::Args;
use futures_util::{SinkExt, StreamExt};
use prost::Message as _;
use robosoc_log::{proto, LogWriter};
use robosoc_web::live::log_frame;
use robosoc_web::live::proto::{
    client_message::Command, server_message::Body, ClientMessage, ServerMessage, SetParam,
};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

/// `robosoc watch`
#[derive(Args)]
pub struct WatchArgs {
    /// The server's live stream, e.g. ws://127.0.0.1:8080 (the /ws path is added).
    url: String,
    /// The controller token (only needed with --set).
    #[arg(long)]
    token: Option<String>,
    /// Frames per second to receive (the server decimates).
    #[arg(long)]
    rate: Option<f64>,
    /// Keep the received frames as a match log (MCAP) that `robosoc stats` reads.
    #[arg(long, value_name = "LOG")]
    record: Option<PathBuf>,
    /// Change a parameter once: TEAM:NAME=VALUE, e.g. home:roles.attack_line_pct=75 (needs
    /// --token). Repeatable.
    #[arg(long, value_name = "TEAM:NAME=VALUE")]
    set: Vec<String>,
    /// Stop after this many seconds (default: when the match is over).
    #[arg(long)]
    seconds: Option<f64>,
    /// Print nothing per second, only the summary (for scripts).
    #[arg(long)]
    quiet: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// What a watch saw.
#[derive(Debug, serde::Serialize)]
pub struct WatchSummary {
    /// Frames received.
    pub frames: u64,
    /// First and last frame numbers.
    pub first: Option<u64>,
    /// Last frame number.
    pub last: Option<u64>,
    /// Bytes received.
    pub bytes: u64,
    /// Times the connection was made (1 + reconnections).
    pub connections: u32,
    /// Changes acknowledged (request id, frame).
    pub acked: Vec<(u64, u64)>,
    /// Changes refused, with the reason.
    pub refused: Vec<(u64, String)>,
    /// Final score.
    pub score: (u32, u32),
}

fn parse_set(s: &str) -> Result<SetParam, String> {
    let bad = || format!("--set: expected TEAM:NAME=VALUE, got '{s}'");
    let (team, rest) = s.split_once(':').ok_or_else(bad)?;
    let (name, value) = rest.split_once('=').ok_or_else(bad)?;
    let team = match team {
        "home" => proto::Team::Home,
        "away" => proto::Team::Away,
        _ => return Err(format!("--set: team '{team}' is not home or away")),
    };
    Ok(SetParam {
        team: team as i32,
        name: name.into(),
        value: value.into(),
    })
}

fn request_base() -> u64 {
    let mut b = [0u8; 8];
    let _ = std::fs::File::open("/dev/urandom")
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut b));
    // 40 random bits, room below for the changes of this run.
    (u64::from_le_bytes(b) >> 24) << 16
}

/// Runs `robosoc watch`.
pub fn run(a: WatchArgs) -> Result<(), Failure> {
    let sets = a
        .set
        .iter()
        .map(|s| parse_set(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::usage)?;
    if !sets.is_empty() && a.token.is_none() {
        return Err(Failure::usage("--set needs the controller's --token"));
    }
    let base = a.url.trim_end_matches('/');
    if !(base.starts_with("ws://") || base.starts_with("wss://")) {
        return Err(Failure::usage(format!(
            "'{}' is not a ws:// address",
            a.url
        )));
    }
    let mut q = Vec::new();
    if let Some(t) = &a.token {
        q.push(format!("token={t}"));
    }
    if let Some(r) = a.rate {
        q.push(format!("rate={r}"));
    }
    let url = format!(
        "{}{}?{}",
        base,
        if base.ends_with("/ws") { "" } else { "/ws" },
        q.join("&")
    );
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| Failure::runtime(e.to_string()))?;
    let summary = rt.block_on(watch(&a, &url, sets))?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&summary).map_err(|e| Failure::runtime(e.to_string()))?
        );
    } else {
        println!(
            "{} frames ({}..{}), {} bytes, {} connection(s), final score {}-{}",
            summary.frames,
            summary.first.map_or("-".into(), |f| f.to_string()),
            summary.last.map_or("-".into(), |f| f.to_string()),
            summary.bytes,
            summary.connections,
            summary.score.0,
            summary.score.1
        );
    }
    Ok(())
}

async fn watch(a: &WatchArgs, url: &str, sets: Vec<SetParam>) -> Result<WatchSummary, Failure> {
    let deadline = a
        .seconds
        .map(|s| Instant::now() + Duration::from_secs_f64(s));
    let base = request_base();
    // Changes still to be acknowledged: (request id, change); resent after a reconnection with
    // the same id, so the server applies each once.
    let mut pending: Vec<(u64, SetParam)> = sets
        .into_iter()
        .enumerate()
        .map(|(k, s)| (base + k as u64, s))
        .collect();
    let mut s = WatchSummary {
        frames: 0,
        first: None,
        last: None,
        bytes: 0,
        connections: 0,
        acked: Vec::new(),
        refused: Vec::new(),
        score: (0, 0),
    };
    let mut writer: Option<LogWriter> = None;
    let mut last_print = Instant::now();
    let mut over = false;
    let mut backoff = Duration::from_millis(200);
    while !over {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let ws = match tokio_tungstenite::connect_async(url).await {
            Ok((ws, _)) => ws,
            Err(e) => {
                if s.connections == 0 {
                    return Err(Failure::runtime(format!("cannot connect to {url}: {e}")));
                }
                // A broken link: try again, a little later each time.
                tokio::time::sleep(backoff).await;
                backoff = (backoff * 2).min(Duration::from_secs(5));
                continue;
            }
        };
        backoff = Duration::from_millis(200);
        s.connections += 1;
        let (mut tx, mut rx) = ws.split();
        loop {
            let left = deadline.map(|d| d.saturating_duration_since(Instant::now()));
            if left == Some(Duration::ZERO) {
                over = true;
                break;
            }
            let next = tokio::time::timeout(left.unwrap_or(Duration::from_secs(3600)), rx.next());
            let msg = match next.await {
                Err(_) => {
                    over = true;
                    break;
                }
                Ok(None) | Ok(Some(Err(_))) => break, // link lost: reconnect
                Ok(Some(Ok(Message::Binary(b)))) => b,
                Ok(Some(Ok(Message::Close(_)))) => break,
                Ok(Some(Ok(_))) => continue,
            };
            s.bytes += msg.len() as u64;
            let Ok(m) = ServerMessage::decode(&msg[..]) else {
                continue;
            };
            match m.body {
                Some(Body::Hello(h)) => {
                    if !a.quiet {
                        eprintln!(
                            "connected as {} ({} Hz, every {} frame(s)){}",
                            h.role,
                            h.frame_rate,
                            h.decimation,
                            if h.paused { ", match paused" } else { "" }
                        );
                    }
                    if !pending.is_empty() && h.role != "controller" {
                        return Err(Failure::runtime("the server did not accept the token: connected as a spectator, so --set cannot be sent"));
                    }
                    if let (Some(path), None) = (&a.record, &writer) {
                        let meta = h.metadata.clone().unwrap_or_default();
                        writer = Some(
                            LogWriter::create(path, &meta)
                                .map_err(|e| Failure::runtime(e.to_string()))?,
                        );
                    }
                    for (id, p) in &pending {
                        let c = ClientMessage {
                            request_id: *id,
                            command: Some(Command::SetParam(p.clone())),
                        };
                        if tx
                            .send(Message::Binary(c.encode_to_vec().into()))
                            .await
                            .is_err()
                        {
                            break;
                        }
                    }
                }
                Some(Body::Frame(f)) => {
                    if f.changes.iter().any(|c| c.kind == "match_over") {
                        over = true;
                        break;
                    }
                    for c in &f.changes {
                        if c.kind != "match_over" && !a.quiet {
                            println!("frame {}: {} {} {}", c.frame, c.kind, c.name, c.value);
                        }
                    }
                    if f.notice {
                        continue;
                    }
                    if s.last.is_some_and(|l| f.frame_number <= l) {
                        continue; // already recorded before a reconnection
                    }
                    s.frames += 1;
                    s.first.get_or_insert(f.frame_number);
                    s.last = Some(f.frame_number);
                    s.score = (f.score_home, f.score_away);
                    for e in &f.events {
                        if !a.quiet {
                            println!("{}", e.description);
                        }
                    }
                    if let Some(w) = writer.as_mut() {
                        w.write_frame(&log_frame(&f))
                            .map_err(|e| Failure::runtime(e.to_string()))?;
                    }
                    if !a.quiet && last_print.elapsed() >= Duration::from_secs(1) {
                        last_print = Instant::now();
                        let t = f.time;
                        let states: Vec<String> = f
                            .robots
                            .iter()
                            .map(|r| {
                                format!(
                                    "{}{} {}",
                                    if r.team == proto::Team::Away as i32 {
                                        "A"
                                    } else {
                                        "H"
                                    },
                                    r.id,
                                    r.state_path
                                        .rsplit('/')
                                        .take(2)
                                        .collect::<Vec<_>>()
                                        .into_iter()
                                        .rev()
                                        .collect::<Vec<_>>()
                                        .join("/")
                                )
                            })
                            .collect();
                        println!(
                            "{} frame {:>6}  {}-{}  {}",
                            robosoc_sim::clock(t),
                            f.frame_number,
                            f.score_home,
                            f.score_away,
                            states.join("  ")
                        );
                    }
                }
                Some(Body::Ack(k)) => {
                    pending.retain(|p| p.0 != k.request_id);
                    s.acked.push((k.request_id, k.frame));
                    if !a.quiet {
                        eprintln!(
                            "change {} applied from frame {}{}",
                            k.request_id,
                            k.frame,
                            if k.duplicate { " (resend)" } else { "" }
                        );
                    }
                }
                Some(Body::Reject(r)) => {
                    pending.retain(|p| p.0 != r.request_id);
                    eprintln!("refused: {}", r.reason);
                    s.refused.push((r.request_id, r.reason));
                }
                None => {}
            }
        }
    }
    if let Some(w) = writer {
        w.finish().map_err(|e| Failure::runtime(e.to_string()))?;
    }
    Ok(s)
}
