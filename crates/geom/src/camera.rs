use serde::{Deserialize, Serialize};

use crate::Vec2;

/// An overhead pinhole camera looking straight down at the field centre, with optional radial
/// distortion: the projection shared by the synthetic camera and the vision stage.
///
/// Pixel coordinates have pixel centres at integers, x to the right and y down; world +y is up in
/// the image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PinholeCamera {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Focal length (px).
    pub focal_px: f64,
    /// Principal point x (px).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
    /// Height of the lens above the floor (m).
    pub height_m: f64,
    /// Radial distortion k1 on the half-diagonal-normalised radius (negative = barrel).
    pub k1: f64,
    /// Field x (m) under the optical axis: 0 for the one camera over the centre, ±L/4 for the
    /// two cameras of the distributed set-up [§3.8].
    #[serde(default)]
    pub x0: f64,
}

impl PinholeCamera {
    fn half_diag(&self) -> f64 {
        self.cx.hypot(self.cy)
    }

    /// Projects a world point at height `z` (m) to pixels, including distortion.
    pub fn project(&self, p: Vec2, z: f64) -> [f64; 2] {
        self.distort(self.project_undistorted(p, z))
    }

    /// Projects without lens distortion.
    pub fn project_undistorted(&self, p: Vec2, z: f64) -> [f64; 2] {
        let s = self.focal_px / (self.height_m - z);
        [self.cx + s * (p.x - self.x0), self.cy - s * p.y]
    }

    /// Applies the radial distortion to an ideal pixel position.
    pub fn distort(&self, u: [f64; 2]) -> [f64; 2] {
        if self.k1 == 0.0 {
            return u;
        }
        let (dx, dy) = (u[0] - self.cx, u[1] - self.cy);
        let f = 1.0 + self.k1 * (dx * dx + dy * dy) / self.half_diag().powi(2);
        [self.cx + dx * f, self.cy + dy * f]
    }

    /// Removes the radial distortion from a measured pixel position (Newton iteration).
    pub fn undistort(&self, d: [f64; 2]) -> [f64; 2] {
        if self.k1 == 0.0 {
            return d;
        }
        let hd = self.half_diag();
        let (dx, dy) = ((d[0] - self.cx) / hd, (d[1] - self.cy) / hd);
        let rd = dx.hypot(dy);
        if rd == 0.0 {
            return d;
        }
        let mut r = rd;
        for _ in 0..20 {
            let f = r * (1.0 + self.k1 * r * r) - rd;
            r -= f / (1.0 + 3.0 * self.k1 * r * r);
        }
        let s = r / rd;
        [self.cx + dx * s * hd, self.cy + dy * s * hd]
    }

    /// Back-projects a pixel onto the horizontal plane at height `z` (m).
    pub fn pixel_to_plane(&self, px: [f64; 2], z: f64) -> Vec2 {
        let u = self.undistort(px);
        let s = (self.height_m - z) / self.focal_px;
        Vec2::new((u[0] - self.cx) * s + self.x0, -(u[1] - self.cy) * s)
    }

    /// Metres per pixel on the floor at the image centre.
    pub fn floor_scale(&self) -> f64 {
        self.height_m / self.focal_px
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_distortion() {
        let cam = PinholeCamera {
            width: 640,
            height: 480,
            focal_px: 700.0,
            cx: 319.5,
            cy: 239.5,
            height_m: 2.0,
            k1: -0.08,
            x0: 0.0,
        };
        for &(x, y, z) in &[(0.0, 0.0, 0.0), (0.7, -0.6, 0.075), (-0.8, 0.5, 0.02)] {
            let p = Vec2::new(x, y);
            let px = cam.project(p, z);
            let back = cam.pixel_to_plane(px, z);
            assert!(back.distance(p) < 1e-9, "{p:?} → {px:?} → {back:?}");
        }
        // Barrel distortion pulls off-centre points towards the centre.
        let u = cam.project_undistorted(Vec2::new(0.7, 0.0), 0.0);
        let d = cam.project(Vec2::new(0.7, 0.0), 0.0);
        assert!(d[0] < u[0]);
    }
}
