//! The positions index at the end of a finished log: it holds exactly the frames' visible
//! tracked poses, over several blocks and across frame gaps, and a log without it (truncated,
//! or damaged index) is reported as having none or as corrupt, never misread.

use robosoc_log::positions::{PositionIndex, BALL, BLOCK_FRAMES};
use robosoc_log::proto::{BallState, Frame, Metadata, RobotState, Team};
use robosoc_log::{read_log, read_position_index, LogWriter};
use std::path::Path;

fn frame(n: u64) -> Frame {
    Frame {
        frame_number: n,
        tracked_robots: (0..4)
            .map(|k| RobotState {
                team: if k < 2 {
                    Team::Home as i32
                } else {
                    Team::Away as i32
                },
                id: k % 2,
                x: (n as f64 * 0.001 + k as f64).sin(),
                y: (n as f64 * 0.002).cos() / 3.0,
                theta: 0.1 * k as f64 - 1e-17,
                // Robot away:1 is unseen one frame in seven; home:1 appears only later.
                visible: !(k == 3 && n.is_multiple_of(7) || k == 1 && n < 100),
                ..Default::default()
            })
            .collect(),
        tracked_ball: Some(BallState {
            x: n as f64 * 1e-4,
            y: -0.2,
            visible: !n.is_multiple_of(11),
            ..Default::default()
        }),
        ..Default::default()
    }
}

fn write(path: &Path, numbers: impl Iterator<Item = u64>) -> Vec<Frame> {
    let mut w = LogWriter::create(path, &Metadata::default()).unwrap();
    let frames: Vec<_> = numbers.map(frame).collect();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    w.finish().unwrap();
    frames
}

fn index_of(frames: &[Frame]) -> PositionIndex {
    let mut ix = PositionIndex::default();
    for f in frames {
        ix.push(f);
    }
    ix
}

#[test]
fn the_index_holds_every_visible_tracked_pose_across_blocks_and_gaps() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    // More than two blocks, with a gap of 500 frame numbers in the middle.
    let n = 2 * BLOCK_FRAMES as u64 + 1234;
    let frames = write(&path, (0..n / 2).chain(n / 2 + 500..n + 500));
    let ix = read_position_index(&path)
        .unwrap()
        .expect("a finished log has an index");
    assert_eq!(ix, index_of(&frames));
    assert_eq!(ix.len(), frames.len());
    // Spot checks against the frames themselves.
    let k = ix
        .objects
        .iter()
        .position(|o| *o == (Team::Away as i32, 1))
        .unwrap();
    assert_eq!(ix.poses[k][7], None);
    let r = &frames[8].tracked_robots[3];
    assert_eq!(ix.poses[k][8], Some([r.x, r.y, r.theta]));
    let home1 = ix
        .objects
        .iter()
        .position(|o| *o == (Team::Home as i32, 1))
        .unwrap();
    assert!(ix.poses[home1][..100].iter().all(Option::is_none));
    assert!(ix.poses[home1][100].is_some());
    let b = ix.objects.iter().position(|o| *o == BALL).unwrap();
    assert_eq!(ix.poses[b][0], None);
    assert_eq!(ix.poses[b][1], Some([1e-4, -0.2, 0.0]));
    // The full reader still returns every frame unchanged.
    let log = read_log(&path).unwrap();
    assert!(log.recovery.clean(), "{:?}", log.recovery);
    assert_eq!(log.frames, frames);
    // Each full block was written as it filled (the writer holds at most one in memory):
    // the first lies before the frames of the third block.
    let bytes = std::fs::read(&path).unwrap();
    let first = bytes
        .windows(22)
        .position(|w| w == b"robosoc/positions/0000")
        .unwrap();
    assert!(first < bytes.len() / 2, "{first} of {}", bytes.len());
}

#[test]
fn a_log_cut_before_its_index_has_none_and_a_damaged_index_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let frames = write(&path, 0..300);
    let bytes = std::fs::read(&path).unwrap();
    // Truncated (a crash before finish): no footer, no index; the frames are all there.
    let at = bytes
        .windows(18)
        .position(|w| w == b"robosoc/positions/")
        .unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..at - 29]).unwrap();
    assert_eq!(read_position_index(&cut).unwrap(), None);
    assert_eq!(read_log(&cut).unwrap().frames, frames);
    // A flipped byte inside the index: the attachment's CRC catches it.
    let mut bad = bytes.clone();
    bad[at + 200] ^= 0x55;
    let damaged = dir.path().join("damaged.mcap");
    std::fs::write(&damaged, &bad).unwrap();
    let e = read_position_index(&damaged).unwrap_err().to_string();
    assert!(e.contains("positions index"), "{e}");
    // Not an MCAP file at all.
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, vec![7u8; 100]).unwrap();
    assert_eq!(read_position_index(&junk).unwrap(), None);
}

/// A frame marked `repositioned` (a hand placement) and the `PLACEMENT_GAP − 1` after it are
/// left out of the index, a second mark inside the gap extends it, and the CSV export lists the
/// marked frames (`repositioned.csv`) so an outside tool can leave out the same ones.
#[test]
fn placements_blank_the_index_and_are_exported() {
    use robosoc_log::positions::PLACEMENT_GAP;
    let mut frames: Vec<Frame> = (0..60).map(frame).collect();
    frames[20].repositioned = true;
    frames[25].repositioned = true;
    let ix = index_of(&frames);
    let b = ix.objects.iter().position(|k| *k == BALL).unwrap();
    let home0 = ix
        .objects
        .iter()
        .position(|k| *k == (Team::Home as i32, 0))
        .unwrap();
    for n in 0..60usize {
        let blanked = (20..25 + PLACEMENT_GAP as usize).contains(&n);
        assert_eq!(ix.poses[home0][n].is_none(), blanked, "frame {n}");
        if blanked {
            assert!(ix.poses[b][n].is_none());
        }
    }
    let dir = tempfile::tempdir().unwrap();
    robosoc_log::export_csv(&frames, dir.path()).unwrap();
    let text = std::fs::read_to_string(dir.path().join("repositioned.csv")).unwrap();
    assert_eq!(text, "frame\n20\n25\n");
}

/// Issue 19's D13: a record length read from a damaged summary was added without a check (an
/// overflow: a panic in debug builds, a wrapped range in release). Now the index is just absent.
#[test]
fn a_huge_length_in_the_summary_is_no_index_and_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    write(&path, 0..120);
    let mut bytes = std::fs::read(&path).unwrap();
    let n = bytes.len();
    // The footer: opcode, length, summary start (u64), … then the 8-byte magic.
    let footer = n - 8 - 29;
    let summary_start =
        u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize;
    bytes[summary_start + 1..summary_start + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    assert!(matches!(read_position_index(&bad), Ok(None) | Err(_)));
}
