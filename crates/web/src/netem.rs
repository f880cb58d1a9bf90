//! A WAN in a box for tests and benchmarks: a TCP proxy on 127.0.0.1 that delays every byte by a
//! fixed latency and, for a given share of the chunks it forwards, adds a retransmission delay —
//! what a lost packet costs a TCP stream (the data arrive late and in order, holding up what
//! follows). It can also cut every connection once, as a dropped link does.
//!
//! This is what netem does to a TCP connection, without root or network namespaces.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;

/// Link conditions.
#[derive(Debug, Clone, Copy)]
pub struct Conditions {
    /// One-way delay.
    pub delay: Duration,
    /// Share of chunks "lost" and retransmitted (0..1).
    pub loss: f64,
    /// Extra delay of a lost chunk (TCP's retransmission timeout, at least 200 ms on Linux).
    pub retransmit: Duration,
    /// Seed of the loss pattern.
    pub seed: u64,
}

/// Counters of a running proxy.
#[derive(Debug, Default)]
pub struct Stats {
    /// Chunks forwarded.
    pub chunks: AtomicU64,
    /// Chunks that took the retransmission delay.
    pub lost: AtomicU64,
    /// Bytes forwarded (both directions).
    pub bytes: AtomicU64,
}

/// A running proxy.
pub struct Proxy {
    /// Where clients connect.
    pub addr: SocketAddr,
    /// Its counters.
    pub stats: Arc<Stats>,
    cut: watch::Sender<u64>,
}

impl Proxy {
    /// Starts a proxy to `upstream` on a free port of 127.0.0.1 (inside a tokio runtime).
    pub async fn start(upstream: SocketAddr, c: Conditions) -> std::io::Result<Proxy> {
        let listener = TcpListener::bind("127.0.0.1:0").await?;
        let addr = listener.local_addr()?;
        let stats = Arc::new(Stats::default());
        let rng = Arc::new(Mutex::new(ChaCha8Rng::seed_from_u64(c.seed)));
        let (cut, cut_rx) = watch::channel(0u64);
        let st = stats.clone();
        tokio::spawn(async move {
            while let Ok((down, _)) = listener.accept().await {
                let Ok(up) = TcpStream::connect(upstream).await else {
                    continue;
                };
                let _ = down.set_nodelay(true);
                let _ = up.set_nodelay(true);
                let (dr, dw) = down.into_split();
                let (ur, uw) = up.into_split();
                for (r, w) in [
                    (
                        Box::new(dr) as Box<dyn Reader>,
                        Box::new(uw) as Box<dyn Writer>,
                    ),
                    (Box::new(ur), Box::new(dw)),
                ] {
                    tokio::spawn(pipe(r, w, c, rng.clone(), st.clone(), cut_rx.clone()));
                }
            }
        });
        Ok(Proxy { addr, stats, cut })
    }

    /// Drops every open connection now (new ones are accepted as before).
    pub fn cut(&self) {
        self.cut.send_modify(|n| *n += 1);
    }
}

trait Reader: tokio::io::AsyncRead + Unpin + Send {}
impl<T: tokio::io::AsyncRead + Unpin + Send> Reader for T {}
trait Writer: tokio::io::AsyncWrite + Unpin + Send {}
impl<T: tokio::io::AsyncWrite + Unpin + Send> Writer for T {}

/// One direction: read, stamp with a delivery time, deliver in order.
async fn pipe(
    mut r: Box<dyn Reader>,
    mut w: Box<dyn Writer>,
    c: Conditions,
    rng: Arc<Mutex<ChaCha8Rng>>,
    stats: Arc<Stats>,
    mut cut: watch::Receiver<u64>,
) {
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(Instant, Vec<u8>)>();
    let mut cut2 = cut.clone();
    cut2.borrow_and_update();
    let writer = tokio::spawn(async move {
        loop {
            tokio::select! {
                item = rx.recv() => {
                    let Some((at, data)) = item else { break };
                    tokio::time::sleep_until(at.into()).await;
                    if w.write_all(&data).await.is_err() {
                        break;
                    }
                }
                _ = cut2.changed() => break,
            }
        }
        let _ = w.shutdown().await;
    });
    cut.borrow_and_update();
    let mut last = Instant::now();
    let mut buf = vec![0u8; 16 * 1024];
    loop {
        let n = tokio::select! {
            n = r.read(&mut buf) => match n { Ok(0) | Err(_) => break, Ok(n) => n },
            _ = cut.changed() => break,
        };
        let lost = c.loss > 0.0
            && rng
                .lock()
                .map(|mut g| g.random::<f64>() < c.loss)
                .unwrap_or(false);
        let mut at = Instant::now() + c.delay;
        if lost {
            at += c.retransmit;
            stats.lost.fetch_add(1, Ordering::Relaxed);
        }
        // A TCP stream delivers in order: nothing overtakes a late chunk.
        at = at.max(last);
        last = at;
        stats.chunks.fetch_add(1, Ordering::Relaxed);
        stats.bytes.fetch_add(n as u64, Ordering::Relaxed);
        if tx.send((at, buf[..n].to_vec())).is_err() {
            break;
        }
    }
    drop(tx);
    let _ = writer.await;
}
