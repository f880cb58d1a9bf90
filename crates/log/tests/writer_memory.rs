//! The log writer's memory does not grow with the match (issue 19: the one-hour soak's
//! `mcap::Writer` kept every chunk's index, 1.1 MiB a minute). This binary counts the bytes
//! allocated and not yet freed.

use robosoc_log::proto::{BallState, Frame, Metadata, RobotState, Team};
use robosoc_log::{read_log, LogWriter};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

struct Live;

static LIVE: AtomicIsize = AtomicIsize::new(0);

// SAFETY: forwards to the system allocator unchanged, only counting the bytes.
unsafe impl GlobalAlloc for Live {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: the caller's layout is passed on as given.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: ptr came from System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(
            new_size as isize - layout.size() as isize,
            Ordering::Relaxed,
        );
        // SAFETY: as for alloc and dealloc.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Live = Live;

fn frame(n: u64) -> Frame {
    let robots = |team: Team| {
        (0..5).map(move |id| RobotState {
            team: team as i32,
            id,
            x: (n as f64 * 1e-3 + id as f64).sin(),
            y: (n as f64 * 2e-3).cos(),
            theta: 0.1 * id as f64,
            visible: true,
            ..Default::default()
        })
    };
    Frame {
        frame_number: n,
        sim_time: n as f64 / 60.0,
        tracked_robots: robots(Team::Home).chain(robots(Team::Away)).collect(),
        tracked_ball: Some(BallState {
            x: 0.1,
            y: 0.2,
            visible: true,
            ..Default::default()
        }),
        ..Default::default()
    }
}

#[test]
fn a_long_log_is_written_in_constant_memory() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.mcap");
    let mut w = LogWriter::create(&path, &Metadata::default()).unwrap();
    // Two positions blocks (one is held in memory until it fills), then the same again.
    let block = robosoc_log::positions::BLOCK_FRAMES as u64;
    let mut at_block_end = Vec::new();
    for n in 0..8 * block {
        w.write_frame(&frame(n)).unwrap();
        if (n + 1) % (2 * block) == 0 {
            at_block_end.push(LIVE.load(Ordering::Relaxed));
        }
    }
    w.finish().unwrap();
    // 7 200 frames between samples: the old writer grew about 320 bytes a frame (2.3 MB).
    let growth: Vec<isize> = at_block_end.windows(2).map(|p| p[1] - p[0]).collect();
    assert!(
        growth.iter().all(|g| *g < 16 * 1024),
        "live heap at each 2-block boundary: {at_block_end:?} (growth {growth:?})"
    );
    let log = read_log(&path).unwrap();
    assert!(log.recovery.clean(), "{:?}", log.recovery);
    assert_eq!(log.frames.len() as u64, 8 * block);
    assert_eq!(log.frames[12_345], frame(12_345));
    let index = robosoc_log::read_position_index(&path).unwrap().unwrap();
    assert_eq!(index.frame_numbers.len() as u64, 8 * block);
}
