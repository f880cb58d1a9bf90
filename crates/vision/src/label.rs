//! Connected-component labelling of a class-id image (spec `vision.md` §5).
//!
//! * [`Labeller::TwoPass`]: the thesis's two-pass sequential labelling with the 2-neighbour
//!   rule (upper and left) and an equivalence table [§3.3, Figs 3.6–3.8].
//! * [`Labeller::FourNeighbour`]: the variant that also consults the lower and right
//!   neighbours; it finds the same components, more slowly (as the thesis reports).
//! * [`Labeller::Runs`]: run-length encoding + union-find over runs (the CMVision /
//!   SSL-Vision approach), the fast alternative.
//!
//! All three label every class at once: two pixels join only if they have the same class, which
//! is the same as labelling each class separately. Blobs carry area, centroid by moments
//! [eq 3.1] and bounding box; area thresholding [§5.3] and merging [§5.4] follow.

use serde::{Deserialize, Serialize};

/// A connected patch of one colour class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Colour class id (1-based, as produced by `ColourTable::classify_row`).
    pub class: u8,
    /// Area (px).
    pub area: u32,
    /// Σx over the blob's pixels (px, 0-based columns).
    pub sum_x: f64,
    /// Σy over the blob's pixels (px, 0-based rows).
    pub sum_y: f64,
    /// Bounding box: first column.
    pub min_x: u32,
    /// Bounding box: last column.
    pub max_x: u32,
    /// Bounding box: first row.
    pub min_y: u32,
    /// Bounding box: last row.
    pub max_y: u32,
}

impl Blob {
    /// Centroid x [eq 3.1].
    pub fn cx(&self) -> f64 {
        self.sum_x / self.area as f64
    }

    /// Centroid y [eq 3.1].
    pub fn cy(&self) -> f64 {
        self.sum_y / self.area as f64
    }

    fn empty(class: u8) -> Self {
        Blob {
            class,
            area: 0,
            sum_x: 0.0,
            sum_y: 0.0,
            min_x: u32::MAX,
            max_x: 0,
            min_y: u32::MAX,
            max_y: 0,
        }
    }

    fn add_run(&mut self, row: u32, x0: u32, x1: u32) {
        let n = (x1 - x0 + 1) as f64;
        self.area += x1 - x0 + 1;
        self.sum_x += (x0 + x1) as f64 * n / 2.0;
        self.sum_y += row as f64 * n;
        self.min_x = self.min_x.min(x0);
        self.max_x = self.max_x.max(x1);
        self.min_y = self.min_y.min(row);
        self.max_y = self.max_y.max(row);
    }

    fn absorb(&mut self, o: &Blob) {
        self.area += o.area;
        self.sum_x += o.sum_x;
        self.sum_y += o.sum_y;
        self.min_x = self.min_x.min(o.min_x);
        self.max_x = self.max_x.max(o.max_x);
        self.min_y = self.min_y.min(o.min_y);
        self.max_y = self.max_y.max(o.max_y);
    }

    /// Gap between two bounding boxes (px; 0 when they touch or overlap), Chebyshev.
    pub fn gap(&self, o: &Blob) -> u32 {
        let gx = o
            .min_x
            .saturating_sub(self.max_x)
            .max(self.min_x.saturating_sub(o.max_x));
        let gy = o
            .min_y
            .saturating_sub(self.max_y)
            .max(self.min_y.saturating_sub(o.max_y));
        gx.max(gy).saturating_sub(1)
    }
}

/// A rectangle of the image to label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First column.
    pub x: u32,
    /// First row.
    pub y: u32,
    /// Width (px).
    pub w: u32,
    /// Height (px).
    pub h: u32,
}

impl Window {
    /// The whole image.
    pub fn full(width: u32, height: u32) -> Self {
        Window {
            x: 0,
            y: 0,
            w: width,
            h: height,
        }
    }

    /// A window of `w` × `h` centred on (cx, cy), clipped to the image.
    pub fn centred(cx: f64, cy: f64, w: u32, h: u32, width: u32, height: u32) -> Self {
        let x0 = (cx - w as f64 / 2.0).round().clamp(0.0, width as f64) as u32;
        let y0 = (cy - h as f64 / 2.0).round().clamp(0.0, height as f64) as u32;
        let x1 = (x0 + w).min(width);
        let y1 = (y0 + h).min(height);
        Window {
            x: x0,
            y: y0,
            w: x1 - x0,
            h: y1 - y0,
        }
    }

    /// Pixels covered.
    pub fn area(&self) -> u64 {
        self.w as u64 * self.h as u64
    }
}

/// Which labelling algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Labeller {
    /// Two-pass, 2-neighbour rule with equivalence table (the thesis's).
    TwoPass,
    /// Two-pass consulting four neighbours.
    FourNeighbour,
    /// Run-length + union-find.
    Runs,
}

/// Union-find with the smallest label as each set's representative (spec §5.1 step 4).
#[derive(Debug, Default, Clone)]
pub struct Equivalences {
    parent: Vec<u32>,
}

impl Equivalences {
    /// Forgets all labels.
    pub fn clear(&mut self) {
        self.parent.clear();
        self.parent.push(0);
    }

    /// A new label (1, 2, …).
    pub fn make(&mut self) -> u32 {
        if self.parent.is_empty() {
            self.parent.push(0);
        }
        let l = self.parent.len() as u32;
        self.parent.push(l);
        l
    }

    /// The lowest label equivalent to `l`.
    pub fn find(&mut self, mut l: u32) -> u32 {
        while self.parent[l as usize] != l {
            let p = self.parent[l as usize];
            self.parent[l as usize] = self.parent[p as usize];
            l = p;
        }
        l
    }

    /// Records a ≡ b.
    pub fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.parent[hi as usize] = lo;
        }
    }
}

/// Reusable labelling state (buffers are kept between frames).
#[derive(Debug, Default, Clone)]
pub struct LabelScratch {
    /// Per-pixel labels of the last window (row-major over the window), after pass 1 for the
    /// two-pass labellers until [`LabelScratch::resolve`] runs.
    pub labels: Vec<u32>,
    eq: Equivalences,
    runs: Vec<(u32, u32, u32, u8)>,
    run_parent: Vec<u32>,
    acc: Vec<Blob>,
}

/// Labels the class image `classes` (row-major, `width` columns) inside `window` and appends
/// the blobs found to `out`.
pub fn label(
    algorithm: Labeller,
    classes: &[u8],
    width: u32,
    window: Window,
    scratch: &mut LabelScratch,
    out: &mut Vec<Blob>,
) {
    match algorithm {
        Labeller::TwoPass => {
            pass_one(classes, width, window, scratch, false);
            resolve(classes, width, window, scratch, out);
        }
        Labeller::FourNeighbour => {
            pass_one(classes, width, window, scratch, true);
            resolve(classes, width, window, scratch, out);
        }
        Labeller::Runs => runs(classes, width, window, scratch, out),
    }
}

/// Pass 1 of the two-pass labelling [§5.1 steps 1–4]: provisional labels and equivalences.
pub fn pass_one(classes: &[u8], width: u32, win: Window, s: &mut LabelScratch, four: bool) {
    let (w, h) = (win.w as usize, win.h as usize);
    s.labels.clear();
    s.labels.resize(w * h, 0);
    s.eq.clear();
    let class_at =
        |r: usize, c: usize| classes[(win.y as usize + r) * width as usize + win.x as usize + c];
    for r in 0..h {
        for c in 0..w {
            let k = class_at(r, c);
            if k == 0 {
                continue;
            }
            let i = r * w + c;
            let up = if r > 0 && class_at(r - 1, c) == k {
                s.labels[i - w]
            } else {
                0
            };
            let left = if c > 0 && class_at(r, c - 1) == k {
                s.labels[i - 1]
            } else {
                0
            };
            let mut l = if up != 0 && left != 0 && up != left {
                s.eq.union(up, left); // rule (c): take the upper label, record the equivalence
                up
            } else if up != 0 || left != 0 {
                up.max(left) // rules (a)/(b): the non-zero one
            } else {
                0
            };
            if four {
                // The right neighbour may already carry a label pushed down from the row above.
                let right = s.labels[i];
                if right != 0 {
                    if l == 0 {
                        l = right;
                    } else if right != l {
                        s.eq.union(l, right);
                    }
                }
            }
            if l == 0 {
                l = s.eq.make(); // rule (d)
            }
            s.labels[i] = l;
            if four {
                // Look ahead at the lower and right neighbours: label them now.
                if c + 1 < w && class_at(r, c + 1) == k && s.labels[i + 1] == 0 {
                    s.labels[i + 1] = l;
                }
                if r + 1 < h && class_at(r + 1, c) == k {
                    let d = i + w;
                    if s.labels[d] == 0 {
                        s.labels[d] = l;
                    } else if s.labels[d] != l {
                        s.eq.union(l, s.labels[d]);
                    }
                }
            }
        }
    }
}

/// Pass 2 [§5.1 step 5]: replaces each label by its set's lowest label and accumulates moments.
pub fn resolve(classes: &[u8], width: u32, win: Window, s: &mut LabelScratch, out: &mut Vec<Blob>) {
    let (w, h) = (win.w as usize, win.h as usize);
    let n = s.eq.parent.len();
    s.acc.clear();
    s.acc.resize(n, Blob::empty(0));
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            let l = s.labels[i];
            if l == 0 {
                continue;
            }
            let rep = s.eq.find(l);
            s.labels[i] = rep;
            let b = &mut s.acc[rep as usize];
            b.class = classes[(win.y as usize + r) * width as usize + win.x as usize + c];
            let (x, y) = (win.x + c as u32, win.y + r as u32);
            b.add_run(y, x, x);
        }
    }
    out.extend(s.acc.iter().filter(|b| b.area > 0).copied());
}

fn runs(classes: &[u8], width: u32, win: Window, s: &mut LabelScratch, out: &mut Vec<Blob>) {
    s.runs.clear();
    s.run_parent.clear();
    let mut prev = 0usize..0usize;
    for row in win.y..win.y + win.h {
        let start = s.runs.len();
        let line = &classes[row as usize * width as usize..(row as usize + 1) * width as usize];
        let mut x = win.x as usize;
        let end = (win.x + win.w) as usize;
        while x < end {
            let k = line[x];
            if k == 0 {
                x += 1;
                continue;
            }
            let x0 = x;
            while x < end && line[x] == k {
                x += 1;
            }
            let id = s.runs.len() as u32;
            s.runs.push((row, x0 as u32, x as u32 - 1, k));
            s.run_parent.push(id);
        }
        // Union with 4-connected runs of the same class on the previous row.
        let (mut i, mut j) = (prev.start, start);
        let stop = s.runs.len();
        while i < prev.end && j < stop {
            let (a, b) = (s.runs[i], s.runs[j]);
            if a.1 <= b.2 && b.1 <= a.2 && a.3 == b.3 {
                let (ra, rb) = (
                    find(&mut s.run_parent, i as u32),
                    find(&mut s.run_parent, j as u32),
                );
                if ra != rb {
                    let (lo, hi) = (ra.min(rb), ra.max(rb));
                    s.run_parent[hi as usize] = lo;
                }
            }
            if a.2 < b.2 {
                i += 1;
            } else {
                j += 1;
            }
        }
        prev = start..stop;
    }
    s.acc.clear();
    s.acc.resize(s.runs.len(), Blob::empty(0));
    for i in 0..s.runs.len() {
        let root = find(&mut s.run_parent, i as u32) as usize;
        let (row, x0, x1, k) = s.runs[i];
        s.acc[root].class = k;
        s.acc[root].add_run(row, x0, x1);
    }
    out.extend(s.acc.iter().filter(|b| b.area > 0).copied());
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// Keeps blobs whose area is at least the minimum of their class [§5.3]; `min_area[k]` is the
/// minimum of class id k (missing entries use the last one).
pub fn filter_area(blobs: &mut Vec<Blob>, min_area: &[u32]) {
    blobs.retain(|b| {
        let m = min_area
            .get(b.class as usize)
            .or(min_area.last())
            .copied()
            .unwrap_or(0);
        b.area >= m
    });
}

/// Merges same-class blobs whose bounding boxes are at most `tolerance` px apart [§5.4];
/// moments add, so the merged centroid is the area-weighted mean.
pub fn merge(blobs: &mut Vec<Blob>, tolerance: u32) {
    let mut i = 0;
    while i < blobs.len() {
        let mut j = i + 1;
        let mut merged = false;
        while j < blobs.len() {
            if blobs[i].class == blobs[j].class && blobs[i].gap(&blobs[j]) <= tolerance {
                let b = blobs.swap_remove(j);
                blobs[i].absorb(&b);
                merged = true;
            } else {
                j += 1;
            }
        }
        if !merged {
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIG_3_6: [&str; 6] = [
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0",
        "0 0 1 1 1 0 0 0 0 0 0 0 0 0",
        "0 0 1 1 1 1 0 0 0 0 0 0 1 0",
        "0 1 1 1 1 0 0 0 0 1 1 0 1 0",
        "0 1 1 1 1 1 1 0 0 1 1 1 1 0",
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0",
    ];
    const FIG_3_7: [&str; 6] = [
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0",
        "0 0 1 1 1 0 0 0 0 0 0 0 0 0",
        "0 0 1 1 1 1 0 0 0 0 0 0 2 0",
        "0 3 1 1 1 0 0 0 0 4 4 0 2 0",
        "0 3 1 1 1 1 1 0 0 4 4 4 2 0",
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0",
    ];
    const FIG_3_8: [&str; 6] = [
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0",
        "0 0 1 1 1 0 0 0 0 0 0 0 0 0",
        "0 0 1 1 1 1 0 0 0 0 0 0 2 0",
        "0 1 1 1 1 0 0 0 0 2 2 0 2 0",
        "0 1 1 1 1 1 1 0 0 2 2 2 2 0",
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0",
    ];

    fn grid(rows: &[&str]) -> Vec<u32> {
        rows.iter()
            .flat_map(|r| r.split(' ').map(|v| v.parse::<u32>().unwrap()))
            .collect()
    }

    /// Spec §15.1: both output grids exactly, and the blob statistics.
    #[test]
    fn worked_example_figs_3_6_to_3_8() {
        let input: Vec<u8> = grid(&FIG_3_6).iter().map(|&v| v as u8).collect();
        let win = Window::full(14, 6);
        let mut s = LabelScratch::default();
        pass_one(&input, 14, win, &mut s, false);
        assert_eq!(s.labels, grid(&FIG_3_7), "pass 1");
        let mut blobs = Vec::new();
        resolve(&input, 14, win, &mut s, &mut blobs);
        assert_eq!(s.labels, grid(&FIG_3_8), "pass 2");
        assert_eq!(blobs.len(), 2);
        let (a, b) = (blobs[0], blobs[1]);
        assert_eq!((a.area, a.sum_x, a.sum_y), (17, 54.0, 47.0));
        assert_eq!((a.min_y, a.max_y, a.min_x, a.max_x), (1, 4, 1, 6));
        assert!((a.cx() - 3.1765).abs() < 1e-4 && (a.cy() - 2.7647).abs() < 1e-4);
        assert_eq!((b.area, b.sum_x, b.sum_y), (8, 85.0, 27.0));
        assert_eq!((b.min_y, b.max_y, b.min_x, b.max_x), (2, 4, 9, 12));
        assert!((b.cx() - 10.625).abs() < 1e-9 && (b.cy() - 3.375).abs() < 1e-9);
        // Area thresholds: with 8 both stay, with 9 blob 2 goes.
        let mut keep = blobs.clone();
        filter_area(&mut keep, &[0, 8]);
        assert_eq!(keep.len(), 2);
        filter_area(&mut keep, &[0, 9]);
        assert_eq!(keep.len(), 1);
        // The other two labellers find the same blobs.
        for alg in [Labeller::FourNeighbour, Labeller::Runs] {
            let mut other = Vec::new();
            label(alg, &input, 14, win, &mut s, &mut other);
            other.sort_by_key(|x| x.min_x);
            assert_eq!(other, blobs, "{alg:?}");
        }
    }

    /// Spec §15.2: odd and even fields of the 16 × 16 bitmap.
    #[test]
    fn odd_even_fields_15_2() {
        let mut img = vec![0u8; 16 * 16];
        for r in 6..10 {
            for c in 5..9 {
                img[r * 16 + c] = 1;
            }
        }
        let mut s = LabelScratch::default();
        // Field row k of the odd field is frame row 2k + 1 (1-based), of the even field 2k + 2.
        let centroid = |first: usize, s: &mut LabelScratch| {
            let field: Vec<u8> = (first..16)
                .step_by(2)
                .flat_map(|r| img[r * 16..(r + 1) * 16].iter().copied())
                .collect();
            let mut b = Vec::new();
            label(
                Labeller::TwoPass,
                &field,
                16,
                Window::full(16, 8),
                s,
                &mut b,
            );
            assert_eq!(b.len(), 1);
            (
                b[0].area,
                b[0].cx() + 1.0,
                2.0 * b[0].cy() + 1.0 + first as f64,
            )
        };
        assert_eq!(centroid(0, &mut s), (8, 7.5, 8.0), "odd field");
        assert_eq!(centroid(1, &mut s), (8, 7.5, 9.0), "even field");
    }

    #[test]
    fn labellers_agree_on_random_images_and_classes_stay_apart() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..50 {
            let (w, h) = (23u32, 17u32);
            let img: Vec<u8> = (0..w * h).map(|_| (rnd() % 4) as u8).collect();
            let win = Window {
                x: 2,
                y: 1,
                w: 19,
                h: 14,
            };
            let mut s = LabelScratch::default();
            let mut sets = Vec::new();
            for alg in [Labeller::TwoPass, Labeller::FourNeighbour, Labeller::Runs] {
                let mut b = Vec::new();
                label(alg, &img, w, win, &mut s, &mut b);
                let mut key: Vec<_> = b
                    .iter()
                    .map(|b| {
                        (
                            b.class,
                            b.area,
                            b.min_x,
                            b.min_y,
                            b.sum_x as u64,
                            b.sum_y as u64,
                        )
                    })
                    .collect();
                key.sort();
                sets.push(key);
            }
            assert_eq!(sets[0], sets[1]);
            assert_eq!(sets[0], sets[2]);
        }
    }

    #[test]
    fn merging_joins_close_fragments_only() {
        let mut blobs = vec![
            Blob::empty(1),
            Blob::empty(1),
            Blob::empty(1),
            Blob::empty(2),
        ];
        blobs[0].add_run(10, 10, 14);
        blobs[1].add_run(10, 17, 19); // gap of 2 columns
        blobs[2].add_run(40, 10, 14); // far away
        blobs[3].add_run(10, 16, 16); // other class, close
        merge(&mut blobs, 2);
        assert_eq!(blobs.len(), 3);
        let m = blobs.iter().find(|b| b.class == 1 && b.area == 8).unwrap();
        assert!((m.cx() - (12.0 * 5.0 + 18.0 * 3.0) / 8.0).abs() < 1e-9);
    }
}
