//! The robot-soccer leagues' wire protocols, spoken over UDP ([`udp`]): SSL-Vision's
//! detection/geometry packets ([`ssl`]), FIRASim's environment/command/replacement packets
//! ([`fira`]), VSSReferee's commands and placements ([`vssref`]) and the distributed-vision
//! node messages of thesis §3.8 ([`node`]), each converted to and from robosoc's SI types
//! (spec `system.md` §1.2 and §3.8).
//!
//! The `.proto` files are our own, written from the public definitions with the same packages,
//! message names, field numbers and types, so our bytes are theirs (golden tests against
//! Google's protobuf in `tests/golden.rs`).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod error;
pub mod fira;
pub mod node;
pub mod nodes;
pub mod ssl;
pub mod ssl_vision;
pub mod udp;
pub mod vssref;

pub use error::{Error, Result};

/// The ecosystem's generated messages, from our own `.proto` files written after the public
/// definitions: SSL-Vision (`SSL_*`, no package), FIRASim (`fira_message`) and VSSReferee
/// (`VSSRef`), with the same packages, names, numbers and types, so our bytes are theirs.
#[allow(missing_docs, clippy::all)]
pub mod ecosystem {
    include!(concat!(env!("OUT_DIR"), "/ecosystem.rs"));
}
