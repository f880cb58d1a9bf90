use mcap::records::Record;
use prost::Message;
use std::collections::{HashMap, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use crate::proto::{Frame, Metadata};
use crate::{LogError, TOPIC_FRAME, TOPIC_METADATA};

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_FOOTER: u8 = 0x02;
/// Larger records than this are taken as corruption (a frame is a few kB).
const MAX_RECORD: u64 = 64 << 20;
const KNOWN_OPS: [u8; 16] = [
    0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F, 0x10,
];

/// What the reader had to do to get the frames out.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    /// The file ended inside a record (or before the footer).
    pub truncated: bool,
    /// The footer was reached: the file is complete.
    pub complete: bool,
    /// Byte ranges (offset, length) that could not be read and were skipped.
    pub corrupt_regions: Vec<(u64, u64)>,
}

impl Recovery {
    /// True when the file was read without any repair.
    pub fn clean(&self) -> bool {
        self.complete && !self.truncated && self.corrupt_regions.is_empty()
    }

    /// One line describing the repair, for users.
    pub fn describe(&self) -> String {
        if self.clean() {
            return "complete".into();
        }
        let mut parts = Vec::new();
        if self.truncated || !self.complete {
            parts.push("truncated".to_string());
        }
        if !self.corrupt_regions.is_empty() {
            let bytes: u64 = self.corrupt_regions.iter().map(|r| r.1).sum();
            parts.push(format!(
                "{} corrupt region(s), {bytes} bytes skipped",
                self.corrupt_regions.len()
            ));
        }
        format!("recovered ({})", parts.join(", "))
    }
}

/// Streams a match log record by record, recovering from truncation and corruption.
///
/// Logs are chunked (one CRC-checked chunk per frame, format 2) or, from older builds, a plain
/// record stream (format 1); both are read. A damaged record is skipped by scanning forward for
/// the next chunk whose CRC matches, or the next record that parses as a complete MCAP message
/// on a known channel, decodes as a frame and continues the frame numbering, so every complete
/// frame before and after the damage is returned. A record whose length runs past the end of
/// the file is taken for damage first; damage with nothing valid after it is a cut.
pub struct LogReader<R: Read> {
    src: R,
    buf: Vec<u8>,
    pos: usize,
    offset: u64,
    eof: bool,
    topics: HashMap<u16, String>,
    metadata: Option<Metadata>,
    recovery: Recovery,
    last_frame: Option<u64>,
    done: bool,
    pending: Option<Frame>,
    last_record_len: u64,
    queued: VecDeque<Frame>,
    /// A chunk has been read: this is a chunked log, where a bare message found while
    /// resynchronising lies inside a chunk that failed its CRC and must not be taken.
    chunked: bool,
}

impl LogReader<BufReader<File>> {
    /// Opens a log file.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let file = File::open(path)
            .map_err(|e| LogError::Io(format!("cannot open log {}", path.display()), e))?;
        LogReader::new(BufReader::with_capacity(1 << 16, file)).map_err(|e| match e {
            LogError::Format(m) => LogError::Format(format!("{}: {m}", path.display())),
            other => other,
        })
    }
}

enum Step {
    Frame(Box<Frame>),
    /// A chunk was read; its frames are queued.
    Chunk,
    Continue,
    Corrupt,
    End,
}

impl<R: Read> LogReader<R> {
    /// Starts reading: checks the MCAP magic and reads up to the first frame (the metadata
    /// message comes before it).
    pub fn new(src: R) -> Result<Self, LogError> {
        let mut r = LogReader {
            src,
            buf: Vec::with_capacity(1 << 16),
            pos: 0,
            offset: 0,
            eof: false,
            topics: HashMap::new(),
            metadata: None,
            recovery: Recovery::default(),
            last_frame: None,
            done: false,
            pending: None,
            last_record_len: 0,
            queued: VecDeque::new(),
            chunked: false,
        };
        if !r.ensure(MAGIC.len()) || &r.buf[..MAGIC.len()] != MAGIC {
            return Err(LogError::Format(
                "not an MCAP file (bad magic bytes)".into(),
            ));
        }
        r.pos = MAGIC.len();
        r.pending = r.next_inner();
        if r.metadata.is_none() && r.pending.is_none() {
            return Err(LogError::Format(
                "no robosoc metadata or frames found (not a robosoc match log?)".into(),
            ));
        }
        Ok(r)
    }

    /// The metadata record, unless it was lost to corruption.
    pub fn metadata(&self) -> Option<&Metadata> {
        self.metadata.as_ref()
    }

    /// What the reader repaired so far (final once iteration has ended).
    pub fn recovery(&self) -> &Recovery {
        &self.recovery
    }

    fn ensure(&mut self, n: usize) -> bool {
        while self.buf.len() - self.pos < n && !self.eof {
            if self.pos > (1 << 20) {
                self.buf.drain(..self.pos);
                self.offset += self.pos as u64;
                self.pos = 0;
            }
            let old = self.buf.len();
            self.buf.resize(old + (1 << 16), 0);
            match self.src.read(&mut self.buf[old..]) {
                Ok(0) => {
                    self.buf.truncate(old);
                    self.eof = true;
                }
                Ok(k) => self.buf.truncate(old + k),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => self.buf.truncate(old),
                Err(_) => {
                    // An unreadable rest of file is treated like a truncation.
                    self.buf.truncate(old);
                    self.eof = true;
                }
            }
        }
        self.buf.len() - self.pos >= n
    }

    fn record_len(&self, at: usize) -> u64 {
        u64::from_le_bytes(self.buf[at + 1..at + 9].try_into().unwrap())
    }

    /// Reads one record at `pos`.
    fn step(&mut self, resyncing: bool) -> Step {
        if !self.ensure(9) {
            if self.buf.len() > self.pos {
                self.recovery.truncated = true;
            }
            return Step::End;
        }
        let op = self.buf[self.pos];
        let len = self.record_len(self.pos);
        if !KNOWN_OPS.contains(&op)
            || len > MAX_RECORD
            || (resyncing && op != OP_CHUNK && (op != OP_MESSAGE || self.chunked))
        {
            return Step::Corrupt;
        }
        let total = 9 + len as usize;
        if !self.ensure(total) {
            // A cut, or a damaged length: which one shows when resynchronising finds (or does
            // not find) a valid record after it.
            return Step::Corrupt;
        }
        if resyncing {
            // The byte after a genuine record starts another record (or the file ends).
            if self.ensure(total + 1) && !KNOWN_OPS.contains(&self.buf[self.pos + total]) {
                return Step::Corrupt;
            }
        }
        let body = &self.buf[self.pos + 9..self.pos + total];
        let Some(parsed) = crate::guard::parse_record(op, body) else {
            return Step::Corrupt;
        };
        let result = match parsed {
            // A chunk's length is implied by its own fields: a length field that says more
            // would swallow the chunks after it (a flipped bit lost 1 223 frames so).
            Record::Chunk { header, data }
                if len
                    != 8 * 3 + 4 + 4 + header.compression.len() as u64 + 8 + data.len() as u64 =>
            {
                let _ = (header, data);
                Step::Corrupt
            }
            // The same for the chunk's message index: a wrong length would skip chunks.
            Record::MessageIndex(ix) if len != 2 + 4 + 16 * ix.records.len() as u64 => {
                Step::Corrupt
            }
            Record::Chunk { header, data } => read_chunk(
                header,
                &data,
                resyncing,
                &mut self.topics,
                &mut self.metadata,
                &mut self.queued,
                self.last_frame,
            ),
            Record::Channel(c) => {
                self.topics.insert(c.id, c.topic.clone());
                Step::Continue
            }
            Record::Message { header, data } => {
                match self.topics.get(&header.channel_id).map(String::as_str) {
                    Some(TOPIC_FRAME) => match Frame::decode(&data[..]) {
                        Ok(f) if self.last_frame.is_none_or(|l| f.frame_number > l) => {
                            Step::Frame(Box::new(f))
                        }
                        _ => Step::Corrupt,
                    },
                    Some(TOPIC_METADATA) => match Metadata::decode(&data[..]) {
                        Ok(m) if !resyncing => {
                            self.metadata = Some(m);
                            Step::Continue
                        }
                        _ => Step::Corrupt,
                    },
                    Some(_) if !resyncing => Step::Continue,
                    _ => Step::Corrupt,
                }
            }
            Record::Footer(_) if op == OP_FOOTER => {
                // The file is whole only with its closing magic after the footer: a cut inside
                // it is a truncated file (every frame is still there).
                let whole = self.ensure(total + MAGIC.len()) && {
                    let end = self.pos + total;
                    &self.buf[end..end + MAGIC.len()] == MAGIC
                };
                self.recovery.complete = whole;
                self.recovery.truncated |= !whole;
                self.done = true;
                Step::End
            }
            _ => Step::Continue,
        };
        if !matches!(result, Step::Corrupt) {
            self.pos += total;
            self.last_record_len = total as u64;
        }
        result
    }

    fn next_inner(&mut self) -> Option<Frame> {
        let mut corrupt_start: Option<u64> = None;
        loop {
            if let Some(f) = self.queued.pop_front() {
                self.last_frame = Some(f.frame_number);
                return Some(f);
            }
            if self.done {
                return None;
            }
            match self.step(corrupt_start.is_some()) {
                Step::Chunk => {
                    self.chunked = true;
                    if let Some(start) = corrupt_start.take() {
                        self.note_corrupt(start, self.last_record_len);
                    }
                }
                Step::Frame(f) => {
                    if let Some(start) = corrupt_start.take() {
                        self.note_corrupt(start, self.last_record_len);
                    }
                    self.last_frame = Some(f.frame_number);
                    return Some(*f);
                }
                Step::Continue => {
                    if let Some(start) = corrupt_start.take() {
                        self.note_corrupt(start, self.last_record_len);
                    }
                }
                Step::Corrupt => {
                    if corrupt_start.is_none() {
                        corrupt_start = Some(self.offset + self.pos as u64);
                    }
                    self.pos += 1;
                    // Skip quickly to the next candidate message opcode.
                    loop {
                        if !self.ensure(1) {
                            break;
                        }
                        if matches!(self.buf[self.pos], OP_MESSAGE | OP_CHUNK) {
                            break;
                        }
                        self.pos += 1;
                    }
                }
                Step::End => {
                    // Damage that runs to the end of the file with nothing valid after it is
                    // a cut (a record half written when the writer was killed, or a length
                    // running past the end): the file is truncated there.
                    if corrupt_start.take().is_some() {
                        self.recovery.truncated = true;
                    }
                    self.done = true;
                }
            }
        }
    }

    /// Records the corrupt region that ended where the record just read began.
    fn note_corrupt(&mut self, start: u64, last_record_len: u64) {
        let end = self.offset + self.pos as u64 - last_record_len;
        if end > start {
            self.recovery.corrupt_regions.push((start, end - start));
        }
    }
}

/// Reads a chunk's records: a chunk whose CRC does not match is damage (and while
/// resynchronising, one without a CRC is not trusted either).
fn read_chunk(
    header: mcap::records::ChunkHeader,
    data: &[u8],
    resyncing: bool,
    known: &mut HashMap<u16, String>,
    metadata_out: &mut Option<Metadata>,
    queued: &mut VecDeque<Frame>,
    mut last: Option<u64>,
) -> Step {
    // robosoc writes uncompressed chunks; a compressed one (a log recompressed by another
    // tool) is not read.
    if !header.compression.is_empty() {
        return Step::Corrupt;
    }
    let crc = header.uncompressed_crc;
    if (crc == 0 && resyncing) || (crc != 0 && crc32fast::hash(data) != crc) {
        return Step::Corrupt;
    }
    let mut frames = Vec::new();
    let mut topics = Vec::new();
    let mut metadata = None;
    // The chunk's records, framed here (uncompressed) so each body is checked before parsing.
    let mut at = 0usize;
    while at < data.len() {
        let Some(head) = data.get(at..at + 9) else {
            return Step::Corrupt;
        };
        let op = head[0];
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or_default());
        let Some(body) = usize::try_from(len)
            .ok()
            .and_then(|n| data.get(at + 9..(at + 9).checked_add(n)?))
        else {
            return Step::Corrupt;
        };
        at += 9 + body.len();
        let Some(r) = crate::guard::parse_record(op, body) else {
            return Step::Corrupt;
        };
        match r {
            Record::Channel(c) => topics.push((c.id, c.topic.to_string())),
            Record::Message { header, data } => {
                let topic = topics
                    .iter()
                    .rev()
                    .find(|(id, _)| *id == header.channel_id)
                    .map(|(_, t)| t.as_str())
                    .or_else(|| known.get(&header.channel_id).map(String::as_str));
                match topic {
                    Some(TOPIC_FRAME) => match Frame::decode(&data[..]) {
                        Ok(f) if last.is_none_or(|l| f.frame_number > l) => {
                            last = Some(f.frame_number);
                            frames.push(f);
                        }
                        _ => return Step::Corrupt,
                    },
                    Some(TOPIC_METADATA) => match Metadata::decode(&data[..]) {
                        Ok(m) => metadata = Some(m),
                        Err(_) => return Step::Corrupt,
                    },
                    Some(_) => {}
                    // The channel was declared in a chunk lost to damage (each channel is
                    // declared once, in the first chunk). The CRC vouches for the bytes, and
                    // the frames' channel id is the same in every chunked format; any other
                    // undeclared channel (Foxglove's messages) is not ours to decode.
                    None if header.channel_id != crate::writer::ids::FRAME => {}
                    None => match Frame::decode(&data[..]) {
                        Ok(f) if last.is_none_or(|l| f.frame_number > l) => {
                            last = Some(f.frame_number);
                            frames.push(f);
                        }
                        _ => return Step::Corrupt,
                    },
                }
            }
            _ => {}
        }
    }
    known.extend(topics);
    if metadata_out.is_none() {
        *metadata_out = metadata;
    }
    queued.extend(frames);
    Step::Chunk
}

impl<R: Read> Iterator for LogReader<R> {
    type Item = Frame;

    fn next(&mut self) -> Option<Frame> {
        if let Some(f) = self.pending.take() {
            return Some(f);
        }
        self.next_inner()
    }
}

/// A whole log in memory.
#[derive(Debug, Clone)]
pub struct LogContents {
    /// The metadata record, unless it was lost.
    pub metadata: Option<Metadata>,
    /// Every frame that could be read, in order.
    pub frames: Vec<Frame>,
    /// What had to be repaired.
    pub recovery: Recovery,
}

/// Reads a whole log, recovering what it can.
pub fn read_log(path: &Path) -> Result<LogContents, LogError> {
    let mut reader = LogReader::open(path)?;
    let frames: Vec<Frame> = reader.by_ref().collect();
    Ok(LogContents {
        metadata: reader.metadata.take(),
        frames,
        recovery: reader.recovery.clone(),
    })
}
