//! The live stream's client-message decoder: any bytes give a command or a refusal, never a
//! panic or a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = robosoc_web::live::parse_client(data);
});
