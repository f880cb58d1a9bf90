//! The live server: the match-analysis web application of Appendix C (spec `system.md` §2.4–2.8)
//! served over HTTP on 127.0.0.1 — the task replay simulator, the raw-data viewer, the statistics
//! screen and the charts — for a recorded match log or a match being played (real-time mode).
//!
//! The page is plain JavaScript, HTML and CSS embedded in the binary (`assets/`). The server
//! holds the match's `proto::Frame` records ([`ReplayData`]) and answers:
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

mod frames;
pub mod live;
pub mod netem;

use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use robosoc_log::proto;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::mpsc;
use std::sync::{Arc, RwLock};

pub use frames::{frame_index, runs, view_frames, MAX_FRAMES_PER_REQUEST};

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
    pub frames: Vec<proto::Frame>,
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
            frames,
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

/// The sending end of a live match: frames go in without blocking.
#[derive(Clone)]
pub struct LiveFeed {
    tx: mpsc::Sender<Option<Box<proto::Frame>>>,
}

impl LiveFeed {
    /// Queues one frame for the server (never blocks; a closed server is ignored, the log
    /// stays the authoritative record).
    pub fn send(&self, frame: &proto::Frame) {
        let _ = self.tx.send(Some(Box::new(frame.clone())));
    }

    /// Marks the match over.
    pub fn finish(&self) {
        let _ = self.tx.send(None);
    }
}

/// Starts the thread that appends a live match's frames to `shared` (and streams them to the
/// WebSocket clients of `hub`), and returns its feed.
pub fn live_feed(shared: &Shared, hub: Option<Arc<live::Hub>>) -> LiveFeed {
    let (tx, rx) = mpsc::channel::<Option<Box<proto::Frame>>>();
    let shared = shared.clone();
    std::thread::Builder::new()
        .name("robosoc-live-feed".into())
        .spawn(move || {
            lower_priority();
            while let Ok(msg) = rx.recv() {
                // Take whatever has queued up meanwhile, so a busy reader costs one lock, not one
                // per frame.
                let mut batch = vec![msg];
                batch.extend(rx.try_iter());
                if let Some(h) = &hub {
                    for f in batch.iter().flatten() {
                        h.send_frame(f);
                    }
                }
                let Ok(mut d) = shared.write() else { return };
                for m in batch {
                    match m {
                        Some(f) => d.frames.push(*f),
                        None => {
                            d.finished = true;
                            d.live = false;
                            if let Some(h) = &hub {
                                h.end(d.frames.last().map_or(0, |f| f.frame_number));
                            }
                        }
                    }
                }
            }
        })
        .expect("spawning the live-feed thread");
    LiveFeed { tx }
}

/// Spec §2.8: analysis and drawing run at a lower priority than the control loop, so on a
/// machine with few cores the 60 Hz loop wins the processor (nice +10 for the calling thread).
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: gettid and setpriority only read their integer arguments. On Linux the nice value
    // belongs to each thread, named by its thread id.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 10);
    }
}

#[derive(Clone)]
pub(crate) struct AppState {
    data: Shared,
    analyst: Arc<dyn Analyst>,
    hub: Option<Arc<live::Hub>>,
}

/// A server running on its own thread.
pub struct RunningServer {
    addr: SocketAddr,
    thread: std::thread::JoinHandle<Result<(), String>>,
}

impl RunningServer {
    /// The address it listens on (the real port when 0 was asked for).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Blocks until the server stops (it runs until the process ends or fails).
    pub fn wait(self) -> Result<(), Error> {
        self.thread
            .join()
            .map_err(|_| Error::Server("the server thread panicked".into()))?
            .map_err(Error::Server)
    }
}

/// Binds `addr` (reporting a taken or invalid address at once) and serves the app from a thread
/// with its own tokio runtime; with a `hub`, also the live stream at `/ws`.
pub fn start(
    addr: &str,
    data: Shared,
    analyst: Arc<dyn Analyst>,
    hub: Option<Arc<live::Hub>>,
) -> Result<RunningServer, Error> {
    let sock: SocketAddr = addr.parse().map_err(|_| {
        Error::Address(format!("'{addr}' is not an address such as 127.0.0.1:8080"))
    })?;
    let listen = |source| Error::Listen {
        addr: addr.to_string(),
        source,
    };
    let listener = std::net::TcpListener::bind(sock).map_err(listen)?;
    listener.set_nonblocking(true).map_err(listen)?;
    let bound = listener.local_addr().map_err(listen)?;
    let state = AppState { data, analyst, hub };
    let thread = std::thread::Builder::new()
        .name("robosoc-server".into())
        .spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .on_thread_start(lower_priority)
                .enable_all()
                .build()
                .map_err(|e| format!("cannot start the server runtime: {e}"))?;
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::from_std(listener)
                    .map_err(|e| format!("cannot listen: {e}"))?;
                axum::serve(listener, router(state))
                    .await
                    .map_err(|e| format!("server: {e}"))
            })
        })
        .map_err(|e| Error::Server(format!("cannot start the server thread: {e}")))?;
    Ok(RunningServer {
        addr: bound,
        thread,
    })
}

fn router(state: AppState) -> Router {
    Router::new()
        .route(
            "/",
            get(|| async { asset("text/html; charset=utf-8", INDEX_HTML) }),
        )
        .route(
            "/index.html",
            get(|| async { asset("text/html; charset=utf-8", INDEX_HTML) }),
        )
        .route(
            "/app.js",
            get(|| async { asset("text/javascript; charset=utf-8", APP_JS) }),
        )
        .route(
            "/live.js",
            get(|| async { asset("text/javascript; charset=utf-8", LIVE_JS) }),
        )
        .route(
            "/style.css",
            get(|| async { asset("text/css; charset=utf-8", STYLE_CSS) }),
        )
        .route("/api/meta", get(meta))
        .route("/api/frames", get(frames_api))
        .route("/api/stats", get(stats_api))
        .route("/api/chart", get(chart_api))
        .route("/ws", get(live::ws_handler))
        .route("/api/control", get(control_api))
        .fallback(|| async { error(StatusCode::NOT_FOUND, "no such page".into()) })
        .with_state(state)
}

/// The page.
pub const INDEX_HTML: &str = include_str!("../assets/index.html");
/// The application script.
pub const APP_JS: &str = include_str!("../assets/app.js");
/// The live stream client and the controller panel.
pub const LIVE_JS: &str = include_str!("../assets/live.js");
/// The style sheet.
pub const STYLE_CSS: &str = include_str!("../assets/style.css");

fn asset(kind: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, kind),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

pub(crate) fn error(code: StatusCode, msg: String) -> Response {
    (code, axum::Json(json!({ "error": msg }))).into_response()
}

/// Runs `f` on the match off the async workers (analysis can take milliseconds).
async fn with_data<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce(&ReplayData, &dyn Analyst) -> T + Send + 'static,
) -> Result<T, Response> {
    let data = st.data.clone();
    let analyst = st.analyst.clone();
    tokio::task::spawn_blocking(move || {
        let d = data.read().map_err(|_| "the match data is unavailable")?;
        Ok::<T, &str>(f(&d, analyst.as_ref()))
    })
    .await
    .map_err(|_| error(StatusCode::INTERNAL_SERVER_ERROR, "request failed".into()))?
    .map_err(|e| error(StatusCode::INTERNAL_SERVER_ERROR, e.into()))
}

async fn control_api(State(st): State<AppState>) -> Response {
    match &st.hub {
        Some(h) => axum::Json(h.control_json()).into_response(),
        None => error(StatusCode::NOT_FOUND, "not a live match".into()),
    }
}

async fn meta(State(st): State<AppState>) -> Response {
    match with_data(&st, |d, _| meta_json(d)).await {
        Ok(v) => axum::Json(v).into_response(),
        Err(r) => r,
    }
}

async fn frames_api(State(st): State<AppState>, Query(q): Query<Params>) -> Response {
    match with_data(&st, move |d, _| view_frames(d, &q)).await {
        Ok(Ok(v)) => axum::Json(v).into_response(),
        Ok(Err(e)) => error(StatusCode::BAD_REQUEST, e.to_string()),
        Err(r) => r,
    }
}

async fn stats_api(State(st): State<AppState>, Query(q): Query<Params>) -> Response {
    match with_data(&st, move |d, a| a.stats(d, &q)).await {
        Ok(Ok(v)) => axum::Json(v).into_response(),
        Ok(Err(e)) => error(StatusCode::BAD_REQUEST, e.to_string()),
        Err(r) => r,
    }
}

async fn chart_api(State(st): State<AppState>, Query(q): Query<Params>) -> Response {
    match with_data(&st, move |d, a| a.chart(d, &q)).await {
        Ok(Ok(svg)) => (
            [
                (header::CONTENT_TYPE, "image/svg+xml"),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            svg,
        )
            .into_response(),
        Ok(Err(e)) => error(StatusCode::BAD_REQUEST, e.to_string()),
        Err(r) => r,
    }
}

fn team_name(t: i32) -> &'static str {
    if t == proto::Team::Away as i32 {
        "away"
    } else {
        "home"
    }
}

/// What `/api/meta` answers.
pub fn meta_json(d: &ReplayData) -> Value {
    let m = &d.meta;
    let field = m.field.clone().unwrap_or_default();
    let (first, last) = match (d.frames.first(), d.frames.last()) {
        (Some(a), Some(b)) => (a.frame_number, b.frame_number),
        _ => (0, 0),
    };
    let has = |f: fn(&proto::Frame) -> bool| d.frames.iter().take(600).any(f);
    let mut sources = Vec::new();
    if has(|f| !f.tracked_robots.is_empty() || f.tracked_ball.is_some()) {
        sources.push("tracked");
    }
    if has(|f| f.detection.is_some()) {
        sources.push("detections");
    }
    if has(|f| !f.truth_robots.is_empty() || f.truth_ball.is_some()) {
        sources.push("truth");
    }
    let events: Vec<Value> = d
        .frames
        .iter()
        .flat_map(|f| f.events.iter().map(move |e| (f.frame_number, e)))
        .map(|(n, e)| {
            json!({
                "frame": n, "kind": e.kind, "team": team_name(e.team),
                "score": [e.score_home, e.score_away], "description": e.description,
            })
        })
        .collect();
    let last_frame = d.frames.last();
    json!({
        "label": d.label,
        "live": d.live,
        "finished": d.finished,
        "frame_rate": d.frame_rate(),
        "first": first,
        "last": last,
        "count": d.frames.len(),
        "runs": runs(&d.frames),
        "sources": sources,
        "home_team": m.home_team,
        "away_team": m.away_team,
        "home_colour": if m.home_colour.is_empty() { "blue" } else { m.home_colour.as_str() },
        "away_colour": if m.away_colour.is_empty() { "yellow" } else { m.away_colour.as_str() },
        "ball_radius": if m.ball_radius > 0.0 { m.ball_radius } else { 0.02135 },
        "field": {
            "name": field.name, "length": field.length, "width": field.width,
            "goal_width": field.goal_width, "goal_depth": field.goal_depth,
            "corner": field.corner, "goal_area_depth": field.goal_area_depth,
            "goal_area_width": field.goal_area_width, "penalty_area_depth": field.penalty_area_depth,
            "penalty_area_width": field.penalty_area_width,
            "penalty_mark_distance": field.penalty_mark_distance,
            "centre_circle_radius": field.centre_circle_radius, "line_width": field.line_width,
        },
        "camera": m.camera.as_ref().map(|c| json!({
            "width": c.width, "height": c.height, "focal_px": c.focal_px, "cx": c.cx,
            "cy": c.cy, "height_m": c.height_m, "k1": c.k1,
        })),
        "robots": m.robots.iter().map(|r| json!({
            "team": team_name(r.team), "id": r.id,
            "size": if r.size > 0.0 { r.size } else { 0.075 }, "mass": r.mass,
        })).collect::<Vec<_>>(),
        "score": last_frame.map(|f| [f.score_home, f.score_away]),
        "events": events,
        "seed": m.seed,
        "version": m.robosoc_version,
    })
}

#[cfg(test)]
mod tests;
