//! The frames the server shows ([`FrameStore`]): a recorded log's all in memory; a live
//! match's last minute in memory and the rest encoded in an unlinked temporary file, so a
//! served match of any length holds constant memory (the one-hour soak grew 10.4 MiB a
//! minute when every frame stayed in memory).

use prost::Message;
use robosoc_log::proto;
use std::borrow::Cow;
use std::collections::VecDeque;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::sync::Mutex;

/// Frames a live store keeps decoded: one minute at 60 Hz, what the live view and a short
/// replay ask for.
pub const HOT_FRAMES: usize = 3600;
/// Frames a request may look back before its window for each object's last pose.
const FIRST_FRAMES_SCANNED: usize = 600;
/// Frames per block of the spill file: a block is read and decoded in one go, and only its
/// offset is kept (a quarter of a byte a frame; a length per frame grew the one-hour soak's
/// served match 0.9 MiB).
const BLOCK: usize = 32;

/// Frames older than the decoded window, each length-delimited, one after another.
struct Spill {
    file: Mutex<File>,
    written: u64,
    /// The file offset of every [`BLOCK`]-th frame.
    offsets: Vec<u64>,
}

/// Which position sources the first frames carry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sources {
    /// Tracked robots or ball.
    pub tracked: bool,
    /// Vision detections.
    pub detections: bool,
    /// Ground truth.
    pub truth: bool,
}

/// A match's frames in frame order, with their numbers, events and sources indexed as they
/// arrive.
pub struct FrameStore {
    hot: VecDeque<proto::Frame>,
    /// Frames kept decoded; older ones go to the spill file (`usize::MAX`: never).
    hot_limit: usize,
    spill: Option<Spill>,
    /// Frames moved to the spill file (they are the first `cold` frames).
    cold: usize,
    /// Runs of consecutive frame numbers: (first number, index of its frame, length).
    runs: Vec<(u64, usize, usize)>,
    events: Vec<(u64, proto::RefereeEvent)>,
    sources: Sources,
    scanned: usize,
}

impl Default for FrameStore {
    fn default() -> Self {
        Self::in_memory()
    }
}

impl std::fmt::Debug for FrameStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameStore")
            .field("len", &self.len())
            .field("in_memory", &self.hot.len())
            .finish()
    }
}

impl FrameStore {
    /// A store that keeps every frame decoded (a recorded log, already in memory).
    pub fn in_memory() -> Self {
        FrameStore {
            hot: VecDeque::new(),
            hot_limit: usize::MAX,
            spill: None,
            cold: 0,
            runs: Vec::new(),
            events: Vec::new(),
            sources: Sources::default(),
            scanned: 0,
        }
    }

    /// A store for a live match: the last `hot` frames decoded, older ones in a temporary
    /// file (unlinked, so nothing is left behind); in memory only if no file can be made.
    pub fn spilling(hot: usize) -> Self {
        let spill = tempfile::tempfile().ok().map(|f| Spill {
            file: Mutex::new(f),
            written: 0,
            offsets: Vec::new(),
        });
        FrameStore {
            hot_limit: if spill.is_some() {
                hot.max(1)
            } else {
                usize::MAX
            },
            spill,
            ..Self::in_memory()
        }
    }

    /// The store of these frames, all in memory.
    pub fn from_frames(frames: Vec<proto::Frame>) -> Self {
        let mut s = Self::in_memory();
        for f in frames {
            s.push(f);
        }
        s
    }

    /// Frames held.
    pub fn len(&self) -> usize {
        self.cold + self.hot.len()
    }

    /// True when no frame has arrived.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frames kept decoded in memory.
    pub fn in_memory_len(&self) -> usize {
        self.hot.len()
    }

    /// The last frame.
    pub fn last(&self) -> Option<&proto::Frame> {
        self.hot.back()
    }

    /// The first frame's number.
    pub fn first_number(&self) -> Option<u64> {
        self.runs.first().map(|r| r.0)
    }

    /// The last frame's number.
    pub fn last_number(&self) -> Option<u64> {
        self.runs.last().map(|r| r.0 + r.2 as u64 - 1)
    }

    /// Appends a frame (frame numbers increase; one that does not is still kept, as the
    /// recording has it).
    pub fn push(&mut self, f: proto::Frame) {
        let index = self.len();
        let n = f.frame_number;
        match self.runs.last_mut() {
            Some(r) if r.0 + r.2 as u64 == n => r.2 += 1,
            _ => self.runs.push((n, index, 1)),
        }
        self.events.extend(f.events.iter().map(|e| (n, e.clone())));
        if self.scanned < FIRST_FRAMES_SCANNED {
            self.scanned += 1;
            self.sources.tracked |= !f.tracked_robots.is_empty() || f.tracked_ball.is_some();
            self.sources.detections |= f.detection.is_some();
            self.sources.truth |= !f.truth_robots.is_empty() || f.truth_ball.is_some();
        }
        self.hot.push_back(f);
        while self.hot.len() > self.hot_limit {
            let Some(old) = self.hot.pop_front() else {
                break;
            };
            if !self.write_cold(&old) {
                // The spill file failed (a full disk): keep everything in memory from now on.
                self.hot.push_front(old);
                self.hot_limit = usize::MAX;
                break;
            }
        }
    }

    fn write_cold(&mut self, f: &proto::Frame) -> bool {
        let Some(s) = self.spill.as_mut() else {
            return false;
        };
        let bytes = f.encode_length_delimited_to_vec();
        let Ok(mut file) = s.file.lock() else {
            return false;
        };
        if file.seek(SeekFrom::Start(s.written)).is_err() || file.write_all(&bytes).is_err() {
            return false;
        }
        if self.cold.is_multiple_of(BLOCK) {
            s.offsets.push(s.written);
        }
        s.written += bytes.len() as u64;
        self.cold += 1;
        true
    }

    /// The frames of spill block `b`, decoded (fewer if the file cannot give them back).
    fn read_block(&self, b: usize) -> Vec<proto::Frame> {
        let Some(s) = self.spill.as_ref() else {
            return Vec::new();
        };
        let (Some(&start), end) = (s.offsets.get(b), s.offsets.get(b + 1)) else {
            return Vec::new();
        };
        let end = end.copied().unwrap_or(s.written);
        let mut buf = vec![0u8; (end - start) as usize];
        let read = s.file.lock().ok().and_then(|mut f| {
            f.seek(SeekFrom::Start(start)).ok()?;
            f.read_exact(&mut buf).ok()
        });
        let mut frames = Vec::with_capacity(BLOCK);
        let mut at = &buf[..];
        while read.is_some() && !at.is_empty() {
            match proto::Frame::decode_length_delimited(&mut at) {
                Ok(f) => frames.push(f),
                Err(_) => break,
            }
        }
        frames
    }

    /// Frame `i` (in store order), decoded from the spill file if it is old.
    pub fn get(&self, i: usize) -> Option<Cow<'_, proto::Frame>> {
        if i < self.cold {
            self.read_block(i / BLOCK)
                .into_iter()
                .nth(i % BLOCK)
                .map(Cow::Owned)
        } else {
            self.hot.get(i - self.cold).map(Cow::Borrowed)
        }
    }

    /// Frames `range` in order, the old ones a block at a time (a frame the spill file
    /// cannot give back is skipped).
    pub fn range(
        &self,
        range: std::ops::Range<usize>,
    ) -> impl Iterator<Item = Cow<'_, proto::Frame>> + '_ {
        let end = range.end.min(self.len());
        let start = range.start.min(end);
        let cold_end = end.min(self.cold);
        let blocks = if start < cold_end {
            start / BLOCK..(cold_end - 1) / BLOCK + 1
        } else {
            0..0
        };
        let cold = blocks.flat_map(move |b| {
            let base = b * BLOCK;
            self.read_block(b)
                .into_iter()
                .enumerate()
                .filter(move |(k, _)| (start..cold_end).contains(&(base + k)))
                .map(|(_, f)| Cow::Owned(f))
        });
        let hot = (start.max(self.cold)..end)
            .filter_map(move |i| self.hot.get(i - self.cold).map(Cow::Borrowed));
        cold.chain(hot)
    }

    /// Every frame, in order.
    pub fn iter(&self) -> impl Iterator<Item = Cow<'_, proto::Frame>> + '_ {
        self.range(0..self.len())
    }

    /// Every frame as one slice, when all are in memory and contiguous (a recorded log).
    pub fn as_slice(&self) -> Option<&[proto::Frame]> {
        match self.hot.as_slices() {
            (a, []) if self.cold == 0 => Some(a),
            _ => None,
        }
    }

    /// Every frame, decoded into one vector (for analyses that take a slice).
    pub fn to_vec(&self) -> Vec<proto::Frame> {
        self.iter().map(Cow::into_owned).collect()
    }

    /// The index of the first frame numbered `n` or later.
    pub fn index_of(&self, n: u64) -> usize {
        let k = self.runs.partition_point(|r| r.0 + (r.2 as u64) <= n);
        match self.runs.get(k) {
            Some(&(first, index, _)) => index + n.saturating_sub(first) as usize,
            None => self.len(),
        }
    }

    /// Runs of consecutive frame numbers, as `[first, last]` pairs (inclusive).
    pub fn runs(&self) -> Vec<[u64; 2]> {
        self.runs
            .iter()
            .map(|&(first, _, len)| [first, first + len as u64 - 1])
            .collect()
    }

    /// The referee's events so far, with their frame numbers.
    pub fn events(&self) -> &[(u64, proto::RefereeEvent)] {
        &self.events
    }

    /// Which sources the first 600 frames carry.
    pub fn sources(&self) -> Sources {
        self.sources
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(n: u64) -> proto::Frame {
        proto::Frame {
            frame_number: n,
            sim_time: n as f64 / 60.0,
            tracked_robots: vec![proto::RobotState {
                id: (n % 5) as u32,
                x: n as f64 * 1e-3,
                ..Default::default()
            }],
            events: if n % 100 == 7 {
                vec![proto::RefereeEvent {
                    frame: n,
                    kind: "goal".into(),
                    ..Default::default()
                }]
            } else {
                Vec::new()
            },
            ..Default::default()
        }
    }

    /// Frame numbers 0..600 and 700..1000: a gap, as a recording may have.
    fn numbers() -> Vec<u64> {
        (0..600).chain(700..1000).collect()
    }

    #[test]
    fn a_spilling_store_keeps_a_window_in_memory_and_gives_back_every_frame() {
        let mut s = FrameStore::spilling(10);
        for n in numbers() {
            s.push(frame(n));
        }
        assert_eq!(s.len(), 900);
        assert_eq!(s.in_memory_len(), 10);
        assert!(s.as_slice().is_none());
        for (i, n) in numbers().into_iter().enumerate() {
            assert_eq!(*s.get(i).unwrap(), frame(n), "frame {n}");
        }
        assert!(s.get(900).is_none());
        let across: Vec<u64> = s.range(885..895).map(|f| f.frame_number).collect();
        assert_eq!(across, (985..995).collect::<Vec<_>>());
        assert_eq!(s.runs(), vec![[0, 599], [700, 999]]);
        assert_eq!(s.index_of(0), 0);
        assert_eq!(s.index_of(599), 599);
        assert_eq!(s.index_of(600), 600, "the gap: the next frame that exists");
        assert_eq!(s.index_of(650), 600);
        assert_eq!(s.index_of(701), 601);
        assert_eq!(s.index_of(5000), 900);
        assert_eq!((s.first_number(), s.last_number()), (Some(0), Some(999)));
        assert_eq!(s.last().unwrap().frame_number, 999);
        let events: Vec<u64> = s.events().iter().map(|e| e.0).collect();
        assert_eq!(events, [7, 107, 207, 307, 407, 507, 707, 807, 907]);
        assert_eq!(
            s.sources(),
            Sources {
                tracked: true,
                ..Default::default()
            }
        );
    }

    #[test]
    fn a_recorded_store_is_one_slice_and_agrees_with_a_spilling_one() {
        let frames: Vec<proto::Frame> = numbers().into_iter().map(frame).collect();
        let all = FrameStore::from_frames(frames.clone());
        assert_eq!(all.as_slice().unwrap(), &frames[..]);
        let mut spilled = FrameStore::spilling(1);
        for f in &frames {
            spilled.push(f.clone());
        }
        assert_eq!(spilled.to_vec(), frames);
        assert_eq!(spilled.runs(), all.runs());
        assert_eq!(spilled.events(), all.events());
        for n in [0, 599, 600, 699, 700, 999, 1000] {
            assert_eq!(spilled.index_of(n), all.index_of(n));
        }
    }
}
