//! TOML a user writes: match configurations, stbc parameter sets, robot profiles.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    match which % 3 {
        0 => drop(robosoc_runtime::MatchConfig::from_toml(text)),
        1 => drop(robosoc_play::StbcParams::from_toml(text)),
        _ => drop(robosoc_sim::RobotProfile::from_toml(text)),
    }
});
