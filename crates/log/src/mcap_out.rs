//! A streaming MCAP writer for robosoc's layout: every chunk is built whole in memory and goes
//! to the file in one write, and the summary's per-chunk index goes to an unlinked temporary
//! file until the end, so a writer's memory does not grow with the match.
//!
//! Why not `mcap::Writer`: it keeps every chunk's index in memory until `finish` (about 320
//! bytes a frame with one chunk per frame: 1.1 MiB a minute, measured in the one-hour soak),
//! and writes a chunk's header before its body and patches it afterwards, which a kill -9 can
//! tear. The records written here follow the MCAP specification (<https://mcap.dev/spec>); the
//! `mcap` crate's reader and the MCAP project's Python reader read them back in the tests.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};

/// The MCAP magic that opens and closes a file.
pub(crate) const MAGIC: &[u8] = b"\x89MCAP0\r\n";

const OP_HEADER: u8 = 0x01;
const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_MESSAGE_INDEX: u8 = 0x07;
const OP_CHUNK_INDEX: u8 = 0x08;
const OP_ATTACHMENT: u8 = 0x09;
const OP_ATTACHMENT_INDEX: u8 = 0x0A;
const OP_STATISTICS: u8 = 0x0B;
const OP_SUMMARY_OFFSET: u8 = 0x0E;
const OP_DATA_END: u8 = 0x0F;

/// One message of a chunk.
pub(crate) struct Out<'a> {
    /// Its channel.
    pub channel: u16,
    /// Nanoseconds (robosoc: simulated time since the start of the match).
    pub time: u64,
    /// The encoded message.
    pub data: &'a [u8],
}

/// A schema declared with [`McapOut::schema`].
struct SchemaRec {
    id: u16,
    name: String,
    encoding: String,
    data: Vec<u8>,
}

/// A channel declared with [`McapOut::channel`].
struct ChannelRec {
    id: u16,
    schema: u16,
    topic: String,
    encoding: String,
}

/// The writer. Schemas and channels are declared first and written into the first chunk, as
/// `mcap::Writer` did, so a format-2 reader finds them where it always did.
pub(crate) struct McapOut {
    out: BufWriter<File>,
    /// Bytes written so far (the file offset of the next record).
    pos: u64,
    schemas: Vec<SchemaRec>,
    channels: Vec<ChannelRec>,
    /// Schemas and channels not yet written (they go into the next chunk).
    undeclared: bool,
    /// Every chunk's index record, encoded, waiting for the summary.
    chunk_indexes: File,
    chunk_count: u32,
    attachment_indexes: Vec<u8>,
    attachment_count: u32,
    counts: BTreeMap<u16, u64>,
    bounds: Option<(u64, u64)>,
    // Reused between chunks: a frame's chunk is built without allocating.
    records: Vec<u8>,
    record: Vec<u8>,
    indexes: BTreeMap<u16, Vec<(u64, u64)>>,
}

fn put_str(b: &mut Vec<u8>, s: &str) {
    b.extend_from_slice(&(s.len() as u32).to_le_bytes());
    b.extend_from_slice(s.as_bytes());
}

fn put_u16(b: &mut Vec<u8>, v: u16) {
    b.extend_from_slice(&v.to_le_bytes());
}

fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}

fn put_u64(b: &mut Vec<u8>, v: u64) {
    b.extend_from_slice(&v.to_le_bytes());
}

/// Appends one record: opcode, length, body.
fn put_record(b: &mut Vec<u8>, op: u8, body: &[u8]) {
    b.push(op);
    put_u64(b, body.len() as u64);
    b.extend_from_slice(body);
}

impl McapOut {
    /// Opens the file: magic and header.
    pub fn create(file: File, profile: &str, library: &str) -> io::Result<Self> {
        let mut w = McapOut {
            out: BufWriter::with_capacity(1 << 16, file),
            pos: 0,
            schemas: Vec::new(),
            channels: Vec::new(),
            undeclared: false,
            chunk_indexes: tempfile::tempfile()?,
            chunk_count: 0,
            attachment_indexes: Vec::new(),
            attachment_count: 0,
            counts: BTreeMap::new(),
            bounds: None,
            records: Vec::with_capacity(8192),
            record: Vec::with_capacity(256),
            indexes: BTreeMap::new(),
        };
        let mut body = Vec::new();
        put_str(&mut body, profile);
        put_str(&mut body, library);
        let mut head = MAGIC.to_vec();
        put_record(&mut head, OP_HEADER, &body);
        w.write(&head)?;
        Ok(w)
    }

    fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.out.write_all(bytes)?;
        self.pos += bytes.len() as u64;
        Ok(())
    }

    /// Declares a schema (written with the next chunk); ids are given by the caller, so a
    /// reader that lost the chunk declaring them can still tell the channels apart.
    pub fn schema(&mut self, id: u16, name: &str, encoding: &str, data: &[u8]) {
        self.schemas.push(SchemaRec {
            id,
            name: name.into(),
            encoding: encoding.into(),
            data: data.to_vec(),
        });
        self.undeclared = true;
    }

    /// Declares a channel (written with the next chunk).
    pub fn channel(&mut self, id: u16, schema: u16, topic: &str, encoding: &str) {
        self.channels.push(ChannelRec {
            id,
            schema,
            topic: topic.into(),
            encoding: encoding.into(),
        });
        self.counts.entry(id).or_insert(0);
        self.undeclared = true;
    }

    fn schema_body(s: &SchemaRec, b: &mut Vec<u8>) {
        put_u16(b, s.id);
        put_str(b, &s.name);
        put_str(b, &s.encoding);
        put_u32(b, s.data.len() as u32);
        b.extend_from_slice(&s.data);
    }

    fn channel_body(c: &ChannelRec, b: &mut Vec<u8>) {
        put_u16(b, c.id);
        put_u16(b, c.schema);
        put_str(b, &c.topic);
        put_str(b, &c.encoding);
        put_u32(b, 0); // no metadata
    }

    /// Writes one chunk holding `messages` (and any pending declarations), then its message
    /// indexes, and hands the bytes to the operating system.
    pub fn chunk(&mut self, messages: &[Out<'_>]) -> io::Result<()> {
        self.records.clear();
        self.indexes.clear();
        if self.undeclared {
            for s in &self.schemas {
                self.record.clear();
                Self::schema_body(s, &mut self.record);
                put_record(&mut self.records, OP_SCHEMA, &self.record);
            }
            for c in &self.channels {
                self.record.clear();
                Self::channel_body(c, &mut self.record);
                put_record(&mut self.records, OP_CHANNEL, &self.record);
            }
            self.undeclared = false;
        }
        let (mut lo, mut hi) = (u64::MAX, 0u64);
        for m in messages {
            let offset = self.records.len() as u64;
            self.indexes
                .entry(m.channel)
                .or_default()
                .push((m.time, offset));
            self.records.push(OP_MESSAGE);
            put_u64(&mut self.records, (2 + 4 + 8 + 8 + m.data.len()) as u64);
            put_u16(&mut self.records, m.channel);
            // The sequence is per channel and optional in MCAP; robosoc numbers messages by
            // their count on the channel.
            let n = self.counts.entry(m.channel).or_insert(0);
            put_u32(&mut self.records, *n as u32);
            *n += 1;
            put_u64(&mut self.records, m.time);
            put_u64(&mut self.records, m.time);
            self.records.extend_from_slice(m.data);
            lo = lo.min(m.time);
            hi = hi.max(m.time);
        }
        if messages.is_empty() {
            lo = 0;
        } else {
            self.bounds = Some(
                self.bounds
                    .map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))),
            );
        }
        let crc = crc32fast::hash(&self.records);
        let mut chunk = Vec::with_capacity(self.records.len() + 64);
        let mut head = Vec::with_capacity(40);
        put_u64(&mut head, lo);
        put_u64(&mut head, hi);
        put_u64(&mut head, self.records.len() as u64);
        put_u32(&mut head, crc);
        put_str(&mut head, "");
        put_u64(&mut head, self.records.len() as u64);
        chunk.push(OP_CHUNK);
        put_u64(&mut chunk, (head.len() + self.records.len()) as u64);
        chunk.extend_from_slice(&head);
        chunk.extend_from_slice(&self.records);
        let chunk_start = self.pos;
        let chunk_length = chunk.len() as u64;
        // The message indexes follow the chunk, one per channel, in the same write.
        let mut offsets: Vec<(u16, u64)> = Vec::new();
        let index_start = chunk_start + chunk_length;
        for (channel, entries) in &self.indexes {
            offsets.push((*channel, chunk_start + chunk.len() as u64));
            self.record.clear();
            put_u16(&mut self.record, *channel);
            put_u32(&mut self.record, (entries.len() * 16) as u32);
            for (t, o) in entries {
                put_u64(&mut self.record, *t);
                put_u64(&mut self.record, *o);
            }
            put_record(&mut chunk, OP_MESSAGE_INDEX, &self.record);
        }
        let index_length = chunk_start + chunk.len() as u64 - index_start;
        self.write(&chunk)?;
        self.out.flush()?;
        // The chunk's index for the summary: to disk, not memory.
        self.record.clear();
        put_u64(&mut self.record, lo);
        put_u64(&mut self.record, hi);
        put_u64(&mut self.record, chunk_start);
        put_u64(&mut self.record, chunk_length);
        put_u32(&mut self.record, (offsets.len() * 10) as u32);
        for (c, o) in &offsets {
            put_u16(&mut self.record, *c);
            put_u64(&mut self.record, *o);
        }
        put_u64(&mut self.record, index_length);
        put_str(&mut self.record, "");
        put_u64(&mut self.record, self.records.len() as u64);
        put_u64(&mut self.record, self.records.len() as u64);
        let mut rec = Vec::with_capacity(self.record.len() + 9);
        put_record(&mut rec, OP_CHUNK_INDEX, &self.record);
        self.chunk_indexes.write_all(&rec)?;
        self.chunk_count += 1;
        Ok(())
    }

    /// Writes an attachment (with its CRC) and flushes it.
    pub fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> io::Result<()> {
        let mut body = Vec::with_capacity(data.len() + name.len() + media_type.len() + 40);
        put_u64(&mut body, 0);
        put_u64(&mut body, 0);
        put_str(&mut body, name);
        put_str(&mut body, media_type);
        put_u64(&mut body, data.len() as u64);
        body.extend_from_slice(data);
        let crc = crc32fast::hash(&body);
        put_u32(&mut body, crc);
        let mut rec = Vec::with_capacity(body.len() + 9);
        put_record(&mut rec, OP_ATTACHMENT, &body);
        let offset = self.pos;
        self.write(&rec)?;
        self.out.flush()?;
        let mut idx = Vec::new();
        put_u64(&mut idx, offset);
        put_u64(&mut idx, rec.len() as u64);
        put_u64(&mut idx, 0);
        put_u64(&mut idx, 0);
        put_u64(&mut idx, data.len() as u64);
        put_str(&mut idx, name);
        put_str(&mut idx, media_type);
        put_record(&mut self.attachment_indexes, OP_ATTACHMENT_INDEX, &idx);
        self.attachment_count += 1;
        Ok(())
    }

    /// Ends the data section and writes the summary (schemas, channels, statistics, chunk and
    /// attachment indexes), its offsets, the footer and the closing magic.
    pub fn finish(mut self) -> io::Result<()> {
        let mut end = Vec::new();
        put_record(&mut end, OP_DATA_END, &0u32.to_le_bytes());
        self.write(&end)?;
        let summary_start = self.pos;
        let mut crc = crc32fast::Hasher::new();
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        // Schemas and channels, then statistics, each a group.
        let mut buf = Vec::new();
        fn group(
            w: &mut McapOut,
            groups: &mut Vec<(u8, u64, u64)>,
            crc: &mut crc32fast::Hasher,
            op: u8,
            buf: &mut Vec<u8>,
        ) -> io::Result<()> {
            if !buf.is_empty() {
                groups.push((op, w.pos, buf.len() as u64));
                crc.update(buf);
                w.write(buf)?;
                buf.clear();
            }
            Ok(())
        }
        for s in &self.schemas {
            let mut b = Vec::new();
            Self::schema_body(s, &mut b);
            put_record(&mut buf, OP_SCHEMA, &b);
        }
        group(&mut self, &mut groups, &mut crc, OP_SCHEMA, &mut buf)?;
        for c in &self.channels {
            let mut b = Vec::new();
            Self::channel_body(c, &mut b);
            put_record(&mut buf, OP_CHANNEL, &b);
        }
        group(&mut self, &mut groups, &mut crc, OP_CHANNEL, &mut buf)?;
        let (lo, hi) = self.bounds.unwrap_or((0, 0));
        let mut st = Vec::new();
        put_u64(&mut st, self.counts.values().sum());
        put_u16(&mut st, self.schemas.len() as u16);
        put_u32(&mut st, self.channels.len() as u32);
        put_u32(&mut st, self.attachment_count);
        put_u32(&mut st, 0);
        put_u32(&mut st, self.chunk_count);
        put_u64(&mut st, lo);
        put_u64(&mut st, hi);
        put_u32(&mut st, (self.counts.len() * 10) as u32);
        for (c, n) in &self.counts {
            put_u16(&mut st, *c);
            put_u64(&mut st, *n);
        }
        put_record(&mut buf, OP_STATISTICS, &st);
        group(&mut self, &mut groups, &mut crc, OP_STATISTICS, &mut buf)?;
        // The chunk indexes, copied from the spill file in blocks.
        let len = self.chunk_indexes.stream_position()?;
        if len > 0 {
            groups.push((OP_CHUNK_INDEX, self.pos, len));
            self.chunk_indexes.seek(SeekFrom::Start(0))?;
            let mut block = vec![0u8; 1 << 16];
            let mut left = len;
            while left > 0 {
                let n = (block.len() as u64).min(left) as usize;
                self.chunk_indexes.read_exact(&mut block[..n])?;
                crc.update(&block[..n]);
                self.write(&block[..n])?;
                left -= n as u64;
            }
        }
        let mut att = std::mem::take(&mut self.attachment_indexes);
        group(
            &mut self,
            &mut groups,
            &mut crc,
            OP_ATTACHMENT_INDEX,
            &mut att,
        )?;
        let offsets_start = self.pos;
        let mut offs = Vec::new();
        for (op, start, length) in &groups {
            let mut b = Vec::new();
            b.push(*op);
            put_u64(&mut b, *start);
            put_u64(&mut b, *length);
            put_record(&mut offs, OP_SUMMARY_OFFSET, &b);
        }
        // The footer's CRC covers the summary, the offsets and the footer up to the CRC.
        let mut footer = Vec::new();
        footer.push(OP_FOOTER);
        put_u64(&mut footer, 20);
        put_u64(&mut footer, summary_start);
        put_u64(&mut footer, offsets_start);
        crc.update(&offs);
        crc.update(&footer);
        put_u32(&mut footer, crc.finalize());
        self.write(&offs)?;
        self.write(&footer)?;
        self.write(MAGIC)?;
        self.out.flush()?;
        Ok(())
    }
}
