//! Image input: any bytes as a picture file, and whatever decodes, at any size, through the
//! colour vision stage as `robosoc vision detect` runs it. The first byte picks the file's
//! extension, which is how the image decoder is chosen (PNG, JPEG, BMP, GIF, TIFF, WebP, PNM,
//! TGA).
#![no_main]
use libfuzzer_sys::fuzz_target;
use robosoc_runtime::detect::{detect, Mapping};
use robosoc_vision::files::ThresholdsFile;

include!("common.rs");

const EXTENSIONS: [&str; 8] = ["png", "jpg", "bmp", "gif", "tiff", "webp", "pnm", "tga"];

fuzz_target!(|data: &[u8]| {
    static THRESHOLDS: std::sync::OnceLock<ThresholdsFile> = std::sync::OnceLock::new();
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let t = THRESHOLDS.get_or_init(|| {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests/data/vss-tag-set/thresholds.toml");
        ThresholdsFile::load(&p).expect("the committed thresholds load")
    });
    let ext = EXTENSIONS[which as usize % EXTENSIONS.len()];
    let p = as_file(&format!("frame.{ext}"), rest);
    let _ = detect(&p, t, Mapping::Flat(300.0), None, Some(1), false);
});
