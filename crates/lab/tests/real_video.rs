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
