//! Set-piece positions: where a team's robots stand for a kick-off, a free ball, a penalty
//! kick, a goal kick or a free kick, in the team's own frame (own goal at -x). They are the
//! preset poses of the auto placement [Table 4.7, spec `behaviour.md` §8], and what a team
//! answers an outside referee (VSSReferee's `VSSRef_Placement`) with.
//!
//! Robot 0 is the goalkeeper. Distances follow the VSSS rules the built-in referee uses:
//! the kicker stands just behind the ball, everyone else outside the centre circle for a
//! kick-off, 20 cm from a free ball, behind the ball's line or in the other half for penalties.

use robosoc_geom::{FieldGeometry, Pose, Vec2};
use std::f64::consts::FRAC_PI_2;

/// The stoppage being set up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetPiece {
    /// Kick-off from the centre spot.
    KickOff,
    /// Free ball on a mark (team frame).
    FreeBall {
        /// The mark (m, team frame).
        mark: Vec2,
    },
    /// Penalty kick.
    PenaltyKick,
    /// Goal kick (from the goal area).
    GoalKick,
    /// Free kick (taken, like a penalty, from the penalty mark).
    FreeKick,
}

/// Sizes the positions depend on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizes {
    /// Robot side (m).
    pub robot: f64,
    /// Ball radius (m).
    pub ball: f64,
    /// Distance of each team's free-ball robot from the ball (m).
    pub free_ball_distance: f64,
}

/// Where a team's free-ball robot stands (team frame): the rule distance behind the mark on
/// its own side, facing the opponents' goal. The referee puts each team's taker here.
pub fn free_ball_taker(mark: Vec2, s: Sizes) -> Pose {
    Pose::new(mark.x - s.free_ball_distance, mark.y, 0.0)
}

/// Angle (rad) between a free-ball taker's approach and the field's long axis.
pub const FREE_BALL_ANGLE: f64 = std::f64::consts::PI / 6.0;

/// The free-ball taker of the league's set pieces: the rule distance from the mark on its own
/// side but 30° towards the near wall, facing the mark. Head on, both takers squeezed the ball
/// between them and the referee called the same free ball every 7 s (38 times in a row in a
/// league match); from the wall side the push carries the ball out towards the middle.
pub fn free_ball_taker_angled(mark: Vec2, s: Sizes) -> Pose {
    let side = if mark.y >= 0.0 { 1.0 } else { -1.0 };
    let d = s.free_ball_distance;
    let (sin, cos) = FREE_BALL_ANGLE.sin_cos();
    Pose::new(
        mark.x - d * cos,
        mark.y + side * d * sin,
        -side * FREE_BALL_ANGLE,
    )
}

/// Where the referee puts the ball for a goal kick (team frame of the kicking team): on the
/// front line of its goal area, in the middle.
pub fn goal_kick_ball(field: &FieldGeometry) -> Vec2 {
    Vec2::new(-field.half_length() + field.goal_area_depth, 0.0)
}

/// VSSReferee's lateral offset of the goal-kick ball on the 3 v 3 field (m): its replacer puts
/// the ball at y = ±(0.375 − ball radius), beside the goal area's front corner.
pub const VSSREF_GOAL_KICK_Y: f64 = 0.375;

/// Where VSSReferee puts the ball for a goal kick (team frame of the kicking team): on the goal
/// area's front line, at y = ±(0.375 m − one ball radius) on the 3 v 3 field (`upper` picks
/// +y), in the middle on the 5 v 5 field. VSSReferee draws the side at random; our referees
/// take the side the ball was on when the foul was called, so a seed replays.
pub fn goal_kick_ball_vssref(field: &FieldGeometry, ball_radius: f64, upper: bool) -> Vec2 {
    let x = -field.half_length() + field.goal_area_depth;
    // VSSReferee's 5 v 5 test is its division flag; the 5 v 5 field is 2.2 m long.
    if field.length > 2.0 {
        return Vec2::new(x, 0.0);
    }
    let y = VSSREF_GOAL_KICK_Y - ball_radius;
    Vec2::new(x, if upper { y } else { -y })
}

/// A team's set-piece plan: where its robots stand for each stoppage (team frame). The built-in
/// referee places each team by its own plan, and the league client sends it to VSSReferee as
/// the team's `VSSRef_Placement`. A plan must keep the rule distances [`poses`] keeps.
pub trait Placer: Send + Sync + std::fmt::Debug {
    /// The pose of every robot in `numbers` for `piece`, awarded to this team when `ours`.
    fn poses(
        &self,
        piece: SetPiece,
        ours: bool,
        numbers: &[u8],
        field: &FieldGeometry,
        s: Sizes,
    ) -> Vec<(u8, Pose)>;
}

/// The league's positions of [`poses`], what a team without a plan of its own is given.
#[derive(Debug, Clone, Copy, Default)]
pub struct LeaguePlacer;

impl Placer for LeaguePlacer {
    fn poses(
        &self,
        piece: SetPiece,
        ours: bool,
        numbers: &[u8],
        field: &FieldGeometry,
        s: Sizes,
    ) -> Vec<(u8, Pose)> {
        poses(piece, ours, numbers, field, s)
    }
}

/// The pose of every robot in `numbers` for `piece`, awarded to this team when `ours`.
/// The two teams' poses for one set piece never come within 1.1 robot sizes of each other
/// (VSSReferee halts and waits for a human when placements collide).
pub fn poses(
    piece: SetPiece,
    ours: bool,
    numbers: &[u8],
    field: &FieldGeometry,
    s: Sizes,
) -> Vec<(u8, Pose)> {
    let hl = field.half_length();
    let half = s.robot / 2.0;
    let gap = half + s.ball + 0.01;
    let keeper = Pose::new(-hl + half + 0.02, 0.0, FRAC_PI_2);
    let r_circle = field.centre_circle_radius.max(0.1) + half + 0.02;
    let waiting = [
        (-r_circle, 0.0),
        (-r_circle, 0.25),
        (-r_circle, -0.25),
        (-r_circle - 0.2, 0.15),
        (-r_circle - 0.2, -0.15),
        (-r_circle - 0.2, 0.40),
        (-r_circle - 0.2, -0.40),
    ];
    let lane = |k: usize| 0.15 * (k as f64 - 1.0) * if k.is_multiple_of(2) { 1.0 } else { -1.0 };
    let solo = numbers.len() == 1;
    let mut out = Vec::with_capacity(numbers.len());
    let mut slot = 0usize;
    for &n in numbers {
        let keeper_here = n == 0 && !solo;
        let pose = match piece {
            SetPiece::KickOff => {
                if keeper_here {
                    keeper
                } else if ours && slot == 0 {
                    slot = 1;
                    Pose::new(-gap, 0.0, 0.0)
                } else {
                    // Beyond the seven places, further rows behind them.
                    let (x, y) = waiting[slot % waiting.len()];
                    let x = x - 0.2 * (slot / waiting.len()) as f64;
                    slot += 1;
                    Pose::new(x.max(-hl + 0.15), y, 0.0)
                }
            }
            SetPiece::FreeBall { mark } => {
                if keeper_here {
                    keeper
                } else if slot == 0 {
                    slot = 1;
                    free_ball_taker_angled(mark, s)
                } else {
                    slot += 1;
                    let x = (mark.x - s.free_ball_distance - 0.15).clamp(-hl + 0.1, hl - 0.1);
                    let y = (mark.y - 0.2 * (slot as f64 - 1.5) * mark.y.signum())
                        .clamp(-field.half_width() + half, field.half_width() - half);
                    Pose::new(x, y, 0.0)
                }
            }
            SetPiece::PenaltyKick | SetPiece::FreeKick => {
                if ours {
                    // The kicker behind the mark in front of the opponents' goal; the others
                    // wait in our half.
                    let mark = hl - field.penalty_mark_distance;
                    if slot == 0 && (n != 0 || solo) {
                        slot = 1;
                        Pose::new(mark - gap, 0.0, 0.0)
                    } else if keeper_here {
                        keeper
                    } else {
                        slot += 1;
                        Pose::new(-0.10, lane(slot), 0.0)
                    }
                } else if keeper_here {
                    Pose::new(-hl + half + 0.005, 0.0, FRAC_PI_2)
                } else {
                    slot += 1;
                    Pose::new(0.30, lane(slot), 0.0)
                }
            }
            SetPiece::GoalKick => {
                let area_front = -hl + field.goal_area_depth;
                if ours {
                    if keeper_here || solo {
                        Pose::new(-hl + field.goal_area_depth / 2.0, 0.0, 0.0)
                    } else {
                        slot += 1;
                        Pose::new(area_front + 0.25, lane(slot) * 1.5, 0.0)
                    }
                } else if keeper_here {
                    keeper
                } else {
                    // Further up than the kickers' robots (0.2 m in x), so the two teams'
                    // lanes never meet.
                    slot += 1;
                    Pose::new(hl - field.goal_area_depth - 0.45, lane(slot) * 1.5, 0.0)
                }
            }
        };
        out.push((n, pose));
    }
    // Large teams on small fields: every pose inside the field, at least a robot from the
    // walls; the lanes then overlap rather than leave the field.
    let (mx, my) = (hl - half - 0.005, field.half_width() - half - 0.005);
    for (_, p) in &mut out {
        p.x = p.x.clamp(-mx, mx);
        p.y = p.y.clamp(-my, my);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_geom::FieldPreset;

    const S: Sizes = Sizes {
        robot: 0.075,
        ball: 0.02135,
        free_ball_distance: 0.20,
    };

    /// VSSReferee's replacer: x = ±(length/2 − 0.15), y = ±(0.375 − r) on the 3 v 3 field,
    /// y = 0 on the 5 v 5.
    #[test]
    fn vssref_goal_kick_ball_is_beside_the_area_corner_in_3v3_and_central_in_5v5() {
        let f = FieldPreset::Vsss3v3.geometry();
        assert_eq!(
            goal_kick_ball_vssref(&f, 0.0215, true),
            Vec2::new(-0.60, 0.3535)
        );
        assert_eq!(
            goal_kick_ball_vssref(&f, 0.0215, false),
            Vec2::new(-0.60, -0.3535)
        );
        let f5 = FieldPreset::Vsss5v5.geometry();
        let b = goal_kick_ball_vssref(&f5, 0.0215, true);
        assert!(
            (b.x + 1.1 - f5.goal_area_depth).abs() < 1e-12 && b.y == 0.0,
            "{b:?}"
        );
    }

    #[test]
    fn kick_off_keeper_in_goal_kicker_behind_ball_rest_outside_circle() {
        let f = FieldPreset::Vsss3v3.geometry();
        let p = poses(SetPiece::KickOff, true, &[0, 1, 2], &f, S);
        assert!(p[0].1.x < -0.65 && p[0].1.y == 0.0);
        assert!(p[1].1.x < 0.0 && p[1].1.x > -0.08, "{:?}", p[1]);
        assert!(p[2].1.position().norm() > f.centre_circle_radius);
        let theirs = poses(SetPiece::KickOff, false, &[0, 1, 2], &f, S);
        for (_, q) in &theirs[1..] {
            assert!(q.x < 0.0 && q.position().norm() > f.centre_circle_radius);
        }
    }

    #[test]
    fn free_ball_robot_stands_the_rule_distance_behind_the_mark() {
        let f = FieldPreset::Vsss3v3.geometry();
        let mark = Vec2::new(0.375, -0.40);
        let p = poses(SetPiece::FreeBall { mark }, false, &[0, 1, 2], &f, S);
        // The rule distance from the mark, on our side, 30° towards the near wall, facing it.
        let t = p[1].1;
        assert!((t.position().distance(mark) - 0.20).abs() < 1e-12);
        assert!(t.x < mark.x && t.y < mark.y, "{t:?}");
        let to_mark = (mark - t.position()).angle();
        assert!((to_mark - t.theta).abs() < 1e-12 && (t.theta - FREE_BALL_ANGLE).abs() < 1e-12);
        for (_, q) in &p {
            assert!(f.contains(q.position()), "{q:?}");
            assert!(q.position().distance(mark) >= 0.2 - 1e-9);
        }
    }

    #[test]
    fn eleven_robots_stay_on_a_small_field() {
        let f = FieldPreset::Vsss3v3.geometry();
        let numbers: Vec<u8> = (0..11).collect();
        for piece in [
            SetPiece::KickOff,
            SetPiece::FreeBall {
                mark: Vec2::new(-0.375, 0.4),
            },
            SetPiece::PenaltyKick,
            SetPiece::GoalKick,
            SetPiece::FreeKick,
        ] {
            for ours in [true, false] {
                for (n, p) in poses(piece, ours, &numbers, &f, S) {
                    assert!(
                        p.x.abs() <= 0.75 - 0.0375 && p.y.abs() <= 0.65 - 0.0375,
                        "{piece:?} {ours} robot {n}: {p:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn penalty_kicker_behind_mark_defenders_keeper_on_line() {
        let f = FieldPreset::Vsss3v3.geometry();
        let ours = poses(SetPiece::PenaltyKick, true, &[0, 1, 2], &f, S);
        let kicker = ours.iter().find(|(n, _)| *n == 1).unwrap().1;
        assert!(kicker.x > 0.3 && kicker.x < 0.75 - 0.375);
        let theirs = poses(SetPiece::PenaltyKick, false, &[0, 1, 2], &f, S);
        assert!(theirs[0].1.x < -0.7);
        assert!(theirs[1].1.x > 0.0 && theirs[2].1.x > 0.0);
    }

    #[test]
    fn the_two_teams_never_collide_for_any_set_piece() {
        // In a real league match both teams placed robot 1 at (-0.35, 0) for a goal kick and
        // VSSReferee halted for a human; it calls any two centres within 1.1 robots a collision.
        for preset in [FieldPreset::Vsss3v3, FieldPreset::Vsss5v5] {
            let f = preset.geometry();
            let numbers: Vec<u8> = (0..preset.robots_per_team() as u8).collect();
            let m = f.free_ball_mark;
            let pieces = [
                SetPiece::KickOff,
                SetPiece::PenaltyKick,
                SetPiece::GoalKick,
                SetPiece::FreeKick,
                SetPiece::FreeBall { mark: m },
                SetPiece::FreeBall {
                    mark: Vec2::new(-m.x, m.y),
                },
                SetPiece::FreeBall {
                    mark: Vec2::new(m.x, -m.y),
                },
                SetPiece::FreeBall {
                    mark: Vec2::new(-m.x, -m.y),
                },
            ];
            for piece in pieces {
                // The other team's frame is ours turned half a turn.
                let theirs_piece = match piece {
                    SetPiece::FreeBall { mark } => SetPiece::FreeBall { mark: -mark },
                    p => p,
                };
                let ours = poses(piece, true, &numbers, &f, S);
                let theirs: Vec<Vec2> = poses(theirs_piece, false, &numbers, &f, S)
                    .iter()
                    .map(|(_, p)| -p.position())
                    .collect();
                let all: Vec<Vec2> = ours
                    .iter()
                    .map(|(_, p)| p.position())
                    .chain(theirs.iter().copied())
                    .collect();
                for i in 0..all.len() {
                    for j in i + 1..all.len() {
                        let d = all[i].distance(all[j]);
                        assert!(
                            d > 1.1 * S.robot,
                            "{preset:?} {piece:?}: robots {i} and {j} {d:.3} m apart"
                        );
                    }
                }
            }
        }
    }
}
