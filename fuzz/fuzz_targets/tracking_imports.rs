//! Real tracking data a user imports: the plain CSV and FIFA EPTS text with its XML metadata.
#![no_main]
use libfuzzer_sys::fuzz_target;

include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let out = as_file("out.mcap", b"");
    if which % 2 == 0 {
        let _ = robosoc_log::import::csv(&as_file("p.csv", rest), &out, 25.0, (105.0, 68.0), 75.0);
    } else {
        // The XML first, then the tracking text, split at the first NUL.
        let cut = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
        let meta = as_file("m.xml", &rest[..cut]);
        let text = as_file("t.txt", rest.get(cut + 1..).unwrap_or(&[]));
        let _ = robosoc_log::import::epts(&text, &meta, &out, 75.0);
    }
});
