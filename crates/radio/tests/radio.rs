//! The radio link to real robots (`robosoc_radio`, thesis §2.4, spec `system.md` §1.2):
//! known-answer packet encodings, decoding, the format parser, the send-rate limit, and the
//! serial link and the UDP→serial bridge over a pseudo-terminal pair made by `socat`.
//!
//! The serial tests need Debian's `socat` (`apt-get install socat`); without it they print a
//! message and pass.

use robosoc_geom::WheelSpeeds;
use robosoc_radio::{
    run_bridge, BridgeConfig, Checksum, Radio, RadioFormat, RadioLink, SerialLink, UdpLink,
};
use std::io;
use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn ws(left: f64, right: f64) -> WheelSpeeds {
    WheelSpeeds::new(left, right)
}

fn encode(f: &RadioFormat, id: u8, w: WheelSpeeds) -> Vec<u8> {
    let mut out = Vec::new();
    f.encode(id, w, &mut out);
    out
}

fn sum_format() -> RadioFormat {
    RadioFormat {
        start: 0x7E,
        speed_bytes: 2,
        scale: 2.0,
        checksum: Checksum::Sum8,
    }
}

// ---------------------------------------------------------------------------------------------
// Packets

#[test]
fn default_format_known_answer() {
    let f = RadioFormat::default();
    assert_eq!(
        f,
        RadioFormat {
            start: 0xAA,
            speed_bytes: 1,
            scale: 1.5,
            checksum: Checksum::Xor
        }
    );
    assert_eq!(f.packet_len(), 5);
    // 0.75 / 1.5 * 127 = 63.5, rounded away from zero: 64 = 0x40; -1.5 m/s is -127 = 0x81.
    // Checksum: 0x02 ^ 0x40 ^ 0x81 = 0xC3.
    assert_eq!(
        encode(&f, 2, ws(0.75, -1.5)),
        [0xAA, 0x02, 0x40, 0x81, 0xC3]
    );
    // Stopped: both wheels 0, checksum is the id.
    assert_eq!(encode(&f, 5, WheelSpeeds::STOP), [0xAA, 0x05, 0, 0, 0x05]);
    // Packets append.
    let mut out = vec![0x11];
    f.encode(2, ws(0.75, -1.5), &mut out);
    f.encode(5, WheelSpeeds::STOP, &mut out);
    assert_eq!(
        out,
        [0x11, 0xAA, 0x02, 0x40, 0x81, 0xC3, 0xAA, 0x05, 0, 0, 0x05]
    );
}

#[test]
fn two_byte_sum_format_known_answer() {
    let f = sum_format();
    assert_eq!(f.packet_len(), 7);
    // 1.0 / 2.0 * 32767 = 16383.5 → 16384 = 0x4000 (little endian 00 40);
    // -0.5 / 2.0 * 32767 = -8191.75 → -8192 = 0xE000 (00 E0).
    // Sum: 0x03 + 0x00 + 0x40 + 0x00 + 0xE0 = 0x123 → 0x23.
    assert_eq!(
        encode(&f, 3, ws(1.0, -0.5)),
        [0x7E, 0x03, 0x00, 0x40, 0x00, 0xE0, 0x23]
    );
    // Full scale: 32767 = 0x7FFF, -32767 = 0x8001; sum 0x01+0xFF+0x7F+0x01+0x80 = 0x200 → 0.
    assert_eq!(
        encode(&f, 1, ws(2.0, -2.0)),
        [0x7E, 0x01, 0xFF, 0x7F, 0x01, 0x80, 0x00]
    );
    // No checksum byte.
    let n = RadioFormat {
        checksum: Checksum::None,
        ..RadioFormat::default()
    };
    assert_eq!(n.packet_len(), 4);
    assert_eq!(encode(&n, 2, ws(0.75, -1.5)), [0xAA, 0x02, 0x40, 0x81]);
}

#[test]
fn speeds_beyond_scale_saturate_and_nan_is_zero() {
    let f = RadioFormat::default();
    // 3 m/s and -100 m/s: ±127; checksum 0x00 ^ 0x7F ^ 0x81 = 0xFE.
    assert_eq!(
        encode(&f, 0, ws(3.0, -100.0)),
        [0xAA, 0x00, 0x7F, 0x81, 0xFE]
    );
    assert_eq!(
        encode(&f, 0, ws(f64::INFINITY, f64::NEG_INFINITY)),
        [0xAA, 0x00, 0x7F, 0x81, 0xFE]
    );
    // Never -128: the range is symmetric.
    assert_eq!(encode(&f, 0, ws(-1.51, 0.0))[2], 0x81);
    assert_eq!(
        encode(&f, 7, ws(f64::NAN, 0.75)),
        [0xAA, 0x07, 0x00, 0x40, 0x47]
    );
    let s = sum_format();
    assert_eq!(
        encode(&s, 1, ws(50.0, f64::NAN)),
        [0x7E, 0x01, 0xFF, 0x7F, 0x00, 0x00, 0x7F]
    );
}

#[test]
fn decode_round_trip_within_one_step() {
    for f in [
        RadioFormat::default(),
        sum_format(),
        RadioFormat {
            checksum: Checksum::None,
            ..RadioFormat::default()
        },
    ] {
        let full = if f.speed_bytes == 1 { 127.0 } else { 32767.0 };
        let step = f.scale / full;
        let mut bytes = Vec::new();
        let mut sent = Vec::new();
        for k in 0..41u8 {
            let l = -f.scale + f.scale * f64::from(k) / 20.0;
            let r = 0.37 * f.scale * (f64::from(k) * 0.7).sin();
            sent.push((k, ws(l, r)));
            f.encode(k, ws(l, r), &mut bytes);
        }
        let got = f.decode(&bytes);
        assert_eq!(got.len(), sent.len(), "{f:?}");
        for ((id, w), (gid, gw)) in sent.iter().zip(&got) {
            assert_eq!(id, gid);
            // Rounding: within half a step; one step is the promise.
            assert!(
                (w.left - gw.left).abs() <= step * 0.5 + 1e-12,
                "{f:?} {w:?} {gw:?}"
            );
            assert!(
                (w.right - gw.right).abs() <= step * 0.5 + 1e-12,
                "{f:?} {w:?} {gw:?}"
            );
        }
    }
    // The known answer decodes to the quantised speeds.
    let got = RadioFormat::default().decode(&[0xAA, 0x02, 0x40, 0x81, 0xC3]);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].0, 2);
    assert!((got[0].1.left - 64.0 / 127.0 * 1.5).abs() < 1e-12);
    assert!((got[0].1.right + 1.5).abs() < 1e-12);
}

#[test]
fn decode_resynchronises_and_rejects_bad_checksums() {
    let f = RadioFormat::default();
    let a = encode(&f, 2, ws(0.75, -1.5));
    let b = encode(&f, 4, ws(-0.3, 0.3));
    let mut stream = vec![0x00, 0x13, 0xAA, 0x55]; // garbage, including a stray start byte
    stream.extend_from_slice(&a);
    stream.extend_from_slice(&[0xAA, 0x09]); // a packet cut short
    stream.extend_from_slice(&b);
    let mut bad = encode(&f, 6, ws(1.0, 1.0));
    *bad.last_mut().unwrap() ^= 0x01; // wrong checksum
    stream.extend_from_slice(&bad);
    stream.extend_from_slice(&a);
    stream.extend_from_slice(&[0xAA, 0x02, 0x40]); // trailing partial packet
    let ids: Vec<u8> = f.decode(&stream).iter().map(|p| p.0).collect();
    assert_eq!(ids, [2, 4, 2]);
    assert!(f.decode(&bad).is_empty());
    assert!(f.decode(&[]).is_empty());
    assert!(f.decode(&a[..4]).is_empty());
    // The same bytes are not packets of another format.
    assert!(sum_format().decode(&stream).is_empty());
    // A bad sum in the 2-byte format.
    let s = sum_format();
    let mut p = encode(&s, 3, ws(1.0, -0.5));
    assert_eq!(s.decode(&p).len(), 1);
    p[3] ^= 0x10;
    assert!(s.decode(&p).is_empty());
}

#[test]
fn format_parse() {
    assert_eq!(
        RadioFormat::parse("start=0x7E,bytes=2,scale=2,checksum=sum").ok(),
        Some(sum_format())
    );
    assert_eq!(RadioFormat::parse("").ok(), Some(RadioFormat::default()));
    assert_eq!(
        RadioFormat::parse(" checksum=none , start=126 ").ok(),
        Some(RadioFormat {
            start: 0x7E,
            checksum: Checksum::None,
            ..RadioFormat::default()
        })
    );
    assert_eq!(
        RadioFormat::parse("checksum=xor,scale=0.5")
            .ok()
            .map(|f| (f.checksum, f.scale)),
        Some((Checksum::Xor, 0.5))
    );
    // One clear message per mistake, naming the offending part.
    for (bad, needle) in [
        ("speed=2", "unknown key 'speed'"),
        ("start", "'start' is not key=value"),
        ("start=0x1FF", "start byte '0x1FF'"),
        ("start=-1", "start byte '-1'"),
        ("bytes=3", "bytes must be 1 or 2, got '3'"),
        ("scale=0", "scale must be > 0 m/s, got '0'"),
        ("scale=-1", "scale must be > 0 m/s"),
        ("scale=nan", "scale must be > 0 m/s"),
        ("scale=fast", "scale must be > 0 m/s"),
        (
            "checksum=crc",
            "checksum must be none, xor or sum, got 'crc'",
        ),
    ] {
        let e = RadioFormat::parse(bad).expect_err(bad).to_string();
        assert!(e.starts_with("radio format: "), "{bad}: {e}");
        assert!(e.contains(needle), "{bad}: {e}");
        assert!(!e.contains('\n'), "{bad}: {e}");
    }
}

// ---------------------------------------------------------------------------------------------
// Radio (send rate) over an in-memory link

#[derive(Clone, Default)]
struct MemLink(Arc<Mutex<Vec<Vec<u8>>>>);

impl RadioLink for MemLink {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.0.lock().unwrap().push(bytes.to_vec());
        Ok(())
    }
    fn describe(&self) -> String {
        "memory".into()
    }
}

#[test]
fn radio_send_rate_limit() {
    let link = MemLink::default();
    let mut r = Radio::new(Box::new(link.clone()), RadioFormat::default(), 30.0);
    assert_eq!(r.describe(), "memory");
    let cmd = [(0u8, ws(0.75, -1.5)), (1, ws(0.0, 0.3))];
    assert!(r.send(0.0, &cmd).unwrap());
    assert!(!r.send(0.01, &cmd).unwrap());
    assert!(r.send(0.034, &cmd).unwrap());
    assert!(!r.send(0.05, &cmd).unwrap());
    // The period counts from the last batch sent, not from the last call.
    assert!(r.send(0.0675, &cmd).unwrap());
    assert_eq!(link.0.lock().unwrap().len(), 3);
    assert_eq!(r.packets, 6);
    r.stop(&[0, 1]).unwrap();
    assert_eq!(r.packets, 8);
    let batches = link.0.lock().unwrap().clone();
    let f = RadioFormat::default();
    let mut want = Vec::new();
    f.encode(0, cmd[0].1, &mut want);
    f.encode(1, cmd[1].1, &mut want);
    assert_eq!(batches[0], want);
    assert_eq!(
        batches[3],
        [0xAA, 0x00, 0x00, 0x00, 0x00, 0xAA, 0x01, 0x00, 0x00, 0x01]
    );
}

#[test]
fn open_link_specs() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let port = rx.local_addr().unwrap().port();
    let mut link =
        robosoc_radio::open_link(&format!("udp:127.0.0.1:{port}"), 115200).expect("udp link");
    assert_eq!(link.describe(), format!("udp 127.0.0.1:{port}"));
    link.send(&[0xAA, 0x02, 0x40, 0x81, 0xC3]).unwrap();
    let mut buf = [0u8; 64];
    let n = rx.recv(&mut buf).unwrap();
    assert_eq!(&buf[..n], [0xAA, 0x02, 0x40, 0x81, 0xC3]);
    // Nobody listening is not an error for a radio.
    drop(rx);
    let mut l = UdpLink::connect(&format!("127.0.0.1:{port}")).unwrap();
    for _ in 0..3 {
        l.send(&[1, 2, 3]).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    for (spec, needle) in [
        (
            "tcp:1.2.3.4:5",
            "neither serial:PATH[@BAUD] nor udp:HOST:PORT",
        ),
        ("serial:/dev/null@fast", "baud rate 'fast' is not a number"),
        (
            "serial:/nonexistent/robosoc-tty@9600",
            "cannot open serial port /nonexistent/robosoc-tty at 9600 baud",
        ),
        ("udp:localhost", "is not an IPv4 address with a port"),
    ] {
        let e = robosoc_radio::open_link(spec, 115200)
            .err()
            .unwrap_or_else(|| panic!("{spec} opened"))
            .to_string();
        assert!(e.contains(needle), "{spec}: {e}");
    }
}

// ---------------------------------------------------------------------------------------------
// Serial over a pseudo-terminal pair (socat)

/// A `socat` pty pair, killed (and its directory removed) on drop.
struct PtyPair {
    child: Child,
    dir: PathBuf,
    a: String,
    b: String,
}

impl PtyPair {
    /// Starts `socat`, or `None` (after saying so) when it is not installed.
    fn start(name: &str) -> Option<PtyPair> {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "robosoc-radio-{}-{}-{}",
            std::process::id(),
            name,
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a"), dir.join("b"));
        let log = std::fs::File::create(dir.join("socat.log")).unwrap();
        let child = match Command::new("socat")
            .arg("-d")
            .arg("-d")
            .arg(format!("pty,raw,echo=0,link={}", a.display()))
            .arg(format!("pty,raw,echo=0,link={}", b.display()))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
        {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let _ = std::fs::remove_dir_all(&dir);
                eprintln!("skipping: socat not installed (apt-get install socat)");
                return None;
            }
            Err(e) => panic!("cannot start socat: {e}"),
        };
        let mut pair = PtyPair {
            child,
            dir,
            a: a.display().to_string(),
            b: b.display().to_string(),
        };
        let t0 = Instant::now();
        while !(a.exists() && b.exists()) {
            if let Some(status) = pair.child.try_wait().unwrap() {
                panic!("socat exited ({status}): {}", pair.log());
            }
            assert!(
                t0.elapsed() < Duration::from_secs(5),
                "socat made no pty pair in 5 s: {}",
                pair.log()
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        Some(pair)
    }

    fn log(&self) -> String {
        std::fs::read_to_string(self.dir.join("socat.log")).unwrap_or_default()
    }
}

impl Drop for PtyPair {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The far end of the pair, read with a short time-out.
fn open_far_end(path: &str) -> Box<dyn serialport::SerialPort> {
    serialport::new(path, 115200)
        .timeout(Duration::from_millis(20))
        .open()
        .unwrap_or_else(|e| panic!("cannot open {path}: {e}"))
}

/// Reads exactly `n` bytes (panics after 2 s).
fn read_exact(port: &mut dyn serialport::SerialPort, n: usize) -> Vec<u8> {
    let mut out = Vec::new();
    let t0 = Instant::now();
    let mut buf = [0u8; 256];
    while out.len() < n {
        assert!(
            t0.elapsed() < Duration::from_secs(2),
            "read {} of {n} bytes: {out:02X?}",
            out.len()
        );
        match port.read(&mut buf[..(n - out.len()).min(256)]) {
            Ok(k) => out.extend_from_slice(&buf[..k]),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
            Err(e) => panic!("read: {e}"),
        }
    }
    out
}

/// Reads whatever arrives until the line is quiet for `quiet`.
fn read_until_quiet(port: &mut dyn serialport::SerialPort, quiet: Duration) -> Vec<u8> {
    let mut out = Vec::new();
    let mut buf = [0u8; 1024];
    let mut last = Instant::now();
    let t0 = Instant::now();
    while last.elapsed() < quiet && t0.elapsed() < Duration::from_secs(3) {
        match port.read(&mut buf) {
            Ok(0) => {}
            Ok(k) => {
                out.extend_from_slice(&buf[..k]);
                last = Instant::now();
            }
            Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
            Err(e) => panic!("read: {e}"),
        }
    }
    out
}

#[test]
fn serial_link_over_pty() {
    let Some(pty) = PtyPair::start("serial") else {
        return;
    };
    let mut far = open_far_end(&pty.b);
    let link = SerialLink::open(&pty.a, 115200).expect("open pty a");
    assert_eq!(link.describe(), format!("serial {}", pty.a));
    let f = RadioFormat::default();
    let mut radio = Radio::new(Box::new(link), f, 30.0);
    let batch = [(2u8, ws(0.75, -1.5)), (3, ws(0.0, 0.0)), (4, ws(3.0, -0.3))];
    // 0.3/1.5*127 = 25.4 → 25 → -25 = 0xE7; 0x04 ^ 0x7F ^ 0xE7 = 0x9C.
    let want1: Vec<u8> = vec![
        0xAA, 0x02, 0x40, 0x81, 0xC3, //
        0xAA, 0x03, 0x00, 0x00, 0x03, //
        0xAA, 0x04, 0x7F, 0xE7, 0x9C,
    ];
    assert!(radio.send(0.0, &batch).unwrap());
    assert_eq!(read_exact(far.as_mut(), want1.len()), want1);
    // 30 Hz: the call at 10 ms is dropped, the one at 34 ms goes out.
    let batch2 = [(2u8, ws(-0.75, 1.5))];
    assert!(!radio.send(0.01, &batch2).unwrap());
    assert!(radio.send(0.034, &batch2).unwrap());
    // -64 = 0xC0, 127 = 0x7F; 0x02 ^ 0xC0 ^ 0x7F = 0xBD.
    assert_eq!(read_exact(far.as_mut(), 5), [0xAA, 0x02, 0xC0, 0x7F, 0xBD]);
    radio.stop(&[2, 3]).unwrap();
    assert_eq!(
        read_exact(far.as_mut(), 10),
        [0xAA, 0x02, 0, 0, 0x02, 0xAA, 0x03, 0, 0, 0x03]
    );
    assert_eq!(radio.packets, 3 + 1 + 2);
    // Nothing else was written (the dropped batch never went out).
    assert!(read_until_quiet(far.as_mut(), Duration::from_millis(60)).is_empty());

    // The port is held exclusively while open.
    let e = SerialLink::open(&pty.a, 115200).err().expect("second open");
    assert!(e.to_string().contains("cannot open serial port"), "{e}");
    drop(radio);

    // A 2-byte format, and a link opened through open_link with a baud rate.
    let s = sum_format();
    let mut radio = Radio::new(
        robosoc_radio::open_link(&format!("serial:{}@57600", pty.a), 115200).unwrap(),
        s,
        60.0,
    );
    assert!(radio.send(0.0, &[(3, ws(1.0, -0.5))]).unwrap());
    assert_eq!(
        read_exact(far.as_mut(), 7),
        [0x7E, 0x03, 0x00, 0x40, 0x00, 0xE0, 0x23]
    );
}

// ---------------------------------------------------------------------------------------------
// The bridge: UDP in, serial out, stop on silence

/// Sends `datagrams` to `to`, one every 10 ms.
fn send_all(tx: &UdpSocket, datagrams: &[Vec<u8>]) {
    for d in datagrams {
        tx.send(d).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The datagram for robots 0 and 1 at step `k`: non-zero, different each step.
fn command(f: &RadioFormat, k: u32) -> Vec<u8> {
    let mut d = Vec::new();
    let x = 0.05 + 0.01 * f64::from(k);
    f.encode(0, ws(x, -x), &mut d);
    f.encode(1, ws(0.5, x), &mut d);
    d
}

fn stop_batch(f: &RadioFormat) -> Vec<u8> {
    let mut d = Vec::new();
    f.encode(0, WheelSpeeds::STOP, &mut d);
    f.encode(1, WheelSpeeds::STOP, &mut d);
    d
}

/// Splits `bytes` into leading stop batches and what follows.
fn strip_stops<'a>(mut bytes: &'a [u8], stop: &[u8]) -> (usize, &'a [u8]) {
    let mut n = 0;
    while bytes.starts_with(stop) {
        bytes = &bytes[stop.len()..];
        n += 1;
    }
    (n, bytes)
}

#[test]
fn bridge_forwards_and_stops_on_silence() {
    let Some(pty) = PtyPair::start("bridge") else {
        return;
    };
    let f = RadioFormat::default();
    let mut far = open_far_end(&pty.b);
    let mut link = SerialLink::open(&pty.a, 115200).expect("open pty a");
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    tx.connect(sock.local_addr().unwrap()).unwrap();
    let quit = AtomicBool::new(false);
    let events = Mutex::new(Vec::<String>::new());
    let timeout = Duration::from_millis(100);
    let stop = stop_batch(&f);

    std::thread::scope(|s| {
        let bridge = s.spawn(|| {
            run_bridge(
                &sock,
                &mut link,
                &BridgeConfig::new(f, timeout),
                &quit,
                |e| {
                    // Refusals are told apart; this test follows the link's state.
                    if !e.starts_with("refused datagram") {
                        events.lock().unwrap().push(e.to_string())
                    }
                },
            )
        });

        // Garbage first: random bytes (no valid packet) are dropped, not forwarded.
        let mut garbage = Vec::new();
        let mut x: u32 = 0x1234_5678;
        for n in [1usize, 7, 40, 300] {
            let d: Vec<u8> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    (x >> 24) as u8
                })
                .collect();
            assert!(f.decode(&d).is_empty());
            garbage.push(d);
        }
        let mut bad_sum = command(&f, 0);
        bad_sum[4] ^= 0xFF;
        bad_sum[9] ^= 0xFF;
        assert!(f.decode(&bad_sum).is_empty());
        garbage.push(bad_sum);
        garbage.push(encode(&sum_format(), 0, ws(0.5, 0.5)));
        send_all(&tx, &garbage);

        // Phase 1: commands for robots 0 and 1, forwarded byte for byte.
        let phase1: Vec<Vec<u8>> = (0..8).map(|k| command(&f, k)).collect();
        send_all(&tx, &phase1);
        let want: Vec<u8> = phase1.concat();
        assert_eq!(read_exact(far.as_mut(), want.len()), want);
        assert!(events.lock().unwrap().is_empty(), "{:?}", events.lock());

        // Phase 2: silence. After the timeout, stop batches for both robots at ~20 Hz.
        let silent = Instant::now();
        let first = read_exact(far.as_mut(), stop.len());
        let waited = silent.elapsed();
        assert_eq!(first, stop, "{first:02X?}");
        assert!(
            waited >= Duration::from_millis(60),
            "stopped {waited:?} after the last command"
        );
        std::thread::sleep(Duration::from_millis(160));
        let more = read_until_quiet(far.as_mut(), Duration::from_millis(5));
        let (n_more, rest) = strip_stops(&more, &stop);
        assert!(rest.is_empty(), "not stops: {rest:02X?}");
        assert!((1..=6).contains(&n_more), "{n_more} more stop batches");
        let stops_seen = 1 + n_more;
        {
            let ev = events.lock().unwrap();
            assert_eq!(ev.len(), 1, "{ev:?}");
            assert!(
                ev[0].starts_with("link lost: no commands for 100 ms, stopping 2 robots"),
                "{ev:?}"
            );
        }

        // Phase 3: commands again; forwarding resumes (after at most a last stop or two).
        let phase3: Vec<Vec<u8>> = (20..25).map(|k| command(&f, k)).collect();
        send_all(&tx, &phase3);
        let after = read_until_quiet(far.as_mut(), Duration::from_millis(40));
        let (n_late, rest) = strip_stops(&after, &stop);
        assert_eq!(rest, phase3.concat().as_slice(), "{after:02X?}");
        assert!(n_late <= 2, "{n_late} stop batches while commands came");
        // One more, and quit right after it arrives (well inside the timeout).
        let last = command(&f, 99);
        tx.send(&last).unwrap();
        assert_eq!(read_exact(far.as_mut(), last.len()), last);
        quit.store(true, Ordering::Relaxed);
        let report = bridge.join().unwrap().expect("bridge");
        // Nothing after quitting.
        let tail = read_until_quiet(far.as_mut(), Duration::from_millis(30));
        assert!(tail.is_empty(), "{tail:02X?}");

        assert_eq!(report.forwarded, (phase1.len() + phase3.len() + 1) as u64);
        assert_eq!(report.malformed, garbage.len() as u64);
        assert_eq!(report.link_losses, 1);
        assert_eq!(report.stops, (stops_seen + n_late) as u64);
        let ev = events.lock().unwrap();
        assert_eq!(ev.len(), 2, "{ev:?}");
        assert_eq!(ev[1], "link back: forwarding commands again");
    });
}

#[test]
fn bridge_stops_only_robots_heard_of_and_counts_each_loss() {
    let Some(pty) = PtyPair::start("bridge2") else {
        return;
    };
    // A 2-byte format; robot 9 only. No stops before anything was heard.
    let f = sum_format();
    let mut far = open_far_end(&pty.b);
    let mut link = SerialLink::open(&pty.a, 115200).expect("open pty a");
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    tx.connect(sock.local_addr().unwrap()).unwrap();
    let quit = AtomicBool::new(false);
    let timeout = Duration::from_millis(50);
    let stop9 = encode(&f, 9, WheelSpeeds::STOP);
    let cmd9 = encode(&f, 9, ws(1.0, -0.5));
    let config = BridgeConfig {
        stop_rate_hz: 50.0,
        ..BridgeConfig::new(f, timeout)
    };

    std::thread::scope(|s| {
        let bridge = s.spawn(|| run_bridge(&sock, &mut link, &config, &quit, |_| {}));
        // Silent from the start: nobody heard of, nothing written.
        std::thread::sleep(Duration::from_millis(120));
        assert!(read_until_quiet(far.as_mut(), Duration::from_millis(5)).is_empty());
        // Two losses.
        let mut stops = 0;
        for _ in 0..2 {
            // Stops keep coming until the command does; then silence, then stops again.
            tx.send(&cmd9).unwrap();
            let got = read_until_quiet(far.as_mut(), Duration::from_millis(15));
            let (n, rest) = strip_stops(&got, &stop9);
            assert_eq!(rest, cmd9.as_slice(), "{got:02X?}");
            assert_eq!(read_exact(far.as_mut(), stop9.len()), stop9);
            stops += n + 1;
        }
        quit.store(true, Ordering::Relaxed);
        let report = bridge.join().unwrap().expect("bridge");
        let rest = read_until_quiet(far.as_mut(), Duration::from_millis(30));
        let (n, tail) = strip_stops(&rest, &stop9);
        assert!(tail.is_empty(), "{tail:02X?}");
        assert_eq!(report.forwarded, 2);
        assert_eq!(report.link_losses, 2);
        assert_eq!(report.stops, (stops + n) as u64);
    });
}

// ---------------------------------------------------------------------------------------------
// Regressions found in review

/// A stop goes out at once and leaves the send period alone: the next batch is due a period
/// after the last batch, not a second later.
#[test]
fn a_stop_does_not_hold_back_the_next_batch() {
    let link = MemLink::default();
    let mut r = Radio::new(Box::new(link.clone()), RadioFormat::default(), 60.0);
    let cmd = [(0u8, ws(0.5, 0.5))];
    assert!(r.send(0.0, &cmd).unwrap());
    r.stop(&[0]).unwrap();
    assert!(r.send(1.0 / 60.0, &cmd).unwrap());
    assert_eq!(link.0.lock().unwrap().len(), 3);
}

/// Garbage arriving all the time is not a live link: the bridge still stops the robots.
#[test]
fn bridge_notices_link_loss_while_garbage_arrives() {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = sock.local_addr().unwrap();
    let quit = AtomicBool::new(false);
    let f = RadioFormat::default();
    let link = MemLink::default();
    let report = std::thread::scope(|s| {
        let mut l = link.clone();
        let (sock, quit) = (&sock, &quit);
        let h = s.spawn(move || {
            run_bridge(
                sock,
                &mut l,
                &BridgeConfig::new(f, Duration::from_millis(100)),
                quit,
                |_| {},
            )
            .unwrap()
        });
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        for _ in 0..3 {
            tx.send_to(&encode(&f, 4, ws(0.3, 0.3)), to).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        let t = Instant::now();
        while t.elapsed() < Duration::from_millis(500) {
            tx.send_to(&[0x13, 0x37, 0x00], to).unwrap();
            std::thread::sleep(Duration::from_millis(5));
        }
        quit.store(true, Ordering::Relaxed);
        h.join().unwrap()
    });
    assert_eq!(report.forwarded, 3);
    assert_eq!(report.link_losses, 1);
    assert!(report.stops >= 2, "{report:?}");
    let stop = encode(&f, 4, WheelSpeeds::STOP);
    assert_eq!(link.0.lock().unwrap().last().unwrap(), &stop);
}

/// A unicast port has one listener (a second is refused, it would take half the datagrams);
/// a multicast group may have several.
#[test]
fn unicast_receivers_do_not_share_a_port() {
    use robosoc_league::udp;
    let free = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = free.local_addr().unwrap().port();
    drop(free);
    let addr: std::net::SocketAddrV4 = format!("127.0.0.1:{port}").parse().unwrap();
    let lo = std::net::Ipv4Addr::LOCALHOST;
    let _first = udp::receiver(addr, lo, Duration::from_millis(5)).unwrap();
    let second = udp::receiver(addr, lo, Duration::from_millis(5));
    assert_eq!(second.unwrap_err().kind(), io::ErrorKind::AddrInUse);
    let free = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = free.local_addr().unwrap().port();
    drop(free);
    let group: std::net::SocketAddrV4 = format!("224.0.0.1:{port}").parse().unwrap();
    let a = udp::receiver(group, lo, Duration::from_millis(5));
    let b = udp::receiver(group, lo, Duration::from_millis(5));
    assert!(a.is_ok() && b.is_ok());
}

// ---------------------------------------------------------------------------------------------
// D3: the bridge parses every datagram and forwards only valid batches, re-framed

/// xorshift bytes: the same noise every run.
fn noise(x: &mut u32, n: usize) -> Vec<u8> {
    (0..n)
        .map(|_| {
            *x ^= *x << 13;
            *x ^= *x >> 17;
            *x ^= *x << 5;
            (*x >> 24) as u8
        })
        .collect()
}

#[test]
fn a_datagram_is_whole_valid_packets_or_nothing() {
    let f = RadioFormat::default();
    let one = encode(&f, 3, ws(0.3, -0.3));
    let two = command(&f, 1);
    assert_eq!(f.parse_datagram(&one).unwrap().len(), 1);
    assert_eq!(
        f.parse_datagram(&two).unwrap(),
        f.decode(&two),
        "a good batch parses as the stream decoder reads it"
    );
    use robosoc_radio::DatagramError as E;
    assert_eq!(f.parse_datagram(&[]), Err(E::Empty));
    // A valid packet inside noise: the stream decoder finds it, the bridge must not.
    let mut x = 99;
    let mut embedded = noise(&mut x, 3);
    embedded.extend_from_slice(&one);
    embedded.extend_from_slice(&[1, 2, 3]);
    assert_eq!(f.decode(&embedded).len(), 1);
    assert_eq!(
        f.parse_datagram(&embedded[1..]),
        Err(E::Packet { index: 0 })
    );
    assert_eq!(
        f.parse_datagram(&embedded),
        Err(E::Length { len: 11, packet: 5 })
    );
    let mut bad = two.clone();
    bad[9] ^= 1;
    assert_eq!(f.parse_datagram(&bad), Err(E::Packet { index: 1 }));
    let twice = [one.clone(), one.clone()].concat();
    assert_eq!(f.parse_datagram(&twice), Err(E::DuplicateId(3)));
    // 257 packets cannot be one batch of distinct robots.
    let long = vec![0u8; 5 * 257];
    assert!(matches!(f.parse_datagram(&long), Err(E::Length { .. })));
}

#[test]
fn allow_list_and_id_parsing() {
    let a = robosoc_radio::parse_allow_list("127.0.0.1, 10.0.0.2:5000,::1").unwrap();
    assert_eq!(a.len(), 3);
    assert_eq!(a[0].port(), 0);
    assert_eq!(a[1].to_string(), "10.0.0.2:5000");
    assert!(robosoc_radio::parse_allow_list("laptop").is_err());
    assert_eq!(
        robosoc_radio::parse_ids("0-2,9,1").unwrap(),
        vec![0, 1, 2, 9]
    );
    for bad in ["", "3-1", "256", "a", "1-"] {
        assert!(robosoc_radio::parse_ids(bad).is_err(), "{bad}");
    }
}

/// The probe's reproduction: a flood of random 64 KB datagrams once put 7.3 MB of noise on
/// the serial port, kept the link "alive" and made the stop go to 125 robots with ids taken
/// from the noise. Now: nothing of it is written, the link counts as lost, and the stop goes
/// to the one robot that was really commanded.
#[test]
fn a_flood_of_random_datagrams_reaches_no_robot() {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = sock.local_addr().unwrap();
    let quit = AtomicBool::new(false);
    let f = RadioFormat::default();
    let link = MemLink::default();
    let config = BridgeConfig::new(f, Duration::from_millis(100));
    let mut sent = 0u64;
    let report = std::thread::scope(|s| {
        let mut l = link.clone();
        let (sock, quit, config) = (&sock, &quit, &config);
        let h = s.spawn(move || run_bridge(sock, &mut l, config, quit, |_| {}).unwrap());
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        let cmd = encode(&f, 4, ws(0.3, 0.3));
        for _ in 0..3 {
            tx.send_to(&cmd, to).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        let mut x = 0xDEAD_BEEF;
        let t = Instant::now();
        while t.elapsed() < Duration::from_millis(600) {
            let mut d = noise(&mut x, 60_000);
            // Valid packets for other robots hidden in the noise, as the old decoder found.
            for (k, id) in [17u8, 80, 200].into_iter().enumerate() {
                let p = encode(&f, id, ws(1.0, 1.0));
                d[1000 + 7 * k..1000 + 7 * k + 5].copy_from_slice(&p);
            }
            tx.send_to(&d, to).unwrap();
            sent += 1;
            std::thread::sleep(Duration::from_millis(2));
        }
        std::thread::sleep(Duration::from_millis(50));
        quit.store(true, Ordering::Relaxed);
        h.join().unwrap()
    });
    assert_eq!(report.forwarded, 3);
    assert_eq!(report.packets, 3);
    assert!(
        report.malformed > 0 && report.malformed <= sent,
        "{report:?}"
    );
    assert_eq!(report.link_losses, 1);
    let stop = encode(&f, 4, WheelSpeeds::STOP);
    let cmd = encode(&f, 4, ws(0.3, 0.3));
    let written = link.0.lock().unwrap();
    assert!(written.len() >= 5, "{report:?}");
    assert!(written[..3].iter().all(|w| w == &cmd));
    assert!(
        written[3..].iter().all(|w| w == &stop),
        "only robot 4 is stopped"
    );
}

/// Senders off the allow-list and ids outside the allowed ones are refused and counted, and
/// do not keep the link alive; a forwarded batch is the bridge's own encoding of it.
#[test]
fn the_bridge_refuses_foreign_senders_and_unknown_ids() {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = sock.local_addr().unwrap();
    let quit = AtomicBool::new(false);
    let f = RadioFormat::default();
    let friend = UdpSocket::bind("127.0.0.1:0").unwrap();
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    let config = BridgeConfig {
        allow: vec![friend.local_addr().unwrap()],
        ids: Some(vec![0, 1]),
        ..BridgeConfig::new(f, Duration::from_secs(5))
    };
    let link = MemLink::default();
    let events = Mutex::new(Vec::<String>::new());
    let report = std::thread::scope(|s| {
        let mut l = link.clone();
        let (sock, quit, config, events) = (&sock, &quit, &config, &events);
        let h = s.spawn(move || {
            run_bridge(sock, &mut l, config, quit, |e| {
                events.lock().unwrap().push(e.to_string())
            })
            .unwrap()
        });
        stranger.send_to(&command(&f, 0), to).unwrap();
        friend.send_to(&encode(&f, 5, ws(0.1, 0.1)), to).unwrap();
        // -128 is one step past full scale: re-framed as -127.
        let mut edge = encode(&f, 1, ws(0.0, 0.0));
        edge[2] = 0x80;
        edge[4] = edge[1] ^ edge[2] ^ edge[3];
        friend.send_to(&edge, to).unwrap();
        std::thread::sleep(Duration::from_millis(100));
        quit.store(true, Ordering::Relaxed);
        h.join().unwrap()
    });
    assert_eq!(
        (report.foreign, report.unknown_ids, report.forwarded),
        (1, 1, 1)
    );
    let written = link.0.lock().unwrap();
    assert_eq!(written.len(), 1);
    assert_eq!(written[0], encode(&f, 1, ws(-1.5, 0.0)));
    let ev = events.lock().unwrap();
    assert!(ev[0].contains("is not on the allow-list"), "{ev:?}");
    assert!(
        ev[1].contains("robot 5 is not one of the allowed ids"),
        "{ev:?}"
    );
}
