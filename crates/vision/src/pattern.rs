//! Jacket and tag patterns: what a robot wears on top, described as data [thesis §3.3,
//! Figs 3.4–3.5; spec `vision.md` §4].
//!
//! A [`Pattern`] is a team marker plus any number of id patches, each with its nominal offset
//! from the robot's centre (robot frame: +x the heading, +y its left) and its size, a rectangle
//! or a circle. The id is read from the colour classes of the patches, in slot order, through
//! a table; the pose is the rigid fit (least squares, rotation and translation) of the pattern's
//! patch centres to the blob centres seen, so the heading follows from the geometry, and the fit
//! residuals and blob areas against the configured sizes give the score.
//!
//! Presets: the thesis jackets ([`Preset::Thesis`], one team and one id patch side by side),
//! the league's two-patch tags ([`Preset::LeagueTwoPatch`], a team bar over two id patches
//! whose colour pair and order give ten ids per team) and a one-id circle pattern
//! ([`Preset::OneIdCircle`]).

use crate::error::{invalid, Error};
use robosoc_geom::{normalize_angle, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The outline of a patch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// A rectangle `size[0]` along the robot's heading by `size[1]` across it.
    #[default]
    Rect,
    /// A circle of diameter `size[0]` (`size[1]` must equal it).
    Circle,
}

/// One coloured patch of a pattern.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    /// Patch centre in the robot frame (m): +x the heading, +y the robot's left.
    pub offset: [f64; 2],
    /// Extent along and across the heading (m); a circle's diameter twice.
    pub size: [f64; 2],
    /// Rectangle or circle.
    #[serde(default, skip_serializing_if = "is_rect")]
    pub shape: Shape,
}

fn is_rect(s: &Shape) -> bool {
    *s == Shape::Rect
}

impl Patch {
    const fn rect(x: f64, y: f64, along: f64, across: f64) -> Self {
        Patch {
            offset: [x, y],
            size: [along, across],
            shape: Shape::Rect,
        }
    }

    const fn circle(x: f64, y: f64, d: f64) -> Self {
        Patch {
            offset: [x, y],
            size: [d, d],
            shape: Shape::Circle,
        }
    }

    /// The patch's area (m²).
    pub fn area(&self) -> f64 {
        match self.shape {
            Shape::Rect => self.size[0] * self.size[1],
            Shape::Circle => std::f64::consts::PI * self.size[0] * self.size[0] / 4.0,
        }
    }

    /// The patch centre in the robot frame.
    pub fn centre(&self) -> Vec2 {
        Vec2::new(self.offset[0], self.offset[1])
    }

    /// The patch's outline in the robot frame, for drawing.
    pub fn outline(&self) -> Vec<Vec2> {
        let c = self.centre();
        let (a, b) = (self.size[0] / 2.0, self.size[1] / 2.0);
        match self.shape {
            Shape::Rect => [(-a, -b), (a, -b), (a, b), (-a, b), (-a, -b)]
                .iter()
                .map(|&(x, y)| c + Vec2::new(x, y))
                .collect(),
            Shape::Circle => (0..=24)
                .map(|k| c + Vec2::from_angle(k as f64 / 24.0 * std::f64::consts::TAU) * a)
                .collect(),
        }
    }
}

/// A built-in pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The thesis's jacket: a 3 × 6.5 cm team patch behind a 3 × 6.5 cm id patch, 3.5 cm apart
    /// (Figs 3.4–3.5); id k is the class `id<k>`.
    Thesis,
    /// The league's (IEEE VSSS) tag: a 3 × 7 cm team bar behind two 3 × 3 cm id patches side
    /// by side; the colour pair, right patch first, gives the id: ten ids from red, green, cyan
    /// and magenta, numbered as the league's tag sheet shows them (`vss-tag-set` video).
    LeagueTwoPatch,
    /// One team circle behind one id circle, 3 cm across, 3.5 cm apart; id k is the class `id<k>`.
    OneIdCircle,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 3] = [Preset::Thesis, Preset::LeagueTwoPatch, Preset::OneIdCircle];

    /// The preset of a name (as in files).
    pub fn from_name(name: &str) -> Result<Self, Error> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                invalid(
                    "pattern",
                    format!(
                        "'{name}' is no preset (presets: {})",
                        Self::ALL.map(Preset::name).join(", ")
                    ),
                )
            })
    }

    /// The preset's name in files.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Thesis => "thesis",
            Preset::LeagueTwoPatch => "league-two-patch",
            Preset::OneIdCircle => "one-id-circle",
        }
    }

    /// The preset as a pattern; `id_classes` are the classes `id<k>` names map to (presets
    /// whose id is one patch's class use them).
    pub fn pattern(self) -> Pattern {
        match self {
            Preset::Thesis => Pattern {
                name: "thesis".into(),
                team: Patch::rect(-0.0175, 0.0, 0.03, 0.065),
                patches: vec![Patch::rect(0.0175, 0.0, 0.03, 0.065)],
                ids: IdTable::ByClassNumber,
                heading_offset_deg: 0.0,
                tolerance: 0.25,
                first_id: 0,
            },
            Preset::LeagueTwoPatch => {
                let pairs = [
                    ("red", "green"),
                    ("red", "cyan"),
                    ("green", "red"),
                    ("green", "cyan"),
                    ("green", "magenta"),
                    ("cyan", "red"),
                    ("cyan", "green"),
                    ("cyan", "magenta"),
                    ("magenta", "green"),
                    ("magenta", "cyan"),
                ];
                Pattern {
                    name: "league-two-patch".into(),
                    team: Patch::rect(-0.0175, 0.0, 0.03, 0.07),
                    patches: vec![
                        Patch::rect(0.0175, -0.0175, 0.03, 0.03),
                        Patch::rect(0.0175, 0.0175, 0.03, 0.03),
                    ],
                    ids: IdTable::Table(
                        pairs
                            .iter()
                            .map(|(a, b)| vec![a.to_string(), b.to_string()])
                            .collect(),
                    ),
                    heading_offset_deg: 0.0,
                    tolerance: 0.25,
                    first_id: 0,
                }
            }
            Preset::OneIdCircle => Pattern {
                name: "one-id-circle".into(),
                team: Patch::circle(-0.0175, 0.0, 0.03),
                patches: vec![Patch::circle(0.0175, 0.0, 0.03)],
                ids: IdTable::ByClassNumber,
                heading_offset_deg: 0.0,
                tolerance: 0.25,
                first_id: 0,
            },
        }
    }
}

/// How the id patches' colours give the robot's id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum IdTable {
    /// `ids[k]` are the classes of the id patches, in slot order, of robot k.
    Table(Vec<Vec<String>>),
    /// One id patch whose class `id<k>` is robot k (the thesis's convention).
    ByClassNumber,
}

/// A robot's pattern (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pattern {
    /// A name for reports.
    pub name: String,
    /// The team marker.
    pub team: Patch,
    /// The id patches, in slot order.
    pub patches: Vec<Patch>,
    /// Colours → id.
    pub ids: IdTable,
    /// Angle added to the fitted pattern's +x to get the robot's heading (degrees).
    pub heading_offset_deg: f64,
    /// Largest distance of a blob centre from its fitted patch centre, as a fraction of the
    /// smallest distance between two of the pattern's patch centres.
    pub tolerance: f64,
    /// The id of the table's first row (rows are numbered on from it; with `id<k>` classes,
    /// added to k), so two patterns on one field can number their robots apart.
    pub first_id: u32,
}

/// A pattern as written in a thresholds file: a preset, a full description, or a preset with
/// some fields replaced.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatternSpec {
    /// A built-in pattern to start from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// A name for reports (default: the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The team marker.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub team: Option<Patch>,
    /// The id patches, in slot order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patches: Option<Vec<Patch>>,
    /// `ids[k]`: the class of each id patch, in slot order, of robot k.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ids: Option<Vec<Vec<String>>>,
    /// Angle added to the fitted pattern's +x to get the heading (degrees).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_offset_deg: Option<f64>,
    /// Fit tolerance (see [`Pattern::tolerance`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// The id of the table's first row (see [`Pattern::first_id`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_id: Option<u32>,
}

impl PatternSpec {
    /// The pattern it describes; refuses a description without a preset that leaves out the
    /// team marker, the patches or the id table.
    pub fn pattern(&self) -> Result<Pattern, Error> {
        let base = self.preset.map(Preset::pattern);
        let missing = |what: &str| {
            invalid(
                "pattern:",
                format!("without a preset, '{what}' is needed (or give preset = \"thesis\", \"league-two-patch\" or \"one-id-circle\")"),
            )
        };
        let team = match (self.team, &base) {
            (Some(t), _) => t,
            (None, Some(b)) => b.team,
            (None, None) => return Err(missing("team")),
        };
        let patches = match (&self.patches, &base) {
            (Some(p), _) => p.clone(),
            (None, Some(b)) => b.patches.clone(),
            (None, None) => return Err(missing("patches")),
        };
        let ids = match (&self.ids, &base) {
            (Some(t), _) => IdTable::Table(t.clone()),
            (None, Some(b)) => b.ids.clone(),
            (None, None) => return Err(missing("ids")),
        };
        let p = Pattern {
            name: self
                .name
                .clone()
                .or_else(|| base.as_ref().map(|b| b.name.clone()))
                .unwrap_or_else(|| "custom".into()),
            team,
            patches,
            ids,
            heading_offset_deg: self
                .heading_offset_deg
                .or(base.as_ref().map(|b| b.heading_offset_deg))
                .unwrap_or(0.0),
            tolerance: self
                .tolerance
                .or(base.as_ref().map(|b| b.tolerance))
                .unwrap_or(0.25),
            first_id: self.first_id.unwrap_or(0),
        };
        p.validate()?;
        Ok(p)
    }
}

impl Pattern {
    /// The thesis jacket with the team and id patch centres `separation` apart, each patch of
    /// `patch_area` (the synthetic camera's jackets).
    pub fn jacket(separation: f64, patch_area: f64, heading_offset: f64) -> Self {
        let side = patch_area.max(0.0).sqrt();
        Pattern {
            name: "thesis".into(),
            team: Patch::rect(-separation / 2.0, 0.0, side, side),
            patches: vec![Patch::rect(separation / 2.0, 0.0, side, side)],
            ids: IdTable::ByClassNumber,
            heading_offset_deg: heading_offset.to_degrees(),
            tolerance: 0.25,
            first_id: 0,
        }
    }

    /// Refuses patterns that cannot be fitted: no id patch, sizes that are not positive and
    /// finite, a circle with two diameters, two patches at one place, table rows of the wrong
    /// length, one colour sequence for two ids.
    pub fn validate(&self) -> Result<(), Error> {
        let what = |m: String| invalid(format!("pattern '{}':", self.name), m);
        if self.patches.is_empty() {
            return Err(what("needs at least one id patch".into()));
        }
        for (k, p) in std::iter::once(&self.team).chain(&self.patches).enumerate() {
            let name = if k == 0 {
                "team".to_string()
            } else {
                format!("patches[{}]", k - 1)
            };
            if !p.offset.iter().chain(&p.size).all(|v| v.is_finite())
                || p.size.iter().any(|&s| s <= 0.0 || s > 0.5)
            {
                return Err(what(format!(
                    "{name}: offsets must be finite and sizes within 0..0.5 m"
                )));
            }
            if p.shape == Shape::Circle && (p.size[0] - p.size[1]).abs() > 1e-12 {
                return Err(what(format!(
                    "{name}: a circle's size is its diameter twice, [d, d]"
                )));
            }
        }
        if self.min_spacing() < 1e-3 {
            return Err(what("two patch centres are less than 1 mm apart".into()));
        }
        if !(self.tolerance > 0.0 && self.tolerance <= 1.0) {
            return Err(what("tolerance must be within 0..1".into()));
        }
        if !self.heading_offset_deg.is_finite() {
            return Err(what("heading_offset_deg must be finite".into()));
        }
        if let IdTable::Table(rows) = &self.ids {
            if rows.is_empty() {
                return Err(what("the id table is empty".into()));
            }
            for (k, row) in rows.iter().enumerate() {
                if row.len() != self.patches.len() {
                    return Err(what(format!(
                        "ids[{k}] names {} classes for {} id patches",
                        row.len(),
                        self.patches.len()
                    )));
                }
                if let Some(j) = rows[..k].iter().position(|r| r == row) {
                    return Err(what(format!(
                        "ids[{j}] and ids[{k}] are both {}",
                        row.join("+")
                    )));
                }
            }
        }
        Ok(())
    }

    /// The smallest distance between two of the pattern's patch centres (m).
    pub fn min_spacing(&self) -> f64 {
        let c: Vec<Vec2> = std::iter::once(&self.team)
            .chain(&self.patches)
            .map(Patch::centre)
            .collect();
        let mut d = f64::INFINITY;
        for i in 0..c.len() {
            for j in i + 1..c.len() {
                d = d.min(c[i].distance(c[j]));
            }
        }
        d
    }

    /// The classes the pattern's id patches may have, by name, in the table's order.
    pub fn id_classes(&self, classes: &[String]) -> Vec<String> {
        match &self.ids {
            IdTable::Table(rows) => {
                let mut v: Vec<String> = Vec::new();
                for c in rows.iter().flatten() {
                    if !v.contains(c) {
                        v.push(c.clone());
                    }
                }
                v
            }
            IdTable::ByClassNumber => classes
                .iter()
                .filter(|c| class_number(c).is_some())
                .cloned()
                .collect(),
        }
    }

    /// The id table resolved against the classifier's class names (`classes[k]` is class
    /// k + 1): class sequence → id. Refuses a table naming a class the classifier lacks.
    pub(crate) fn table(&self, classes: &[String]) -> Result<BTreeMap<Vec<u8>, u32>, Error> {
        let index = |name: &str| -> Result<u8, Error> {
            classes
                .iter()
                .position(|c| c == name)
                .filter(|&i| i >= 3)
                .map(|i| i as u8 + 1)
                .ok_or_else(|| {
                    invalid(
                        format!("pattern '{}':", self.name),
                        format!(
                            "the id table names '{name}', which is no id colour class (classes: {})",
                            classes.join(", ")
                        ),
                    )
                })
        };
        let mut out = BTreeMap::new();
        match &self.ids {
            IdTable::Table(rows) => {
                for (k, row) in rows.iter().enumerate() {
                    let seq = row
                        .iter()
                        .map(|n| index(n))
                        .collect::<Result<Vec<_>, _>>()?;
                    out.insert(seq, self.first_id + k as u32);
                }
            }
            IdTable::ByClassNumber => {
                for (i, c) in classes.iter().enumerate().skip(3) {
                    if let Some(k) = class_number(c) {
                        out.insert(vec![i as u8 + 1], self.first_id + k);
                    }
                }
            }
        }
        Ok(out)
    }
}

fn class_number(name: &str) -> Option<u32> {
    name.strip_prefix("id").and_then(|n| n.parse().ok())
}

/// The rigid (rotation + translation) least-squares fit of `model` points onto `seen` points:
/// returns (translation, rotation, residual of each point).
pub fn rigid_fit(model: &[Vec2], seen: &[Vec2]) -> (Vec2, f64, Vec<f64>) {
    let n = model.len().min(seen.len()).max(1) as f64;
    let mm = model.iter().fold(Vec2::ZERO, |a, &p| a + p) * (1.0 / n);
    let sm = seen.iter().fold(Vec2::ZERO, |a, &p| a + p) * (1.0 / n);
    let (mut dot, mut cross) = (0.0, 0.0);
    for (&m, &s) in model.iter().zip(seen) {
        let (a, b) = (m - mm, s - sm);
        dot += a.x * b.x + a.y * b.y;
        cross += a.x * b.y - a.y * b.x;
    }
    let theta = cross.atan2(dot);
    let t = sm - mm.rotated(theta);
    let res = model
        .iter()
        .zip(seen)
        .map(|(&m, &s)| (m.rotated(theta) + t).distance(s))
        .collect();
    (t, normalize_angle(theta), res)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rigid_fit_recovers_a_pose_and_tells_a_mirror_image() {
        let p = Preset::LeagueTwoPatch.pattern();
        let model: Vec<Vec2> = std::iter::once(&p.team)
            .chain(&p.patches)
            .map(Patch::centre)
            .collect();
        let (t0, th0) = (Vec2::new(0.3, -0.2), 2.0);
        let seen: Vec<Vec2> = model.iter().map(|&m| m.rotated(th0) + t0).collect();
        let (t, th, res) = rigid_fit(&model, &seen);
        assert!(t.distance(t0) < 1e-12 && (th - th0).abs() < 1e-12);
        assert!(res.iter().all(|&r| r < 1e-12));
        // The id patches swapped: no rotation explains it, the residuals show it.
        let swapped = [seen[0], seen[2], seen[1]];
        let (_, _, res) = rigid_fit(&model, &swapped);
        let gate = p.tolerance * p.min_spacing();
        assert!(res.iter().any(|&r| r > gate), "{res:?} vs {gate}");
    }

    #[test]
    fn presets_are_valid_and_the_league_table_has_ten_ids() {
        for preset in [Preset::Thesis, Preset::LeagueTwoPatch, Preset::OneIdCircle] {
            preset.pattern().validate().unwrap();
        }
        let classes: Vec<String> = ["ball", "home", "away", "red", "green", "cyan", "magenta"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let t = Preset::LeagueTwoPatch.pattern().table(&classes).unwrap();
        assert_eq!(t.len(), 10);
        // Red (class 4) then green (class 5) is robot 0; green then red robot 2.
        assert_eq!(t[&vec![4, 5]], 0);
        assert_eq!(t[&vec![5, 4]], 2);
        let circle = Preset::OneIdCircle.pattern();
        assert!((circle.team.area() - 7.0686e-4).abs() < 1e-7);
    }

    #[test]
    fn bad_patterns_are_refused_by_name() {
        let spec = |s: &str| -> Result<Pattern, Error> {
            toml::from_str::<PatternSpec>(s)
                .map_err(|e| invalid("pattern", e.to_string()))?
                .pattern()
        };
        for (text, needle) in [
            ("name = \"x\"", "'team' is needed"),
            (
                "preset = \"league-two-patch\"\nids = [[\"red\"]]",
                "ids[0] names 1 classes for 2 id patches",
            ),
            (
                "preset = \"league-two-patch\"\nids = [[\"red\", \"cyan\"], [\"red\", \"cyan\"]]",
                "ids[0] and ids[1] are both red+cyan",
            ),
            (
                "preset = \"one-id-circle\"\npatches = [{ offset = [0.02, 0.0], size = [0.03, 0.02], shape = \"circle\" }]",
                "diameter twice",
            ),
            ("preset = \"thesis\"\ntolerance = 0.0", "tolerance"),
            ("preset = \"thesis\"\ncolour = 1", "unknown field"),
        ] {
            let err = spec(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{text}: {err}");
        }
        let classes: Vec<String> = ["ball", "home", "away", "red"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let err = Preset::LeagueTwoPatch
            .pattern()
            .table(&classes)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("'green', which is no id colour class"),
            "{err}"
        );
    }
}
