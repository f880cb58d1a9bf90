//! The four colour classifiers of Table 3.1 (spec `vision.md` §8.3–8.6).
//!
//! * System #1: one composite table of 2^24 cells indexed by `(R<<16)|(G<<8)|B` [eq 3.10],
//!   posted from YUV thresholds with the Fig 3.15 conversion.
//! * System #2: three 256-cell tables Y, U, V with one bit per class, fed by eq 3.11.
//! * System #3: the same tables fed by eq 3.12.
//! * System #4: Y'U'V' tables of 766 + 1021 + 511 = 2298 cells [eq 3.13], U' offset by +510 and
//!   V' by +255.
//!
//! Every cell holds a bitmask, one bit per class, so a pixel's membership of *all* classes is
//! one AND of three lookups [Fig 3.21]. Cells are `u8` (8 classes) by default, wider cells give
//! 16 or 32. Overlapping classes are resolved by the lowest set bit.

use serde::{Deserialize, Serialize};
use std::ops::{BitAnd, BitOr};

use crate::colour_space::{yuv_div, yuv_post, yuv_prime, yuv_shift};
use crate::Error;

/// A table cell: one bit per colour class.
pub trait Cell:
    Copy + Default + Eq + BitAnd<Output = Self> + BitOr<Output = Self> + Send + Sync + 'static
{
    /// Number of classes a cell holds.
    const BITS: u32;
    /// The cell with only bit `k` set.
    fn bit(k: u32) -> Self;
    /// Index of the lowest set bit (the class that wins an overlap), if any.
    fn lowest(self) -> Option<u32>;
}

macro_rules! cell {
    ($t:ty) => {
        impl Cell for $t {
            const BITS: u32 = <$t>::BITS;
            #[inline]
            fn bit(k: u32) -> Self {
                1 << k
            }
            #[inline]
            fn lowest(self) -> Option<u32> {
                (self != 0).then(|| self.trailing_zeros())
            }
        }
    };
}
cell!(u8);
cell!(u16);
cell!(u32);

/// Which of the four classifiers of Table 3.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum System {
    /// #1: composite 16 MB RGB table [eq 3.10].
    Composite,
    /// #2: discrete YUV tables, integer division [eq 3.11].
    YuvDiv,
    /// #3: discrete YUV tables, shifts [eq 3.12].
    YuvShift,
    /// #4: discrete Y'U'V' tables [eq 3.13].
    YuvPrime,
}

impl System {
    /// All four, in Table 3.1 order.
    pub const ALL: [System; 4] = [
        System::Composite,
        System::YuvDiv,
        System::YuvShift,
        System::YuvPrime,
    ];

    /// The thesis's number (#1…#4).
    pub fn number(self) -> u32 {
        match self {
            System::Composite => 1,
            System::YuvDiv => 2,
            System::YuvShift => 3,
            System::YuvPrime => 4,
        }
    }

    /// The colour space its thresholds are written in.
    pub fn space(self) -> Space {
        match self {
            System::YuvPrime => Space::YuvPrime,
            _ => Space::Yuv,
        }
    }

    /// Converts a pixel the way this system does before looking it up (for sampling thresholds
    /// consistently with classification, spec §8.5 requirement).
    pub fn convert(self, r: u8, g: u8, b: u8) -> [i32; 3] {
        match self {
            System::Composite => yuv_post(r, g, b).map(i32::from),
            System::YuvDiv => yuv_div(r, g, b).map(i32::from),
            System::YuvShift => yuv_shift(r, g, b).map(i32::from),
            System::YuvPrime => yuv_prime(r, g, b).map(i32::from),
        }
    }
}

/// A threshold colour space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Space {
    /// Y, U+128, V+128, each 0…255.
    Yuv,
    /// Y' 0…765, U' −510…510, V' −255…255.
    YuvPrime,
}

impl Space {
    /// Inclusive channel ranges.
    pub fn ranges(self) -> [(i32, i32); 3] {
        match self {
            Space::Yuv => [(0, 255), (0, 255), (0, 255)],
            Space::YuvPrime => [(0, 765), (-510, 510), (-255, 255)],
        }
    }
}

/// One colour class: a box in the system's colour space [eq 3.8].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassThresholds {
    /// Class name (`ball`, `blue`, `id0`, …).
    pub name: String,
    /// Lower bounds per channel, inclusive.
    pub min: [i32; 3],
    /// Upper bounds per channel, inclusive.
    pub max: [i32; 3],
}

/// A posted classifier.
#[derive(Clone)]
pub struct ColourTable<C: Cell = u8> {
    system: System,
    composite: Vec<C>,
    y: Vec<C>,
    u: Vec<C>,
    v: Vec<C>,
    classes: usize,
}

impl<C: Cell> ColourTable<C> {
    /// An empty table (every pixel background) for `system`.
    pub fn new(system: System) -> Self {
        let [ry, ru, rv] = system.space().ranges();
        let len = |r: (i32, i32)| (r.1 - r.0 + 1) as usize;
        ColourTable {
            system,
            composite: if system == System::Composite {
                vec![C::default(); 1 << 24]
            } else {
                Vec::new()
            },
            y: vec![C::default(); len(ry)],
            u: vec![C::default(); len(ru)],
            v: vec![C::default(); len(rv)],
            classes: 0,
        }
    }

    /// The system.
    pub fn system(&self) -> System {
        self.system
    }

    /// Cells in the per-channel tables (768 for YUV, 2298 for Y'U'V').
    pub fn discrete_len(&self) -> usize {
        self.y.len() + self.u.len() + self.v.len()
    }

    /// Number of classes posted.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// Posts the thresholds [Figs 3.15, 3.19–3.20]: clears the tables and ORs each class's bit
    /// into every cell inside its range. For system #1 the composite table is then filled from
    /// the per-channel masks of every RGB value.
    pub fn post(&mut self, classes: &[ClassThresholds]) -> Result<(), Error> {
        if classes.len() > C::BITS as usize {
            return Err(Error::TooManyClasses {
                classes: classes.len(),
                bits: C::BITS,
            });
        }
        let ranges = self.system.space().ranges();
        self.y.fill(C::default());
        self.u.fill(C::default());
        self.v.fill(C::default());
        for (k, c) in classes.iter().enumerate() {
            let bit = C::bit(k as u32);
            for (ch, table) in [&mut self.y, &mut self.u, &mut self.v]
                .into_iter()
                .enumerate()
            {
                let (lo, hi) = ranges[ch];
                let a = c.min[ch].max(lo);
                let b = c.max[ch].min(hi);
                if a > b {
                    continue;
                }
                for cell in &mut table[(a - lo) as usize..=(b - lo) as usize] {
                    *cell = *cell | bit;
                }
            }
        }
        self.classes = classes.len();
        if self.system == System::Composite {
            self.post_composite();
        }
        Ok(())
    }

    fn post_composite(&mut self) {
        let (y, u, v) = (&self.y, &self.u, &self.v);
        for (i, cell) in self.composite.iter_mut().enumerate() {
            let [yy, uu, vv] = yuv_post((i >> 16) as u8, (i >> 8) as u8, i as u8);
            *cell = y[yy as usize] & u[uu as usize] & v[vv as usize];
        }
    }

    /// The class mask of one pixel.
    #[inline]
    pub fn mask(&self, r: u8, g: u8, b: u8) -> C {
        match self.system {
            System::Composite => {
                self.composite[((r as usize) << 16) | ((g as usize) << 8) | b as usize]
            }
            System::YuvDiv => {
                let [y, u, v] = yuv_div(r, g, b);
                self.y[y as usize] & self.u[u as usize] & self.v[v as usize]
            }
            System::YuvShift => {
                let [y, u, v] = yuv_shift(r, g, b);
                self.y[y as usize] & self.u[u as usize] & self.v[v as usize]
            }
            System::YuvPrime => {
                let [y, u, v] = yuv_prime(r, g, b);
                self.y[y as usize] & self.u[(u + 510) as usize] & self.v[(v + 255) as usize]
            }
        }
    }

    /// Class ids of a row of RGB8 pixels: `k + 1` for class k (lowest bit wins), 0 for none.
    pub fn classify_row(&self, rgb: &[u8], out: &mut [u8]) {
        // One specialised loop per system keeps the match out of the per-pixel path.
        macro_rules! run {
            ($f:expr) => {
                for (o, p) in out.iter_mut().zip(rgb.chunks_exact(3)) {
                    let m: C = $f(p[0], p[1], p[2]);
                    *o = m.lowest().map_or(0, |k| k as u8 + 1);
                }
            };
        }
        match self.system {
            System::Composite => run!(|r: u8, g: u8, b: u8| self.composite
                [((r as usize) << 16) | ((g as usize) << 8) | b as usize]),
            System::YuvDiv => run!(|r, g, b| {
                let [y, u, v] = yuv_div(r, g, b);
                self.y[y as usize] & self.u[u as usize] & self.v[v as usize]
            }),
            System::YuvShift => run!(|r, g, b| {
                let [y, u, v] = yuv_shift(r, g, b);
                self.y[y as usize] & self.u[u as usize] & self.v[v as usize]
            }),
            System::YuvPrime => run!(|r, g, b| {
                let [y, u, v] = yuv_prime(r, g, b);
                self.y[y as usize] & self.u[(u + 510) as usize] & self.v[(v + 255) as usize]
            }),
        }
    }
}

/// Thresholds that cover every sample with a margin: the calibration rule of §8.2 steps 4–5
/// (min/max of the converted samples), widened by `margin` (fraction of each channel's span)
/// and with the luminance range widened further by `luma_span` (fraction of the full range),
/// as the thesis advises for changing light.
pub fn thresholds_from_samples(
    name: &str,
    system: System,
    samples: impl IntoIterator<Item = [u8; 3]>,
    margin: f64,
    luma_span: f64,
) -> Option<ClassThresholds> {
    let mut min = [i32::MAX; 3];
    let mut max = [i32::MIN; 3];
    let mut any = false;
    for [r, g, b] in samples {
        let c = system.convert(r, g, b);
        for k in 0..3 {
            min[k] = min[k].min(c[k]);
            max[k] = max[k].max(c[k]);
        }
        any = true;
    }
    if !any {
        return None;
    }
    let ranges = system.space().ranges();
    for k in 0..3 {
        let full = (ranges[k].1 - ranges[k].0) as f64;
        let extra = if k == 0 { luma_span } else { 0.0 };
        let pad = ((max[k] - min[k]) as f64 * margin + full * extra).round() as i32 + 1;
        min[k] = (min[k] - pad).max(ranges[k].0);
        max[k] = (max[k] + pad).min(ranges[k].1);
    }
    Some(ClassThresholds {
        name: name.to_string(),
        min,
        max,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec_classes() -> Vec<ClassThresholds> {
        // Spec §15.4: class 1 (0x01) Y 50–200, U 90–110, V 150–175; class 2 unused (0x02);
        // class 3 (0x04) Y 0–255, U 200–255, V 0–255.
        vec![
            ClassThresholds {
                name: "c1".into(),
                min: [50, 90, 150],
                max: [200, 110, 175],
            },
            ClassThresholds {
                name: "c2".into(),
                min: [0, 0, 0],
                max: [-1, -1, -1],
            },
            ClassThresholds {
                name: "c3".into(),
                min: [0, 200, 0],
                max: [255, 255, 255],
            },
        ]
    }

    #[test]
    fn membership_known_answers_15_4() {
        let mut t = ColourTable::<u8>::new(System::YuvShift);
        t.post(&spec_classes()).unwrap();
        assert_eq!(t.y[79], 0x05);
        assert_eq!(t.u[101], 0x01);
        assert_eq!(t.v[162], 0x05);
        assert_eq!(t.mask(128, 64, 32), 0x01);
        assert_eq!(t.mask(0, 0, 255), 0x04);
        assert_eq!(t.discrete_len(), 768);
        let p = ColourTable::<u8>::new(System::YuvPrime);
        assert_eq!(
            (p.y.len(), p.u.len(), p.v.len(), p.discrete_len()),
            (766, 1021, 511, 2298)
        );
        assert_eq!(((128usize) << 16) | (64 << 8) | 32, 8_405_024);
    }

    #[test]
    fn discrete_tables_equal_the_box_test_of_eq_3_8() {
        let classes = spec_classes();
        for system in [System::YuvDiv, System::YuvShift, System::Composite] {
            let mut t = ColourTable::<u8>::new(system);
            t.post(&classes).unwrap();
            for r in (0..=255u8).step_by(5) {
                for g in (0..=255u8).step_by(7) {
                    for b in (0..=255u8).step_by(3) {
                        let c = system.convert(r, g, b);
                        let mut expect = 0u8;
                        for (k, cl) in classes.iter().enumerate() {
                            if (0..3).all(|i| c[i] >= cl.min[i] && c[i] <= cl.max[i]) {
                                expect |= 1 << k;
                            }
                        }
                        assert_eq!(t.mask(r, g, b), expect, "{system:?} ({r},{g},{b})");
                    }
                }
            }
        }
    }

    #[test]
    fn reposting_clears_old_bits_and_wide_cells_hold_more_classes() {
        let mut t = ColourTable::<u8>::new(System::YuvPrime);
        let red =
            thresholds_from_samples("red", System::YuvPrime, [[220, 30, 30]], 0.0, 0.0).unwrap();
        t.post(std::slice::from_ref(&red)).unwrap();
        assert_eq!(t.mask(220, 30, 30), 1);
        let blue =
            thresholds_from_samples("blue", System::YuvPrime, [[30, 30, 220]], 0.0, 0.0).unwrap();
        t.post(&[blue]).unwrap();
        assert_eq!(t.mask(220, 30, 30), 0, "bits of the old thresholds survive");
        let many: Vec<_> = (0..12)
            .map(|k| ClassThresholds {
                name: format!("c{k}"),
                min: [0, -510, -255],
                max: [765, 510, 255],
            })
            .collect();
        assert!(t.post(&many).is_err());
        let mut wide = ColourTable::<u16>::new(System::YuvPrime);
        wide.post(&many).unwrap();
        assert_eq!(wide.mask(1, 2, 3), 0x0fff);
        let mut ids = [0u8; 1];
        wide.classify_row(&[1, 2, 3], &mut ids);
        assert_eq!(ids[0], 1, "lowest set bit wins");
    }
}
