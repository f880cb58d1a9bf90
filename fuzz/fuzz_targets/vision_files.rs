//! The vision stage's files: thresholds (with classes and patterns), landmarks (fitted into a
//! calibration, lens terms and all, bounded solvers) and OpenCV calibrations (YAML and JSON).
#![no_main]
use libfuzzer_sys::fuzz_target;
use robosoc_vision::files::{load_landmarks, ThresholdsFile};

include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    match which % 4 {
        0 => {
            if let Ok(t) = ThresholdsFile::load(&as_file("t.toml", rest)) {
                let _ = t.ordered();
            }
        }
        1 => drop(load_landmarks(&as_file("l.toml", rest), 640, 480)),
        2 => drop(robosoc_vision::opencv::read(&as_file("c.yml", rest))),
        _ => drop(robosoc_vision::opencv::read(&as_file("c.json", rest))),
    }
});
