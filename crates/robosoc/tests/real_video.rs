//! The real VSS recording in ../shared/data/video (skipped with a message when it, or ffmpeg, is
//! absent): with the committed thresholds every robot and the ball are found in ≥ 99 % of frames.

use std::path::PathBuf;

fn shared() -> PathBuf {
    match std::env::var_os("ROBOSOC_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    }
}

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
    let th = robosoc::vision_cli::ThresholdsFile::load(&data.join("thresholds.toml")).unwrap();
    let report = robosoc::vision_cli::detect(
        &video,
        &th,
        Some(&data.join("landmarks.toml")),
        "vsss-3v3",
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
