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
    let n = mcap::MessageStream::new(&bytes)
        .unwrap()
        .filter(|m| m.as_ref().unwrap().channel.topic.starts_with("/robosoc/"))
        .count();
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

/// End offset of the metadata's chunk and of every frame's chunk in a clean file (one chunk
/// per frame; a frame is readable once its chunk is whole).
fn read_offsets(bytes: &[u8]) -> (usize, Vec<usize>) {
    let mut ends = Vec::new();
    let mut meta_end = 0;
    let mut pos = 8;
    let mut seen_meta = false;
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        let end = pos + 9 + len;
        if op == 0x06 {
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

// ---------------------------------------------------------------------------------------------
// Issue 19's D4: one flipped bit in one record's length field ended recovery there (999 of
// 3 600 frames). Logs are now one CRC-checked chunk per frame, and the reader resynchronises.

/// Every top-level record of a file: (opcode, offset, length).
fn records(bytes: &[u8]) -> Vec<(u8, usize, u64)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
        out.push((op, pos, len));
        if op == 0x0F {
            break;
        }
        pos += 9 + len as usize;
    }
    out
}

fn read_bytes(dir: &Path, bytes: &[u8]) -> robosoc_log::LogContents {
    let p = dir.join("damaged.mcap");
    std::fs::write(&p, bytes).unwrap();
    read_log(&p).unwrap()
}

/// The frames read are the originals, in order, and all but `lost` of them.
fn assert_all_but(frames: &[Frame], got: &[Frame], lost: &[u64], what: &str) {
    let want: Vec<&Frame> = frames
        .iter()
        .filter(|f| !lost.contains(&f.frame_number))
        .collect();
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g, w, "{what}");
    }
}

#[test]
fn a_log_is_one_chunk_per_frame_with_crcs() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    write(&path, 50);
    let bytes = std::fs::read(&path).unwrap();
    let recs = records(&bytes);
    let chunks: Vec<_> = recs.iter().filter(|r| r.0 == 0x06).collect();
    assert_eq!(chunks.len(), 51, "the metadata's chunk and one per frame");
    assert!(
        recs.iter().all(|r| r.0 != 0x05),
        "no message outside a chunk"
    );
    for &&(_, at, _) in &chunks {
        // Chunk body: start, end, uncompressed size (u64 each), then the CRC (u32).
        let crc = u32::from_le_bytes(bytes[at + 9 + 24..at + 9 + 28].try_into().unwrap());
        assert_ne!(crc, 0);
    }
    // Other MCAP readers read it: the crate's own stream reader finds every message.
    // Beside each frame: its Foxglove transforms, and the scene in the first.
    assert_eq!(
        mcap::MessageStream::new(&bytes).unwrap().count(),
        51 + 50 + 1
    );
}

#[test]
fn any_flipped_bit_in_a_length_field_loses_at_most_that_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 300);
    let bytes = std::fs::read(&path).unwrap();
    let recs = records(&bytes);
    let chunks: Vec<_> = recs.iter().filter(|r| r.0 == 0x06).copied().collect();
    let indexes: Vec<_> = recs.iter().filter(|r| r.0 == 0x07).copied().collect();
    // chunks[k + 1] holds frame k.
    for (target, lost) in [
        (chunks[151], vec![150u64]),
        (chunks[300], vec![299]),
        (indexes[150], vec![]),
    ] {
        for bit in 0..64 {
            let mut b = bytes.clone();
            let at = target.1 + 1;
            let v = u64::from_le_bytes(b[at..at + 8].try_into().unwrap()) ^ (1 << bit);
            b[at..at + 8].copy_from_slice(&v.to_le_bytes());
            let log = read_bytes(dir.path(), &b);
            let what = format!("op {:#x} at {}, bit {bit}", target.0, target.1);
            // A few low bits leave the chunk readable: then nothing at all is lost.
            if log.frames.len() == frames.len() {
                assert_all_but(&frames, &log.frames, &[], &what);
            } else {
                assert_all_but(&frames, &log.frames, &lost, &what);
            }
            assert!(log.metadata.is_some(), "{what}");
            assert!(!log.recovery.clean(), "{what}");
        }
    }
}

#[test]
fn a_damaged_frame_fails_its_crc_and_only_that_frame_is_lost() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 200);
    let bytes = std::fs::read(&path).unwrap();
    let chunks: Vec<_> = records(&bytes)
        .into_iter()
        .filter(|r| r.0 == 0x06)
        .collect();
    let (_, at, len) = chunks[101];
    // Every 7th byte of frame 100's chunk, one at a time. In its records (past the 40-byte
    // chunk header) a changed coordinate would decode as a frame without complaint: the CRC
    // must catch it. In the header's time and size fields it harms nothing.
    let records_at = at + 9 + 40;
    for k in (at + 9..at + 9 + len as usize).step_by(7) {
        let mut b = bytes.clone();
        b[k] ^= 0x10;
        let log = read_bytes(dir.path(), &b);
        if k >= records_at || log.frames.len() != frames.len() {
            assert_all_but(&frames, &log.frames, &[100], &format!("byte {k}"));
        } else {
            assert_all_but(&frames, &log.frames, &[], &format!("byte {k}"));
        }
    }
}

#[test]
fn losing_the_metadata_chunk_keeps_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 100);
    let mut bytes = std::fs::read(&path).unwrap();
    let (_, at, _) = records(&bytes)[1];
    assert_eq!(bytes[at], 0x06);
    // The metadata's chunk also declares the channels the frames use.
    bytes[at + 9 + 40] ^= 0xFF;
    let log = read_bytes(dir.path(), &bytes);
    assert!(log.metadata.is_none());
    assert_all_but(&frames, &log.frames, &[], "metadata chunk damaged");
}

#[test]
fn a_cut_inside_a_frame_is_a_truncation_not_damage() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 100);
    let bytes = std::fs::read(&path).unwrap();
    let (_, at, len) = records(&bytes)
        .into_iter()
        .filter(|r| r.0 == 0x06)
        .nth(61)
        .unwrap();
    let log = read_bytes(dir.path(), &bytes[..at + 9 + len as usize / 2]);
    assert!(log.recovery.truncated && !log.recovery.complete);
    assert!(
        log.recovery.corrupt_regions.is_empty(),
        "{:?}",
        log.recovery
    );
    assert_all_but(&frames, &log.frames, &(60..100).collect::<Vec<_>>(), "cut");
}

/// Logs written before chunking (format 1: a plain record stream) are still read, and a
/// length that runs past the end of the file no longer ends recovery.
#[test]
fn format_1_logs_are_read_and_resynchronised() {
    use prost::Message;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v1.mcap");
    let frames: Vec<Frame> = (0..300).map(frame).collect();
    {
        let mut w = mcap::WriteOptions::new()
            .use_chunks(false)
            .compression(None)
            .create(std::io::BufWriter::new(
                std::fs::File::create(&path).unwrap(),
            ))
            .unwrap();
        let d = robosoc_log::DESCRIPTOR_SET;
        let none = std::collections::BTreeMap::new();
        let ms = w.add_schema("robosoc.log.Metadata", "protobuf", d).unwrap();
        let fs = w.add_schema("robosoc.log.Frame", "protobuf", d).unwrap();
        let mc = w
            .add_channel(ms, robosoc_log::TOPIC_METADATA, "protobuf", &none)
            .unwrap();
        let fc = w
            .add_channel(fs, robosoc_log::TOPIC_FRAME, "protobuf", &none)
            .unwrap();
        let header = |channel_id, sequence| mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: 0,
            publish_time: 0,
        };
        let meta = Metadata {
            frame_rate: 60.0,
            format_version: 1,
            ..Default::default()
        };
        w.write_to_known_channel(&header(mc, 0), &meta.encode_to_vec())
            .unwrap();
        for (k, f) in frames.iter().enumerate() {
            w.write_to_known_channel(&header(fc, k as u32 + 1), &f.encode_to_vec())
                .unwrap();
        }
        w.finish().unwrap();
    }
    let bytes = std::fs::read(&path).unwrap();
    let clean = read_log(&path).unwrap();
    assert!(clean.recovery.clean());
    assert_all_but(&frames, &clean.frames, &[], "format 1");
    let messages: Vec<_> = records(&bytes)
        .into_iter()
        .filter(|r| r.0 == 0x05)
        .collect();
    let (_, at, _) = messages[151];
    for bit in [12, 16, 20, 22, 24, 40] {
        let mut b = bytes.clone();
        let v = u64::from_le_bytes(b[at + 1..at + 9].try_into().unwrap()) ^ (1 << bit);
        b[at + 1..at + 9].copy_from_slice(&v.to_le_bytes());
        let log = read_bytes(dir.path(), &b);
        assert_all_but(&frames, &log.frames, &[150], &format!("bit {bit}"));
    }
}
