//! VSSReferee's protocol (package `VSSRef`): the referee multicasts `VSSRef_Command` (foul,
//! team, quadrant, half; default 224.5.23.2:10003), and each team answers a stoppage with
//! `VSSRef_Placement` (its robots' poses; default 224.5.23.2:10004), which the referee applies.
//!
//! Coordinates are absolute field coordinates in metres; a placement's orientations are in
//! **degrees** (VSSReferee builds its own placements that way and passes them unchanged to
//! FIRASim's Replacement, which reads degrees), converted to and from robosoc's radians here.
//! Quadrants count from the top right (x > 0, y > 0) counter-clockwise, in absolute
//! coordinates whatever the teams' sides; `timestamp` is the seconds elapsed in the half.

pub use crate::ecosystem::vss_ref::ref_to_team::VssRefCommand;
pub use crate::ecosystem::vss_ref::team_to_ref::VssRefPlacement;
pub use crate::ecosystem::vss_ref::{Color, Foul, Half, Quadrant};
use crate::ecosystem::vss_ref::{Frame, Robot};
use crate::fira::Colour;
use prost::Message;
use robosoc_geom::{Pose, Vec2};

/// The referee's default command address.
pub const DEFAULT_COMMAND_ADDR: &str = "224.5.23.2:10003";
/// The referee's default placement address.
pub const DEFAULT_PLACEMENT_ADDR: &str = "224.5.23.2:10004";

/// A team colour in VSSRef's terms.
pub fn color(c: Colour) -> Color {
    match c {
        Colour::Blue => Color::Blue,
        Colour::Yellow => Color::Yellow,
    }
}

/// The team a command names, `None` for `NONE` (or a value this version does not know).
pub fn command_team(c: &VssRefCommand) -> Option<Colour> {
    match Color::try_from(c.teamcolor).ok()? {
        Color::Blue => Some(Colour::Blue),
        Color::Yellow => Some(Colour::Yellow),
        Color::None => None,
    }
}

/// The quadrant of a field point (absolute coordinates).
pub fn quadrant_of(p: Vec2) -> Quadrant {
    match (p.x > 0.0, p.y > 0.0) {
        (true, true) => Quadrant::Quadrant1,
        (false, true) => Quadrant::Quadrant2,
        (false, false) => Quadrant::Quadrant3,
        (true, false) => Quadrant::Quadrant4,
    }
}

/// The free-ball mark of a quadrant, given the marks' |x| and |y|; `None` for no quadrant.
pub fn quadrant_mark(q: Quadrant, mark: Vec2) -> Option<Vec2> {
    Some(match q {
        Quadrant::NoQuadrant => return None,
        Quadrant::Quadrant1 => Vec2::new(mark.x, mark.y),
        Quadrant::Quadrant2 => Vec2::new(-mark.x, mark.y),
        Quadrant::Quadrant3 => Vec2::new(-mark.x, -mark.y),
        Quadrant::Quadrant4 => Vec2::new(mark.x, -mark.y),
    })
}

/// A command's bytes.
pub fn command(
    foul: Foul,
    team: Option<Colour>,
    quadrant: Quadrant,
    half: Half,
    timestamp: f64,
) -> VssRefCommand {
    VssRefCommand {
        foul: foul as i32,
        teamcolor: team.map_or(Color::None, color) as i32,
        foul_quadrant: quadrant as i32,
        timestamp,
        game_half: half as i32,
    }
}

/// A team's placement: its robots' poses (absolute field coordinates, by robot number; the
/// headings go out in degrees).
pub fn placement(team: Colour, robots: &[(u32, Pose)]) -> VssRefPlacement {
    VssRefPlacement {
        world: Some(Frame {
            team_color: color(team) as i32,
            robots: robots
                .iter()
                .map(|&(id, p)| Robot {
                    robot_id: id,
                    x: p.x,
                    y: p.y,
                    orientation: p.theta.to_degrees(),
                })
                .collect(),
        }),
    }
}

/// The team and poses of a placement (headings read as degrees, returned in radians); entries
/// that are not finite are dropped. `None` when it names no team.
pub fn placement_poses(p: &VssRefPlacement) -> Option<(Colour, Vec<(u32, Pose)>)> {
    let w = p.world.as_ref()?;
    let team = match Color::try_from(w.team_color).ok()? {
        Color::Blue => Colour::Blue,
        Color::Yellow => Colour::Yellow,
        Color::None => return None,
    };
    let robots = w
        .robots
        .iter()
        .filter(|r| [r.x, r.y, r.orientation].iter().all(|v| v.is_finite()))
        .map(|r| {
            (
                r.robot_id,
                Pose::new(
                    r.x,
                    r.y,
                    robosoc_geom::normalize_angle(r.orientation.to_radians()),
                ),
            )
        })
        .collect();
    Some((team, robots))
}

/// Decodes a command datagram (a malformed one is an error message, never a panic).
pub fn decode_command(bytes: &[u8]) -> crate::Result<VssRefCommand> {
    VssRefCommand::decode(bytes).map_err(crate::Error::malformed("VSSRef_Command"))
}

/// Decodes a placement datagram.
pub fn decode_placement(bytes: &[u8]) -> crate::Result<VssRefPlacement> {
    VssRefPlacement::decode(bytes).map_err(crate::Error::malformed("VSSRef_Placement"))
}

/// The foul's name as VSSRef spells it.
pub fn foul_name(f: i32) -> &'static str {
    match Foul::try_from(f) {
        Ok(f) => f.as_str_name(),
        Err(_) => "UNKNOWN",
    }
}
