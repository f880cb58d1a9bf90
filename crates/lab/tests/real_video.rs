//! The real VSS recording in ../shared/data/video (skipped with a message when it, or ffmpeg, is
//! absent): with the committed thresholds every robot and the ball are found in ≥ 99 % of frames.

/// The shared data folder: $ROBOSOC_SHARED, or ../shared beside the checkout.
fn shared() -> PathBuf {
    match std::env::var_os("ROBOSOC_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    }
}

use std::path::PathBuf;

#[test]
fn real_static_scene_all_objects_found() {
    let video = shared().join("data/video/vss-static-640x480.mp4");
    if !video.exists() {
        eprintln!(
            "SKIPPED: {} not found (set ROBOSOC_SHARED to the shared folder)",
            video.display()
        );
        return;
    }
    if std::process::Command::new("ffprobe")
        .arg("-version")
        .output()
        .is_err()
    {
        eprintln!("SKIPPED: ffmpeg/ffprobe not installed (apt-get install ffmpeg)");
        return;
    }
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/vss-static");
    let th = robosoc_vision::files::ThresholdsFile::load(&data.join("thresholds.toml")).unwrap();
    let report = robosoc_runtime::detect::detect(
        &video,
        &th,
        robosoc_runtime::detect::Mapping::Landmarks(&data.join("landmarks.toml")),
        None,
        None,
        false,
    )
    .unwrap();
    assert_eq!(report.frames, 375);
    let names: Vec<_> = report.stats.iter().map(|s| s.object.as_str()).collect();
    assert_eq!(
        names,
        ["ball", "away0", "away1", "away2", "home0", "home1", "home2"]
    );
    for s in &report.stats {
        assert!(
            s.found >= 0.99,
            "{} found in {:.1} % of frames",
            s.object,
            s.found * 100.0
        );
        // A static scene: real noise moves a detection by well under a centimetre.
        assert!(
            s.jitter_mm[0] < 5.0 && s.jitter_mm[1] < 5.0,
            "{} jitter {:?}",
            s.object,
            s.jitter_mm
        );
    }
}

/// The league's full tag set (10 blue, 10 yellow two-patch tags, drawn upright in two rows
/// in id order): every tag decoded with its team and id in every frame, each at its place in
/// the rows, and every heading pointing down the picture (from the team bar to the id
/// patches), as the tags are drawn.
#[test]
fn the_league_tag_set_is_decoded_in_every_frame() {
    let video = shared().join("data/video/vss-tag-set-1280x720.mp4");
    if !video.exists() || !ffmpeg() {
        eprintln!("SKIPPED: the tag-set video or ffmpeg is absent");
        return;
    }
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/vss-tag-set");
    let th = robosoc_vision::files::ThresholdsFile::load(&data.join("thresholds.toml")).unwrap();
    let report = robosoc_runtime::detect::detect(
        &video,
        &th,
        robosoc_runtime::detect::Mapping::Flat(536.0),
        None,
        None,
        false,
    )
    .unwrap();
    assert_eq!(report.frames, 125);
    assert_eq!(report.duplicate_ids, 0);
    for d in &report.detections {
        assert!(d.balls.is_empty());
        for (list, row_y) in [(&d.robots_home, 0.32), (&d.robots_away, 0.16)] {
            let ids: Vec<_> = list.iter().map(|r| r.robot_id).collect();
            assert_eq!(
                ids,
                (0..10).map(Some).collect::<Vec<_>>(),
                "frame {}",
                d.frame_number
            );
            let mut last_x = f64::NEG_INFINITY;
            for r in list.iter() {
                // Ids run left to right along each row, as drawn.
                assert!(r.x > last_x + 0.08, "{r:?}");
                last_x = r.x;
                assert!((r.y - row_y).abs() < 0.01, "{r:?}");
                let heading = r.orientation.unwrap().to_degrees();
                assert!((heading + 90.0).abs() < 8.0, "{r:?}");
            }
        }
    }
}

/// The real field with mixed patterns (`vss-static-5v5-1047x730.mp4`) against our own labels
/// (tests/data/vss-static-5v5/labels.toml): in every frame exactly the labelled robots and the
/// ball — right team, right id (the two-patch tag by its colour pair and order), centre within
/// 6 px, heading within 20° — and nothing else; the lens fit's residuals are small.
#[test]
fn the_real_mixed_pattern_field_matches_our_labels() {
    let video = shared().join("data/video/vss-static-5v5-1047x730.mp4");
    if !video.exists() || !ffmpeg() {
        eprintln!("SKIPPED: the 5 v 5 clip or ffmpeg is absent");
        return;
    }
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/vss-static-5v5");
    let labels: toml::Table =
        toml::from_str(&std::fs::read_to_string(data.join("labels.toml")).unwrap()).unwrap();
    let px = |v: &toml::Value| -> [f64; 2] {
        let a = v.as_array().unwrap();
        [
            a[0].as_integer().unwrap() as f64,
            a[1].as_integer().unwrap() as f64,
        ]
    };
    let ball = px(&labels["ball"]["pixel"]);
    let robots: Vec<(String, u32, [f64; 2], f64)> = labels["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["team"].as_str().unwrap().to_string(),
                r["id"].as_integer().unwrap() as u32,
                px(&r["pixel"]),
                r["heading"].as_integer().unwrap() as f64,
            )
        })
        .collect();
    let lm = data.join("landmarks.toml");
    let (cal, _) = robosoc_vision::files::load_landmarks(&lm, 1047, 730).unwrap();
    assert!(
        cal.rms_pixels < 3.0 && cal.rms_error < 0.005,
        "{} px",
        cal.rms_pixels
    );
    let th = robosoc_vision::files::ThresholdsFile::load(&data.join("thresholds.toml")).unwrap();
    let report = robosoc_runtime::detect::detect(
        &video,
        &th,
        robosoc_runtime::detect::Mapping::Landmarks(&lm),
        None,
        None,
        false,
    )
    .unwrap();
    assert_eq!(report.frames, 250);
    assert_eq!(report.duplicate_ids, 0);
    let near =
        |a: [f64; 2], b: [f32; 2], tol: f64| (a[0] - b[0] as f64).hypot(a[1] - b[1] as f64) <= tol;
    for d in &report.detections {
        assert_eq!(d.balls.len(), 1, "frame {}", d.frame_number);
        assert!(near(ball, [d.balls[0].pixel_x, d.balls[0].pixel_y], 6.0));
        let seen: Vec<(&str, &robosoc_vision::DetectionRobot)> = d
            .robots_home
            .iter()
            .map(|r| ("home", r))
            .chain(d.robots_away.iter().map(|r| ("away", r)))
            .collect();
        assert_eq!(
            seen.len(),
            robots.len(),
            "frame {}: {seen:?}",
            d.frame_number
        );
        for (team, id, pixel, heading) in &robots {
            let (_, r) = seen
                .iter()
                .find(|(t, r)| t == team && r.robot_id == Some(*id))
                .unwrap_or_else(|| panic!("frame {}: no {team}{id}", d.frame_number));
            assert!(
                near(*pixel, [r.pixel_x, r.pixel_y], 6.0),
                "{team}{id}: {r:?}"
            );
            let err = robosoc_geom::normalize_angle(r.orientation.unwrap() - heading.to_radians());
            assert!(err.abs() < 20f64.to_radians(), "{team}{id}: {r:?}");
        }
    }
}

fn ffmpeg() -> bool {
    std::process::Command::new("ffprobe")
        .arg("-version")
        .output()
        .is_ok()
}

#[test]
fn real_static_scene_filter_sweep_reproduces_the_field_alternation() {
    let video = shared().join("data/video/vss-static-640x480.mp4");
    if !video.exists()
        || std::process::Command::new("ffprobe")
            .arg("-version")
            .output()
            .is_err()
    {
        eprintln!("SKIPPED: the real recording or ffmpeg is absent");
        return;
    }
    use robosoc_lab::filter_sweep::{sweep, Scan, Source, Target};
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/vss-static");
    let th = robosoc_vision::files::ThresholdsFile::load(&data.join("thresholds.toml")).unwrap();
    let src = Source::Video {
        path: video,
        thresholds: Box::new(th),
        landmarks: Some(data.join("landmarks.toml")),
        preset: "vsss-3v3".into(),
        object: "ball".into(),
    };
    let r = sweep(
        &src,
        Target::BallPosition,
        Scan::Fields,
        200,
        None,
        |_, _| {},
    )
    .unwrap();
    assert_eq!(r.pairs.len(), 99);
    assert_eq!(r.samples, 200);
    let p = r
        .pairs
        .iter()
        .find(|p| (p.g - 0.6).abs() < 1e-9 && (p.h - 0.4).abs() < 1e-9)
        .unwrap();
    assert!(p.detected > 0.99);
    // Separate fields sample alternate rows: the still ball's y jumps every field (the
    // thesis's odd/even effect), x hardly moves, and g=0.6, h=0.4 removes most of the jump.
    assert!(
        p.y.avg_raw > 1.0 && p.y.avg_raw > 10.0 * p.x.avg_raw,
        "{p:?}"
    );
    assert!(p.y.avg_filtered < 0.5 * p.y.avg_raw, "{p:?}");
    // The thesis's selection rule picks g=0.6, h=0.4 for y on the real recording too.
    let y = r.crossings.iter().find(|c| c.channel == "y").unwrap();
    assert_eq!(y.chosen, Some((0.6, 0.4)));
    // Table 5.9: full frames vary far less than separate fields.
    assert!(r.scan_modes[0].frames[0] < 0.5 * r.scan_modes[0].fields[0]);
}
