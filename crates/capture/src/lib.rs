//! Frame capture [thesis §3.4; spec `vision.md` §6]: the [`FrameSource`]s a real camera's
//! vision reads — still images, a directory of PNG/JPEG files, video files decoded by an
//! `ffmpeg` subprocess into a raw RGB pipe, a V4L2 device (cargo feature `v4l2`) — and the
//! four-buffer capture [`ring`] that decouples grabbing from processing.

#![warn(missing_docs)]
// Only the V4L2 source declares kernel structures and calls ioctl.
#![cfg_attr(not(feature = "v4l2"), forbid(unsafe_code))]

pub mod ring;
#[cfg(feature = "v4l2")]
pub mod v4l2;

pub use ring::{Captured, Ring, RingStats, RING_SIZE};

use image::RgbImage;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// What can go wrong opening or reading a frame source.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The path names nothing.
    #[error("{} does not exist", .0.display())]
    NotFound(PathBuf),
    /// An image file could not be read or decoded.
    #[error("cannot read image {}: {message}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The decoder's reason.
        message: String,
    },
    /// A directory could not be listed.
    #[error("cannot list {}: {source}", path.display())]
    ListDir {
        /// The directory.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A directory holds no images.
    #[error("no PNG or JPEG images in {}", .0.display())]
    NoImages(PathBuf),
    /// An image in a directory differs in size from the first.
    #[error("{} is {}x{}, expected {}x{} like the first image", path.display(), got.0, got.1, expected.0, expected.1)]
    SizeMismatch {
        /// The image.
        path: PathBuf,
        /// Its size.
        got: (u32, u32),
        /// The first image's size.
        expected: (u32, u32),
    },
    /// ffmpeg or ffprobe could not be started.
    #[error("cannot run {tool}{hint}: {source}")]
    Spawn {
        /// The program.
        tool: &'static str,
        /// What to do about it.
        hint: &'static str,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A video file that ffprobe cannot describe.
    #[error("{}: {reason}", path.display())]
    BadVideo {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: &'static str,
    },
    /// Reading decoded frames failed.
    #[error("reading from {what}: {source}")]
    Read {
        /// The source.
        what: &'static str,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A camera device refused an operation.
    #[error("{0}")]
    Device(String),
    /// The capture thread stopped on an error of its source.
    #[error("{0}")]
    Source(String),
}

/// The result of a capture operation.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Something that yields RGB8 frames.
pub trait FrameSource: Send {
    /// Frame size.
    fn size(&self) -> (u32, u32);
    /// The next frame, `Ok(None)` at the end.
    fn next_frame(&mut self) -> Result<Option<RgbImage>>;
    /// Native frame rate, when the source has one (videos, cameras).
    fn fps(&self) -> Option<f64> {
        None
    }
}

fn is_video(p: &Path) -> bool {
    matches!(
        p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref(),
        Some("mp4" | "avi" | "mkv" | "mov" | "webm" | "m4v" | "mpg" | "mpeg")
    )
}

/// Opens an image, a directory of images, a video, or (with the `v4l2` feature) a camera device
/// such as `/dev/video0`.
pub fn open(path: &Path) -> Result<Box<dyn FrameSource>> {
    #[cfg(feature = "v4l2")]
    if path.to_str().is_some_and(|p| p.starts_with("/dev/video")) {
        return Ok(Box::new(crate::v4l2::V4l2Camera::open(path, 640, 480)?));
    }
    if !path.exists() {
        return Err(Error::NotFound(path.to_path_buf()));
    }
    if path.is_dir() {
        return Ok(Box::new(ImageFiles::directory(path)?));
    }
    if is_video(path) {
        return Ok(Box::new(Video::open(path)?));
    }
    Ok(Box::new(ImageFiles::single(path)?))
}

/// Still images, in name order.
pub struct ImageFiles {
    files: Vec<PathBuf>,
    next: usize,
    size: (u32, u32),
}

fn load(p: &Path) -> Result<RgbImage> {
    image::open(p)
        .map(|i| i.to_rgb8())
        .map_err(|e| Error::Image {
            path: p.to_path_buf(),
            message: e.to_string(),
        })
}

impl ImageFiles {
    /// One image.
    pub fn single(p: &Path) -> Result<Self> {
        let img = load(p)?;
        Ok(ImageFiles {
            files: vec![p.to_path_buf()],
            next: 0,
            size: img.dimensions(),
        })
    }

    /// Every PNG/JPEG in a directory, sorted by name; all must have the first one's size.
    pub fn directory(dir: &Path) -> Result<Self> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|source| Error::ListDir {
                path: dir.to_path_buf(),
                source,
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                matches!(
                    p.extension()
                        .and_then(|e| e.to_str())
                        .map(|e| e.to_ascii_lowercase())
                        .as_deref(),
                    Some("png" | "jpg" | "jpeg")
                )
            })
            .collect();
        files.sort();
        let first = files
            .first()
            .ok_or_else(|| Error::NoImages(dir.to_path_buf()))?;
        let size = load(first)?.dimensions();
        Ok(ImageFiles {
            files,
            next: 0,
            size,
        })
    }
}

impl FrameSource for ImageFiles {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn next_frame(&mut self) -> Result<Option<RgbImage>> {
        let Some(p) = self.files.get(self.next) else {
            return Ok(None);
        };
        self.next += 1;
        let img = load(p)?;
        if img.dimensions() != self.size {
            return Err(Error::SizeMismatch {
                path: p.clone(),
                got: img.dimensions(),
                expected: self.size,
            });
        }
        Ok(Some(img))
    }
}

/// A video decoded by `ffmpeg` (raw RGB24 on a pipe).
pub struct Video {
    child: Child,
    size: (u32, u32),
    /// Frames per second reported by ffprobe.
    pub fps: f64,
}

impl Video {
    /// Starts decoding.
    pub fn open(p: &Path) -> Result<Self> {
        let probe = Command::new("ffprobe")
            .args([
                "-v",
                "error",
                "-select_streams",
                "v:0",
                "-show_entries",
                "stream=width,height,r_frame_rate",
                "-of",
                "csv=p=0",
            ])
            .arg(p)
            .output()
            .map_err(|source| Error::Spawn {
                tool: "ffprobe",
                hint: " (install ffmpeg)",
                source,
            })?;
        let text = String::from_utf8_lossy(&probe.stdout);
        let parts: Vec<&str> = text.trim().split(',').collect();
        if !probe.status.success() || parts.len() < 3 {
            return Err(Error::BadVideo {
                path: p.to_path_buf(),
                reason: "not a readable video",
            });
        }
        let w: u32 = parts[0].parse().map_err(|_| Error::BadVideo {
            path: p.to_path_buf(),
            reason: "bad width",
        })?;
        let h: u32 = parts[1].parse().map_err(|_| Error::BadVideo {
            path: p.to_path_buf(),
            reason: "bad height",
        })?;
        // The frame buffer is w × h × 3 bytes: a probed size that would overflow it (or a
        // picture of nothing) is a bad video, not a wrapped allocation.
        if frame_bytes(w, h).is_none() {
            return Err(Error::BadVideo {
                path: p.to_path_buf(),
                reason: "frame size zero or beyond 16384 × 16384",
            });
        }
        let fps = match parts[2].split_once('/') {
            Some((a, b)) => a.parse::<f64>().unwrap_or(0.0) / b.parse::<f64>().unwrap_or(1.0),
            None => parts[2].parse().unwrap_or(0.0),
        };
        let child = Command::new("ffmpeg")
            .args(["-v", "error", "-i"])
            .arg(p)
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|source| Error::Spawn {
                tool: "ffmpeg",
                hint: "",
                source,
            })?;
        Ok(Video {
            child,
            size: (w, h),
            fps,
        })
    }
}

/// Bytes of one RGB frame of `w` × `h`, for sizes up to 16384 × 16384 (none for an empty
/// frame or a larger one).
pub fn frame_bytes(w: u32, h: u32) -> Option<usize> {
    if w == 0 || h == 0 || w > 16_384 || h > 16_384 {
        return None;
    }
    (w as usize).checked_mul(h as usize)?.checked_mul(3)
}

impl FrameSource for Video {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn fps(&self) -> Option<f64> {
        (self.fps > 0.0).then_some(self.fps)
    }

    fn next_frame(&mut self) -> Result<Option<RgbImage>> {
        let (w, h) = self.size;
        let mut buf = vec![0u8; frame_bytes(w, h).expect("checked when opened")];
        let out = self
            .child
            .stdout
            .as_mut()
            .ok_or_else(|| Error::Source("ffmpeg has no output".into()))?;
        let mut filled = 0;
        while filled < buf.len() {
            match out.read(&mut buf[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(source) => {
                    return Err(Error::Read {
                        what: "ffmpeg",
                        source,
                    })
                }
            }
        }
        if filled < buf.len() {
            return Ok(None); // end of video (a partial last frame is dropped)
        }
        Ok(RgbImage::from_raw(w, h, buf))
    }
}

impl Drop for Video {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod size_tests {
    use super::frame_bytes;

    /// Issue 19's D13: `w * h * 3` in u32 wrapped for a probed 65535 × 65535 video (a small
    /// buffer for a huge frame); sizes are checked and computed without overflow.
    #[test]
    fn frame_sizes_are_checked() {
        assert_eq!(frame_bytes(640, 480), Some(921_600));
        assert_eq!(frame_bytes(16_384, 16_384), Some(805_306_368));
        assert_eq!(frame_bytes(65_535, 65_535), None);
        assert_eq!(frame_bytes(0, 480), None);
    }
}
