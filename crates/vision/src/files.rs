//! The files a real camera's vision is set up with: colour thresholds sampled from an image
//! rectangle ([`ThresholdsFile`], spec `vision.md` §8.2, steps 1–6) and the landmark
//! calibration ([`LandmarksFile`]).

use crate::calibrate::{landmarks, Calibration, Correspondence, Lens, LensTerm};
use crate::lut::{thresholds_from_samples, ClassThresholds, System};
use crate::pattern::{Patch, PatternSpec, Preset};
use crate::Error;
use crate::{CameraVision, CameraVisionConfig, JacketColours, Region};
use image::RgbImage;
use robosoc_geom::FieldPreset;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A thresholds file: the classifier, its classes and the jacket geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThresholdsFile {
    /// Classifier the thresholds are written for.
    pub system: System,
    /// Smallest blob kept (px).
    #[serde(default = "default_min_area")]
    pub min_area: u32,
    /// Angle added to the team→id patch direction to get the heading (degrees).
    #[serde(default)]
    pub heading_offset_deg: f64,
    /// Distance between team and id patch centres (m).
    #[serde(default = "default_sep")]
    pub patch_separation: f64,
    /// Largest team–id patch distance accepted (m).
    #[serde(default = "default_max_sep")]
    pub max_patch_separation: f64,
    /// Classes: `ball`, `home`, `away`, `id0`, `id1`, …
    #[serde(default)]
    pub classes: Vec<ClassThresholds>,
    /// Region of interest from the landmarks: only blobs within this distance (m) of the field
    /// or its goals, as the calibration maps them, can become objects (absent: no field
    /// region; 0.03 holds robots leaning on the walls).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field_margin: Option<f64>,
    /// Region of interest as a mask image the camera's size (white inside), its path relative
    /// to this file. With `field_margin` too, a blob must be inside both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<PathBuf>,
    /// Blob area limits per class (px), `name = [min, max]`: e.g. `id0 = [20, 400]`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub areas: BTreeMap<String, [u32; 2]>,
    /// A team patch with no id patch is no robot.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub require_id: bool,
    /// The patterns robots wear, `[[patterns]]` (absent: the thesis jacket with
    /// `patch_separation` and `heading_offset_deg`). See `robosoc_vision::pattern`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub patterns: Vec<PatternSpec>,
    /// The directory the file was read from (a relative `mask` is found there).
    #[serde(skip)]
    pub dir: PathBuf,
}

fn default_min_area() -> u32 {
    8
}
fn default_sep() -> f64 {
    0.035
}
fn default_max_sep() -> f64 {
    0.06
}

impl ThresholdsFile {
    /// Reads a thresholds file.
    pub fn load(p: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(p)
            .map_err(|e| Error::unreadable("cannot read thresholds", p, e))?;
        let mut file: Self = toml::from_str(&text)
            .map_err(|e| Error::file("thresholds", p, e.to_string().trim().replace('\n', " ")))?;
        file.dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
        file.check(p)?;
        Ok(file)
    }

    /// Refuses area limits for classes the file does not have, inverted limits and a
    /// negative or non-finite margin, naming the entry.
    fn check(&self, p: &Path) -> Result<(), Error> {
        let names: Vec<String> = self.ordered().into_iter().map(|c| c.name).collect();
        for (name, [lo, hi]) in &self.areas {
            if !names.contains(name) {
                return Err(Error::file(
                    "thresholds",
                    p,
                    format!(
                        "areas.{name}: no such class (classes: {})",
                        names.join(", ")
                    ),
                ));
            }
            if lo > hi {
                return Err(Error::file(
                    "thresholds",
                    p,
                    format!("areas.{name}: the minimum {lo} is above the maximum {hi}"),
                ));
            }
        }
        for (k, spec) in self.patterns.iter().enumerate() {
            spec.pattern()
                .and_then(|pat| pat.table(&names).map(|_| ()))
                .map_err(|e| Error::file("thresholds", p, format!("patterns[{k}]: {e}")))?;
        }
        for (name, v) in [
            ("patch_separation", self.patch_separation),
            ("max_patch_separation", self.max_patch_separation),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(Error::file(
                    "thresholds",
                    p,
                    format!("{name} must be a distance within 0..1 m, got {v}"),
                ));
            }
        }
        if let Some(m) = self.field_margin {
            if !(m.is_finite() && m >= 0.0) {
                return Err(Error::file(
                    "thresholds",
                    p,
                    format!("field_margin must be a distance of 0 m or more, got {m}"),
                ));
            }
        }
        Ok(())
    }

    /// The region of interest the file asks for on `field` (seen `width` × `height`): the
    /// field with its margin, the mask, or both (a blob must then be inside both).
    pub fn region(
        &self,
        field: &robosoc_geom::FieldGeometry,
        width: u32,
        height: u32,
    ) -> Result<Option<Region>, Error> {
        let mask = match &self.mask {
            None => None,
            Some(m) => {
                let path = self.dir.join(m);
                let img = image::open(&path)
                    .map_err(|e| Error::unreadable("cannot read the mask", &path, e))?
                    .to_luma8();
                if img.dimensions() != (width, height) {
                    return Err(Error::file(
                        "mask",
                        &path,
                        format!(
                            "is {}×{} px, the camera's images {width}×{height}",
                            img.width(),
                            img.height()
                        ),
                    ));
                }
                Some(img)
            }
        };
        let field = self.field_margin.map(|m| Region::field(field.clone(), m));
        Ok(match (field, mask) {
            (None, None) => None,
            (Some(f), None) => Some(f),
            (None, Some(m)) => Some(Region::Mask(m)),
            (Some(f), Some(m)) => Some(Region::Both(Box::new(f), m)),
        })
    }

    /// Writes it (whole file, replaced atomically).
    pub fn save(&self, p: &Path) -> Result<(), Error> {
        let text = format!(
            "# robosoc vision thresholds (written by `robosoc vision calibrate`)\n{}",
            toml::to_string(self).map_err(|e| Error::unreadable("cannot write", p, e))?
        );
        let tmp = p.with_extension("toml.tmp");
        std::fs::write(&tmp, text).map_err(|e| Error::unreadable("cannot write", &tmp, e))?;
        std::fs::rename(&tmp, p).map_err(|e| Error::unreadable("cannot write", p, e))
    }

    /// The classes in pipeline order: ball, home, away, `id0`… `id<max>`, then the other
    /// (named) id colours in file order; absent ones never match.
    pub fn ordered(&self) -> Vec<ClassThresholds> {
        let number = |c: &ClassThresholds| {
            c.name
                .strip_prefix("id")
                .and_then(|n| n.parse::<usize>().ok())
        };
        let ids = self
            .classes
            .iter()
            .filter_map(number)
            .max()
            .map_or(0, |m| m + 1);
        let mut names = vec!["ball".to_string(), "home".into(), "away".into()];
        names.extend((0..ids).map(|k| format!("id{k}")));
        for c in &self.classes {
            if !names.contains(&c.name) {
                names.push(c.name.clone());
            }
        }
        // Colours a pattern's id table names but not yet sampled: their ids never match.
        for spec in &self.patterns {
            if let Ok(pat) = spec.pattern() {
                for n in pat.id_classes(&[]) {
                    if !names.contains(&n) {
                        names.push(n);
                    }
                }
            }
        }
        names
            .into_iter()
            .map(|n| {
                self.classes
                    .iter()
                    .find(|c| c.name == n)
                    .cloned()
                    .unwrap_or(ClassThresholds {
                        name: n,
                        min: [1, 1, 1],
                        max: [0, 0, 0],
                    })
            })
            .collect()
    }

    /// The patterns the file asks for: its `[[patterns]]`, or the thesis jacket with the
    /// file's `patch_separation` and `heading_offset_deg`.
    pub fn pattern_specs(&self) -> Vec<PatternSpec> {
        if !self.patterns.is_empty() {
            return self.patterns.clone();
        }
        let base = Preset::Thesis.pattern();
        let sep = self.patch_separation / 2.0;
        let at = |p: Patch, x: f64| Patch {
            offset: [x, 0.0],
            ..p
        };
        vec![PatternSpec {
            preset: Some(Preset::Thesis),
            team: Some(at(base.team, -sep)),
            patches: Some(vec![at(base.patches[0], sep)]),
            heading_offset_deg: Some(self.heading_offset_deg),
            ..Default::default()
        }]
    }

    /// A vision pipeline using these thresholds.
    pub fn vision(&self, incremental: bool) -> Result<CameraVision, Error> {
        let ordered = self.ordered();
        let ids = ordered.len().saturating_sub(3).max(1);
        let cfg = CameraVisionConfig {
            system: self.system,
            min_area: self.min_area,
            incremental,
            max_patch_separation: self.max_patch_separation,
            area_limits: ordered
                .iter()
                .map(|c| self.areas.get(&c.name).copied().unwrap_or([0, u32::MAX]))
                .collect(),
            require_id: self.require_id,
            patterns: self.pattern_specs(),
            thresholds: Some(ordered),
            ..Default::default()
        };
        CameraVision::new(
            cfg,
            JacketColours {
                home_team: [0; 3],
                away_team: [0; 3],
                ids: vec![[0; 3]; ids],
                ball: [0; 3],
                patch_area: 0.03 * 0.065,
                heading_offset: self.heading_offset_deg.to_radians(),
                patch_separation: self.patch_separation,
            },
        )
    }
}

/// Parses `X,Y,W,H`.
pub fn parse_rect(s: &str) -> Result<[u32; 4], Error> {
    let v: Vec<u32> = s
        .split(',')
        .map(|p| p.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| Error::BadInput(format!("expected X,Y,W,H in pixels, got '{s}'")))?;
    match v[..] {
        [x, y, w, h] if w > 0 && h > 0 => Ok([x, y, w, h]),
        _ => Err(Error::BadInput(format!(
            "expected X,Y,W,H with W, H > 0, got '{s}'"
        ))),
    }
}

/// Samples the rectangle and returns the class thresholds (min/max of the converted pixels,
/// widened by `margin` of each span and by `luma` of the full luminance range).
pub fn calibrate_class(
    img: &RgbImage,
    rect: [u32; 4],
    name: &str,
    system: System,
    margin: f64,
    luma: f64,
) -> Result<ClassThresholds, Error> {
    let [x, y, w, h] = rect;
    if x + w > img.width() || y + h > img.height() {
        return Err(Error::BadInput(format!(
            "rectangle {x},{y},{w},{h} is outside the {}x{} image",
            img.width(),
            img.height()
        )));
    }
    let samples = (y..y + h)
        .flat_map(|j| (x..x + w).map(move |i| (i, j)))
        .map(|(i, j)| img.get_pixel(i, j).0);
    thresholds_from_samples(name, system, samples, margin, luma)
        .ok_or_else(|| Error::BadInput("empty rectangle".into()))
}

/// Two colours in one sampled rectangle: the share of the smaller cluster and the two cluster
/// centres (in the classifier's colour space), when a rectangle spans two colours — a patch
/// and the floor around it, or two patches. `None` when its pixels form one colour.
///
/// Two-means on the converted pixels; one colour under uneven light spreads along luminance,
/// so only a chroma separation above a sixth of a chroma channel's range, with at least 10 %
/// of the pixels on each side, counts as two colours.
pub fn two_colours(
    img: &RgbImage,
    rect: [u32; 4],
    system: System,
) -> Option<(f64, [f64; 3], [f64; 3])> {
    let [x, y, w, h] = rect;
    let px: Vec<[f64; 3]> = (y..(y + h).min(img.height()))
        .flat_map(|j| (x..(x + w).min(img.width())).map(move |i| (i, j)))
        .map(|(i, j)| {
            let [r, g, b] = img.get_pixel(i, j).0;
            system.convert(r, g, b).map(f64::from)
        })
        .collect();
    if px.len() < 10 {
        return None;
    }
    let ranges = system.space().ranges();
    let span = |k: usize| (ranges[k].1 - ranges[k].0) as f64;
    // Start from the two pixels farthest apart in chroma.
    let chroma =
        |a: &[f64; 3], b: &[f64; 3]| ((a[1] - b[1]) / span(1)).hypot((a[2] - b[2]) / span(2));
    let first = px[0];
    let mut a = *px
        .iter()
        .max_by(|p, q| chroma(p, &first).total_cmp(&chroma(q, &first)))?;
    let mut b = *px
        .iter()
        .max_by(|p, q| chroma(p, &a).total_cmp(&chroma(q, &a)))?;
    let mut in_a = 0;
    for _ in 0..10 {
        let (mut sa, mut sb) = ([0.0; 3], [0.0; 3]);
        let (mut na, mut nb) = (0usize, 0usize);
        for p in &px {
            let (s, n) = if chroma(p, &a) <= chroma(p, &b) {
                (&mut sa, &mut na)
            } else {
                (&mut sb, &mut nb)
            };
            for k in 0..3 {
                s[k] += p[k];
            }
            *n += 1;
        }
        if na == 0 || nb == 0 {
            return None;
        }
        a = sa.map(|v| v / na as f64);
        b = sb.map(|v| v / nb as f64);
        in_a = na;
    }
    let share = in_a.min(px.len() - in_a) as f64 / px.len() as f64;
    let apart = ((a[1] - b[1]) / span(1))
        .abs()
        .max(((a[2] - b[2]) / span(2)).abs());
    (share >= 0.10 && apart > 1.0 / 6.0).then_some((share, a, b))
}

/// Pairs of classes whose boxes overlap: a colour inside both is classified as only one of
/// them (the first in class order), so one of the two loses those pixels.
pub fn overlapping_classes(classes: &[ClassThresholds]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (i, a) in classes.iter().enumerate() {
        for b in &classes[i + 1..] {
            let empty = |c: &ClassThresholds| (0..3).any(|k| c.min[k] > c.max[k]);
            if empty(a) || empty(b) {
                continue;
            }
            if (0..3).all(|k| a.min[k] <= b.max[k] && b.min[k] <= a.max[k]) {
                out.push((a.name.clone(), b.name.clone()));
            }
        }
    }
    out
}

/// Landmarks file: pixel positions of named field landmarks, and the lens terms to fit.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarksFile {
    /// Field preset the names refer to.
    pub field: String,
    /// Camera height (m), for markers above the floor.
    #[serde(default = "default_height")]
    pub camera_height: f64,
    /// Fit the radial term k1 (the older files' switch; `distortion = ["k1"]` is the same).
    #[serde(default)]
    pub fit_distortion: bool,
    /// Lens terms to fit: any of `k1`, `k2`, `k3`, `p1`, `p2`, `centre`.
    #[serde(default)]
    pub distortion: Vec<LensTerm>,
    /// Start from (and, for the terms not freed, keep) the lens of an OpenCV calibration:
    /// a FileStorage `.yml` or a `.json`, relative to this file.
    #[serde(default)]
    pub opencv: Option<PathBuf>,
    /// The points.
    pub points: Vec<LandmarkPoint>,
    /// Landmarks kept out of the fit and only checked against it: how well the calibration
    /// maps points it was not fitted to.
    #[serde(default)]
    pub checks: Vec<LandmarkPoint>,
    /// The directory the file was read from.
    #[serde(skip)]
    pub dir: PathBuf,
}

fn default_height() -> f64 {
    2.0
}

/// One landmark seen in the image.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkPoint {
    /// Landmark name (see `robosoc_vision::calibrate::landmarks`).
    pub name: String,
    /// Pixel position.
    pub pixel: [f64; 2],
}

impl LandmarksFile {
    /// Reads a landmarks file.
    pub fn load(p: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(p)
            .map_err(|e| Error::unreadable("cannot read landmarks", p, e))?;
        let mut file: LandmarksFile = toml::from_str(&text)
            .map_err(|e| Error::file("landmarks", p, e.to_string().trim().replace('\n', " ")))?;
        file.dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(file)
    }

    /// The lens terms to fit.
    pub fn terms(&self) -> Vec<LensTerm> {
        let mut t = self.distortion.clone();
        if self.fit_distortion {
            t.push(LensTerm::K1);
        }
        t.sort();
        t.dedup();
        t
    }

    /// The correspondences of `points` on `field`; an unknown or repeated name is refused.
    fn pairs(
        &self,
        p: &Path,
        field: &robosoc_geom::FieldGeometry,
        points: &[LandmarkPoint],
    ) -> Result<Vec<Correspondence>, Error> {
        let known = landmarks(field);
        let mut pairs = Vec::new();
        for (i, pt) in points.iter().enumerate() {
            let (_, pos) = known.iter().find(|(n, _)| *n == pt.name).ok_or_else(|| {
                Error::file(
                    "landmarks",
                    p,
                    format!(
                        "unknown landmark '{}' (known: {}; `robosoc vision landmarks` lists them)",
                        pt.name,
                        known
                            .iter()
                            .map(|k| k.0.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
            if points[..i].iter().any(|q| q.name == pt.name) {
                return Err(Error::file(
                    "landmarks",
                    p,
                    format!("landmark '{}' is given twice", pt.name),
                ));
            }
            pairs.push(Correspondence {
                pixel: pt.pixel,
                field: *pos,
            });
        }
        Ok(pairs)
    }

    /// The residuals of the `checks` landmarks against a calibration fitted to the points.
    pub fn check_residuals(
        &self,
        p: &Path,
        cal: &Calibration,
        field: &robosoc_geom::FieldGeometry,
    ) -> Result<Vec<crate::calibrate::Residual>, Error> {
        Ok(self
            .pairs(p, field, &self.checks)?
            .iter()
            .enumerate()
            .map(|(index, c)| cal.residual(index, c))
            .collect())
    }

    /// Fits the calibration for a `width` × `height` camera; gives the field too. `p` names
    /// the file in errors.
    pub fn fit(
        &self,
        p: &Path,
        width: u32,
        height: u32,
    ) -> Result<(Calibration, robosoc_geom::FieldGeometry), Error> {
        let field = FieldPreset::from_name(&self.field)
            .map_err(|e| Error::file("landmarks", p, e.to_string()))?
            .geometry();
        let pairs = self.pairs(p, &field, &self.points)?;
        // A pixel well off the picture cannot have been read off it (a corner just outside,
        // found by extending the lines, is fine): a file for another camera or size?
        let (mx, my) = (0.05 * width as f64, 0.05 * height as f64);
        // (A pixel that is not a number is refused by the fit, with its own message.)
        let off = |px: [f64; 2]| {
            px.iter().all(|v| v.is_finite())
                && !(px[0] >= -mx
                    && px[1] >= -my
                    && px[0] <= width as f64 + mx
                    && px[1] <= height as f64 + my)
        };
        if let Some(pt) = self
            .points
            .iter()
            .chain(&self.checks)
            .find(|q| off(q.pixel))
        {
            return Err(Error::file(
                "landmarks",
                p,
                format!(
                    "landmark '{}' at ({}, {}) is outside the {width}×{height} picture: are \
                     these landmarks for another camera or size?",
                    pt.name, pt.pixel[0], pt.pixel[1]
                ),
            ));
        }
        let lens = match &self.opencv {
            Some(f) => {
                let l = crate::opencv::read(&self.dir.join(f))?;
                let out = |v: f64, max: u32| !(0.0..=max as f64).contains(&v);
                if out(l.cx, width) || out(l.cy, height) {
                    return Err(Error::file(
                        "landmarks",
                        p,
                        format!(
                            "the OpenCV calibration's principal point ({:.0}, {:.0}) is outside \
                             the {width}×{height} picture: was it made at another size?",
                            l.cx, l.cy
                        ),
                    ));
                }
                l
            }
            None => Lens::ideal(width, height),
        };
        let cal = Calibration::fit_lens(&pairs, lens, &self.terms(), self.camera_height)
            .map_err(|e| Error::file("landmarks", p, e))?;
        Ok((cal, field))
    }
}

/// Fits a calibration from a landmarks file.
pub fn load_calibration(p: &Path, width: u32, height: u32) -> Result<Calibration, Error> {
    load_landmarks(p, width, height).map(|(c, _)| c)
}

/// Fits a calibration from a landmarks file and gives the field its landmarks are named on.
pub fn load_landmarks(
    p: &Path,
    width: u32,
    height: u32,
) -> Result<(Calibration, robosoc_geom::FieldGeometry), Error> {
    LandmarksFile::load(p)?.fit(p, width, height)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("robosoc-files-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const CLASSES: &str = "[[classes]]\nname = \"ball\"\nmin = [0, 0, 0]\nmax = [10, 10, 10]\n\
                           [[classes]]\nname = \"id0\"\nmin = [0, 0, 0]\nmax = [10, 10, 10]\n";

    /// The region, area limits and id requirement a thresholds file asks for reach the
    /// pipeline; a mask is found beside the file and must be the camera's size.
    #[test]
    fn a_thresholds_file_sets_region_areas_and_the_id_requirement() {
        let d = tmp("roi");
        image::GrayImage::new(8, 6)
            .save(d.join("mask.png"))
            .unwrap();
        let p = write(
            &d,
            "t.toml",
            &format!(
                "system = \"yuv-prime\"\nfield_margin = 0.03\nmask = \"mask.png\"\n\
                 require_id = true\n[areas]\nid0 = [20, 400]\n{CLASSES}"
            ),
        );
        let t = ThresholdsFile::load(&p).unwrap();
        assert!(t.require_id);
        assert_eq!(t.areas["id0"], [20, 400]);
        let field = FieldPreset::Vsss3v3.geometry();
        assert!(matches!(
            t.region(&field, 8, 6).unwrap(),
            Some(Region::Both(..))
        ));
        let err = t.region(&field, 640, 480).unwrap_err().to_string();
        assert!(err.contains("8×6") && err.contains("640×480"), "{err}");
        t.vision(false).unwrap();
        // Round trip: the new keys are written back.
        t.save(&d.join("u.toml")).unwrap();
        assert_eq!(ThresholdsFile::load(&d.join("u.toml")).unwrap(), t);
    }

    /// A rectangle on a patch is one colour; one that takes in the floor beside the patch is
    /// two, and the warning says so; a patch under a light gradient is still one.
    #[test]
    fn a_rectangle_spanning_two_colours_is_found() {
        let mut img = RgbImage::from_pixel(20, 10, image::Rgb([40, 40, 40]));
        for y in 0..10 {
            for x in 0..10 {
                let shade = 150 + 10 * x as u8;
                img.put_pixel(x, y, image::Rgb([shade / 5, shade, shade / 4]));
            }
        }
        assert_eq!(two_colours(&img, [0, 0, 10, 10], System::YuvPrime), None);
        let (share, _, _) = two_colours(&img, [4, 0, 12, 10], System::YuvPrime).unwrap();
        assert!((share - 0.5).abs() < 0.01, "{share}");
        // A 1 × 1 rectangle has too few pixels to say.
        assert_eq!(two_colours(&img, [9, 0, 1, 1], System::YuvPrime), None);
    }

    #[test]
    fn overlapping_class_boxes_are_named() {
        let c = |name: &str, min: [i32; 3], max: [i32; 3]| ClassThresholds {
            name: name.into(),
            min,
            max,
        };
        let classes = [
            c("ball", [0, 0, 0], [10, 10, 10]),
            c("home", [5, 5, 5], [20, 20, 20]),
            c("away", [11, 0, 0], [30, 4, 30]),
            c("id0", [1, 1, 1], [0, 0, 0]),
        ];
        assert_eq!(
            overlapping_classes(&classes),
            [("ball".to_string(), "home".to_string())]
        );
    }

    /// Patterns are read from the file and written back; a colour the id table names but not
    /// yet sampled is a class that never matches (so a file can be calibrated class by class),
    /// and a broken pattern is refused with its place in the file.
    #[test]
    fn patterns_are_read_from_the_file() {
        let d = tmp("patterns");
        let p = write(
            &d,
            "t.toml",
            &format!(
                "system = \"yuv-prime\"\n{CLASSES}[[classes]]\nname = \"red\"\nmin = [0, 0, 0]\n\
                 max = [10, 10, 10]\n[[patterns]]\npreset = \"league-two-patch\"\n\
                 [[patterns]]\npreset = \"thesis\"\nids = [[\"red\"]]\n"
            ),
        );
        let t = ThresholdsFile::load(&p).unwrap();
        let names: Vec<String> = t.ordered().into_iter().map(|c| c.name).collect();
        assert_eq!(
            names,
            ["ball", "home", "away", "id0", "red", "green", "cyan", "magenta"]
        );
        let v = t.vision(false).unwrap();
        let pats = v.patterns();
        assert_eq!(pats.len(), 2);
        assert_eq!(pats[0].name, "league-two-patch");
        t.save(&d.join("u.toml")).unwrap();
        assert_eq!(ThresholdsFile::load(&d.join("u.toml")).unwrap(), t);
        let bad = write(
            &d,
            "b.toml",
            &format!(
                "system = \"yuv-prime\"\n{CLASSES}[[patterns]]\npreset = \"thesis\"\n\
                 [[patterns]]\npreset = \"league-two-patch\"\ntolerance = 2.0\n"
            ),
        );
        let err = ThresholdsFile::load(&bad).unwrap_err().to_string();
        assert!(
            err.contains("patterns[1]") && err.contains("tolerance"),
            "{err}"
        );
    }

    #[test]
    fn wrong_area_limits_and_margins_are_refused_by_name() {
        let d = tmp("bad");
        for (extra, needle) in [
            ("[areas]\nid7 = [1, 2]\n", "areas.id7: no such class"),
            ("[areas]\nball = [30, 20]\n", "areas.ball: the minimum 30"),
            ("field_margin = -0.1\n", "field_margin"),
            (
                "max_patch_separation = nan\n",
                "max_patch_separation must be",
            ),
            (
                "[[classes]]\nname = \"away\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\ncolour = 3\n",
                "unknown field",
            ),
        ] {
            let (head, tables) = if extra.starts_with('[') {
                ("", extra)
            } else {
                (extra, "")
            };
            let p = write(
                &d,
                "t.toml",
                &format!("system = \"yuv-prime\"\n{head}{CLASSES}{tables}"),
            );
            let err = ThresholdsFile::load(&p).unwrap_err().to_string();
            assert!(err.contains(needle), "{err}");
        }
    }
}
