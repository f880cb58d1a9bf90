//! The match log: one MCAP file per match, holding a `robosoc.log.Metadata` message and one
//! `robosoc.log.Frame` protobuf message per 60 Hz frame (detections, tracked state, behaviour
//! state paths, wheel commands, stage timings, referee events and, when simulated, ground truth).
//!
//! Spec: `system.md` §2.3 (data logging). Messages are defined in `proto/robosoc/log.proto`,
//! compiled at build time with protox + prost (no system protoc). Each frame is its own MCAP
//! chunk with a CRC, flushed as it is written, so a crash or a full disk loses at most the frame
//! being written, and [`LogReader`] streams the file record by record, recovering every complete
//! frame of a truncated or partly corrupt file by resynchronising on the next chunk whose CRC
//! matches (format 1 logs, unchunked, are read too).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod csv;
mod error;
pub mod foxglove;
mod guard;
pub mod import;
mod mcap_out;
pub mod positions;
mod reader;
pub mod record;
pub mod tables;
mod writer;

pub use csv::{export_csv, DetectionRow, DETECTIONS_HEADER};
pub use error::{Error, LogError};
pub use positions::{read_position_index, PositionIndex};
pub use reader::{read_log, LogContents, LogReader, Recovery};
pub use writer::LogWriter;

/// Generated protobuf types (`proto/robosoc/log.proto`).
#[allow(missing_docs, clippy::all)]
pub mod proto {
    include!(concat!(env!("OUT_DIR"), "/robosoc.log.rs"));
}

/// The encoded `FileDescriptorSet` of `log.proto`, stored as the MCAP schema.
pub const DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/robosoc_log_descriptor.bin"));

/// Version of the log layout written by this build.
pub const FORMAT_VERSION: u32 = 3;

/// MCAP topic of the metadata message.
pub const TOPIC_METADATA: &str = "/robosoc/metadata";
/// MCAP topic of the frame messages.
pub const TOPIC_FRAME: &str = "/robosoc/frame";

use sha2::{Digest, Sha256};

/// protobuf does not store a zero, so -0.0 reads back as +0.0: hash both the same.
fn canonical_bits(v: f64) -> [u8; 8] {
    (v + 0.0).to_bits().to_le_bytes()
}

/// Folds the ground truth of one frame into a trajectory hash.
///
/// The hash covers frame numbers and the exact bit patterns of every truth pose and ball
/// position, so two runs hash the same only if their trajectories are identical.
#[derive(Clone, Default)]
pub struct TrajectoryHasher {
    hasher: Sha256,
    frames: u64,
}

impl TrajectoryHasher {
    /// A hasher with nothing folded in.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one frame.
    pub fn add(&mut self, frame: &proto::Frame) {
        self.frames += 1;
        let h = &mut self.hasher;
        h.update(frame.frame_number.to_le_bytes());
        for r in &frame.truth_robots {
            h.update(r.team.to_le_bytes());
            h.update(r.id.to_le_bytes());
            for v in [r.x, r.y, r.theta] {
                h.update(canonical_bits(v));
            }
        }
        if let Some(b) = &frame.truth_ball {
            h.update(canonical_bits(b.x));
            h.update(canonical_bits(b.y));
        }
    }

    /// Frames folded in so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The hash as 16 hex digits (the first 64 bits of SHA-256).
    pub fn hex(&self) -> String {
        let d = self.hasher.clone().finalize();
        d[..8].iter().map(|b| format!("{b:02x}")).collect()
    }
}
