//! The match as the server holds it ([`ReplayData`]), what its requests carry ([`Params`]), who
//! computes statistics and charts for it ([`Analyst`]), and the errors and error answers.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use robosoc_log::proto;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::sync::{Arc, RwLock};

/// What the web server or one of its requests ran into.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A request the API refuses (answered with 400 and this message).
    #[error("{0}")]
    BadRequest(String),
    /// A listen address that is not an address (a usage error).
    #[error("{0}")]
    Address(String),
    /// The address cannot be listened on (taken, not ours).
    #[error("cannot listen on {addr}: {source}")]
    Listen {
        /// The address asked for.
        addr: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The server stopped on a failure.
    #[error("{0}")]
    Server(String),
}

impl Error {
    /// True for errors in what the user asked for (an address that is not one).
    pub fn is_usage(&self) -> bool {
        matches!(self, Error::Address(_))
    }
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::BadRequest(message)
    }
}

/// Query parameters of a request, by name.
pub type Params = HashMap<String, String>;

/// A match as the server holds it: the log's metadata and its frames in frame order.
#[derive(Debug, Default)]
pub struct ReplayData {
    /// The log's metadata (field geometry, robots, frame rate, camera).
    pub meta: proto::Metadata,
    /// Every frame so far, in increasing frame number.
    pub frames: crate::FrameStore,
    /// What is shown: the log's path, or `live`.
    pub label: String,
    /// True while frames are still arriving from a match being played.
    pub live: bool,
    /// True once the match is over (always true for a log).
    pub finished: bool,
}

impl ReplayData {
    /// A finished recording.
    pub fn recorded(label: &str, meta: proto::Metadata, frames: Vec<proto::Frame>) -> Self {
        Self {
            meta,
            frames: crate::FrameStore::from_frames(frames),
            label: label.into(),
            live: false,
            finished: true,
        }
    }

    /// The frame rate from the metadata (60 Hz when it does not say).
    pub fn frame_rate(&self) -> f64 {
        if self.meta.frame_rate > 0.0 {
            self.meta.frame_rate
        } else {
            60.0
        }
    }
}

/// The match, shared between the server and whoever feeds it.
pub type Shared = Arc<RwLock<ReplayData>>;

/// Computes what the statistics screen and the charts show; implemented by the `robosoc`
/// crate with the same code as `robosoc stats` and `robosoc plot`.
pub trait Analyst: Send + Sync + 'static {
    /// The statistics report for the request's window and options, as JSON.
    fn stats(&self, data: &ReplayData, params: &Params) -> Result<Value, Error>;
    /// A chart as SVG text.
    fn chart(&self, data: &ReplayData, params: &Params) -> Result<String, Error>;
}

/// An error answer: the status and `{"error": msg}`.
pub(crate) fn error(code: StatusCode, msg: String) -> Response {
    (code, axum::Json(json!({ "error": msg }))).into_response()
}

pub(crate) fn team_name(t: i32) -> &'static str {
    if t == proto::Team::Away as i32 {
        "away"
    } else {
        "home"
    }
}
