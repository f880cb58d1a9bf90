//! A V4L2 camera as a frame source (Linux, cargo feature `v4l2`): the device is set to the
//! requested size in RGB24 (or YUYV, converted with BT.601) and read with the `read()` I/O
//! method. The kernel structures are declared here from the V4L2 UAPI (`videodev2.h`), so no
//! system headers or bindgen are needed.

use image::RgbImage;
use std::fs::{File, OpenOptions};
use std::io::Read;
use std::os::fd::AsRawFd;
use std::path::Path;

use crate::{Error, FrameSource};

#[repr(C)]
struct Capability {
    driver: [u8; 16],
    card: [u8; 32],
    bus_info: [u8; 32],
    version: u32,
    capabilities: u32,
    device_caps: u32,
    reserved: [u32; 3],
}

#[repr(C)]
#[derive(Clone, Copy)]
struct PixFormat {
    width: u32,
    height: u32,
    pixelformat: u32,
    field: u32,
    bytesperline: u32,
    sizeimage: u32,
    colorspace: u32,
    priv_: u32,
    flags: u32,
    ycbcr_enc: u32,
    quantization: u32,
    xfer_func: u32,
}

/// `struct v4l2_format`: the union is 200 bytes, aligned to 8 on 64-bit targets.
#[repr(C)]
struct Format {
    type_: u32,
    _pad: u32,
    pix: PixFormat,
    _rest: [u8; 200 - std::mem::size_of::<PixFormat>()],
}

const fn ioc(dir: u64, nr: u64, size: usize) -> u64 {
    (dir << 30) | ((size as u64) << 16) | ((b'V' as u64) << 8) | nr
}
const VIDIOC_QUERYCAP: u64 = ioc(2, 0, std::mem::size_of::<Capability>());
const VIDIOC_S_FMT: u64 = ioc(3, 5, std::mem::size_of::<Format>());
const BUF_TYPE_VIDEO_CAPTURE: u32 = 1;
const CAP_VIDEO_CAPTURE: u32 = 0x0000_0001;
const CAP_READWRITE: u32 = 0x0100_0000;

const fn fourcc(a: u8, b: u8, c: u8, d: u8) -> u32 {
    (a as u32) | ((b as u32) << 8) | ((c as u32) << 16) | ((d as u32) << 24)
}
const PIX_RGB24: u32 = fourcc(b'R', b'G', b'B', b'3');
const PIX_YUYV: u32 = fourcc(b'Y', b'U', b'Y', b'V');

/// A V4L2 capture device.
pub struct V4l2Camera {
    file: File,
    fmt: PixFormat,
    raw: Vec<u8>,
}

impl V4l2Camera {
    /// Opens `path` (e.g. `/dev/video0`) and asks for `width` × `height`.
    pub fn open(path: &Path, width: u32, height: u32) -> crate::Result<Self> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| Error::Device(format!("cannot open camera {}: {e}", path.display())))?;
        let fd = file.as_raw_fd();
        // SAFETY: the structures match the kernel UAPI layout and outlive the calls.
        let mut cap: Capability = unsafe { std::mem::zeroed() };
        if unsafe { libc::ioctl(fd, VIDIOC_QUERYCAP as _, &mut cap) } < 0 {
            return Err(Error::Device(format!(
                "{} is not a V4L2 device",
                path.display()
            )));
        }
        let caps = if cap.device_caps != 0 {
            cap.device_caps
        } else {
            cap.capabilities
        };
        if caps & CAP_VIDEO_CAPTURE == 0 || caps & CAP_READWRITE == 0 {
            return Err(Error::Device(format!(
                "{} cannot capture with read() (needs V4L2_CAP_READWRITE)",
                path.display()
            )));
        }
        let mut fmt = None;
        for pixelformat in [PIX_RGB24, PIX_YUYV] {
            let mut f: Format = unsafe { std::mem::zeroed() };
            f.type_ = BUF_TYPE_VIDEO_CAPTURE;
            f.pix.width = width;
            f.pix.height = height;
            f.pix.pixelformat = pixelformat;
            // SAFETY: as above.
            if unsafe { libc::ioctl(fd, VIDIOC_S_FMT as _, &mut f) } == 0
                && f.pix.pixelformat == pixelformat
            {
                fmt = Some(f.pix);
                break;
            }
        }
        let fmt = fmt.ok_or_else(|| {
            Error::Device(format!("{} offers neither RGB24 nor YUYV", path.display()))
        })?;
        Ok(V4l2Camera {
            raw: vec![0; fmt.sizeimage as usize],
            file,
            fmt,
        })
    }
}

/// BT.601 YUYV (4:2:2) → RGB24.
fn yuyv_to_rgb(src: &[u8], w: u32, h: u32, stride: u32, out: &mut [u8]) {
    let clamp = |v: i32| v.clamp(0, 255) as u8;
    for y in 0..h as usize {
        let row = &src[y * stride as usize..];
        for x in (0..w as usize).step_by(2) {
            let (y0, u, y1, v) = (
                row[x * 2] as i32,
                row[x * 2 + 1] as i32 - 128,
                row[x * 2 + 2] as i32,
                row[x * 2 + 3] as i32 - 128,
            );
            for (k, yy) in [(0, y0), (1, y1)] {
                let i = (y * w as usize + x + k) * 3;
                out[i] = clamp(yy + ((359 * v) >> 8));
                out[i + 1] = clamp(yy - ((88 * u + 183 * v) >> 8));
                out[i + 2] = clamp(yy + ((454 * u) >> 8));
            }
        }
    }
}

impl FrameSource for V4l2Camera {
    fn size(&self) -> (u32, u32) {
        (self.fmt.width, self.fmt.height)
    }

    fn next_frame(&mut self) -> crate::Result<Option<RgbImage>> {
        let n = self
            .file
            .read(&mut self.raw)
            .map_err(|e| Error::Device(format!("camera read failed: {e}")))?;
        if n == 0 {
            return Ok(None);
        }
        let (w, h) = (self.fmt.width, self.fmt.height);
        let mut img = RgbImage::new(w, h);
        if self.fmt.pixelformat == PIX_RGB24 {
            let stride = self.fmt.bytesperline.max(w * 3) as usize;
            for y in 0..h as usize {
                let src = &self.raw[y * stride..y * stride + w as usize * 3];
                img.as_mut()[y * w as usize * 3..(y + 1) * w as usize * 3].copy_from_slice(src);
            }
        } else {
            yuyv_to_rgb(
                &self.raw,
                w,
                h,
                self.fmt.bytesperline.max(w * 2),
                img.as_mut(),
            );
        }
        Ok(Some(img))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn ioctl_numbers_match_videodev2() {
        assert_eq!(super::VIDIOC_QUERYCAP, 0x8068_5600);
        assert_eq!(super::VIDIOC_S_FMT, 0xC0D0_5605);
        assert_eq!(std::mem::size_of::<super::Format>(), 208);
    }

    #[test]
    fn missing_device_is_a_clear_error() {
        let e = super::V4l2Camera::open(std::path::Path::new("/dev/video-none"), 640, 480)
            .err()
            .unwrap();
        assert!(e.to_string().contains("cannot open camera"));
    }

    #[test]
    fn yuyv_grey_and_colour() {
        let src = [128u8, 128, 128, 128, 81, 90, 81, 240];
        let mut out = [0u8; 12];
        super::yuyv_to_rgb(&src, 4, 1, 8, &mut out);
        assert_eq!(&out[..6], &[128, 128, 128, 128, 128, 128]);
        assert!(out[6] > 200 && out[7] < 60, "red-ish {:?}", &out[6..9]);
    }
}
