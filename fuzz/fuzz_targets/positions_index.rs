//! A log's positions index block (an attachment `robosoc stats` trusts for speed).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut ix = robosoc_log::PositionIndex::default();
    let _ = ix.decode_block(data);
    let _ = ix.len();
});
