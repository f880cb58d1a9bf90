use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};
use prost::Message;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::positions::{PositionIndex, ATTACHMENT_PREFIX, MEDIA_TYPE};
use crate::proto::{Frame, Metadata};
use crate::{LogError, DESCRIPTOR_SET, TOPIC_FRAME, TOPIC_METADATA};

/// Writes a match log: one CRC-checked chunk per frame, flushed to the operating system as soon
/// as it is written.
pub struct LogWriter {
    path: PathBuf,
    writer: Option<Writer<BufWriter<File>>>,
    frame_channel: u16,
    sequence: u32,
    buf: Vec<u8>,
    index: PositionIndex,
    /// Positions blocks already written (each as soon as it filled).
    blocks: usize,
}

impl LogWriter {
    /// Creates (or truncates) `path` and writes the metadata record.
    pub fn create(path: &Path, metadata: &Metadata) -> Result<Self, LogError> {
        let io = |e| LogError::Io(format!("cannot write log {}", path.display()), e);
        let file = File::create(path).map_err(io)?;
        let mcap_err = |e: mcap::McapError| {
            LogError::Format(format!("cannot write log {}: {e}", path.display()))
        };
        // One chunk per frame, closed by the flush after it: each frame is on disk as soon as
        // it is written (kill -9 loses at most the frame being written) and carries its own
        // CRC, so a reader can tell a damaged frame from a good one and resynchronise on the
        // next good chunk. Uncompressed: one frame compresses poorly and costs time.
        let options = WriteOptions::new()
            .profile("robosoc")
            .library(concat!("robosoc-log ", env!("CARGO_PKG_VERSION")))
            .use_chunks(true)
            .chunk_size(None)
            .calculate_chunk_crcs(true)
            .compression(None);
        let mut writer = options.create(BufWriter::new(file)).map_err(mcap_err)?;
        let meta_schema = writer
            .add_schema("robosoc.log.Metadata", "protobuf", DESCRIPTOR_SET)
            .map_err(mcap_err)?;
        let frame_schema = writer
            .add_schema("robosoc.log.Frame", "protobuf", DESCRIPTOR_SET)
            .map_err(mcap_err)?;
        let none = BTreeMap::new();
        let meta_channel = writer
            .add_channel(meta_schema, TOPIC_METADATA, "protobuf", &none)
            .map_err(mcap_err)?;
        let frame_channel = writer
            .add_channel(frame_schema, TOPIC_FRAME, "protobuf", &none)
            .map_err(mcap_err)?;
        writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: meta_channel,
                    sequence: 0,
                    log_time: 0,
                    publish_time: 0,
                },
                &metadata.encode_to_vec(),
            )
            .map_err(mcap_err)?;
        writer.flush().map_err(mcap_err)?;
        Ok(LogWriter {
            path: path.to_path_buf(),
            writer: Some(writer),
            frame_channel,
            sequence: 0,
            buf: Vec::with_capacity(4096),
            index: PositionIndex::default(),
            blocks: 0,
        })
    }

    /// Appends one frame and flushes it.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), LogError> {
        let Some(writer) = self.writer.as_mut() else {
            return Err(LogError::Format("log already finished".into()));
        };
        self.buf.clear();
        frame
            .encode(&mut self.buf)
            .map_err(|e| LogError::Format(e.to_string()))?;
        let t = (frame.sim_time * 1e9).round().max(0.0) as u64;
        self.sequence = self.sequence.wrapping_add(1);
        let path = &self.path;
        let err = |e: mcap::McapError| {
            LogError::Format(format!("cannot write log {}: {e}", path.display()))
        };
        writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: self.frame_channel,
                    sequence: self.sequence,
                    log_time: t,
                    publish_time: t,
                },
                &self.buf,
            )
            .map_err(err)?;
        writer.flush().map_err(err)?;
        self.index.push(frame);
        // A full block goes out now, not at the end: the index holds at most one block.
        if self.index.len() >= crate::positions::BLOCK_FRAMES {
            let body = self.index.take_block();
            attach_block(writer, self.blocks, body).map_err(err)?;
            writer.flush().map_err(err)?;
            self.blocks += 1;
        }
        Ok(())
    }

    /// Writes the positions index, the summary and the footer, and closes the file.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.close()
    }

    fn close(&mut self) -> Result<(), LogError> {
        if let Some(mut w) = self.writer.take() {
            let path = &self.path;
            let err = |e: mcap::McapError| {
                LogError::Format(format!("cannot finish log {}: {e}", path.display()))
            };
            // The frames are already on disk; the index after them only speeds up reading.
            for (k, body) in self.index.encode_blocks().into_iter().enumerate() {
                attach_block(&mut w, self.blocks + k, body).map_err(err)?;
            }
            w.finish().map_err(|e| {
                LogError::Format(format!("cannot finish log {}: {e}", path.display()))
            })?;
        }
        Ok(())
    }
}

/// Writes positions block `k` as its attachment.
fn attach_block(
    w: &mut Writer<BufWriter<File>>,
    k: usize,
    body: Vec<u8>,
) -> Result<(), mcap::McapError> {
    w.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: format!("{ATTACHMENT_PREFIX}{k:04}"),
        media_type: MEDIA_TYPE.into(),
        data: body.into(),
    })
}

impl Drop for LogWriter {
    fn drop(&mut self) {
        // A writer dropped early (an error elsewhere) still ends with a valid footer.
        let _ = self.close();
    }
}
