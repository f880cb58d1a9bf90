//! The league loops (spec `system.md` §1.2): our team as a client of an outside world and our
//! simulator as a server of FIRASim's protocol.
//!
//! - [`client`]: `robosoc play` — a [`WorldSource`] (FIRASim's Environment, SSL-Vision's
//!   cameras) → [`TeamPipeline`](crate::TeamPipeline) → a [`CommandSink`] (FIRASim's command
//!   port, the radio), following a VSSReferee with set-piece placements;
//! - [`server`]: `robosoc sim serve --fira` — our physics and referee behind FIRASim's
//!   protocol, with built-in teams on the same pipeline, a synchronous mode, seeded noise and
//!   VSSRef commands for outside teams;
//! - [`referee`]: `robosoc referee` — a headless league referee on FIRASim's world (VSSRef
//!   commands, teams' placements, replacements, score, clock, log);
//! - [`io`]: the sources and sinks.
//!
//! Protocol details live in `robosoc_league::{fira, ssl, vssref}` and `robosoc_radio`.

pub mod client;
pub mod io;
pub mod referee;
pub mod server;

pub use client::{our_team, referee_action, run_play, PlayOptions, PlaySummary, RefereeAction};
pub use io::{CommandSink, FiraSink, FiraSource, Polled, SourceFrame, SslSource, WorldSource};
pub use referee::{run_referee, RefereeOptions, RefereeSummary};
pub use server::{builtin_team, run_sim_serve, ServeOptions, ServeSummary};

use robosoc_geom::Direction;
use robosoc_league::fira::Colour;
use std::net::Ipv4Addr;
use std::path::PathBuf;

use crate::config::MatchConfig;
use crate::{Error, Result};

pub(crate) fn usage(e: impl std::fmt::Display) -> Error {
    Error::Invalid(e.to_string())
}

pub(crate) fn io_fail(what: &str, e: std::io::Error) -> Error {
    Error::io(what, e)
}

pub(crate) fn load_config(p: &Option<PathBuf>) -> Result<MatchConfig> {
    match p {
        Some(p) => MatchConfig::load(p),
        None => Ok(MatchConfig::default()),
    }
}

pub(crate) fn iface(s: &str) -> Result<Ipv4Addr> {
    s.parse()
        .map_err(|_| usage(format!("--iface: '{s}' is not an IPv4 address")))
}

pub(crate) fn attack_of(s: &str, colour: Colour) -> Result<Direction> {
    match s {
        // FIRASim counts a ball past +x as a blue goal: blue attacks +x.
        "auto" => Ok(match colour {
            Colour::Blue => Direction::PositiveX,
            Colour::Yellow => Direction::NegativeX,
        }),
        "+x" => Ok(Direction::PositiveX),
        "-x" => Ok(Direction::NegativeX),
        o => Err(usage(format!(
            "--attack: '{o}' is not auto, +x or -x (the direction our team attacks)"
        ))),
    }
}
