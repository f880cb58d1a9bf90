//! The web app's server (`robosoc serve LOG`, `robosoc match --serve`) over plain HTTP: the API
//! answers what the CLI says about the same log, on a simulated match and on the imported Metrica
//! sample (skipped with a message when ../shared is absent); bad input is one clear error.

mod common;
use common::{robosoc, shared, start};

use serde_json::Value;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

fn get(addr: &str, path: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    let out = String::from_utf8_lossy(&out).into_owned();
    let code = out[9..12].parse().unwrap();
    let (head, body) = out.split_once("\r\n\r\n").unwrap();
    // Chunked bodies (streamed answers) are reassembled.
    let body = if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        let mut b = String::new();
        let mut rest = body;
        while let Some((len, tail)) = rest.split_once("\r\n") {
            let n = usize::from_str_radix(len.trim(), 16).unwrap_or(0);
            if n == 0 {
                break;
            }
            b.push_str(&tail[..n]);
            rest = &tail[n + 2..];
        }
        b
    } else {
        body.to_string()
    };
    (code, body)
}

fn json(addr: &str, path: &str) -> Value {
    let (code, body) = get(addr, path);
    assert_eq!(code, 200, "{path}: {body}");
    serde_json::from_str(&body).unwrap()
}

fn cli_json(args: &[&str]) -> Value {
    let (c, out, e) = robosoc(args);
    assert_eq!(c, 0, "{e}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn a_served_log_answers_as_the_cli_does() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("m.mcap");
    let log_s = log.to_str().unwrap();
    let (c, _, e) = robosoc(&["match", "--seed", "4", "--duration", "12", "--log", log_s]);
    assert_eq!(c, 0, "{e}");
    let srv = start(&["serve", log_s, "--addr", "127.0.0.1:0"]);
    let a = srv.addr.as_str();
    let (code, page) = get(a, "/");
    assert_eq!(code, 200);
    assert!(page.contains("robosoc"));
    let meta = json(a, "/api/meta");
    assert_eq!(meta["first"], 0);
    assert_eq!(meta["last"], 719);
    assert_eq!(meta["runs"], serde_json::json!([[0, 719]]));
    assert_eq!(meta["live"], false);
    assert_eq!(meta["field"]["length"], 1.5);
    // Frames carry the logged tracked poses.
    let f = json(a, "/api/frames?from=300&to=302");
    let frames = f["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    assert_eq!(frames[0]["n"], 300);
    assert_eq!(frames[0]["objects"].as_array().unwrap().len(), 7);
    // Statistics: the same JSON as `robosoc stats --json`, for the whole match and a window.
    assert_eq!(json(a, "/api/stats"), cli_json(&["stats", log_s, "--json"]));
    assert_eq!(
        json(
            a,
            "/api/stats?from=0:02&to=500&smoothing=gh:0.6,0.4&source=truth"
        ),
        cli_json(&[
            "stats",
            log_s,
            "--json",
            "--from",
            "0:02",
            "--to",
            "500",
            "--smoothing",
            "gh:0.6,0.4",
            "--source",
            "truth"
        ])
    );
    // Charts are SVG; the CLI draws the same chart to the same text.
    let (code, svg) = get(a, "/api/chart?chart=distance");
    assert_eq!(code, 200);
    let out = dir.path().join("d.svg");
    let (c, _, e) = robosoc(&[
        "plot",
        log_s,
        "--chart",
        "distance",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    assert_eq!(svg, std::fs::read_to_string(&out).unwrap());
    for chart in ["work-intervals", "work-share", "heatmap", "trajectories"] {
        let (code, svg) = get(a, &format!("/api/chart?chart={chart}&from=60&to=600"));
        assert_eq!(code, 200, "{chart}: {svg}");
        assert!(svg.starts_with("<svg"), "{chart}");
    }
    // Bad requests: one clear message each, and the server keeps serving.
    for (path, want) in [
        ("/api/stats?from=0:99", "seconds"),
        ("/api/stats?source=video", "source"),
        ("/api/stats?to=99999", "inside the log"),
        ("/api/chart?chart=pie", "not one of"),
        ("/api/chart?chart=series&var=ball.mass", "unknown variable"),
        ("/api/frames?from=10&to=5", "empty"),
    ] {
        let (code, body) = get(a, path);
        assert_eq!(code, 400, "{path}");
        assert!(body.contains(want), "{path}: {body}");
    }
    let mut s = TcpStream::connect(a).unwrap();
    s.write_all(b"\x00\x01garbage\r\n\r\n").unwrap();
    let mut junk = Vec::new();
    let _ = s.read_to_end(&mut junk);
    assert_eq!(
        get(a, "/api/meta").0,
        200,
        "still serving after a malformed request"
    );
}

#[test]
fn the_imported_metrica_sample_is_served_with_its_frame_gap() {
    let data = shared().join("data/tracking/metrica_epts_tracking.txt");
    let meta = shared().join("data/tracking/metrica_epts_metadata.xml");
    if !data.exists() {
        eprintln!("SKIPPED: {} not found (set ROBOSOC_SHARED)", data.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("metrica.mcap");
    let log_s = log.to_str().unwrap();
    let (c, _, e) = robosoc(&[
        "import",
        "epts",
        data.to_str().unwrap(),
        "--meta",
        meta.to_str().unwrap(),
        "--out",
        log_s,
    ]);
    assert_eq!(c, 0, "{e}");
    let srv = start(&["serve", log_s, "--addr", "127.0.0.1:0"]);
    let a = srv.addr.as_str();
    let m = json(a, "/api/meta");
    assert_eq!(m["runs"], serde_json::json!([[0, 49], [200, 249]]));
    assert_eq!(m["frame_rate"], 25.0);
    assert_eq!(m["field"]["length"], 105.0);
    // The sample's frames 450–499 and 650–699, numbered from the first: a window over the gap
    // returns only the frames that exist.
    let f = json(a, "/api/frames?from=40&to=210");
    let numbers: Vec<u64> = f["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["n"].as_u64().unwrap())
        .collect();
    assert_eq!(numbers, (40..50).chain(200..210).collect::<Vec<_>>());
    // The 19 players with data in the sample, and the ball.
    assert_eq!(f["frames"][0]["objects"].as_array().unwrap().len(), 20);
    assert_eq!(json(a, "/api/stats"), cli_json(&["stats", log_s, "--json"]));
    let (code, svg) = get(a, "/api/chart?chart=heatmap&object=home:1");
    assert_eq!(code, 200, "{svg}");
    assert!(svg.contains("Where home:1 was"));
}

#[test]
fn real_time_mode_ends_with_the_offline_statistics() {
    // Spec §2.10 #12: the final real-time statistics equal the off-line ones for the same log.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("live.mcap");
    let log_s = log.to_str().unwrap();
    let srv = start(&[
        "match",
        "--seed",
        "2",
        "--duration",
        "3",
        "--log",
        log_s,
        "--serve",
        "127.0.0.1:0",
    ]);
    let a = srv.addr.as_str();
    let t0 = Instant::now();
    let mut seen_live = false;
    loop {
        let m = json(a, "/api/meta");
        if m["live"] == true && m["count"].as_u64().unwrap() > 0 {
            seen_live = true;
            // Statistics are available while the match is played.
            let s = json(a, "/api/stats");
            assert_eq!(s["robots"].as_array().unwrap().len(), 6);
        }
        if m["finished"] == true {
            assert_eq!(m["last"], 179);
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "the match ends");
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(seen_live, "the match was seen live");
    // Played in real time: 3 simulated seconds took at least about 3 s of wall clock.
    assert!(t0.elapsed() > Duration::from_millis(2500));
    let live = json(a, "/api/stats");
    let mut off = cli_json(&["stats", log_s, "--json"]);
    off["log"] = live["log"].clone();
    assert_eq!(live, off);
}

#[test]
fn bad_serve_arguments_are_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.mcap");
    let (c, _, e) = robosoc(&["serve", missing.to_str().unwrap(), "--addr", "127.0.0.1:0"]);
    assert_eq!(c, 1);
    assert!(e.contains("cannot open log"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    let (c, _, e) = robosoc(&["serve"]);
    assert_eq!(c, 2, "{e}");
    let (c, _, e) = robosoc(&["serve", "x.mcap", "--seed", "3"]);
    assert_eq!(c, 2);
    assert!(e.contains("--live"), "{e}");
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, b"not a log").unwrap();
    let (c, _, e) = robosoc(&["serve", bad.to_str().unwrap(), "--addr", "127.0.0.1:0"]);
    assert_eq!(c, 1, "{e}");
    let log = dir.path().join("m.mcap");
    let (c, _, e) = robosoc(&["match", "--duration", "1", "--log", log.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    let (c, _, e) = robosoc(&["serve", log.to_str().unwrap(), "--addr", "localhost"]);
    assert_eq!(c, 1);
    assert!(e.contains("not an address"), "{e}");
    let srv = start(&["serve", log.to_str().unwrap(), "--addr", "127.0.0.1:0"]);
    let (c, _, e) = robosoc(&["serve", log.to_str().unwrap(), "--addr", &srv.addr]);
    assert_eq!(c, 1);
    assert!(e.contains("cannot listen"), "{e}");
    let (c, _, e) = robosoc(&["match", "--duration", "1", "--serve", &srv.addr]);
    assert_eq!(c, 1);
    assert!(e.contains("cannot listen"), "{e}");
}
