//! The command line: the README's commands, error paths and exit codes.

mod common;
use common::robosoc;

#[test]
fn match_json_twice_is_identical_and_log_info_agrees() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("m.mcap");
    let log_s = log.to_str().unwrap();
    let (code, out1, err) = robosoc(&[
        "match",
        "--seed",
        "7",
        "--duration",
        "10",
        "--json",
        "--log",
        log_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, out2, _) = robosoc(&["match", "--seed", "7", "--duration", "10", "--json"]);
    let a: serde_json::Value = serde_json::from_str(&out1).unwrap();
    let b: serde_json::Value = serde_json::from_str(&out2).unwrap();
    assert_eq!(a["trajectory_hash"], b["trajectory_hash"]);
    assert_eq!(a["score"], b["score"]);
    assert_eq!(a["frames"], 600);
    let (code, info, err) = robosoc(&["log", "info", log_s, "--json"]);
    assert_eq!(code, 0, "{err}");
    let i: serde_json::Value = serde_json::from_str(&info).unwrap();
    assert_eq!(i["frames"], 600);
    assert_eq!(i["trajectory_hash"], a["trajectory_hash"]);
    assert_eq!(i["score"], a["score"]);
    assert_eq!(i["integrity"], "complete");
    // Text output carries the same facts.
    let (_, text, _) = robosoc(&["log", "info", log_s]);
    assert!(text.contains("frames     600"), "{text}");
    // Export writes tidy CSV with one row per robot per frame.
    let csv_dir = dir.path().join("csv");
    let (code, _, err) = robosoc(&["export", log_s, "--csv", csv_dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let truth = std::fs::read_to_string(csv_dir.join("truth.csv")).unwrap();
    assert_eq!(truth.lines().count(), 1 + 600 * 7);
}

#[test]
fn truncated_log_is_reported_and_still_read() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("m.mcap");
    let (code, _, _) = robosoc(&[
        "match",
        "--seed",
        "1",
        "--duration",
        "5",
        "--log",
        log.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let (code, out, _) = robosoc(&["log", "info", cut.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["integrity"].as_str().unwrap().contains("truncated"));
    let frames = v["frames"].as_u64().unwrap();
    assert!(frames > 100 && frames < 300, "{frames}");
}

#[test]
fn snapshot_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("f.png");
    let (code, out, err) = robosoc(&[
        "camera",
        "snapshot",
        "--seed",
        "3",
        "--time",
        "1",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("6 robots"));
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (640, 480));
}

#[test]
fn errors_are_one_clear_line_with_the_right_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(Vec<String>, i32, &str)> = vec![
        (
            vec!["match".into(), "--field".into(), "moon".into()],
            2,
            "unknown field preset 'moon'",
        ),
        (
            vec!["match".into(), "--home".into(), "zidane".into()],
            2,
            "invalid value 'zidane'",
        ),
        (
            vec!["match".into(), "--duration".into(), "abc".into()],
            2,
            "invalid value",
        ),
        (
            vec!["match".into(), "--vision".into(), "sonar".into()],
            2,
            "is not ideal, camera, nodes or ssl-vision:ADDR",
        ),
        (
            vec!["log".into(), "info".into(), "/nonexistent/x.mcap".into()],
            1,
            "cannot open log",
        ),
        (
            vec![
                "scenario".into(),
                "obstacles".into(),
                "--robots".into(),
                "1".into(),
            ],
            2,
            "at least 2 robots",
        ),
        (vec!["scenario".into(), "dance".into()], 2, "invalid value"),
        (
            vec![
                "experiment".into(),
                "saves".into(),
                "--speeds".into(),
                "1,fast".into(),
            ],
            2,
            "'fast' is not a number",
        ),
        (
            vec![
                "match".into(),
                "--home".into(),
                "stbc".into(),
                "--params".into(),
                "/nonexistent/p.toml".into(),
            ],
            1,
            "cannot read /nonexistent/p.toml",
        ),
        (
            vec![
                "camera".into(),
                "snapshot".into(),
                "--out".into(),
                "x.jpg".into(),
            ],
            2,
            ".png",
        ),
        (
            vec![
                "match".into(),
                "--config".into(),
                "/nonexistent.toml".into(),
            ],
            1,
            "cannot read config",
        ),
        (vec!["frobnicate".into()], 2, "unrecognized subcommand"),
        (
            vec![
                "filter".into(),
                "sweep".into(),
                "--target".into(),
                "ball".into(),
            ],
            2,
            "invalid value",
        ),
        (
            vec![
                "filter".into(),
                "sweep".into(),
                "--target".into(),
                "ball-position".into(),
                "--source".into(),
                "video".into(),
            ],
            2,
            "needs the video FILE",
        ),
        (
            vec![
                "filter".into(),
                "sweep".into(),
                "--target".into(),
                "ball-position".into(),
                "--source".into(),
                "video".into(),
                "/nonexistent.mp4".into(),
                "--thresholds".into(),
                "/nonexistent.toml".into(),
            ],
            1,
            "cannot read thresholds",
        ),
        (
            vec![
                "filter".into(),
                "compare".into(),
                "--ball".into(),
                "1.9,0.5".into(),
            ],
            2,
            "stable region",
        ),
        (
            vec![
                "motion".into(),
                "trial".into(),
                "--from".into(),
                "20,25".into(),
                "--to".into(),
                "110,65,0".into(),
            ],
            2,
            "X,Y,DEG",
        ),
        (
            vec![
                "motion".into(),
                "trial".into(),
                "--from".into(),
                "20,25,90".into(),
                "--to".into(),
                "110,65,0".into(),
                "--controller".into(),
                "fuzzy".into(),
            ],
            2,
            "invalid value 'fuzzy'",
        ),
        (
            vec!["match".into(), "--controller".into(), "warp".into()],
            2,
            "invalid value 'warp'",
        ),
    ];
    for (args, code, needle) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (c, _, err) = robosoc(&a);
        assert_eq!(c, code, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // A corrupt file and a bad config file.
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"\x89MCAP0\r\n garbage garbage").unwrap();
    let (c, _, err) = robosoc(&["log", "info", junk.to_str().unwrap()]);
    assert_eq!(c, 1);
    assert_eq!(err.lines().count(), 1, "{err}");
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "seed = \"seven\"").unwrap();
    let (c, _, err) = robosoc(&["match", "--config", cfg.to_str().unwrap()]);
    assert_eq!(c, 2, "{err}");
    assert!(err.starts_with("error: config"), "{err}");
    // An unwritable log path fails before playing.
    let (c, _, err) = robosoc(&[
        "match",
        "--duration",
        "1",
        "--log",
        "/nonexistent/dir/m.mcap",
    ]);
    assert_eq!(c, 1);
    assert!(err.contains("cannot write log"), "{err}");
}

#[test]
fn every_command_has_help_with_an_example() {
    for args in [
        vec!["match", "--help"],
        vec!["camera", "snapshot", "--help"],
        vec!["log", "info", "--help"],
        vec!["export", "--help"],
        vec!["bench", "--help"],
        vec!["filter", "run", "--help"],
        vec!["filter", "sweep", "--help"],
        vec!["filter", "penalty", "--help"],
        vec!["filter", "trajectory", "--help"],
        vec!["filter", "compare", "--help"],
        vec!["motion", "trial", "--help"],
        vec!["motion", "reproduce", "--help"],
        vec!["motion", "tune", "--help"],
        vec!["scenario", "--help"],
        vec!["stats", "--help"],
        vec!["plot", "--help"],
        vec!["import", "epts", "--help"],
        vec!["import", "csv", "--help"],
        vec!["experiment", "saves", "--help"],
        vec!["experiment", "strength", "--help"],
        vec!["experiment", "timing", "--help"],
    ] {
        let (c, out, _) = robosoc(&args);
        assert_eq!(c, 0);
        assert!(out.contains("Example"), "{args:?}");
    }
}

#[test]
fn filter_run_reads_stdin_and_rejects_bad_numbers() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let run = |input: &str| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_robosoc"))
            .args([
                "filter", "run", "--g", "0.8", "--h", "0.2", "--dt", "1", "--x0", "0", "--v0", "0",
                "--json",
            ])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child
            .stdin
            .take()
            .unwrap()
            .write_all(input.as_bytes())
            .unwrap();
        let out = child.wait_with_output().unwrap();
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).to_string(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    // KAT 11.2: the ramp 1..9 ends at x = 8.97568, v = 0.93632.
    let (c, out, _) = run("1 2 3 4 5 6 7 8 9");
    assert_eq!(c, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["x"][8][0].as_f64().unwrap() - 8.97568).abs() < 1e-12);
    assert!((v["v"][8][0].as_f64().unwrap() - 0.93632).abs() < 1e-12);
    let (c, _, err) = run("1 2 three");
    assert_eq!(c, 2);
    assert!(
        err.contains("value 3 ('three')") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn stats_of_a_match_log_add_up_across_windows() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("m.mcap");
    let log_s = log.to_str().unwrap();
    let (c, _, e) = robosoc(&[
        "match",
        "--seed",
        "4",
        "--duration",
        "20",
        "--log",
        log_s,
        "--json",
    ]);
    assert_eq!(c, 0, "{e}");
    let stats = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["stats", log_s, "--json"];
        args.extend_from_slice(extra);
        let (c, out, e) = robosoc(&args);
        assert_eq!(c, 0, "{e}");
        serde_json::from_str(&out).unwrap()
    };
    let whole = stats(&[]);
    let robots = whole["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 6);
    assert_eq!(whole["from_frame"], 0);
    assert_eq!(whole["to_frame"], 1200);
    let first = stats(&["--to", "0:10"]);
    let second = stats(&["--from", "600"]);
    for k in 0..6 {
        for key in ["distance_m", "total_work_j", "active_s", "on_ball_s"] {
            let w = robots[k][key].as_f64().unwrap();
            let a = first["robots"][k][key].as_f64().unwrap();
            let b = second["robots"][k][key].as_f64().unwrap();
            assert!(
                (a + b - w).abs() < 1e-6,
                "robot {k} {key}: {a} + {b} vs {w}"
            );
        }
        assert!(robots[k]["distance_m"].as_f64().unwrap() > 0.1);
    }
    // Every chart is drawn from the same log.
    for (chart, extra, needle) in [
        ("work-intervals", vec!["--intervals", "3"], "home 1"),
        ("work-share", vec![], "%"),
        ("distance", vec![], "interval 4"),
        (
            "compare",
            vec!["--stat", "max_speed"],
            "max_speed per robot",
        ),
        ("series", vec!["--var", "ball.speed"], "ball.speed"),
        ("heatmap", vec!["--object", "home:1"], "home:1"),
        ("trajectories", vec![], "away 2"),
    ] {
        let out = dir.path().join(format!("{chart}.svg"));
        let mut args = vec![
            "plot",
            log_s,
            "--chart",
            chart,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let (c, _, e) = robosoc(&args);
        assert_eq!(c, 0, "{chart}: {e}");
        let svg = std::fs::read_to_string(&out).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains(needle), "{chart}");
    }
    let png = dir.path().join("distance.png");
    let (c, _, e) = robosoc(&[
        "plot",
        log_s,
        "--chart",
        "distance",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    let (c, _, e) = robosoc(&["plot", log_s, "--chart", "series", "--out", "/tmp/x.svg"]);
    assert_eq!(c, 2);
    assert!(e.contains("needs --var"), "{e}");
    let bad = dir.path().join("bad.svg");
    let (c, _, e) = robosoc(&[
        "plot",
        log_s,
        "--chart",
        "compare",
        "--stat",
        "height",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(c, 2);
    assert!(e.contains("not one of") && e.contains("distance_m"), "{e}");
    // Robots that never move do no work: no pie chart is drawn (spec §2.7).
    let idle = dir.path().join("idle.mcap");
    let (c, _, e) = robosoc(&[
        "match",
        "--home",
        "idle",
        "--away",
        "idle",
        "--duration",
        "2",
        "--log",
        idle.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    let (c, _, e) = robosoc(&[
        "plot",
        idle.to_str().unwrap(),
        "--chart",
        "work-share",
        "--source",
        "truth",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(c, 1);
    assert!(e.contains("no pie chart"), "{e}");
    assert!(!bad.exists());
    // CSV: a header and one row per robot; the table names every robot.
    let (_, csv, _) = robosoc(&["stats", log_s, "--csv"]);
    assert_eq!(csv.lines().count(), 7);
    let (_, table, _) = robosoc(&["stats", log_s, "--source", "truth"]);
    assert!(table.contains("positions truth") && table.contains("away"));
    // Bad windows and smoothings are refused.
    for (args, msg) in [
        (
            vec!["stats", log_s, "--from", "0:30"],
            "inside the log's frames",
        ),
        (
            vec!["stats", log_s, "--to", "abc"],
            "not a frame number or mm:ss",
        ),
        (
            vec!["stats", log_s, "--smoothing", "spline"],
            "unknown smoothing",
        ),
    ] {
        let (c, _, e) = robosoc(&args);
        assert_eq!(c, 2, "{args:?}");
        assert!(e.contains(msg), "{e}");
    }
}

#[test]
fn stats_from_the_positions_index_equal_stats_from_the_frames() {
    // A finished log's statistics come from its positions index; the same log cut just before
    // the index (as a crash would leave it) is read frame by frame. Both must say the same.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("m.mcap");
    let (c, _, e) = robosoc(&[
        "match",
        "--seed",
        "6",
        "--duration",
        "30",
        "--log",
        log.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    let bytes = std::fs::read(&log).unwrap();
    let at = bytes
        .windows(18)
        .position(|w| w == b"robosoc/positions/")
        .expect("a finished log has a positions index");
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..at - 29]).unwrap();
    for extra in [
        &[][..],
        &["--from", "0:05", "--to", "1500", "--smoothing", "savgol:4"],
    ] {
        let stats = |p: &std::path::Path| -> serde_json::Value {
            let mut args = vec!["stats", p.to_str().unwrap(), "--json"];
            args.extend_from_slice(extra);
            let (c, out, e) = robosoc(&args);
            assert_eq!(c, 0, "{e}");
            let mut v: serde_json::Value = serde_json::from_str(&out).unwrap();
            v["log"] = serde_json::Value::Null;
            v
        };
        assert_eq!(stats(&log), stats(&cut), "{extra:?}");
    }
    // Issue 19's D5: a damaged index (one flipped byte inside it) made stats exit 1 although
    // every frame is intact; it warns and reads the frames.
    let mut bad = bytes.clone();
    bad[at + 200] ^= 0x55;
    let damaged = dir.path().join("damaged.mcap");
    std::fs::write(&damaged, &bad).unwrap();
    let (c, out, e) = robosoc(&["stats", damaged.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    assert!(
        e.contains("warning:") && e.contains("computed from the frames"),
        "{e}"
    );
    let mut v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(
        v["warnings"].as_array().is_some_and(|w| w.len() == 1),
        "{v}"
    );
    v["log"] = serde_json::Value::Null;
    v.as_object_mut().unwrap().remove("warnings");
    let (_, whole, _) = robosoc(&["stats", log.to_str().unwrap(), "--json"]);
    let mut w: serde_json::Value = serde_json::from_str(&whole).unwrap();
    w["log"] = serde_json::Value::Null;
    assert_eq!(v, w);
}

#[test]
fn the_same_bad_config_gives_the_same_exit_code_in_every_command() {
    // Before: an unreadable config exited 1 in `match` and 2 in `play` and `experiment`. Now
    // an unreadable file is an I/O failure (1) and a file that does not parse a usage error
    // (2), wherever it is given.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "sed = 3\n").unwrap();
    let bad = bad.to_str().unwrap().to_string();
    let commands: Vec<Vec<&str>> = vec![
        vec!["match", "--duration", "1"],
        vec!["play", "--fira", "--seconds", "1"],
        vec!["experiment", "strength", "--seeds", "1"],
        vec!["sim", "serve", "--fira", "--fast", "--duration", "1"],
    ];
    for cmd in &commands {
        for (file, code, text) in [
            (
                "/nonexistent/config.toml",
                1,
                "cannot read config /nonexistent/config.toml",
            ),
            (bad.as_str(), 2, "unknown field"),
        ] {
            let mut args = cmd.clone();
            args.extend(["--config", file]);
            let (got, _, err) = robosoc(&args);
            assert_eq!(got, code, "{args:?}: {err}");
            assert!(err.contains(text), "{args:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{args:?}: one line: {err}");
        }
    }
}

/// `motion field` prints the univector field on a grid: a header, one row per point, the
/// heading along the guide behind the target; bad numbers are usage errors (exit 2).
#[test]
fn motion_field_prints_the_univector_grid() {
    let (code, out, err) = robosoc(&[
        "motion",
        "field",
        "--target",
        "0.2,0",
        "--guide",
        "0",
        "--step",
        "0.1",
        "--area",
        "-0.3,-0.2,0.3,0.2",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "x,y,heading");
    assert_eq!(lines.len(), 1 + 7 * 5);
    // (−0.1, 0): behind the target on the guide line, heading 0.
    let row = lines
        .iter()
        .find(|l| l.starts_with("-0.100000,0.000000,"))
        .expect("the point behind the target");
    let h: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
    assert!(h.abs() < 1e-6, "{row}");
    for bad in [
        vec!["--target", "0.2"],
        vec!["--target", "0.2,nan"],
        vec!["--target", "0,0", "--step", "0"],
        vec!["--target", "0,0", "--area", "1,1,0,0"],
    ] {
        let mut args = vec!["motion", "field"];
        args.extend(bad.iter());
        let (code, _, err) = robosoc(&args);
        assert_eq!(code, 2, "{bad:?}: {err}");
        assert!(err.contains("error"), "{err}");
    }
}

/// `robosoc … | head` (issue 17): a reader that closes the pipe ended the command with a
/// panic and exit code 101; now it ends quietly with success.
#[test]
fn a_closed_stdout_pipe_ends_the_command_quietly() {
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_robosoc"))
        .args(["experiment", "strength", "--seeds", "2", "--duration", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the command prints anything.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `vision detect --annotate out.mp4` wrote 25 fps whatever the source (issue 17); it now keeps
/// the source's rate, and `--csv` writes every frame's detections with times at that rate.
#[test]
fn annotated_video_keeps_the_source_rate_and_csv_has_every_frame() {
    use std::process::Command;
    if Command::new("ffprobe").arg("-version").output().is_err() {
        eprintln!("SKIPPED: ffmpeg/ffprobe not installed (apt-get install ffmpeg)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("robosoc-annotate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("src.mp4");
    let made = Command::new("ffmpeg")
        .args([
            "-v",
            "error",
            "-y",
            "-f",
            "lavfi",
            "-i",
            "testsrc=size=320x240:rate=30",
        ])
        .args(["-frames:v", "12", "-pix_fmt", "yuv420p"])
        .arg(&src)
        .status()
        .unwrap();
    assert!(made.success());
    let data = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data");
    let (out, csv) = (dir.join("out.mp4"), dir.join("det.csv"));
    let (c, _, e) = common::robosoc(&[
        "vision",
        "detect",
        src.to_str().unwrap(),
        "--thresholds",
        data.join("vss-static/thresholds.toml").to_str().unwrap(),
        "--annotate",
        out.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=r_frame_rate,nb_frames",
            "-of",
            "csv=p=0",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "30/1,12");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(robosoc_log::DETECTIONS_HEADER));
    let mut rows = 0;
    for l in lines {
        rows += 1;
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells.len(), 12, "{l}");
        let frame: f64 = cells[0].parse().unwrap();
        let t: f64 = cells[1].parse().unwrap();
        assert!((t - frame / 30.0).abs() < 1e-9, "{l}");
    }
    // The test pattern's colour bars fall into some classes: rows, not only a header.
    assert!(rows > 0);
}

/// Landmark names were found only in the error for a wrong one (issue 17): `vision landmarks`
/// lists every one with its field position and what it is, as a landmarks file to fill in.
#[test]
fn vision_landmarks_lists_every_landmark_as_a_file_to_fill_in() {
    let (c, out, e) = common::robosoc(&["vision", "landmarks", "--field", "vsss-3v3"]);
    assert_eq!(c, 0, "{e}");
    let t: toml::Table = toml::from_str(&out).unwrap();
    assert_eq!(t["field"].as_str(), Some("vsss-3v3"));
    assert!(
        t["camera_height"].as_float().is_some()
            && t["distortion"].as_array().is_some_and(|d| d.is_empty())
    );
    assert_eq!(t["points"].as_array().map(|p| p.len()), Some(1));
    for name in [
        "centre",
        "left-top-corner-end",
        "right-bottom-post",
        "centre-line-top",
        "left-top-goal-area",
        "right-penalty-mark",
        "left-bottom-free-ball",
    ] {
        assert!(
            out.contains(&format!("# {name} ")),
            "{name} missing:\n{out}"
        );
    }
    let (c, _, e) = common::robosoc(&["vision", "landmarks", "--field", "nowhere"]);
    assert_eq!(c, 2, "{e}");
}

/// `vision calibrate IMAGE --landmarks F` prints every landmark's residual, the RMS and the
/// lens, writes OpenCV's form and a check picture; a landmark given twice, a NaN pixel and a
/// zero camera height are refused with one clear message (issue 19's D2 / D9 found NaN hung
/// the solver and a zero height gave NaN coordinates).
#[test]
fn vision_calibrate_fits_landmarks_and_reports_each_residual() {
    let dir = tempfile::tempdir().unwrap();
    let img = dir.path().join("f.png");
    image::RgbImage::from_pixel(640, 480, image::Rgb([30, 30, 30]))
        .save(&img)
        .unwrap();
    let lm = dir.path().join("lm.toml");
    let pts = [
        // 373.33 px per metre, centred: an exact homography.
        ("centre", 319.5, 239.5),
        ("left-top-post", 39.5, 164.833333333333),
        ("left-bottom-post", 39.5, 314.166666666667),
        ("right-top-post", 599.5, 164.833333333333),
        ("right-bottom-post", 599.5, 314.166666666667),
        ("centre-line-top", 319.5, -3.166666666667),
    ];
    let body = |pts: &[(&str, f64, f64)], extra: &str| {
        let mut s = format!("field = \"vsss-3v3\"\n{extra}\n");
        for (n, x, y) in pts {
            // TOML spells NaN `nan`.
            let x = if x.is_nan() {
                "nan".to_string()
            } else {
                x.to_string()
            };
            s += &format!("[[points]]\nname = \"{n}\"\npixel = [{x}, {y}]\n");
        }
        s
    };
    std::fs::write(&lm, body(&pts, "")).unwrap();
    let cv = dir.path().join("cam.yml");
    let check = dir.path().join("check.png");
    let (c, out, e) = common::robosoc(&[
        "vision",
        "calibrate",
        img.to_str().unwrap(),
        "--landmarks",
        lm.to_str().unwrap(),
        "--opencv-out",
        cv.to_str().unwrap(),
        "--annotate",
        check.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    assert!(out.contains("6 landmarks on 640×480"), "{out}");
    assert!(
        out.contains("left-bottom-post") && out.contains("RMS 0.00 px"),
        "{out}"
    );
    let yml = std::fs::read_to_string(&cv).unwrap();
    assert!(yml.starts_with("%YAML:1.0") && yml.contains("distortion_coefficients"));
    assert!(check.exists());
    for (extra, pts2, needle) in [
        (
            "",
            vec![pts[0], pts[1], pts[2], pts[3], pts[0]],
            "given twice",
        ),
        (
            "camera_height = 0.0",
            pts.to_vec(),
            "camera_height must be a positive",
        ),
        (
            "",
            vec![
                pts[0],
                pts[1],
                pts[2],
                ("right-top-post", f64::NAN, 3.0),
                pts[4],
            ],
            "not a finite number",
        ),
        (
            "distortion = [\"k1\", \"k2\", \"k3\", \"p1\", \"p2\", \"centre\"]",
            pts[..5].to_vec(),
            "10 equations for 15 unknowns",
        ),
        (
            "",
            vec![
                pts[0],
                pts[1],
                pts[2],
                ("right-top-post", 900.0, 164.8),
                pts[4],
            ],
            "outside the 640×480 picture",
        ),
    ] {
        std::fs::write(&lm, body(&pts2, extra)).unwrap();
        let (c, _, e) = common::robosoc(&[
            "vision",
            "calibrate",
            img.to_str().unwrap(),
            "--landmarks",
            lm.to_str().unwrap(),
        ]);
        assert_ne!(c, 0);
        assert!(e.contains(needle) && e.lines().count() <= 2, "{extra}: {e}");
    }
}

/// Issue 19's D4: `log repair` writes every frame a damaged log still holds into a complete
/// log, and never writes over its input.
#[test]
fn log_repair_writes_a_complete_log_of_every_readable_frame() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("m.mcap");
    let (c, _, e) = robosoc(&[
        "match",
        "--seed",
        "3",
        "--duration",
        "10",
        "--log",
        log.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    let info = |p: &std::path::Path| -> serde_json::Value {
        let (c, out, e) = robosoc(&["log", "info", p.to_str().unwrap(), "--json"]);
        assert_eq!(c, 0, "{e}");
        serde_json::from_str(&out).unwrap()
    };
    let whole = info(&log);
    assert_eq!(whole["frames"], 600);
    // Damage the middle (a flipped length bit and a smashed frame) and cut the end off.
    let mut bytes = std::fs::read(&log).unwrap();
    let mut chunks = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() && bytes[pos] != 0x0F {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        if bytes[pos] == 0x06 {
            chunks.push(pos);
        }
        pos += 9 + len;
    }
    bytes[chunks[201] + 3] ^= 0x20; // frame 200's length, bit 21
    bytes[chunks[401] + 100] ^= 0xFF; // inside frame 400
    bytes.truncate(chunks[591] + 50); // inside frame 590
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let damaged = info(&bad);
    assert_eq!(damaged["frames"], 600 - 2 - 10, "{damaged}");
    let fixed = dir.path().join("fixed.mcap");
    let (c, out, e) = robosoc(&[
        "log",
        "repair",
        bad.to_str().unwrap(),
        fixed.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(c, 0, "{e}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(r["frames"], 588, "{r}");
    assert_eq!(r["corrupt_regions"], 2, "{r}");
    assert_eq!(r["truncated"], true, "{r}");
    let repaired = info(&fixed);
    assert_eq!(repaired["integrity"], "complete", "{repaired}");
    assert_eq!(repaired["frames"], 588);
    assert_eq!(repaired["home"], whole["home"]);
    assert_eq!(repaired["trajectory_hash"], damaged["trajectory_hash"]);
    // Statistics of the repaired log come from its rebuilt index.
    let (c, _, e) = robosoc(&["stats", fixed.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    assert!(!e.contains("warning"), "{e}");
    // Never onto the input; a file that is not a log is one clear error.
    let (c, _, e) = robosoc(&[
        "log",
        "repair",
        bad.to_str().unwrap(),
        bad.to_str().unwrap(),
    ]);
    assert_eq!(c, 2, "{e}");
    assert!(e.contains("is the input"), "{e}");
    assert_eq!(std::fs::read(&bad).unwrap(), bytes);
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"hello").unwrap();
    let (c, _, e) = robosoc(&[
        "log",
        "repair",
        junk.to_str().unwrap(),
        fixed.to_str().unwrap(),
    ]);
    assert_eq!(c, 1, "{e}");
    assert!(e.contains("not an MCAP file"), "{e}");
    assert_eq!(
        info(&fixed)["frames"],
        588,
        "a failed repair leaves the old output alone"
    );
}

/// D4's "keep today's crash-safety": a match killed with SIGKILL mid-log keeps every frame
/// it had written, contiguous from frame 0 and identical to an uninterrupted run's.
#[cfg(unix)]
#[test]
fn a_match_killed_mid_log_keeps_every_frame_written() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("killed.mcap");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_robosoc"))
        .args([
            "match",
            "--seed",
            "11",
            "--duration",
            "600",
            "--realtime",
            "--log",
        ])
        .arg(&log)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Until the log holds a second or so of frames (real time: 60 a second).
    let t0 = std::time::Instant::now();
    while std::fs::metadata(&log).map_or(0, |m| m.len()) < 150_000 {
        assert!(t0.elapsed().as_secs() < 60, "the match never wrote its log");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let (c, out, e) = robosoc(&["log", "info", log.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    let killed: serde_json::Value = serde_json::from_str(&out).unwrap();
    let n = killed["frames"].as_u64().unwrap();
    assert!(n >= 30, "{killed}");
    assert_eq!(killed["frame_gaps"], 0, "{killed}");
    assert!(
        killed["integrity"]
            .as_str()
            .unwrap()
            .starts_with("recovered (truncated"),
        "{killed}"
    );
    // Every frame whose chunk the process finished writing is read, and what follows the
    // last whole record is at most the one frame it was writing when killed.
    let bytes = std::fs::read(&log).unwrap();
    let (mut pos, mut whole_chunks) = (8usize, 0u64);
    while pos + 9 <= bytes.len() {
        // A chunk being written when killed may still carry the writer's placeholder length
        // (u64::MAX): checked, so it ends the walk instead of overflowing.
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
        let Some(end) = usize::try_from(len)
            .ok()
            .and_then(|l| (pos + 9).checked_add(l))
            .filter(|&e| e <= bytes.len())
        else {
            break;
        };
        whole_chunks += u64::from(bytes[pos] == 0x06);
        pos = end;
    }
    assert_eq!(
        whole_chunks,
        n + 1,
        "the metadata's chunk and one per frame read"
    );
    assert!(
        bytes.len() - pos < 16_384,
        "{} bytes after the last whole record",
        bytes.len() - pos
    );
    let fixed = dir.path().join("fixed.mcap");
    let (c, _, e) = robosoc(&[
        "log",
        "repair",
        log.to_str().unwrap(),
        fixed.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    // The same seed played to the same frame count gives the same frames.
    let full = dir.path().join("full.mcap");
    let secs = format!("{}", n as f64 / 60.0);
    let (c, _, e) = robosoc(&[
        "match",
        "--seed",
        "11",
        "--duration",
        &secs,
        "--log",
        full.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    let (c, out, e) = robosoc(&["log", "info", full.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    let full: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(full["frames"].as_u64(), Some(n), "{full}");
    assert_eq!(full["trajectory_hash"], killed["trajectory_hash"]);
}

/// Issue 19's D14: a referee's placement teleports robots, and the span across it is not
/// motion. In a minute of the demo match (four free balls, a goal kick, a goal and its
/// kick-off) no robot's top speed in `stats`, from any position source, exceeds the profile's
/// 1.6 m/s rim-speed limit; with the log's placement marks erased the same frames give
/// speeds above the limit (2.04 m/s), so the marks are what keeps them out.
#[test]
fn placements_produce_no_speeds_in_statistics() {
    use robosoc_analysis::recording::{report, stats_query, Recording};
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("d14.mcap");
    let log_s = log.to_str().unwrap();
    let (c, _, e) = robosoc(&["match", "--seed", "7", "--duration", "60", "--log", log_s]);
    assert_eq!(c, 0, "{e}");
    let drive_limit = 1.6;
    let contents = robosoc_log::read_log(&log).unwrap();
    let meta = contents.metadata.clone().unwrap();
    let marked = contents.frames.iter().filter(|f| f.repositioned).count();
    assert!(marked >= 6, "only {marked} placements marked");
    let top = |frames: &[robosoc_log::proto::Frame], source: &str| {
        let rec = Recording::build(&meta, frames, source, "robot").unwrap();
        let r = report(&rec, &stats_query(&log, source), None, None).unwrap();
        r.robots
            .iter()
            .map(|l| (l.stats.max_speed, format!("{} {}", l.team, l.id)))
            .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
    };
    for source in ["tracked", "truth", "detections"] {
        let (v, who) = top(&contents.frames, source);
        assert!(
            v > 0.5 && v <= drive_limit,
            "{source}: {who} reaches {v:.2} m/s, above the {drive_limit} m/s drive limit"
        );
        // The command line agrees with the library.
        let (c, out, e) = robosoc(&["stats", log_s, "--source", source, "--json"]);
        assert_eq!(c, 0, "{e}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        let cli_top = j["robots"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["max_speed"].as_f64().unwrap())
            .fold(0.0, f64::max);
        assert!((cli_top - v).abs() < 1e-9, "{source}: {cli_top} vs {v}");
    }
    let mut unmarked = contents.frames.clone();
    for f in &mut unmarked {
        f.repositioned = false;
    }
    let (v, who) = top(&unmarked, "truth");
    assert!(
        v > drive_limit,
        "without the marks {who} reaches only {v:.2} m/s: the test no longer sees placements"
    );
}
