//! The HTTP server: the routes of the web app, the live feed from the match loop, and the
//! server's thread with its own tokio runtime.

use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use robosoc_log::proto;
use std::net::SocketAddr;
use std::sync::mpsc;
use std::sync::Arc;

use crate::data::{error, Analyst, Error, Params, ReplayData, Shared};
use crate::frames::meta_json;
use crate::{frames, live};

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
        .route(
            "/ws",
            get(
                |State(st): State<AppState>, q: Query<Params>, ws: WebSocketUpgrade| async move {
                    live::ws_handler(st.hub.clone(), q, ws).await
                },
            ),
        )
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
    match with_data(&st, move |d, _| frames::view_frames(d, &q)).await {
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
