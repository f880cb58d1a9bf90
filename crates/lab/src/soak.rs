//! `robosoc bench soak`: the whole networked product running for a long time (issue 19, spec
//! `system.md` §2.8). A served real-time match with its log (`robosoc match --serve --log`),
//! spectators on the live stream, a controller changing a parameter every few seconds, and
//! the league side beside it: our simulator speaking FIRASim's protocol (`sim serve --fira`)
//! with our FIRASim client playing it (`play --fira --log`). Reported: resident memory of each
//! process over time, the match loop's late frames, frames the spectators missed, the
//! controller's changes acknowledged and logged, and both logs' integrity at the end.

use futures_util::{SinkExt, StreamExt};
use prost::Message as _;
use robosoc_log::proto as log;
use robosoc_web::live::proto::{
    client_message::Command, server_message::Body, ClientMessage, ServerMessage, SetParam,
};
use serde::Serialize;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

use crate::live_bench::{loop_figures, spawn_match};
use crate::{Error, Result};

/// What `robosoc bench soak` runs.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    /// Minutes to run (at most 24 h).
    pub minutes: f64,
    /// Spectators on the live stream.
    pub spectators: usize,
    /// Seconds between the controller's parameter changes.
    pub change_every_s: f64,
    /// Seconds between memory samples.
    pub sample_every_s: f64,
    /// Where the logs go (kept); a temporary folder, removed at the end, when absent.
    pub dir: Option<PathBuf>,
}

/// One memory sample: minutes since the start and resident set (MiB) of each process.
#[derive(Debug, Clone, Serialize)]
pub struct RssSample {
    /// Minutes since the match started.
    pub minute: f64,
    /// The served match (`match --serve --log`).
    pub match_mib: f64,
    /// The FIRASim-protocol simulator (`sim serve --fira`).
    pub fira_sim_mib: f64,
    /// The FIRASim client (`play --fira --log`).
    pub fira_client_mib: f64,
}

/// A log's state at the end.
#[derive(Debug, Clone, Serialize)]
pub struct LogCheck {
    /// The file.
    pub path: String,
    /// The reader's verdict (`complete` for an intact file).
    pub integrity: String,
    /// Frames read.
    pub frames: u64,
    /// Breaks in the frame numbering.
    pub frame_gaps: u64,
}

/// What `robosoc bench soak` measured.
#[derive(Debug, Serialize)]
pub struct SoakReport {
    /// Minutes run.
    pub minutes: f64,
    /// Memory samples.
    pub rss: Vec<RssSample>,
    /// Minutes left out of the growth figure as warm-up (5, or a quarter of a short run).
    pub warmup_minutes: f64,
    /// Growth of the match's resident memory from the end of warm-up to the end (%).
    pub match_rss_growth_pct: f64,
    /// Growth of the FIRASim client's resident memory over the same span (%).
    pub fira_client_rss_growth_pct: f64,
    /// Growth of the FIRASim-protocol simulator's resident memory (%).
    pub fira_sim_rss_growth_pct: f64,
    /// Match-loop frames that started more than one period late.
    pub late_frames: u64,
    /// Latest start (ms after its tick).
    pub max_late_ms: f64,
    /// Frames over the 16.67 ms budget.
    pub over_budget: u64,
    /// Spectators connected.
    pub spectators: usize,
    /// Frames each spectator should have seen (60 a second while connected).
    pub frames_expected: u64,
    /// Fewest frames a spectator received.
    pub spectator_frames_min: u64,
    /// Frames the spectators missed, summed (breaks in the numbers they received).
    pub spectator_frames_missed: u64,
    /// Times a spectator lost its connection.
    pub spectator_disconnects: u64,
    /// Parameter changes the controller sent.
    pub changes_sent: u64,
    /// Acknowledged by the server.
    pub changes_acked: u64,
    /// Found in the match log.
    pub changes_logged: u64,
    /// The served match's log.
    pub match_log: LogCheck,
    /// The FIRASim client's log.
    pub fira_log: LogCheck,
    /// The FIRASim client's summary (`play --json`).
    pub fira_client: serde_json::Value,
}

struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Resident set of a process (MiB), from /proc.
fn rss_mib(pid: u32) -> f64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmRSS:"))?.to_string();
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

fn free_udp_port() -> Result<u16> {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .map(|a| a.port())
        .map_err(|e| Error::Failed(format!("no free port: {e}")))
}

fn spawn(args: &[String]) -> Result<Kill> {
    let exe = std::env::current_exe().map_err(|e| Error::Failed(e.to_string()))?;
    let child = Process::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| Error::Failed(format!("cannot start {}: {e}", args.join(" "))))?;
    Ok(Kill(child))
}

/// Growth (%) of a series from the first sample at or after `from` (minutes) to the last.
fn growth(samples: &[RssSample], from: f64, pick: fn(&RssSample) -> f64) -> f64 {
    let Some(first) = samples.iter().find(|s| s.minute >= from) else {
        return f64::NAN;
    };
    let last = samples.last().map_or(f64::NAN, pick);
    100.0 * (last - pick(first)) / pick(first)
}

fn check_log(path: &Path) -> LogCheck {
    match robosoc_log::read_log(path) {
        Ok(c) => LogCheck {
            path: path.display().to_string(),
            integrity: c.recovery.describe(),
            frames: c.frames.len() as u64,
            frame_gaps: c
                .frames
                .windows(2)
                .filter(|w| w[1].frame_number != w[0].frame_number + 1)
                .count() as u64,
        },
        Err(e) => LogCheck {
            path: path.display().to_string(),
            integrity: format!("unreadable: {e}"),
            frames: 0,
            frame_gaps: 0,
        },
    }
}

/// A spectator for the whole run: frames received, frames missed, disconnections.
async fn spectator(url: String, until: Instant, stop: Arc<AtomicBool>) -> (u64, u64, u64) {
    let (mut frames, mut missed, mut drops) = (0u64, 0u64, 0u64);
    let mut last: Option<u64> = None;
    while Instant::now() < until && !stop.load(Ordering::Relaxed) {
        let Ok((ws, _)) = tokio_tungstenite::connect_async(url.clone()).await else {
            tokio::time::sleep(Duration::from_millis(500)).await;
            continue;
        };
        let (_, mut rx) = ws.split();
        loop {
            let left = until.saturating_duration_since(Instant::now());
            match tokio::time::timeout(left, rx.next()).await {
                Ok(Some(Ok(Message::Binary(b)))) => {
                    if let Ok(ServerMessage {
                        body: Some(Body::Frame(f)),
                    }) = ServerMessage::decode(&b[..])
                    {
                        if f.notice {
                            continue;
                        }
                        if let Some(l) = last {
                            missed += f.frame_number.saturating_sub(l + 1);
                        }
                        last = Some(f.frame_number);
                        frames += 1;
                    }
                }
                Ok(Some(Ok(_))) => {}
                Ok(Some(Err(_))) | Ok(None) => {
                    if Instant::now() < until && !stop.load(Ordering::Relaxed) {
                        drops += 1;
                    }
                    break;
                }
                Err(_) => return (frames, missed, drops),
            }
        }
    }
    (frames, missed, drops)
}

/// The controller: one change every `every`, alternating two values, until `until`; each
/// acknowledgement awaited (2 s). Returns (sent, acked, request ids).
async fn controller(url: String, every: Duration, until: Instant) -> (u64, u64, Vec<u64>) {
    let (mut sent, mut acked, mut ids) = (0u64, 0u64, Vec::new());
    let Ok((ws, _)) = tokio_tungstenite::connect_async(url).await else {
        return (0, 0, ids);
    };
    let (mut tx, mut rx) = ws.split();
    let mut k = 0u64;
    while Instant::now() + every < until {
        tokio::time::sleep(every).await;
        k += 1;
        let id = 9_000_000 + k;
        let m = ClientMessage {
            request_id: id,
            command: Some(Command::SetParam(SetParam {
                team: log::Team::Home as i32,
                name: "roles.attack_line_pct".into(),
                value: if k.is_multiple_of(2) { "50" } else { "60" }.into(),
            })),
        };
        if tx
            .send(Message::Binary(m.encode_to_vec().into()))
            .await
            .is_err()
        {
            break;
        }
        sent += 1;
        ids.push(id);
        let wait = Instant::now() + Duration::from_secs(2);
        while let Ok(Some(Ok(msg))) =
            tokio::time::timeout(wait.saturating_duration_since(Instant::now()), rx.next()).await
        {
            if let Message::Binary(b) = msg {
                if let Ok(ServerMessage {
                    body: Some(Body::Ack(a)),
                }) = ServerMessage::decode(&b[..])
                {
                    if a.request_id == id {
                        acked += 1;
                        break;
                    }
                }
            }
        }
    }
    (sent, acked, ids)
}

/// Runs `robosoc bench soak`, printing a progress line per memory sample to stderr.
pub fn run(a: SoakOptions) -> Result<SoakReport> {
    if !(a.minutes > 0.0 && a.minutes <= 1440.0) {
        return Err(Error::Invalid("--minutes must be in (0, 1440]".into()));
    }
    if a.spectators > 200 {
        return Err(Error::Invalid("--spectators must be at most 200".into()));
    }
    if !(a.change_every_s >= 0.5 && a.sample_every_s >= 1.0) {
        return Err(Error::Invalid(
            "the change period must be >= 0.5 s and the sample period >= 1 s".into(),
        ));
    }
    let temp = a.dir.is_none();
    let dir = a.dir.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("robosoc-soak-{}", std::process::id()))
    });
    std::fs::create_dir_all(&dir)
        .map_err(|e| Error::Failed(format!("cannot make {}: {e}", dir.display())))?;
    let seconds = a.minutes * 60.0;
    let match_log = dir.join("soak-match.mcap");
    let fira_log = dir.join("soak-fira.mcap");

    // The league side: FIRASim's protocol on loopback ports of our own.
    let (vision_port, command_port) = (free_udp_port()?, free_udp_port()?);
    let vision = format!("127.0.0.1:{vision_port}");
    let command = format!("127.0.0.1:{command_port}");
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let mut client = spawn(&s(&[
        "play",
        "--fira",
        "--team",
        "blue",
        "--vision-addr",
        &vision,
        "--command-addr",
        &command,
        "--seconds",
        &format!("{}", seconds + 2.0),
        "--quit-after-silence",
        "2",
        "--log",
        fira_log.to_str().unwrap_or("soak-fira.mcap"),
        "--json",
    ]))?;
    let sim = spawn(&s(&[
        "sim",
        "serve",
        "--fira",
        "--vision-addr",
        &vision,
        "--command-addr",
        &command,
        "--duration",
        &format!("{seconds}"),
    ]))?;
    // The league's default full time is 2 × 5 min: halves as long as the soak, so the match
    // plays all of it (a first try stopped at 10 minutes and served a finished match).
    let config = dir.join("soak-match.toml");
    std::fs::write(
        &config,
        format!(
            "[referee]\nhalf_duration = {}\nhalves = 2\n",
            seconds / 2.0 + 1.0
        ),
    )
    .map_err(|e| Error::Failed(format!("cannot write {}: {e}", config.display())))?;
    let mut served = spawn_match(
        seconds,
        &[
            "--home",
            "stbc",
            "--config",
            config.to_str().unwrap_or("soak-match.toml"),
            "--log",
            match_log.to_str().unwrap_or("soak-match.mcap"),
        ],
    )
    .map_err(Error::Failed)?;
    let t_start = Instant::now();
    let until = t_start + Duration::from_secs_f64(seconds);
    let pids = (served.child.id(), sim.0.id(), client.0.id());

    // Memory samples on a thread of their own, so the clients' runtime cannot delay them.
    let stop = Arc::new(AtomicBool::new(false));
    let samples = Arc::new(std::sync::Mutex::new(Vec::<RssSample>::new()));
    let sampler = {
        let (stop, samples) = (stop.clone(), samples.clone());
        let every = Duration::from_secs_f64(a.sample_every_s);
        let n = AtomicU64::new(0);
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                let k = n.fetch_add(1, Ordering::Relaxed);
                let due = t_start + every * k as u32;
                if let Some(d) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(d);
                }
                if stop.load(Ordering::Relaxed) || Instant::now() > until {
                    break;
                }
                let r = RssSample {
                    minute: t_start.elapsed().as_secs_f64() / 60.0,
                    match_mib: rss_mib(pids.0),
                    fira_sim_mib: rss_mib(pids.1),
                    fira_client_mib: rss_mib(pids.2),
                };
                eprintln!(
                    "soak: {:6.1} min  rss match {:.1} MiB, fira sim {:.1} MiB, fira client {:.1} MiB",
                    r.minute, r.match_mib, r.fira_sim_mib, r.fira_client_mib
                );
                if let Ok(mut v) = samples.lock() {
                    v.push(r);
                }
            }
        })
    };

    // The clients stand in for other machines: below the server's priority, as in bench live.
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority only reads its integer arguments (0 = this process).
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, 19);
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| Error::Failed(e.to_string()))?;
    let spec_url = format!("ws://{}/ws", served.addr);
    let ctl_url = format!("ws://{}/ws?token={}", served.addr, served.token);
    let every = Duration::from_secs_f64(a.change_every_s);
    let (specs, ctl) = rt.block_on(async {
        let tasks: Vec<_> = (0..a.spectators)
            .map(|_| tokio::spawn(spectator(spec_url.clone(), until, stop.clone())))
            .collect();
        let ctl = tokio::spawn(controller(ctl_url, every, until));
        let mut out = Vec::new();
        for t in tasks {
            out.push(t.await.unwrap_or((0, 0, 0)));
        }
        (out, ctl.await.unwrap_or((0, 0, Vec::new())))
    });
    stop.store(true, Ordering::Relaxed);
    let _ = sampler.join();

    let (over, late, max_late) = loop_figures(&mut served);
    // The match keeps serving once over; its log is complete when the file has its footer.
    let t0 = Instant::now();
    let contents = loop {
        match robosoc_log::read_log(&match_log) {
            Ok(c) if c.recovery.complete => break Some(c),
            _ if t0.elapsed() > Duration::from_secs(60) => break None,
            _ => std::thread::sleep(Duration::from_millis(250)),
        }
    };
    drop(served);
    let changes_logged = contents.as_ref().map_or(0, |c| {
        c.frames
            .iter()
            .flat_map(|f| f.changes.iter())
            .filter(|ch| ctl.2.contains(&ch.request_id))
            .count() as u64
    });
    // The client quits a moment after the simulator stops (2 s of silence) and prints its
    // summary as JSON.
    drop(sim);
    let (tx, rx) = std::sync::mpsc::channel();
    if let Some(out) = client.0.stdout.take() {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = BufReader::new(out).read_to_string(&mut text);
            let _ = tx.send(text);
        });
    }
    let summary = rx.recv_timeout(Duration::from_secs(30)).unwrap_or_default();
    drop(client);
    let fira_client = serde_json::from_str(&summary).unwrap_or(serde_json::Value::Null);
    let rss = samples.lock().map(|v| v.clone()).unwrap_or_default();
    let warmup = (a.minutes / 4.0).min(5.0);
    let report = SoakReport {
        minutes: a.minutes,
        warmup_minutes: warmup,
        match_rss_growth_pct: growth(&rss, warmup, |s| s.match_mib),
        fira_client_rss_growth_pct: growth(&rss, warmup, |s| s.fira_client_mib),
        fira_sim_rss_growth_pct: growth(&rss, warmup, |s| s.fira_sim_mib),
        rss,
        late_frames: late,
        max_late_ms: max_late,
        over_budget: over,
        spectators: a.spectators,
        frames_expected: (seconds * 60.0).round() as u64,
        spectator_frames_min: specs.iter().map(|s| s.0).min().unwrap_or(0),
        spectator_frames_missed: specs.iter().map(|s| s.1).sum(),
        spectator_disconnects: specs.iter().map(|s| s.2).sum(),
        changes_sent: ctl.0,
        changes_acked: ctl.1,
        changes_logged,
        match_log: check_log(&match_log),
        fira_log: check_log(&fira_log),
        fira_client,
    };
    if temp {
        std::fs::remove_dir_all(&dir).ok();
    }
    Ok(report)
}
