//! Log round trip, truncation and corruption recovery.

use proptest::prelude::*;
use robosoc_log::proto::{BallState, Frame, Metadata, RobotState, Team};
use robosoc_log::{read_log, LogReader, LogWriter, TrajectoryHasher};
use std::path::Path;

fn frame(n: u64) -> Frame {
    Frame {
        frame_number: n,
        sim_time: n as f64 / 60.0,
        capture_time: n as f64 / 60.0,
        parity: (n % 2) as u32,
        truth_robots: (0..6)
            .map(|k| RobotState {
                team: if k < 3 {
                    Team::Home as i32
                } else {
                    Team::Away as i32
                },
                id: k % 3,
                x: (n as f64 * 0.01 + k as f64).sin(),
                y: (n as f64 * 0.02).cos(),
                theta: 0.1 * k as f64,
                ..Default::default()
            })
            .collect(),
        truth_ball: Some(BallState {
            x: n as f64 * 1e-3,
            y: -0.2,
            ..Default::default()
        }),
        score_home: (n / 100) as u32,
        ..Default::default()
    }
}

fn write(path: &Path, n: u64) -> Vec<Frame> {
    let meta = Metadata {
        seed: 7,
        home_team: "chaser".into(),
        frame_rate: 60.0,
        ..Default::default()
    };
    let mut w = LogWriter::create(path, &meta).unwrap();
    let frames: Vec<_> = (0..n).map(frame).collect();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    w.finish().unwrap();
    frames
}

#[test]
fn round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 500);
    let log = read_log(&path).unwrap();
    assert!(log.recovery.clean(), "{:?}", log.recovery);
    assert_eq!(log.metadata.unwrap().seed, 7);
    assert_eq!(log.frames, frames);
    // The file is also valid MCAP for other readers: the mcap crate reads every message.
    let bytes = std::fs::read(&path).unwrap();
    let n = mcap::MessageStream::new(&bytes).unwrap().count();
    assert_eq!(n, 501);
}

#[test]
fn hash_depends_on_trajectory() {
    let mut a = TrajectoryHasher::new();
    let mut b = TrajectoryHasher::new();
    for n in 0..10 {
        a.add(&frame(n));
        let mut f = frame(n);
        if n == 9 {
            f.truth_ball.as_mut().unwrap().x += 1e-12;
        }
        b.add(&f);
    }
    assert_ne!(a.hex(), b.hex());
    assert_eq!(a.hex().len(), 16);
}

#[test]
fn garbage_and_empty_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("junk.mcap");
    std::fs::write(&p, b"hello, this is not a log").unwrap();
    let e = LogReader::open(&p).err().unwrap().to_string();
    assert!(e.contains("not an MCAP file"), "{e}");
    std::fs::write(&p, b"").unwrap();
    assert!(LogReader::open(&p).is_err());
    let e = LogReader::open(&dir.path().join("missing.mcap"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("cannot open log"), "{e}");
}

#[test]
fn corruption_in_the_middle_loses_only_the_damaged_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 300);
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    for b in &mut bytes[mid..mid + 40] {
        *b = 0xA5;
    }
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let log = read_log(&bad).unwrap();
    assert!(!log.recovery.corrupt_regions.is_empty());
    assert!(log.frames.len() >= 298, "recovered {}", log.frames.len());
    for f in &log.frames {
        assert_eq!(f, &frames[f.frame_number as usize]);
    }
    assert_eq!(log.frames.last().unwrap().frame_number, 299);
}

fn check_truncated(bytes: &[u8], cut: usize, frames: &[Frame], dir: &Path) -> Option<usize> {
    let p = dir.join(format!("cut{cut}.mcap"));
    std::fs::write(&p, &bytes[..cut]).unwrap();
    let (meta_end, ends) = read_offsets(bytes);
    match read_log(&p) {
        Ok(log) => {
            assert!(!log.recovery.complete);
            // Every frame that lies completely before the cut is recovered, exactly.
            for (i, f) in log.frames.iter().enumerate() {
                assert_eq!(f, &frames[i]);
            }
            assert_eq!(
                log.frames.len(),
                ends.iter().filter(|&&end| end <= cut).count()
            );
            Some(log.frames.len())
        }
        Err(e) => {
            // Only a cut inside the header or the metadata may leave nothing to read.
            assert!(
                cut < meta_end,
                "cut at {cut} (metadata ends at {meta_end}) gave error {e}"
            );
            None
        }
    }
}

/// A file cut inside its closing magic, after the footer, is truncated, not complete (the
/// property test found a one-byte cut read as a complete file); every frame is still read.
#[test]
fn a_cut_in_the_closing_magic_is_a_truncated_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 120);
    let bytes = std::fs::read(&path).unwrap();
    for cut in bytes.len() - 7..bytes.len() {
        assert_eq!(check_truncated(&bytes, cut, &frames, dir.path()), Some(120));
    }
    let whole = read_log(&path).unwrap();
    assert!(whole.recovery.clean());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn truncation_recovers_every_complete_frame(frac in 0.0f64..1.0) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.mcap");
        let frames = write(&path, 120);
        let bytes = std::fs::read(&path).unwrap();
        let cut = ((bytes.len() as f64) * frac) as usize;
        check_truncated(&bytes, cut, &frames, dir.path());
    }
}

/// End offset of the metadata record and of every frame record in a clean file.
fn read_offsets(bytes: &[u8]) -> (usize, Vec<usize>) {
    let mut ends = Vec::new();
    let mut meta_end = 0;
    let mut pos = 8;
    let mut seen_meta = false;
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        let end = pos + 9 + len;
        if op == 0x05 {
            if seen_meta {
                ends.push(end);
            } else {
                meta_end = end;
            }
            seen_meta = true;
        }
        if op == 0x0F {
            break;
        }
        pos = end;
    }
    (meta_end, ends)
}

#[test]
fn truncation_at_every_record_boundary_and_inside_each() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 30);
    let bytes = std::fs::read(&path).unwrap();
    let (_, ends) = read_offsets(&bytes);
    for &end in &ends {
        for cut in [end - 1, end, end + 5] {
            check_truncated(&bytes, cut.min(bytes.len() - 1), &frames, dir.path());
        }
    }
}
