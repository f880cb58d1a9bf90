//! Frame sources for the vision tools and the capture ring: still images, a directory of
//! PNG/JPEG files, and video files decoded by an `ffmpeg` subprocess into a raw RGB pipe.

use image::RgbImage;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// Something that yields RGB8 frames.
pub trait FrameSource: Send {
    /// Frame size.
    fn size(&self) -> (u32, u32);
    /// The next frame, `Ok(None)` at the end.
    fn next_frame(&mut self) -> Result<Option<RgbImage>, String>;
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
pub fn open(path: &Path) -> Result<Box<dyn FrameSource>, String> {
    #[cfg(feature = "v4l2")]
    if path.to_str().is_some_and(|p| p.starts_with("/dev/video")) {
        return Ok(Box::new(crate::v4l2::V4l2Camera::open(path, 640, 480)?));
    }
    if !path.exists() {
        return Err(format!("{} does not exist", path.display()));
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

fn load(p: &Path) -> Result<RgbImage, String> {
    image::open(p)
        .map(|i| i.to_rgb8())
        .map_err(|e| format!("cannot read image {}: {e}", p.display()))
}

impl ImageFiles {
    /// One image.
    pub fn single(p: &Path) -> Result<Self, String> {
        let img = load(p)?;
        Ok(ImageFiles {
            files: vec![p.to_path_buf()],
            next: 0,
            size: img.dimensions(),
        })
    }

    /// Every PNG/JPEG in a directory, sorted by name; all must have the first one's size.
    pub fn directory(dir: &Path) -> Result<Self, String> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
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
            .ok_or_else(|| format!("no PNG or JPEG images in {}", dir.display()))?;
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

    fn next_frame(&mut self) -> Result<Option<RgbImage>, String> {
        let Some(p) = self.files.get(self.next) else {
            return Ok(None);
        };
        self.next += 1;
        let img = load(p)?;
        if img.dimensions() != self.size {
            return Err(format!(
                "{} is {}x{}, expected {}x{} like the first image",
                p.display(),
                img.width(),
                img.height(),
                self.size.0,
                self.size.1
            ));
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
    pub fn open(p: &Path) -> Result<Self, String> {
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
            .map_err(|e| format!("cannot run ffprobe (install ffmpeg): {e}"))?;
        let text = String::from_utf8_lossy(&probe.stdout);
        let parts: Vec<&str> = text.trim().split(',').collect();
        if !probe.status.success() || parts.len() < 3 {
            return Err(format!("{} is not a readable video", p.display()));
        }
        let w: u32 = parts[0]
            .parse()
            .map_err(|_| format!("{}: bad width", p.display()))?;
        let h: u32 = parts[1]
            .parse()
            .map_err(|_| format!("{}: bad height", p.display()))?;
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
            .map_err(|e| format!("cannot run ffmpeg: {e}"))?;
        Ok(Video {
            child,
            size: (w, h),
            fps,
        })
    }
}

impl FrameSource for Video {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn fps(&self) -> Option<f64> {
        (self.fps > 0.0).then_some(self.fps)
    }

    fn next_frame(&mut self) -> Result<Option<RgbImage>, String> {
        let (w, h) = self.size;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        let out = self.child.stdout.as_mut().ok_or("ffmpeg has no output")?;
        let mut filled = 0;
        while filled < buf.len() {
            match out.read(&mut buf[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) => return Err(format!("reading from ffmpeg: {e}")),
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

/// The simulated camera as a live source: plays a match and renders every frame.
pub struct SimulatedCamera {
    game: crate::match_loop::Match,
    previous: Option<robosoc_geom::WorldState>,
    size: (u32, u32),
}

impl SimulatedCamera {
    /// A source that plays the configured match.
    pub fn new(cfg: crate::config::MatchConfig) -> Result<Self, String> {
        let size = (cfg.camera.width, cfg.camera.height);
        Ok(SimulatedCamera {
            game: crate::match_loop::Match::new(cfg)?,
            previous: None,
            size,
        })
    }
}

impl FrameSource for SimulatedCamera {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn fps(&self) -> Option<f64> {
        Some(robosoc_geom::FRAME_RATE)
    }

    fn next_frame(&mut self) -> Result<Option<RgbImage>, String> {
        if self.game.finished() {
            return Ok(None);
        }
        let state = self.game.simulator().state();
        let frame = self.game.camera().render(&state, self.previous.as_ref());
        self.previous = Some(state);
        self.game.step();
        Ok(Some(frame.image))
    }
}
