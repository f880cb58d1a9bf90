//! Distributed vision's messages [thesis §3.8, Fig 3.28]: the strategy server feeds each vision
//! node (simulation: the world to render; `CameraFeed`) and asks for full-image scans
//! (`NodeControl`); nodes answer with SSL-Vision's `SSL_WrapperPacket` carrying their camera id
//! ([`crate::ssl`]).

#[allow(missing_docs, clippy::all)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/robosoc.node.rs"));
}
pub use generated::server_to_node::Msg;
pub use generated::{CameraFeed, FeedBall, FeedRobot, NodeControl, ServerToNode};

use prost::Message;
use robosoc_geom::{BallState, Pose, RobotId, RobotState, Side, Vec2, WorldState};

/// The world as a camera feed.
pub fn feed(state: &WorldState) -> CameraFeed {
    CameraFeed {
        frame: state.frame,
        time: state.time,
        robots: state
            .robots
            .iter()
            .map(|r| FeedRobot {
                away: r.id.side == Side::Away,
                id: r.id.number as u32,
                x: r.pose.x,
                y: r.pose.y,
                theta: r.pose.theta,
                vx: r.vel.x,
                vy: r.vel.y,
                omega: r.omega,
            })
            .collect(),
        ball: Some(FeedBall {
            x: state.ball.pos.x,
            y: state.ball.pos.y,
            vx: state.ball.vel.x,
            vy: state.ball.vel.y,
        }),
    }
}

/// A camera feed as the world it describes; `None` when it holds values that are not finite
/// or robot numbers beyond 255.
pub fn world(f: &CameraFeed) -> Option<WorldState> {
    let ok = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let ball = f.ball.unwrap_or_default();
    if !ok(&[f.time, ball.x, ball.y, ball.vx, ball.vy]) {
        return None;
    }
    let mut robots = Vec::with_capacity(f.robots.len());
    for r in &f.robots {
        if !ok(&[r.x, r.y, r.theta, r.vx, r.vy, r.omega]) || r.id > 255 {
            return None;
        }
        let side = if r.away { Side::Away } else { Side::Home };
        robots.push(RobotState {
            id: RobotId::new(side, r.id as u8),
            pose: Pose::new(r.x, r.y, robosoc_geom::normalize_angle(r.theta)),
            vel: Vec2::new(r.vx, r.vy),
            omega: r.omega,
        });
    }
    Some(WorldState {
        frame: f.frame,
        time: f.time,
        robots,
        ball: BallState {
            pos: Vec2::new(ball.x, ball.y),
            vel: Vec2::new(ball.vx, ball.vy),
        },
    })
}

/// A server-to-node datagram's bytes.
pub fn encode(msg: Msg) -> Vec<u8> {
    ServerToNode { msg: Some(msg) }.encode_to_vec()
}

/// Decodes a server-to-node datagram.
pub fn decode(bytes: &[u8]) -> crate::Result<Msg> {
    ServerToNode::decode(bytes)
        .map_err(crate::Error::malformed("node message"))?
        .msg
        .ok_or(crate::Error::Empty("node message with nothing in it"))
}

/// Decodes a feed datagram.
pub fn decode_feed(bytes: &[u8]) -> crate::Result<CameraFeed> {
    CameraFeed::decode(bytes).map_err(crate::Error::malformed("CameraFeed"))
}

/// Decodes a control datagram.
pub fn decode_control(bytes: &[u8]) -> crate::Result<NodeControl> {
    NodeControl::decode(bytes).map_err(crate::Error::malformed("NodeControl"))
}
