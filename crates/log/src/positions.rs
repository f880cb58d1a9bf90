//! The positions index: every frame's tracked poses, kept column by column in MCAP attachments
//! at the end of a finished log, so the match statistics (App. C) read a few tens of MB instead
//! of decoding every frame record (a 1-hour log is 350 MB of frames).
//!
//! Each attachment `robosoc/positions/NNNN` holds up to [`BLOCK_FRAMES`] frames:
//!
//! ```text
//! magic "RSPOSv1\0" · n_frames u32 · n_objects u32
//! n_objects × (team i32, id u32)            team -1 is the ball
//! n_frames × frame_number u64
//! n_objects × n_frames × (x f64, y f64, theta f64)   NaN x: not seen in that frame
//! ```
//!
//! all little-endian. The values are the frames' own `f64`s, so statistics from the index equal
//! statistics from the frames bit for bit. A log without the index (an older or truncated file)
//! is read the slow way.

use mcap::records::Record;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::proto::{Frame, Team};
use crate::LogError;

/// Frames per attachment (1 minute at 60 Hz, about 0.6 MB for 7 objects). A writer holds one
/// block in memory (about 360 bytes a frame for 11 objects), so a short block keeps a long
/// match's writer flat.
pub const BLOCK_FRAMES: usize = 3_600;
/// Attachment name prefix.
pub const ATTACHMENT_PREFIX: &str = "robosoc/positions/";
/// Attachment media type.
pub const MEDIA_TYPE: &str = "application/x-robosoc-positions";
const MAGIC: &[u8; 8] = b"RSPOSv1\0";

/// The key of the ball in [`PositionIndex::objects`].
pub const BALL: (i32, u32) = (-1, 0);

/// Tracked poses by object and frame.
#[derive(Debug, Clone, Default)]
pub struct PositionIndex {
    /// Frame numbers, increasing (gaps where the recording has none).
    pub frame_numbers: Vec<u64>,
    /// Objects as (team, id); [`BALL`] for the ball.
    pub objects: Vec<(i32, u32)>,
    /// Per object, per frame: (x, y, theta) when seen.
    pub poses: Vec<Vec<Option<[f64; 3]>>>,
    /// While pushing: frames before this number are left out (after a hand placement).
    blank_until: u64,
}

/// Two indexes are equal when they hold the same poses; the pushing state is not content.
impl PartialEq for PositionIndex {
    fn eq(&self, other: &Self) -> bool {
        self.frame_numbers == other.frame_numbers
            && self.objects == other.objects
            && self.poses == other.poses
    }
}

/// Frames left out of the statistics from a frame marked `repositioned` on: longer than the
/// default interpolation gap (6 frames) plus the plausibility window (2), so a placement's
/// jump is never taken for motion. The index and the frames leave out the same frames.
pub const PLACEMENT_GAP: u64 = 10;

impl PositionIndex {
    /// Adds one frame's visible tracked poses.
    pub fn push(&mut self, f: &Frame) {
        let n = self.frame_numbers.len();
        self.frame_numbers.push(f.frame_number);
        for p in &mut self.poses {
            p.push(None);
        }
        if f.repositioned {
            self.blank_until = f.frame_number + PLACEMENT_GAP;
        }
        if f.frame_number < self.blank_until {
            return;
        }
        let mut put = |key: (i32, u32), v: [f64; 3]| {
            let i = match self.objects.iter().position(|k| *k == key) {
                Some(i) => i,
                None => {
                    self.objects.push(key);
                    self.poses.push(vec![None; n + 1]);
                    self.objects.len() - 1
                }
            };
            self.poses[i][n] = Some(v);
        };
        for r in f.tracked_robots.iter().filter(|r| r.visible) {
            put((r.team, r.id), [r.x, r.y, r.theta]);
        }
        if let Some(b) = f.tracked_ball.as_ref().filter(|b| b.visible) {
            put(BALL, [b.x, b.y, 0.0]);
        }
    }

    /// Frames held.
    pub fn len(&self) -> usize {
        self.frame_numbers.len()
    }

    /// True when no frame is held.
    pub fn is_empty(&self) -> bool {
        self.frame_numbers.is_empty()
    }

    /// Takes what is held as one attachment body and starts the next block empty (the objects
    /// and the placement state carry on), so a writer holds at most one block in memory.
    pub fn take_block(&mut self) -> Vec<u8> {
        let body = self.encode_blocks().into_iter().next().unwrap_or_default();
        self.frame_numbers.clear();
        for p in &mut self.poses {
            p.clear();
        }
        body
    }

    /// The attachments' bodies, [`BLOCK_FRAMES`] frames each.
    pub fn encode_blocks(&self) -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        let mut start = 0;
        while start < self.len() {
            let end = (start + BLOCK_FRAMES).min(self.len());
            let n = end - start;
            let mut b = Vec::with_capacity(
                16 + 8 * self.objects.len() + 8 * n * (1 + 3 * self.objects.len()),
            );
            b.extend_from_slice(MAGIC);
            b.extend_from_slice(&(n as u32).to_le_bytes());
            b.extend_from_slice(&(self.objects.len() as u32).to_le_bytes());
            for (t, id) in &self.objects {
                b.extend_from_slice(&t.to_le_bytes());
                b.extend_from_slice(&id.to_le_bytes());
            }
            for f in &self.frame_numbers[start..end] {
                b.extend_from_slice(&f.to_le_bytes());
            }
            for p in &self.poses {
                for v in &p[start..end] {
                    let v = v.unwrap_or([f64::NAN; 3]);
                    for c in v {
                        b.extend_from_slice(&c.to_le_bytes());
                    }
                }
            }
            out.push(b);
            start = end;
        }
        out
    }

    /// Appends one attachment body.
    pub fn decode_block(&mut self, b: &[u8]) -> Result<(), LogError> {
        let bad = || LogError::PositionIndex("malformed block");
        if b.len() < 16 || &b[..8] != MAGIC {
            return Err(bad());
        }
        let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
        let (n, k) = (u32_at(8) as usize, u32_at(12) as usize);
        let need = 16usize
            .checked_add(k.checked_mul(8).ok_or_else(bad)?)
            .and_then(|x| x.checked_add(n.checked_mul(8)?))
            .and_then(|x| x.checked_add(k.checked_mul(n)?.checked_mul(24)?))
            .ok_or_else(bad)?;
        if b.len() != need {
            return Err(bad());
        }
        let before = self.len();
        let mut at = 16;
        let mut slots = Vec::with_capacity(k);
        for _ in 0..k {
            let key = (u32_at(at) as i32, u32_at(at + 4));
            at += 8;
            let i = match self.objects.iter().position(|x| *x == key) {
                Some(i) => i,
                None => {
                    self.objects.push(key);
                    self.poses.push(vec![None; before]);
                    self.objects.len() - 1
                }
            };
            slots.push(i);
        }
        for _ in 0..n {
            let f = u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
            if self.frame_numbers.last().is_some_and(|&l| f <= l) {
                return Err(LogError::PositionIndex("frame numbers out of order"));
            }
            self.frame_numbers.push(f);
            at += 8;
        }
        for p in &mut self.poses {
            p.resize(before + n, None);
        }
        let f64_at = |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().unwrap());
        for &slot in &slots {
            let col = &mut self.poses[slot][before..];
            for v in col.iter_mut() {
                let x = f64_at(at);
                if !x.is_nan() {
                    *v = Some([x, f64_at(at + 8), f64_at(at + 16)]);
                }
                at += 24;
            }
        }
        Ok(())
    }
}

/// Reads the positions index of a finished log: `Ok(None)` when the file has none (an older,
/// unfinished or truncated log), so the caller reads the frames instead.
pub fn read_position_index(path: &Path) -> Result<Option<PositionIndex>, LogError> {
    let io = |e| LogError::Io(format!("cannot read log {}", path.display()), e);
    let mut f = File::open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len();
    // Footer record (opcode, length, 20-byte body) and the closing magic.
    const TAIL: u64 = 1 + 8 + 20 + 8;
    if len < 8 + TAIL {
        return Ok(None);
    }
    let mut tail = [0u8; TAIL as usize];
    f.seek(SeekFrom::Start(len - TAIL)).map_err(io)?;
    f.read_exact(&mut tail).map_err(io)?;
    if tail[0] != 0x02 || &tail[29..] != b"\x89MCAP0\r\n" {
        return Ok(None);
    }
    let summary_start = u64::from_le_bytes(tail[9..17].try_into().unwrap());
    if summary_start == 0 || summary_start >= len - TAIL {
        return Ok(None);
    }
    let mut summary = vec![0u8; (len - TAIL - summary_start) as usize];
    f.seek(SeekFrom::Start(summary_start)).map_err(io)?;
    f.read_exact(&mut summary).map_err(io)?;
    let mut blocks = Vec::new();
    let mut at = 0usize;
    while at + 9 <= summary.len() {
        let op = summary[at];
        let rlen = u64::from_le_bytes(summary[at + 1..at + 9].try_into().unwrap());
        // A length read from the file: checked, so a damaged one cannot overflow the sum.
        let Some(end) = usize::try_from(rlen)
            .ok()
            .and_then(|r| (at + 9).checked_add(r))
        else {
            return Ok(None);
        };
        let Some(body) = summary.get(at + 9..end) else {
            return Ok(None);
        };
        let rlen = end - at - 9;
        if let Some(Record::AttachmentIndex(ix)) = crate::guard::parse_record(op, body) {
            if ix.name.starts_with(ATTACHMENT_PREFIX) && ix.media_type == MEDIA_TYPE {
                blocks.push(ix);
            }
        }
        at += 9 + rlen;
    }
    if blocks.is_empty() {
        return Ok(None);
    }
    blocks.sort_by(|a, b| a.name.cmp(&b.name));
    let mut index = PositionIndex::default();
    let corrupt = |what: &str| LogError::Format(format!("{}: {what}", path.display()));
    for ix in blocks {
        if ix.offset.checked_add(ix.length).is_none_or(|end| end > len) || ix.length < 9 {
            return Err(corrupt("positions index points outside the file"));
        }
        let mut rec = vec![0u8; ix.length as usize];
        f.seek(SeekFrom::Start(ix.offset)).map_err(io)?;
        f.read_exact(&mut rec).map_err(io)?;
        match crate::guard::parse_record(rec[0], &rec[9..]) {
            Some(Record::Attachment { data, .. }) => index
                .decode_block(&data)
                .map_err(|e| corrupt(&e.to_string()))?,
            _ => return Err(corrupt("positions index attachment is damaged")),
        }
    }
    Ok(Some(index))
}

/// `home` / `away` / `ball` for an index key.
pub fn object_name(key: (i32, u32)) -> String {
    if key == BALL {
        "ball".into()
    } else if key.0 == Team::Away as i32 {
        format!("away:{}", key.1)
    } else {
        format!("home:{}", key.1)
    }
}
