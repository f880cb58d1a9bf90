//! The live server: the match-analysis web application of Appendix C (spec `system.md` §2.4–2.8)
//! served over HTTP on 127.0.0.1 — the task replay simulator, the raw-data viewer, the statistics
//! screen and the charts — for a recorded match log or a match being played (real-time mode).
//!
//! The page is plain JavaScript, HTML and CSS embedded in the binary (`assets/`). The server
//! holds the match's `proto::Frame` records ([`ReplayData`], a live match's older frames on disk:
//! [`FrameStore`]) and answers:
//!
//! | path | answer |
//! |---|---|
//! | `/` , `/app.js`, `/style.css` | the application |
//! | `/api/meta` | field geometry, robots, frame rate, first/last frame, runs of existing frames, events, live/finished |
//! | `/api/frames?from=&to=&source=` | each object's pose per frame (`tracked`, `detections` or `truth`), in metres and pixels |
//! | `/api/stats?from=&to=&…` | the statistics report, the same JSON as `robosoc stats --json` |
//! | `/api/chart?chart=&…` | a chart as SVG, drawn by the same code as `robosoc plot` |
//! | `/ws?token=&rate=` | live match only: the WebSocket stream and the controller's commands ([`live`]) |
//! | `/api/control` | live match only: the parameter sets, strategies and pause state in use |
//!
//! Statistics and charts are computed by an [`Analyst`] the caller supplies, so this crate
//! depends only on the log's plain data types. In real-time mode the match loop hands frames to
//! a [`LiveFeed`] — an unbounded channel, so the 16.67 ms loop never waits for the server
//! (spec §2.8 "no waiting on the network") — and a thread of the server appends them.
//!
//! The league protocols (SSL-Vision, FIRASim, VSSRef, node messages) live in `robosoc-league`
//! and the radio in `robosoc-radio`; this crate serves people, not robots.

#![warn(missing_docs)]

mod data;
mod frames;
pub mod live;
pub mod netem;
mod server;
pub mod store;

pub use data::{Analyst, Error, Params, ReplayData, Shared};
pub use frames::{meta_json, view_frames, MAX_FRAMES_PER_REQUEST};
pub use server::{
    live_feed, start, start_with, Limits, LiveFeed, RunningServer, APP_JS, INDEX_HTML, LIVE_JS,
    STYLE_CSS,
};
pub use store::FrameStore;

#[cfg(test)]
mod tests;
