//! The match-log reader (files a user opens): any bytes give frames, a recovery report or one
//! error, never a panic, a hang or an unbounded allocation.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mut r) = robosoc_log::LogReader::new(std::io::Cursor::new(data)) {
        let n = r.by_ref().count();
        let rec = r.recovery();
        let _ = (n, rec.describe());
    }
});
