//! Every datagram a league peer sends us: FIRASim environment and command packets, SSL-Vision
//! wrappers, VSSReferee commands and placements, vision-node messages. The first byte picks
//! the decoder so one corpus covers them all.
#![no_main]
use libfuzzer_sys::fuzz_target;
use robosoc_league::{fira, node, ssl, vssref};

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    match which % 8 {
        0 => drop(fira::decode_environment(rest)),
        1 => drop(fira::decode_packet(rest)),
        2 => drop(ssl::decode(rest)),
        3 => drop(vssref::decode_command(rest)),
        4 => drop(vssref::decode_placement(rest)),
        5 => drop(node::decode(rest)),
        6 => drop(node::decode_feed(rest)),
        _ => drop(node::decode_control(rest)),
    }
});
