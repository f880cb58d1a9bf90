//! `robosoc bench live` and `robosoc bench wan`: the networked mode under load and over a bad
//! link (spec `system.md` §2.8). A served match runs as a child process (`robosoc match
//! --serve 127.0.0.1:0`), so its CPU time and its loop's punctuality are measured apart from
//! the clients, which run here on tokio. Everything talks to 127.0.0.1 only and is bounded in
//! time and connections.

use futures_util::{SinkExt, StreamExt};
use prost::Message as _;
use robosoc_log::proto as log;
use robosoc_web::live::proto::{
    client_message::Command, server_message::Body, ClientMessage, ServerMessage, SetParam,
};
use robosoc_web::live::unix_us;
use robosoc_web::netem::{Conditions, Proxy};
use serde::Serialize;

use crate::{Error, Result};
use std::io::{BufRead, BufReader, Read};
use std::net::SocketAddr;
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

/// The load of `robosoc bench live`.
#[derive(Debug, Clone)]
pub struct LiveBenchOptions {
    /// Spectators connected at once (at most 1000).
    pub spectators: usize,
    /// Seconds to measure (at most 600).
    pub seconds: f64,
    /// Frames per second each spectator asks for (default: all 60).
    pub rate: Option<f64>,
}

/// The link of `robosoc bench wan`.
#[derive(Debug, Clone)]
pub struct WanBenchOptions {
    /// One-way delay of the link (ms).
    pub delay_ms: f64,
    /// Share of packets lost (%), each costing a 200 ms retransmission.
    pub loss: f64,
    /// Seconds to run (at most 600).
    pub seconds: f64,
}

/// What `bench live` measured.
#[derive(Debug, Serialize)]
pub struct LiveReport {
    /// Spectators asked for and connected.
    pub spectators: usize,
    /// Connected.
    pub connected: usize,
    /// Seconds measured.
    pub seconds: f64,
    /// Frames each spectator should have received.
    pub frames_expected: u64,
    /// Mean frames received per spectator.
    pub frames_mean: f64,
    /// Fewest frames any spectator received.
    pub frames_min: u64,
    /// Delivery latency, server send to client receive (ms).
    pub latency_p50_ms: f64,
    /// 99th percentile.
    pub latency_p99_ms: f64,
    /// Maximum.
    pub latency_max_ms: f64,
    /// Payload received per spectator (bytes per second).
    pub bytes_per_s_per_spectator: f64,
    /// Server CPU over the window (% of one core).
    pub server_cpu_pct: f64,
    /// Match-loop frames over the 16.67 ms budget, and frames that started late.
    pub loop_over_budget: u64,
    /// Frames that started more than one period after their tick.
    pub loop_late_frames: u64,
    /// Latest start (ms after the tick).
    pub loop_max_late_ms: f64,
}

pub(crate) struct Served {
    pub(crate) child: Child,
    pub(crate) addr: SocketAddr,
    pub(crate) token: String,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub(crate) fn spawn_match(seconds: f64, extra: &[&str]) -> Result<Served, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let token = "bench-token-0001".to_string();
    let mut child = Process::new(exe)
        .args([
            "match",
            "--duration",
            &format!("{seconds}"),
            "--serve",
            "127.0.0.1:0",
            "--token",
            &token,
            "--json",
        ])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start the match: {e}"))?;
    let stderr = child.stderr.take().ok_or("no stderr")?;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let t0 = Instant::now();
    let addr = loop {
        let line = rx
            .recv_timeout(Duration::from_secs(30).saturating_sub(t0.elapsed()))
            .map_err(|_| "the match did not start serving".to_string())?;
        if let Some(rest) = line.strip_prefix("serving http://") {
            break rest
                .split('/')
                .next()
                .unwrap_or("")
                .parse::<SocketAddr>()
                .map_err(|e| format!("server address: {e}"))?;
        }
    };
    // Keep reading stderr so the child never blocks on a full pipe; the loop's lateness line
    // is wanted later.
    std::thread::spawn(move || {
        for line in rx.iter() {
            if line.starts_with("live loop:") {
                let _ = std::fs::write(late_file(), line);
            }
        }
    });
    Ok(Served { child, addr, token })
}

fn late_file() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("robosoc-bench-late-{}", std::process::id()))
}

/// utime + stime of a process (clock ticks).
pub(crate) fn cpu_ticks(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split(' ').collect();
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}

fn ticks_per_s() -> f64 {
    100.0 // Linux USER_HZ
}

/// One spectator: frames, bytes, latencies (µs) until `until`.
async fn spectator(url: String, start: Instant, until: Instant) -> Option<(u64, u64, Vec<u32>)> {
    let (ws, _) = tokio_tungstenite::connect_async(url).await.ok()?;
    let (_, mut rx) = ws.split();
    let (mut frames, mut bytes, mut lat) = (0u64, 0u64, Vec::with_capacity(4096));
    while let Ok(Some(Ok(m))) =
        tokio::time::timeout(until.saturating_duration_since(Instant::now()), rx.next()).await
    {
        if let Message::Binary(b) = m {
            if Instant::now() < start {
                continue;
            }
            bytes += b.len() as u64;
            if let Ok(ServerMessage {
                body: Some(Body::Frame(f)),
            }) = ServerMessage::decode(&b[..])
            {
                if !f.notice {
                    frames += 1;
                    lat.push(
                        unix_us()
                            .saturating_sub(f.sent_unix_us)
                            .min(u32::MAX as u64) as u32,
                    );
                }
            }
        }
    }
    Some((frames, bytes, lat))
}

pub(crate) fn percentile(sorted: &[u32], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i] as f64 / 1000.0
}

pub(crate) fn loop_figures(served: &mut Served) -> (u64, u64, f64) {
    // The match prints its JSON summary (stdout) and its lateness line (stderr) at full time.
    let mut out = String::new();
    if let Some(mut so) = served.child.stdout.take() {
        let mut buf = [0u8; 1 << 16];
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(30) {
            match so.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    out.push_str(&String::from_utf8_lossy(&buf[..n]));
                    if out.contains('\n') {
                        break;
                    }
                }
            }
        }
    }
    let over = serde_json::from_str::<serde_json::Value>(out.lines().next().unwrap_or(""))
        .ok()
        .and_then(|v| v["timing"]["over_budget"].as_u64())
        .unwrap_or(0);
    std::thread::sleep(Duration::from_millis(200));
    let late = std::fs::read_to_string(late_file()).unwrap_or_default();
    std::fs::remove_file(late_file()).ok();
    // "live loop: N frames started late (max X ms)"
    let n = late
        .split_whitespace()
        .nth(2)
        .and_then(|x| x.parse().ok())
        .unwrap_or(0);
    let max = late
        .split("max ")
        .nth(1)
        .and_then(|x| x.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or(0.0);
    (over, n, max)
}

/// Runs `robosoc bench live`.
pub fn run_live(a: LiveBenchOptions) -> Result<LiveReport> {
    if a.spectators == 0 || a.spectators > 1000 {
        return Err(Error::Invalid("--spectators must be 1..=1000".into()));
    }
    if !(a.seconds > 0.0 && a.seconds <= 600.0) {
        return Err(Error::Invalid("--seconds must be in (0, 600]".into()));
    }
    let mut served = spawn_match(a.seconds + 4.0, &[]).map_err(Error::Failed)?;
    // The spectators stand in for remote machines: on this one they must not take the
    // server's processor, so they run below its priority (the server's threads are at +10).
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority only reads its integer arguments (0 = this process).
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, 19);
    }
    let url = match a.rate {
        Some(r) => format!("ws://{}/ws?rate={r}", served.addr),
        None => format!("ws://{}/ws", served.addr),
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| Error::Failed(e.to_string()))?;
    let pid = served.child.id();
    let results = rt.block_on(async {
        // Connect everyone first, then measure a common window.
        let start = Instant::now() + Duration::from_millis(1500);
        let until = start + Duration::from_secs_f64(a.seconds);
        let tasks: Vec<_> = (0..a.spectators)
            .map(|_| tokio::spawn(spectator(url.clone(), start, until)))
            .collect();
        tokio::time::sleep_until(start.into()).await;
        let c0 = cpu_ticks(pid);
        let mut out = Vec::new();
        for t in tasks {
            out.push(t.await.ok().flatten());
        }
        let c1 = cpu_ticks(pid);
        (out, c0, c1)
    });
    let (clients, c0, c1) = results;
    let connected: Vec<_> = clients.into_iter().flatten().collect();
    let mut lat: Vec<u32> = connected.iter().flat_map(|c| c.2.iter().copied()).collect();
    lat.sort_unstable();
    let rate = a.rate.map_or(60.0, |r| 60.0 / (60.0 / r).round().max(1.0));
    let (over, late, max_late) = loop_figures(&mut served);
    let r = LiveReport {
        spectators: a.spectators,
        connected: connected.len(),
        seconds: a.seconds,
        frames_expected: (a.seconds * rate).round() as u64,
        frames_mean: connected.iter().map(|c| c.0 as f64).sum::<f64>()
            / connected.len().max(1) as f64,
        frames_min: connected.iter().map(|c| c.0).min().unwrap_or(0),
        latency_p50_ms: percentile(&lat, 0.5),
        latency_p99_ms: percentile(&lat, 0.99),
        latency_max_ms: lat.last().map_or(f64::NAN, |&x| x as f64 / 1000.0),
        bytes_per_s_per_spectator: connected.iter().map(|c| c.1 as f64).sum::<f64>()
            / connected.len().max(1) as f64
            / a.seconds,
        server_cpu_pct: match (c0, c1) {
            (Some(x), Some(y)) => 100.0 * (y - x) as f64 / ticks_per_s() / a.seconds,
            _ => f64::NAN,
        },
        loop_over_budget: over,
        loop_late_frames: late,
        loop_max_late_ms: max_late,
    };
    Ok(r)
}

/// What `bench wan` measured.
#[derive(Debug, Serialize)]
pub struct WanReport {
    /// One-way delay (ms).
    pub delay_ms: f64,
    /// Loss (%).
    pub loss_pct: f64,
    /// Chunks the link delayed as lost.
    pub chunks_lost: u64,
    /// Chunks forwarded.
    pub chunks: u64,
    /// Frames the spectator received, of those sent.
    pub spectator_frames: u64,
    /// Frames sent while it was connected.
    pub frames_expected: u64,
    /// Latency of the spectator's frames (ms): p50, p99.
    pub latency_p50_ms: f64,
    /// 99th percentile.
    pub latency_p99_ms: f64,
    /// Reconnections after the link was cut.
    pub reconnections: u32,
    /// Changes sent (with resends after the cut), acknowledged, and applied in the log.
    pub changes_sent: u32,
    /// Acknowledged.
    pub changes_acked: u32,
    /// Times each change appears in the server's log (must be 1).
    pub changes_in_log: Vec<usize>,
}

/// Runs `robosoc bench wan`.
pub fn run_wan(a: WanBenchOptions) -> Result<WanReport> {
    if !(a.seconds >= 5.0 && a.seconds <= 600.0) {
        return Err(Error::Invalid("--seconds must be in [5, 600]".into()));
    }
    if !(0.0..=50.0).contains(&a.loss) || !(0.0..=5000.0).contains(&a.delay_ms) {
        return Err(Error::Invalid(
            "--loss must be 0..=50 % and --delay-ms 0..=5000".into(),
        ));
    }
    let dir = std::env::temp_dir().join(format!("robosoc-wan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| Error::Failed(e.to_string()))?;
    let log_path = dir.join("server.mcap");
    let mut served = spawn_match(
        a.seconds + 2.0,
        &[
            "--home",
            "stbc",
            "--log",
            log_path.to_str().unwrap_or("server.mcap"),
        ],
    )
    .map_err(Error::Failed)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| Error::Failed(e.to_string()))?;
    let cond = Conditions {
        delay: Duration::from_secs_f64(a.delay_ms / 1000.0),
        loss: a.loss / 100.0,
        retransmit: Duration::from_millis(200),
        seed: 7,
    };
    let addr = served.addr;
    let token = served.token.clone();
    let r = rt.block_on(async move {
        let proxy = Proxy::start(addr, cond).await.map_err(|e| e.to_string())?;
        let until = Instant::now() + Duration::from_secs_f64(a.seconds);
        let spec_url = format!("ws://{}/ws", proxy.addr);
        let spec = tokio::spawn(async move {
            // A spectator that reconnects whenever the link drops.
            let (mut frames, mut lat, mut conns, mut last) = (0u64, Vec::new(), 0u32, 0u64);
            while Instant::now() < until {
                let Ok((ws, _)) = tokio_tungstenite::connect_async(spec_url.clone()).await else {
                    tokio::time::sleep(Duration::from_millis(200)).await;
                    continue;
                };
                conns += 1;
                let (_, mut rx) = ws.split();
                while let Ok(Some(Ok(m))) =
                    tokio::time::timeout(until.saturating_duration_since(Instant::now()), rx.next())
                        .await
                {
                    if let Message::Binary(b) = m {
                        if let Ok(ServerMessage {
                            body: Some(Body::Frame(f)),
                        }) = ServerMessage::decode(&b[..])
                        {
                            if !f.notice && f.frame_number > last {
                                frames += 1;
                                last = f.frame_number;
                                lat.push(unix_us().saturating_sub(f.sent_unix_us) as u32);
                            }
                        }
                    }
                }
            }
            (frames, lat, conns)
        });
        // The controller: three changes at a quarter, half and three quarters of the run. Just
        // after the second is sent the link is cut, so its acknowledgement is lost on the way
        // back: the controller reconnects and resends it with the same request id.
        let ctl_url = format!("ws://{}/ws?token={token}", proxy.addr);
        let t_start = Instant::now();
        let changes: Vec<(u64, String)> = (0..3u64)
            .map(|k| (7_000_000 + k, format!("{}", 50 + 10 * k)))
            .collect();
        let mut acked = std::collections::HashSet::new();
        let mut sent = 0u32;
        let mut link: Option<(_, _)> = None;
        for (k, (id, value)) in changes.iter().enumerate() {
            let at = t_start + Duration::from_secs_f64(a.seconds * (k as f64 + 1.0) / 4.0);
            tokio::time::sleep_until(at.into()).await;
            while !acked.contains(id) && Instant::now() < until {
                if link.is_none() {
                    match tokio_tungstenite::connect_async(ctl_url.clone()).await {
                        Ok((ws, _)) => link = Some(ws.split()),
                        Err(_) => {
                            tokio::time::sleep(Duration::from_millis(200)).await;
                            continue;
                        }
                    }
                }
                let Some((tx, rx)) = link.as_mut() else {
                    continue;
                };
                let m = ClientMessage {
                    request_id: *id,
                    command: Some(Command::SetParam(SetParam {
                        team: log::Team::Home as i32,
                        name: "roles.attack_line_pct".into(),
                        value: value.clone(),
                    })),
                };
                sent += 1;
                if tx
                    .send(Message::Binary(m.encode_to_vec().into()))
                    .await
                    .is_err()
                {
                    link = None;
                    continue;
                }
                if k == 1 && sent == 2 {
                    // The request reaches the server after one delay; cut before its answer
                    // gets back.
                    tokio::time::sleep(cond.delay + Duration::from_millis(20)).await;
                    proxy.cut();
                }
                let wait = Instant::now() + Duration::from_millis(2000);
                loop {
                    match tokio::time::timeout(
                        wait.saturating_duration_since(Instant::now()),
                        rx.next(),
                    )
                    .await
                    {
                        Ok(Some(Ok(Message::Binary(b)))) => {
                            if let Ok(ServerMessage {
                                body: Some(Body::Ack(ack)),
                            }) = ServerMessage::decode(&b[..])
                            {
                                acked.insert(ack.request_id);
                                if ack.request_id == *id {
                                    break;
                                }
                            }
                        }
                        Ok(Some(Ok(_))) => {}
                        Ok(None) | Ok(Some(Err(_))) => {
                            link = None;
                            break;
                        }
                        Err(_) => break,
                    }
                }
            }
        }
        let (frames, mut lat, conns) = spec.await.map_err(|e| e.to_string())?;
        lat.sort_unstable();
        let stats = proxy.stats.clone();
        Ok::<_, String>((frames, lat, conns, sent, acked.len() as u32, changes, stats))
    });
    let (frames, lat, conns, sent, acked, changes, stats) = r.map_err(Error::Failed)?;
    // Let the match finish and read its log.
    let _ = loop_figures(&mut served);
    let t0 = Instant::now();
    let contents = loop {
        match robosoc_log::read_log(&log_path) {
            Ok(c) if c.recovery.complete => break c,
            _ if t0.elapsed() > Duration::from_secs(20) => {
                return Err(Error::Failed(
                    "the served match's log did not complete".into(),
                ))
            }
            _ => std::thread::sleep(Duration::from_millis(200)),
        }
    };
    let in_log: Vec<usize> = changes
        .iter()
        .map(|(id, _)| {
            contents
                .frames
                .iter()
                .flat_map(|f| f.changes.iter())
                .filter(|c| c.request_id == *id)
                .count()
        })
        .collect();
    drop(served);
    std::fs::remove_dir_all(&dir).ok();
    let r = WanReport {
        delay_ms: a.delay_ms,
        loss_pct: a.loss,
        chunks_lost: stats.lost.load(std::sync::atomic::Ordering::Relaxed),
        chunks: stats.chunks.load(std::sync::atomic::Ordering::Relaxed),
        spectator_frames: frames,
        frames_expected: (a.seconds * 60.0) as u64,
        latency_p50_ms: percentile(&lat, 0.5),
        latency_p99_ms: percentile(&lat, 0.99),
        reconnections: conns.saturating_sub(1),
        changes_sent: sent,
        changes_acked: acked,
        changes_in_log: in_log,
    };
    Ok(r)
}
