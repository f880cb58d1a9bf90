//! Real tracking data into match logs: the Metrica Sports EPTS sample in ../shared (skipped
//! with a message when absent) and a plain CSV, then statistics on them.

mod common;
use common::{robosoc, shared};

#[test]
fn metrica_epts_sample_imports_with_its_frame_gap_and_gives_human_statistics() {
    let data = shared().join("data/tracking/metrica_epts_tracking.txt");
    let meta = shared().join("data/tracking/metrica_epts_metadata.xml");
    if !data.exists() {
        eprintln!("SKIPPED: {} not found (set ROBOSOC_SHARED)", data.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("metrica.mcap");
    let (c, out, e) = robosoc(&[
        "import",
        "epts",
        data.to_str().unwrap(),
        "--meta",
        meta.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(c, 0, "{e}");
    let s: serde_json::Value = serde_json::from_str(&out).unwrap();
    // Frames 450–499 and 650–699 of the match: 100 frames and a 150-frame gap.
    assert_eq!(s["frames"], 100);
    assert_eq!(s["missing_frames"], 150);
    assert_eq!(s["players"], serde_json::json!([11, 11]));
    assert_eq!(s["pitch"], serde_json::json!([105.0, 68.0]));
    let (c, out, e) = robosoc(&["stats", log.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    let st: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(st["preset"], "human");
    assert_eq!(st["frame_rate"], 25.0);
    let robots = st["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 19, "players with data in the sample");
    for r in robots {
        // Footballers: top speeds between a walk and a sprint, distances of metres in 4 s.
        let v = r["max_speed"].as_f64().unwrap();
        let d = r["distance_m"].as_f64().unwrap();
        assert!(v > 0.5 && v < 12.0, "{r}");
        assert!(d > 1.0 && d < 40.0, "{r}");
    }
}

#[test]
fn csv_positions_import_and_a_constant_speed_run_is_measured() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("p.csv");
    // home:1 runs at 5 m/s for 10 s at 25 Hz; away:1 stands; the ball is 0.5 m from away:1.
    let mut text = String::from("frame,object,x,y\n");
    for f in 0..=250 {
        text.push_str(&format!("{f},home:1,{},0\n", -20.0 + 5.0 * f as f64 / 25.0));
        text.push_str(&format!("{f},away:1,10,5\n"));
        text.push_str(&format!("{f},ball,10.5,5\n"));
    }
    std::fs::write(&csv, text).unwrap();
    let log = dir.path().join("p.mcap");
    let (c, _, e) = robosoc(&[
        "import",
        "csv",
        csv.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
        "--rate",
        "25",
    ]);
    assert_eq!(c, 0, "{e}");
    let (c, out, e) = robosoc(&["stats", log.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    let st: serde_json::Value = serde_json::from_str(&out).unwrap();
    let runner = &st["robots"][0];
    assert_eq!(runner["team"], "home");
    assert!(
        (runner["distance_m"].as_f64().unwrap() - 50.0).abs() < 0.5,
        "{runner}"
    );
    assert!(
        (runner["max_speed"].as_f64().unwrap() - 5.0).abs() < 0.05,
        "{runner}"
    );
    let stander = &st["robots"][1];
    assert_eq!(stander["distance_m"], 0.0);
    assert_eq!(stander["on_ball_pct"], 100.0);
    // Malformed rows are one clear error.
    std::fs::write(&csv, "frame,object,x,y\n0,home:1,abc,0\n").unwrap();
    let (c, _, e) = robosoc(&[
        "import",
        "csv",
        csv.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
    ]);
    assert_eq!(c, 1);
    assert!(e.contains(":2: x: 'abc' is not a number"), "{e}");
}

/// Issue 19's D16: real tracking data with gaps in its frame numbers (200 frames spread over
/// 4 630..265 050) became a 241.6 MB log of empty frames, "0 skipped"; an empty x/y (pandas'
/// NaN) was an error without the field's name while `nan` became a visible player at NaN;
/// duplicate rows were taken. Gaps stay gaps, untracked rows are counted, duplicates refused.
#[test]
fn csv_gaps_stay_gaps_and_untracked_rows_are_counted() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("g.csv");
    let mut text = String::from("frame,object,x,y\n");
    for k in 0..200u64 {
        let f = 4630 + k * 1308;
        text.push_str(&format!("{f},home:1,{},0\n", k as f64 * 0.01));
        text.push_str(&format!("{f},ball,1,1\n"));
    }
    text.push_str("4630,away:2,,\n4630,away:3,nan,nan\n");
    std::fs::write(&csv, &text).unwrap();
    let log = dir.path().join("g.mcap");
    let import = |csv: &std::path::Path| {
        robosoc(&[
            "import",
            "csv",
            csv.to_str().unwrap(),
            "--out",
            log.to_str().unwrap(),
            "--rate",
            "25",
            "--json",
        ])
    };
    let (c, out, e) = import(&csv);
    assert_eq!(c, 0, "{e}");
    let s: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(s["frames"], 200);
    assert_eq!(s["missing_frames"], (199 * 1308 + 1 - 200) as u64);
    assert_eq!(s["untracked_rows"], 2);
    assert!(std::fs::metadata(&log).unwrap().len() < 1_000_000);
    let (c, info, e) = robosoc(&["log", "info", log.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    let info: serde_json::Value = serde_json::from_str(&info).unwrap();
    assert_eq!(info["frames"], 200, "{info}");
    // No player at NaN: the untracked ones are not in the log at all.
    let (c, st, e) = robosoc(&["stats", log.to_str().unwrap(), "--json"]);
    assert_eq!(c, 0, "{e}");
    assert!(!st.contains("NaN") && !st.contains("null"), "{st}");
    // A duplicate row is refused, naming the line.
    std::fs::write(&csv, "frame,object,x,y\n0,home:1,1,1\n0,home:1,2,2\n").unwrap();
    let (c, _, e) = import(&csv);
    assert_eq!(c, 1);
    assert!(e.contains(":3: home:1 appears twice in frame 0"), "{e}");
}

/// D16's last part: the human preset's 12 m/s jump limit is an option, `--max-speed`.
#[test]
fn the_jump_limit_is_an_option() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("j.csv");
    // A 5 m/s run along a 105 m pitch with one 0.8 m glitch sideways: 11.2 m/s against the
    // sample two frames before (the limit compares samples of one field parity), under the
    // preset's 12 m/s, so it counts as motion unless the limit is lowered.
    let mut text = String::from("frame,object,x,y\n");
    for f in 0..=250 {
        let y = if f == 120 { 0.8 } else { 0.0 };
        text.push_str(&format!(
            "{f},home:1,{},{y}\n",
            -20.0 + 5.0 * f as f64 / 25.0
        ));
        text.push_str(&format!("{f},ball,40,30\n"));
    }
    std::fs::write(&csv, text).unwrap();
    let log = dir.path().join("j.mcap");
    let (c, _, e) = robosoc(&[
        "import",
        "csv",
        csv.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
        "--rate",
        "25",
        "--pitch",
        "105x68",
    ]);
    assert_eq!(c, 0, "{e}");
    let top_speed = |extra: &[&str]| {
        let mut args = vec!["stats", log.to_str().unwrap(), "--json"];
        args.extend_from_slice(extra);
        let (c, out, e) = robosoc(&args);
        assert_eq!(c, 0, "{e}");
        let st: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(st["preset"], "human");
        st["robots"][0]["max_speed"].as_f64().unwrap()
    };
    // Kept, the glitch shows in the centred ±5-frame derivative as 0.8 m / 0.4 s = 2 m/s
    // sideways: top speed √(5² + 2²) = 5.39 m/s. Dropped (and filled in), it is 5 m/s.
    let kept = top_speed(&[]);
    let dropped = top_speed(&["--max-speed", "8"]);
    assert!((kept - 29f64.sqrt()).abs() < 0.01, "{kept}");
    assert!((dropped - 5.0).abs() < 0.01, "{dropped}");
    for bad in ["--max-speed=0", "--max-speed=-1", "--max-speed=nan"] {
        let (c, _, e) = robosoc(&["stats", log.to_str().unwrap(), bad]);
        assert_eq!(c, 2, "{bad}: {e}");
        assert!(e.contains("--max-speed must be a positive number"), "{e}");
    }
}
