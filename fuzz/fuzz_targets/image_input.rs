//! Image input: any bytes as a picture file (PNG, JPEG, BMP, ... by content), and whatever
//! decodes, at any size, through the colour vision stage as `robosoc vision detect` runs it.
#![no_main]
use libfuzzer_sys::fuzz_target;
use robosoc_runtime::detect::{detect, Mapping};
use robosoc_vision::files::ThresholdsFile;

include!("common.rs");

fuzz_target!(|data: &[u8]| {
    static THRESHOLDS: std::sync::OnceLock<ThresholdsFile> = std::sync::OnceLock::new();
    let t = THRESHOLDS.get_or_init(|| {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests/data/vss-tag-set/thresholds.toml");
        ThresholdsFile::load(&p).expect("the committed thresholds load")
    });
    let p = as_file("frame.img", data);
    let _ = detect(&p, t, Mapping::Flat(300.0), None, Some(1), false);
});
