use prost::Message;
use std::fs::File;
use std::path::{Path, PathBuf};

use crate::foxglove::{self as fox, FoxgloveView};
use crate::mcap_out::{McapOut, Out};
use crate::positions::{PositionIndex, ATTACHMENT_PREFIX, MEDIA_TYPE};
use crate::proto::{Frame, Metadata};
use crate::{LogError, DESCRIPTOR_SET, TOPIC_FRAME, TOPIC_METADATA};
use foxglove::messages::{FrameTransforms, Log, SceneUpdate};

/// The channel ids of a log. They are fixed (and the first two are those of format 2), so a
/// reader that lost the chunk declaring the channels still knows the frames by their id.
pub(crate) mod ids {
    /// The metadata message.
    pub const METADATA: u16 = 1;
    /// The frames.
    pub const FRAME: u16 = 2;
    /// Foxglove's coordinate frames.
    pub const TRANSFORMS: u16 = 3;
    /// Foxglove's scene.
    pub const SCENE: u16 = 4;
    /// Foxglove's log messages (the referee's events).
    pub const REFEREE: u16 = 5;
}

/// Writes a match log: one CRC-checked chunk per frame, handed to the operating system as soon
/// as it is written. Each chunk holds the robosoc frame and the same frame as Foxglove's
/// well-known messages.
pub struct LogWriter {
    path: PathBuf,
    out: Option<McapOut>,
    buf: Vec<u8>,
    view: FoxgloveView,
    index: PositionIndex,
    /// Positions blocks already written (each as soon as it filled).
    blocks: usize,
}

impl LogWriter {
    /// Creates (or truncates) `path` and writes the metadata record.
    pub fn create(path: &Path, metadata: &Metadata) -> Result<Self, LogError> {
        let io = |e| LogError::Io(format!("cannot write log {}", path.display()), e);
        let file = File::create(path).map_err(io)?;
        // One chunk per frame, written whole and flushed: each frame is on disk as soon as it
        // is written (kill -9 loses at most the frame being written) and carries its own CRC,
        // so a reader can tell a damaged frame from a good one and resynchronise on the next
        // good chunk. Uncompressed: one frame compresses poorly and costs time.
        let mut out = McapOut::create(
            file,
            "robosoc",
            concat!("robosoc-log ", env!("CARGO_PKG_VERSION")),
        )
        .map_err(io)?;
        out.schema(1, "robosoc.log.Metadata", "protobuf", DESCRIPTOR_SET);
        out.schema(2, "robosoc.log.Frame", "protobuf", DESCRIPTOR_SET);
        let foxglove_schemas = [
            (3, fox::schema::<FrameTransforms>()),
            (4, fox::schema::<SceneUpdate>()),
            (5, fox::schema::<Log>()),
        ];
        for (id, (name, encoding, data)) in &foxglove_schemas {
            out.schema(*id, name, encoding, data);
        }
        out.channel(ids::METADATA, 1, TOPIC_METADATA, "protobuf");
        out.channel(ids::FRAME, 2, TOPIC_FRAME, "protobuf");
        out.channel(ids::TRANSFORMS, 3, fox::TOPIC_TRANSFORMS, "protobuf");
        out.channel(ids::SCENE, 4, fox::TOPIC_SCENE, "protobuf");
        out.channel(ids::REFEREE, 5, fox::TOPIC_REFEREE, "protobuf");
        out.chunk(&[Out {
            channel: ids::METADATA,
            time: 0,
            data: &metadata.encode_to_vec(),
        }])
        .map_err(io)?;
        Ok(LogWriter {
            path: path.to_path_buf(),
            out: Some(out),
            buf: Vec::with_capacity(4096),
            view: FoxgloveView::new(metadata),
            index: PositionIndex::default(),
            blocks: 0,
        })
    }

    /// Appends one frame and flushes it.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), LogError> {
        let Some(out) = self.out.as_mut() else {
            return Err(LogError::Format("log already finished".into()));
        };
        self.buf.clear();
        frame
            .encode(&mut self.buf)
            .map_err(|e| LogError::Format(e.to_string()))?;
        let t = (frame.sim_time * 1e9).round().max(0.0) as u64;
        let fx = self.view.frame(frame);
        let transforms = fox::encode(&fx.transforms);
        let scene = fx.scene.as_ref().map(fox::encode);
        let events: Vec<Vec<u8>> = fx.events.iter().map(fox::encode).collect();
        let mut messages = vec![
            Out {
                channel: ids::FRAME,
                time: t,
                data: &self.buf,
            },
            Out {
                channel: ids::TRANSFORMS,
                time: t,
                data: &transforms,
            },
        ];
        if let Some(s) = &scene {
            messages.push(Out {
                channel: ids::SCENE,
                time: t,
                data: s,
            });
        }
        for e in &events {
            messages.push(Out {
                channel: ids::REFEREE,
                time: t,
                data: e,
            });
        }
        let path = &self.path;
        let err = |e| LogError::Io(format!("cannot write log {}", path.display()), e);
        out.chunk(&messages).map_err(err)?;
        self.index.push(frame);
        // A full block goes out now, not at the end: the index holds at most one block.
        if self.index.len() >= crate::positions::BLOCK_FRAMES {
            let body = self.index.take_block();
            attach_block(out, self.blocks, &body).map_err(err)?;
            self.blocks += 1;
        }
        Ok(())
    }

    /// Writes the positions index, the summary and the footer, and closes the file.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.close()
    }

    fn close(&mut self) -> Result<(), LogError> {
        if let Some(mut out) = self.out.take() {
            let path = &self.path;
            let err = |e| LogError::Io(format!("cannot finish log {}", path.display()), e);
            // The frames are already on disk; the index after them only speeds up reading.
            for (k, body) in self.index.encode_blocks().into_iter().enumerate() {
                attach_block(&mut out, self.blocks + k, &body).map_err(err)?;
            }
            out.finish().map_err(err)?;
        }
        Ok(())
    }
}

/// Writes positions block `k` as its attachment.
fn attach_block(out: &mut McapOut, k: usize, body: &[u8]) -> std::io::Result<()> {
    out.attach(&format!("{ATTACHMENT_PREFIX}{k:04}"), MEDIA_TYPE, body)
}

impl Drop for LogWriter {
    fn drop(&mut self) {
        // A writer dropped early (an error elsewhere) still ends with a valid footer.
        let _ = self.close();
    }
}
