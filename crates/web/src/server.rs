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

/// How much the server lets clients hold: every limit closes the connection of a client that
/// would otherwise keep a slot for nothing (a half-sent request, a stalled reader).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// HTTP connections open at once; one more is answered 503 and closed. A WebSocket leaves
    /// this count once upgraded (the live hub has its own limit).
    pub max_connections: usize,
    /// Time to receive a request's headers, counted from when the server is ready for the
    /// request: this is also how long an idle keep-alive connection stays open.
    pub header_timeout: std::time::Duration,
    /// Time a response may wait on a client that does not read it.
    pub write_stall: std::time::Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_connections: 512,
            header_timeout: std::time::Duration::from_secs(10),
            write_stall: std::time::Duration::from_secs(30),
        }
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
    start_with(addr, data, analyst, hub, Limits::default())
}

/// [`start`] with chosen [`Limits`].
pub fn start_with(
    addr: &str,
    data: Shared,
    analyst: Arc<dyn Analyst>,
    hub: Option<Arc<live::Hub>>,
    limits: Limits,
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
                serve(listener, router(state), limits).await;
                Ok(())
            })
        })
        .map_err(|e| Error::Server(format!("cannot start the server thread: {e}")))?;
    Ok(RunningServer {
        addr: bound,
        thread,
    })
}

/// The accept loop. axum's own `serve` sets no header timeout and no connection limit, so
/// 300 half-sent requests stayed open for ever; this one serves each connection with hyper's
/// HTTP/1 builder, a header timeout and a watchdog on stalled writes, under a semaphore.
async fn serve(listener: tokio::net::TcpListener, app: Router, limits: Limits) {
    use hyper_util::rt::{TokioIo, TokioTimer};
    let slots = Arc::new(tokio::sync::Semaphore::new(limits.max_connections));
    loop {
        let stream = match listener.accept().await {
            Ok((s, _)) => s,
            Err(_) => {
                // Out of file descriptors and the like: wait rather than spin.
                tokio::time::sleep(std::time::Duration::from_millis(50)).await;
                continue;
            }
        };
        let Ok(slot) = slots.clone().try_acquire_owned() else {
            tokio::spawn(refuse_busy(stream));
            continue;
        };
        let _ = stream.set_nodelay(true);
        let progress = Arc::new(Stall::default());
        let io = TokioIo::new(Watched {
            inner: stream,
            stall: progress.clone(),
        });
        let service = hyper_util::service::TowerToHyperService::new(app.clone());
        tokio::spawn(async move {
            let mut builder = hyper::server::conn::http1::Builder::new();
            builder
                .timer(TokioTimer::new())
                .header_read_timeout(limits.header_timeout)
                .keep_alive(true);
            let conn = builder.serve_connection(io, service).with_upgrades();
            tokio::select! {
                _ = conn => {}
                _ = progress.stalled_for(limits.write_stall) => {}
            }
            drop(slot);
        });
    }
}

/// Answers a connection over the limit with 503 and closes it, waiting at most a second on the
/// client.
async fn refuse_busy(mut stream: tokio::net::TcpStream) {
    use tokio::io::AsyncWriteExt;
    let body = "the server has too many connections open; try again shortly";
    let reply = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: text/plain; charset=utf-8\r\ncontent-length: {}\r\nretry-after: 1\r\nconnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = tokio::time::timeout(
        std::time::Duration::from_secs(1),
        stream.write_all(reply.as_bytes()),
    )
    .await;
    let _ = tokio::time::timeout(std::time::Duration::from_secs(1), stream.shutdown()).await;
    // A lingering close: closing with the client's request unread would send a reset, which
    // can reach the client before the 503 and hide it (a test saw a broken pipe under load).
    // Read and drop what the client sends, for a second at most.
    let _ = tokio::time::timeout(std::time::Duration::from_secs(1), async {
        use tokio::io::AsyncReadExt;
        let mut sink = [0u8; 4096];
        let mut left = 64 * 1024usize;
        while left > 0 {
            match stream.read(&mut sink).await {
                Ok(0) | Err(_) => break,
                Ok(n) => left = left.saturating_sub(n),
            }
        }
    })
    .await;
}

/// When a connection's writes began to wait on the client (ms since `origin`; 0: not waiting).
struct Stall {
    origin: std::time::Instant,
    since_ms: std::sync::atomic::AtomicU64,
}

impl Default for Stall {
    fn default() -> Self {
        Stall {
            origin: std::time::Instant::now(),
            since_ms: std::sync::atomic::AtomicU64::new(0),
        }
    }
}

impl Stall {
    fn now_ms(&self) -> u64 {
        // +1 so that a stall at the very start is not read as "not waiting".
        self.origin.elapsed().as_millis() as u64 + 1
    }

    fn blocked(&self) {
        use std::sync::atomic::Ordering;
        let _ =
            self.since_ms
                .compare_exchange(0, self.now_ms(), Ordering::Relaxed, Ordering::Relaxed);
    }

    fn moved(&self) {
        self.since_ms.store(0, std::sync::atomic::Ordering::Relaxed);
    }

    /// Resolves once writes have waited on the client for `limit` without moving.
    async fn stalled_for(&self, limit: std::time::Duration) {
        let limit_ms = limit.as_millis() as u64;
        let tick = (limit / 4).clamp(
            std::time::Duration::from_millis(10),
            std::time::Duration::from_secs(1),
        );
        loop {
            tokio::time::sleep(tick).await;
            let since = self.since_ms.load(std::sync::atomic::Ordering::Relaxed);
            if since != 0 && self.now_ms().saturating_sub(since) >= limit_ms {
                return;
            }
        }
    }
}

/// A TCP stream that notes when its writes start and stop waiting on the peer.
struct Watched {
    inner: tokio::net::TcpStream,
    stall: Arc<Stall>,
}

impl tokio::io::AsyncRead for Watched {
    fn poll_read(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: &mut tokio::io::ReadBuf<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.inner).poll_read(cx, buf)
    }
}

impl tokio::io::AsyncWrite for Watched {
    fn poll_write(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: &[u8],
    ) -> std::task::Poll<std::io::Result<usize>> {
        let r = std::pin::Pin::new(&mut self.inner).poll_write(cx, buf);
        self.note(r.is_pending());
        r
    }

    fn poll_write_vectored(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> std::task::Poll<std::io::Result<usize>> {
        let r = std::pin::Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        self.note(r.is_pending());
        r
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.inner).poll_flush(cx)
    }

    fn poll_shutdown(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.inner).poll_shutdown(cx)
    }
}

impl Watched {
    fn note(&self, pending: bool) {
        if pending {
            self.stall.blocked()
        } else {
            self.stall.moved()
        }
    }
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
