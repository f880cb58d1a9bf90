//! `robosoc radio ...`: the radio link's command line (thesis §2.4 radio, spec `system.md`
//! §1.2) — a UDP→serial radio bridge that stops every robot when commands fall silent, and a
//! bench tool that sends one wheel command to one robot over a serial port or a UDP bridge.

use crate::failure::{usage, Failure};
use clap::{Args, Subcommand};
use robosoc_geom::WheelSpeeds;
use robosoc_radio::{self as radio, Radio, RadioFormat, SerialLink};
use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The baud rate of a `serial:PATH` link without `@BAUD`.
const DEFAULT_BAUD: u32 = 115_200;

/// `robosoc radio`
#[derive(Subcommand)]
pub enum RadioCommand {
    /// Forward radio packets arriving over UDP to a serial radio; stop every robot heard of
    /// when the UDP side falls silent past the timeout.
    #[command(
        after_help = "Example:\n  robosoc radio bridge --serial /dev/ttyUSB0 --baud 115200 --timeout-ms 300\n  robosoc radio bridge --listen 0.0.0.0:10100 --allow 192.168.1.20 --ids 0-4 --serial /dev/ttyUSB0"
    )]
    Bridge(BridgeArgs),
    /// Send one wheel command to one robot repeatedly, then stop it (a bench/hardware check).
    #[command(
        after_help = "Examples:\n  robosoc radio send --link serial:/dev/ttyUSB0@115200 --robot 2 --left 0.3 --right 0.3 --seconds 2\n  robosoc radio send --link udp:127.0.0.1:10100 --robot 0 --left=-0.2 --right 0.2"
    )]
    Send(SendArgs),
}

/// `robosoc radio bridge`
#[derive(Args)]
pub struct BridgeArgs {
    /// UDP address to receive radio packets on (IPv4 HOST:PORT). This machine only unless
    /// told otherwise: use 0.0.0.0:PORT, ideally with --allow, for a strategy server elsewhere.
    #[arg(long, default_value = "127.0.0.1:10100", value_name = "HOST:PORT")]
    pub listen: String,
    /// Accept datagrams only from these senders: HOST (any port) or HOST:PORT, comma
    /// separated (default: anyone who can reach --listen).
    #[arg(long, value_name = "HOST[:PORT],...")]
    pub allow: Option<String>,
    /// Robot ids that may be commanded, e.g. 0-4 or 0,1,2 (default: any).
    #[arg(long, value_name = "IDS")]
    pub ids: Option<String>,
    /// The serial radio, e.g. /dev/ttyUSB0.
    #[arg(long, value_name = "PATH")]
    pub serial: String,
    /// Serial baud rate (8N1).
    #[arg(long, default_value_t = DEFAULT_BAUD)]
    pub baud: u32,
    /// Packet format: start=0xAA,bytes=1|2,scale=M/S,checksum=none|xor|sum (any subset; the
    /// rest default to start=0xAA,bytes=1,scale=1.5,checksum=xor).
    #[arg(long, value_name = "KEY=VALUE,...")]
    pub format: Option<String>,
    /// Silence on the UDP side (ms) after which every robot heard of is commanded to stop.
    #[arg(long, default_value_t = 300)]
    pub timeout_ms: u64,
    /// Stop batches per second while the UDP side is silent.
    #[arg(long, default_value_t = 20.0)]
    pub stop_rate: f64,
    /// Run this many seconds, then print the summary (default: forever).
    #[arg(long)]
    pub seconds: Option<f64>,
}

/// `robosoc radio send`
#[derive(Args)]
pub struct SendArgs {
    /// Where to send: serial:PATH[@BAUD] (default 115200 baud) or udp:HOST:PORT.
    #[arg(long, value_name = "SPEC")]
    pub link: String,
    /// The robot's radio id.
    #[arg(long)]
    pub robot: u8,
    /// Left wheel rim speed (m/s, positive forward).
    #[arg(long, allow_negative_numbers = true, value_name = "M/S")]
    pub left: f64,
    /// Right wheel rim speed (m/s, positive forward).
    #[arg(long, allow_negative_numbers = true, value_name = "M/S")]
    pub right: f64,
    /// Packet format (as for `radio bridge --format`).
    #[arg(long, value_name = "KEY=VALUE,...")]
    pub format: Option<String>,
    /// Commands per second.
    #[arg(long, default_value_t = 60.0)]
    pub rate: f64,
    /// How long to send (s), before the stop command.
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
}

/// Runs a `robosoc radio` command; on failure the exit code (2: bad arguments, 1: the link
/// failed while running) and one message.
pub fn run(c: RadioCommand) -> Result<(), Failure> {
    match c {
        RadioCommand::Bridge(a) => bridge(a),
        RadioCommand::Send(a) => send(a),
    }
}

fn bridge(a: BridgeArgs) -> Result<(), Failure> {
    let addr = robosoc_league::udp::parse_addr("--listen", &a.listen).map_err(usage)?;
    let format = RadioFormat::parse(a.format.as_deref().unwrap_or("")).map_err(usage)?;
    if a.timeout_ms == 0 {
        return Err(usage("--timeout-ms must be at least 1"));
    }
    if !(a.stop_rate.is_finite() && a.stop_rate > 0.0) {
        return Err(usage(format!(
            "--stop-rate must be > 0 per second, got {}",
            a.stop_rate
        )));
    }
    if let Some(s) = a.seconds {
        if !(s.is_finite() && s >= 0.0) {
            return Err(usage(format!("--seconds must be >= 0, got {s}")));
        }
    }
    let allow = match &a.allow {
        Some(s) => radio::parse_allow_list(s).map_err(|e| usage(format!("--allow: {e}")))?,
        None => Vec::new(),
    };
    if a.allow.is_some() && allow.is_empty() {
        return Err(usage("--allow: no address given"));
    }
    let ids = match &a.ids {
        Some(s) => Some(radio::parse_ids(s).map_err(|e| usage(format!("--ids: {e}")))?),
        None => None,
    };
    let sock = UdpSocket::bind(addr).map_err(|e| usage(format!("--listen {addr}: {e}")))?;
    let mut link = SerialLink::open(&a.serial, a.baud).map_err(usage)?;
    let config = radio::BridgeConfig {
        format,
        timeout: Duration::from_millis(a.timeout_ms),
        stop_rate_hz: a.stop_rate,
        allow,
        ids,
    };
    eprintln!(
        "radio bridge: udp {} -> serial {} at {} baud, {}, stop after {} ms of silence",
        sock.local_addr().map_or(addr.into(), |x| x),
        a.serial,
        a.baud,
        describe_format(&format),
        a.timeout_ms
    );
    if !config.allow.is_empty() {
        let list: Vec<String> = config
            .allow
            .iter()
            .map(|a| match a.port() {
                0 => a.ip().to_string(),
                _ => a.to_string(),
            })
            .collect();
        eprintln!("radio bridge: accepting senders {}", list.join(", "));
    } else if !addr.ip().is_loopback() {
        eprintln!(
            "radio bridge: warning: listening on {} with no --allow: anyone who can reach it can drive the robots",
            addr
        );
    }
    if let Some(ids) = &config.ids {
        eprintln!("radio bridge: commanding ids {ids:?} only");
    }
    let quit = AtomicBool::new(false);
    let report = std::thread::scope(|s| {
        if let Some(secs) = a.seconds {
            let quit = &quit;
            s.spawn(move || {
                // Validated finite and positive; a huge value means "practically forever".
                let end = Duration::try_from_secs_f64(secs)
                    .ok()
                    .and_then(|d| Instant::now().checked_add(d));
                let Some(end) = end else {
                    return;
                };
                while !quit.load(Ordering::Relaxed) {
                    let now = Instant::now();
                    if now >= end {
                        quit.store(true, Ordering::Relaxed);
                        break;
                    }
                    std::thread::sleep((end - now).min(Duration::from_millis(20)));
                }
            });
        }
        let r = radio::run_bridge(&sock, &mut link, &config, &quit, |e| {
            eprintln!("radio bridge: {e}")
        });
        // Let the timer thread end if the bridge failed early.
        quit.store(true, Ordering::Relaxed);
        r
    })
    .map_err(|e| Failure::runtime(format!("radio bridge: serial {}: {e}", a.serial)))?;
    println!(
        "radio bridge: forwarded {} datagrams ({} packets); refused {} malformed, {} for unknown ids, {} from senders not allowed; {} link losses, {} stop batches",
        report.forwarded,
        report.packets,
        report.malformed,
        report.unknown_ids,
        report.foreign,
        report.link_losses,
        report.stops
    );
    Ok(())
}

fn describe_format(f: &RadioFormat) -> String {
    let checksum = match f.checksum {
        radio::Checksum::None => "none",
        radio::Checksum::Xor => "xor",
        radio::Checksum::Sum8 => "sum",
    };
    format!(
        "format start=0x{:02X},bytes={},scale={},checksum={checksum}",
        f.start, f.speed_bytes, f.scale
    )
}

fn send(a: SendArgs) -> Result<(), Failure> {
    let format = RadioFormat::parse(a.format.as_deref().unwrap_or("")).map_err(usage)?;
    for (name, v) in [("--left", a.left), ("--right", a.right)] {
        if !v.is_finite() {
            return Err(usage(format!("{name} must be a number of m/s, got {v}")));
        }
    }
    if !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= 10_000.0) {
        return Err(usage(format!(
            "--rate must be > 0 and <= 10000 per second, got {}",
            a.rate
        )));
    }
    if !(a.seconds.is_finite() && a.seconds >= 0.0) {
        return Err(usage(format!("--seconds must be >= 0, got {}", a.seconds)));
    }
    let link = radio::open_link(&a.link, DEFAULT_BAUD).map_err(usage)?;
    if a.left.abs().max(a.right.abs()) > format.scale {
        eprintln!(
            "radio send: note: speeds beyond {} m/s (the format's full scale) saturate",
            format.scale
        );
    }
    let mut radio = Radio::new(link, format, a.rate);
    let what = radio.describe();
    let fail = |e: std::io::Error| Failure::runtime(format!("radio send: {what}: {e}"));
    let cmd = [(a.robot, WheelSpeeds::new(a.left, a.right))];
    let period = 1.0 / a.rate;
    let t0 = Instant::now();
    let mut commands = 0u64;
    let mut k = 0u64;
    loop {
        let due = k as f64 * period;
        if due >= a.seconds {
            break;
        }
        let now = t0.elapsed().as_secs_f64();
        if now < due {
            std::thread::sleep(Duration::from_secs_f64(due - now));
        }
        // Sent at its due time so that oversleeping never skips a command.
        if radio.send(due, &cmd).map_err(&fail)? {
            commands += 1;
        }
        k += 1;
    }
    radio.stop(&[a.robot]).map_err(&fail)?;
    println!(
        "radio send: {} packets to robot {} over {what} ({commands} commands at {} Hz, then 1 stop)",
        radio.packets, a.robot, a.rate
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(subcommand)]
        radio: RadioCommand,
    }

    fn parse(args: &[&str]) -> RadioCommand {
        Cli::try_parse_from(std::iter::once("radio").chain(args.iter().copied()))
            .unwrap_or_else(|e| panic!("{args:?}: {e}"))
            .radio
    }

    #[test]
    fn command_line_parses() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
        let RadioCommand::Send(a) = parse(&[
            "send",
            "--link",
            "udp:127.0.0.1:1",
            "--robot",
            "3",
            "--left",
            "-0.5",
            "--right",
            "0.25",
        ]) else {
            panic!("not send");
        };
        assert_eq!((a.robot, a.left, a.right), (3, -0.5, 0.25));
        assert_eq!((a.rate, a.seconds, a.format.as_deref()), (60.0, 1.0, None));
        let RadioCommand::Bridge(b) = parse(&["bridge", "--serial", "/dev/ttyUSB0"]) else {
            panic!("not bridge");
        };
        assert_eq!(b.listen, "127.0.0.1:10100");
        assert_eq!((b.allow, b.ids), (None, None));
        assert_eq!((b.baud, b.timeout_ms, b.stop_rate), (115_200, 300, 20.0));
        assert_eq!(b.seconds, None);
    }

    #[test]
    fn send_over_udp_counts_packets_and_stops() {
        let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
        rx.set_read_timeout(Some(Duration::from_millis(500)))
            .unwrap();
        let port = rx.local_addr().unwrap().port();
        let link = format!("udp:127.0.0.1:{port}");
        let c = parse(&[
            "send",
            "--link",
            &link,
            "--robot",
            "2",
            "--left",
            "0.75",
            "--right",
            "-1.5",
            "--rate",
            "100",
            "--seconds",
            "0.1",
        ]);
        run(c).unwrap();
        let mut got = Vec::new();
        let mut buf = [0u8; 64];
        while let Ok(n) = rx.recv(&mut buf) {
            got.push(buf[..n].to_vec());
        }
        assert_eq!(got.len(), 11, "{got:02X?}");
        assert!(got[..10]
            .iter()
            .all(|d| d == &[0xAA, 0x02, 0x40, 0x81, 0xC3]));
        assert_eq!(got[10], [0xAA, 0x02, 0, 0, 0x02]);
    }

    #[test]
    fn bad_arguments_exit_2() {
        for args in [
            &[
                "send", "--link", "tcp:x", "--robot", "1", "--left", "0", "--right", "0",
            ][..],
            &[
                "send",
                "--link",
                "udp:127.0.0.1:9",
                "--robot",
                "1",
                "--left",
                "0",
                "--right",
                "0",
                "--format",
                "bytes=4",
            ],
            &[
                "send",
                "--link",
                "udp:127.0.0.1:9",
                "--robot",
                "1",
                "--left",
                "0",
                "--right",
                "0",
                "--rate",
                "0",
            ],
            &["bridge", "--listen", "nowhere", "--serial", "/dev/null"],
            &[
                "bridge",
                "--listen",
                "127.0.0.1:0",
                "--serial",
                "/nonexistent/robosoc-tty",
            ],
            &[
                "bridge",
                "--serial",
                "/dev/null",
                "--format",
                "checksum=crc",
            ],
            &["bridge", "--serial", "/dev/null", "--stop-rate", "0"],
            &["bridge", "--serial", "/dev/null", "--allow", "my-laptop"],
            &["bridge", "--serial", "/dev/null", "--allow", ","],
            &["bridge", "--serial", "/dev/null", "--ids", "5-2"],
            &["bridge", "--serial", "/dev/null", "--ids", "300"],
        ] {
            let f = run(parse(args)).err().unwrap_or_else(|| panic!("{args:?}"));
            let (code, msg) = (f.code(), f.message().to_string());
            assert_eq!(code, 2, "{args:?}: {msg}");
            assert!(!msg.is_empty() && !msg.contains('\n'), "{args:?}: {msg}");
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn bridge_runs_for_seconds_over_a_pty() {
        use std::io::Read;
        use std::os::unix::fs::OpenOptionsExt;
        let dir = std::env::temp_dir().join(format!("robosoc-radio-cli-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (pa, pb) = (dir.join("a"), dir.join("b"));
        let child = std::process::Command::new("socat")
            .args(["-d", "-d"])
            .arg(format!("pty,raw,echo=0,link={}", pa.display()))
            .arg(format!("pty,raw,echo=0,link={}", pb.display()))
            .stderr(std::process::Stdio::null())
            .spawn();
        let Ok(child) = child else {
            eprintln!("skipping: socat not installed (apt-get install socat)");
            return;
        };
        struct Kill(std::process::Child, std::path::PathBuf);
        impl Drop for Kill {
            fn drop(&mut self) {
                let _ = self.0.kill();
                let _ = self.0.wait();
                let _ = std::fs::remove_dir_all(&self.1);
            }
        }
        let _guard = Kill(child, dir.clone());
        let t0 = Instant::now();
        while !(pa.exists() && pb.exists()) {
            assert!(t0.elapsed() < Duration::from_secs(5), "no pty pair");
            std::thread::sleep(Duration::from_millis(5));
        }
        // The far end, non-blocking: read what the bridge wrote once it is done.
        let mut far = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
            .open(&pb)
            .unwrap();
        let port = UdpSocket::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let listen = format!("127.0.0.1:{port}");
        let serial = pa.display().to_string();
        let c = parse(&[
            "bridge",
            "--listen",
            &listen,
            "--serial",
            &serial,
            "--timeout-ms",
            "100",
            "--seconds",
            "0.4",
        ]);
        let t0 = Instant::now();
        let bridge = std::thread::spawn(move || run(c));
        std::thread::sleep(Duration::from_millis(50));
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        tx.send_to(&[0xAA, 0x02, 0x40, 0x81, 0xC3], &listen)
            .unwrap();
        bridge.join().unwrap().unwrap();
        let took = t0.elapsed();
        std::thread::sleep(Duration::from_millis(50)); // through socat
        assert!(
            took >= Duration::from_millis(390) && took < Duration::from_secs(2),
            "{took:?}"
        );
        let mut got = Vec::new();
        let mut buf = [0u8; 256];
        while let Ok(n) = far.read(&mut buf) {
            got.extend_from_slice(&buf[..n]);
        }
        // The command, then stop batches for robot 2 after 100 ms of silence.
        assert!(
            got.starts_with(&[0xAA, 0x02, 0x40, 0x81, 0xC3]),
            "{got:02X?}"
        );
        let stops = &got[5..];
        assert!(!stops.is_empty() && stops.len() % 5 == 0, "{got:02X?}");
        assert!(
            stops.chunks(5).all(|p| p == [0xAA, 0x02, 0, 0, 0x02]),
            "{got:02X?}"
        );
    }
}
