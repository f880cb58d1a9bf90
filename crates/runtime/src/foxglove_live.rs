//! The live match over Foxglove's WebSocket protocol (the Foxglove SDK's server), next to our
//! own web app: the same scene, transforms and referee log that a log carries
//! ([`robosoc_log::foxglove`]), and the robosoc frame itself with its protobuf schema, so any
//! of its values can be plotted live.

use foxglove::messages::{FrameTransforms, Log, SceneUpdate};
use foxglove::{Channel, Context, RawChannel, Schema, WebSocketServerHandle};
use robosoc_log::foxglove::{self as fox, FoxgloveView};
use robosoc_log::proto::{Frame, Metadata};
use std::sync::Arc;

use crate::{Error, Result};

/// A running Foxglove WebSocket server and the channels the match is published on.
pub struct FoxgloveLive {
    // Held so the channels stay attached to a live context.
    _ctx: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    host: String,
    port: u16,
    view: FoxgloveView,
    transforms: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    referee: Channel<Log>,
    frame: Arc<RawChannel>,
    buf: Vec<u8>,
}

/// Splits `HOST:PORT` (a usage error if it is not one).
fn host_port(addr: &str) -> Result<(String, u16)> {
    let bad = || {
        Error::Invalid(format!(
            "--foxglove: '{addr}' is not HOST:PORT (for example 127.0.0.1:8765)"
        ))
    };
    let (host, port) = addr.rsplit_once(':').ok_or_else(bad)?;
    let port: u16 = port.parse().map_err(|_| bad())?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() || host.parse::<std::net::IpAddr>().is_err() && host != "localhost" {
        return Err(bad());
    }
    Ok((host.to_string(), port))
}

impl FoxgloveLive {
    /// Starts the server on `addr` (`HOST:PORT`; port 0 picks a free one) for a match
    /// described by `meta`. Must not be called from inside a tokio runtime.
    pub fn start(addr: &str, meta: &Metadata) -> Result<Self> {
        let (host, port) = host_port(addr)?;
        let ctx = Context::new();
        let transforms = ctx
            .channel_builder(fox::TOPIC_TRANSFORMS)
            .build::<FrameTransforms>();
        let scene = ctx.channel_builder(fox::TOPIC_SCENE).build::<SceneUpdate>();
        let referee = ctx.channel_builder(fox::TOPIC_REFEREE).build::<Log>();
        let frame = ctx
            .channel_builder(robosoc_log::TOPIC_FRAME)
            .message_encoding("protobuf")
            .schema(Schema::new(
                "robosoc.log.Frame",
                "protobuf",
                robosoc_log::DESCRIPTOR_SET,
            ))
            .build_raw()
            .map_err(|e| Error::Invalid(format!("--foxglove: {e}")))?;
        let server = ctx
            .websocket_server()
            .name(concat!("robosoc ", env!("CARGO_PKG_VERSION")))
            .bind(host.clone(), port)
            .start_blocking()
            .map_err(|e| {
                Error::io(
                    format!("Foxglove server on {host}:{port}"),
                    std::io::Error::other(e.to_string()),
                )
            })?;
        let port = server.port();
        Ok(FoxgloveLive {
            _ctx: ctx,
            server: Some(server),
            host,
            port,
            view: FoxgloveView::new(meta),
            transforms,
            scene,
            referee,
            frame,
            buf: Vec::with_capacity(4096),
        })
    }

    /// The port it listens on (the real one when 0 was asked for).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The address a Foxglove client opens, with the real port.
    pub fn url(&self) -> String {
        if self.host.contains(':') {
            format!("ws://[{}]:{}", self.host, self.port)
        } else {
            format!("ws://{}:{}", self.host, self.port)
        }
    }

    /// Publishes one frame, stamped with its simulated time (never blocks: a client that
    /// does not keep up loses messages, not the match).
    pub fn publish(&mut self, f: &Frame) {
        let t = (f.sim_time.max(0.0) * 1e9).round() as u64;
        let fx = self.view.frame(f);
        self.transforms.log_with_time(&fx.transforms, t);
        if let Some(s) = &fx.scene {
            self.scene.log_with_time(s, t);
        }
        for e in &fx.events {
            self.referee.log_with_time(e, t);
        }
        if self.frame.has_sinks() {
            use prost::Message;
            self.buf.clear();
            if f.encode(&mut self.buf).is_ok() {
                self.frame
                    .log_with_meta(&self.buf, foxglove::PartialMetadata { log_time: Some(t) });
            }
        }
    }
}

impl Drop for FoxgloveLive {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            // Closes the clients' connections; the shutdown itself finishes on the SDK's
            // runtime.
            drop(s.stop());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::host_port;

    #[test]
    fn addresses_are_host_and_port() {
        assert_eq!(
            host_port("127.0.0.1:8765").unwrap(),
            ("127.0.0.1".to_string(), 8765)
        );
        assert_eq!(host_port("[::1]:0").unwrap(), ("::1".to_string(), 0));
        for bad in ["8765", "127.0.0.1:", "127.0.0.1:99999", "no where:1", ":80"] {
            assert!(host_port(bad).is_err(), "{bad}");
        }
    }
}
