use serde::{Deserialize, Serialize};

use crate::{Error, Vec2};

/// Field geometry in metres, origin at the centre of the field.
///
/// The thesis notes (spec `system.md` §1.2) that its field size differs from the MiroSot rules,
/// so geometry is always configuration, never a constant in code.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldGeometry {
    /// Preset name this geometry came from (`custom` when edited).
    pub name: String,
    /// Goal line to goal line (m).
    pub length: f64,
    /// Side wall to side wall (m).
    pub width: f64,
    /// Goal mouth width (m).
    pub goal_width: f64,
    /// Goal depth behind the goal line (m).
    pub goal_depth: f64,
    /// Leg length of the 45° corner triangles (m).
    pub corner: f64,
    /// Goal area depth from the goal line (m).
    pub goal_area_depth: f64,
    /// Goal area width (m).
    pub goal_area_width: f64,
    /// Penalty area depth (m), 0 when the rules have none.
    pub penalty_area_depth: f64,
    /// Penalty area width (m), 0 when the rules have none.
    pub penalty_area_width: f64,
    /// Distance of the penalty mark from the goal line (m).
    pub penalty_mark_distance: f64,
    /// Centre circle radius (m).
    pub centre_circle_radius: f64,
    /// |x| and |y| of the four free-ball marks (m).
    pub free_ball_mark: Vec2,
    /// Width of the painted lines (m).
    pub line_width: f64,
    /// Wall thickness (m), used by the simulator and the renderer.
    pub wall_thickness: f64,
    /// Wall height (m), used by the renderer.
    pub wall_height: f64,
}

/// The named field presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FieldPreset {
    /// IEEE Very Small Size Soccer, 3 robots a side: 1.50 × 1.30 m.
    Vsss3v3,
    /// Very Small Size Soccer 5 a side: 2.20 × 1.80 m.
    Vsss5v5,
    /// The thesis's test bed: 1.70 × 1.50 m with a 0.40 m goal (spec `system.md` §1.2).
    Thesis,
}

impl FieldPreset {
    /// Every preset name, as accepted by [`FieldPreset::from_name`].
    pub const NAMES: [&'static str; 3] = ["vsss-3v3", "vsss-5v5", "thesis"];

    /// Parses a preset name.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "vsss-3v3" => Ok(FieldPreset::Vsss3v3),
            "vsss-5v5" => Ok(FieldPreset::Vsss5v5),
            "thesis" => Ok(FieldPreset::Thesis),
            other => Err(Error::UnknownName {
                kind: "field preset",
                name: other.to_string(),
                expected: FieldPreset::NAMES.join(", "),
            }),
        }
    }

    /// The preset's name.
    pub fn name(self) -> &'static str {
        match self {
            FieldPreset::Vsss3v3 => "vsss-3v3",
            FieldPreset::Vsss5v5 => "vsss-5v5",
            FieldPreset::Thesis => "thesis",
        }
    }

    /// Robots per team the preset is played with.
    pub fn robots_per_team(self) -> usize {
        match self {
            FieldPreset::Vsss5v5 => 5,
            _ => 3,
        }
    }

    /// The geometry of the preset.
    pub fn geometry(self) -> FieldGeometry {
        match self {
            // IEEE VSSS rules: goal 40 × 10 cm, goal area 15 × 70 cm, 7 cm corner triangles,
            // centre circle r = 20 cm, penalty and free-ball marks 37.5 cm in from the goal line.
            FieldPreset::Vsss3v3 => FieldGeometry {
                name: self.name().into(),
                length: 1.50,
                width: 1.30,
                goal_width: 0.40,
                goal_depth: 0.10,
                corner: 0.07,
                goal_area_depth: 0.15,
                goal_area_width: 0.70,
                penalty_area_depth: 0.0,
                penalty_area_width: 0.0,
                penalty_mark_distance: 0.375,
                centre_circle_radius: 0.20,
                free_ball_mark: Vec2::new(0.375, 0.40),
                line_width: 0.005,
                wall_thickness: 0.025,
                wall_height: 0.05,
            },
            // VSSS 5v5 (IEEE Division B style): goal 40 × 15 cm, goal area 15 × 50 cm,
            // penalty area 35 × 80 cm, centre circle r = 25 cm.
            FieldPreset::Vsss5v5 => FieldGeometry {
                name: self.name().into(),
                length: 2.20,
                width: 1.80,
                goal_width: 0.40,
                goal_depth: 0.15,
                corner: 0.07,
                goal_area_depth: 0.15,
                goal_area_width: 0.50,
                penalty_area_depth: 0.35,
                penalty_area_width: 0.80,
                penalty_mark_distance: 0.375,
                centre_circle_radius: 0.25,
                free_ball_mark: Vec2::new(0.55, 0.60),
                line_width: 0.005,
                wall_thickness: 0.025,
                wall_height: 0.05,
            },
            // Thesis test bed (Fig 2.11): 170 × 150 cm, 40 cm goal (App. A). Depth, areas and
            // marks are MiroSot values: Proposed default.
            FieldPreset::Thesis => FieldGeometry {
                name: self.name().into(),
                length: 1.70,
                width: 1.50,
                goal_width: 0.40,
                goal_depth: 0.15,
                corner: 0.07,
                goal_area_depth: 0.15,
                goal_area_width: 0.50,
                penalty_area_depth: 0.35,
                penalty_area_width: 0.80,
                penalty_mark_distance: 0.375,
                centre_circle_radius: 0.25,
                free_ball_mark: Vec2::new(0.425, 0.45),
                line_width: 0.005,
                wall_thickness: 0.025,
                wall_height: 0.05,
            },
        }
    }
}

impl FieldGeometry {
    /// Half the length (x of the goal lines).
    pub fn half_length(&self) -> f64 {
        self.length / 2.0
    }

    /// Half the width (y of the side walls).
    pub fn half_width(&self) -> f64 {
        self.width / 2.0
    }

    /// Checks the geometry is physically sensible; the error names the offending field.
    pub fn validate(&self) -> Result<(), Error> {
        let pos = [
            ("length", self.length),
            ("width", self.width),
            ("goal_width", self.goal_width),
            ("goal_depth", self.goal_depth),
            ("wall_thickness", self.wall_thickness),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name: format!("field.{name}"),
                    reason: format!("must be a positive number, got {v}"),
                });
            }
        }
        if self.goal_width + 2.0 * self.corner >= self.width {
            return Err(Error::InvalidParameter {
                name: "field.goal_width".into(),
                reason: "plus the corners must be narrower than the field".into(),
            });
        }
        if self.corner < 0.0 || self.corner * 2.0 >= self.length {
            return Err(Error::InvalidParameter {
                name: "field.corner".into(),
                reason: format!("{} is out of range", self.corner),
            });
        }
        Ok(())
    }

    /// The closed outline of the playing area including the goals, counter-clockwise, as the
    /// inner face of the walls. Used by the simulator (walls) and the renderer (floor).
    pub fn boundary(&self) -> Vec<Vec2> {
        let (hl, hw, c) = (self.half_length(), self.half_width(), self.corner);
        let (gw, gd) = (self.goal_width / 2.0, self.goal_depth);
        vec![
            // right (+x) end: lower wall, goal, upper wall
            Vec2::new(hl - c, -hw),
            Vec2::new(hl, -hw + c),
            Vec2::new(hl, -gw),
            Vec2::new(hl + gd, -gw),
            Vec2::new(hl + gd, gw),
            Vec2::new(hl, gw),
            Vec2::new(hl, hw - c),
            Vec2::new(hl - c, hw),
            // left (-x) end
            Vec2::new(-hl + c, hw),
            Vec2::new(-hl, hw - c),
            Vec2::new(-hl, gw),
            Vec2::new(-hl - gd, gw),
            Vec2::new(-hl - gd, -gw),
            Vec2::new(-hl, -gw),
            Vec2::new(-hl, -hw + c),
            Vec2::new(-hl + c, -hw),
        ]
    }

    /// True when `p` is inside the wall outline (field or goals).
    pub fn contains(&self, p: Vec2) -> bool {
        let b = self.boundary();
        // Even-odd rule; the outline is simple, so this is exact.
        let mut inside = false;
        let mut j = b.len() - 1;
        for i in 0..b.len() {
            let (a, c) = (b[i], b[j]);
            if (a.y > p.y) != (c.y > p.y) && p.x < (c.x - a.x) * (p.y - a.y) / (c.y - a.y) + a.x {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// Centre of the goal on the +x (`positive = true`) or -x end, on the goal line.
    pub fn goal_centre(&self, positive: bool) -> Vec2 {
        let x = if positive {
            self.half_length()
        } else {
            -self.half_length()
        };
        Vec2::new(x, 0.0)
    }

    /// The penalty mark in front of the goal on the +x or -x end.
    pub fn penalty_mark(&self, positive: bool) -> Vec2 {
        let x = self.half_length() - self.penalty_mark_distance;
        Vec2::new(if positive { x } else { -x }, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_and_validate() {
        for name in FieldPreset::NAMES {
            let p = FieldPreset::from_name(name).unwrap();
            assert_eq!(p.name(), name);
            p.geometry().validate().unwrap();
        }
        let e = FieldPreset::from_name("mirosot").unwrap_err();
        assert!(e.to_string().contains("vsss-3v3"));
    }

    #[test]
    fn vsss_dimensions() {
        let g = FieldPreset::Vsss3v3.geometry();
        assert_eq!(
            (g.length, g.width, g.goal_width, g.goal_depth),
            (1.5, 1.3, 0.4, 0.1)
        );
        assert_eq!(g.corner, 0.07);
        let g5 = FieldPreset::Vsss5v5.geometry();
        assert_eq!((g5.length, g5.width), (2.2, 1.8));
        let t = FieldPreset::Thesis.geometry();
        assert_eq!((t.length, t.width, t.goal_width), (1.7, 1.5, 0.4));
    }

    #[test]
    fn contains_respects_corners_and_goals() {
        let g = FieldPreset::Vsss3v3.geometry();
        assert!(g.contains(Vec2::new(0.0, 0.0)));
        assert!(g.contains(Vec2::new(0.80, 0.0)), "inside the goal");
        assert!(!g.contains(Vec2::new(0.80, 0.3)), "behind the end wall");
        assert!(
            !g.contains(Vec2::new(0.74, 0.64)),
            "cut off by the corner triangle"
        );
        assert!(g.contains(Vec2::new(0.60, 0.60)));
        assert!(!g.contains(Vec2::new(0.0, 0.66)));
    }
}
