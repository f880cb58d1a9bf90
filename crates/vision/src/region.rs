//! Region of interest: where objects may be. A real camera sees more than the field — people,
//! cables, a lime-green floor outside the walls — and the colour classes find blobs there too.
//! A region drops every blob whose centre lies outside it before blobs become objects, so a
//! patch outside the field is neither a robot nor a neighbour's id patch.

use image::GrayImage;
use robosoc_geom::{FieldGeometry, Vec2};

/// Where objects may be.
#[derive(Debug, Clone)]
pub enum Region {
    /// The field and its goals as the calibration maps them, grown by `margin` (m) on every
    /// side (the walls' thickness plus a robot leaning on them fits in 3 cm).
    Field {
        /// The field.
        geometry: FieldGeometry,
        /// Growth on every side (m).
        margin: f64,
    },
    /// A mask image the size of the camera's: pixels brighter than 127 are inside.
    Mask(GrayImage),
    /// Inside a region and inside a mask.
    Both(Box<Region>, GrayImage),
}

impl Region {
    /// The field region with a margin (m).
    pub fn field(geometry: FieldGeometry, margin: f64) -> Self {
        Region::Field { geometry, margin }
    }

    /// True when a blob centred at pixel `px`, at `floor` on the field, may be an object.
    pub fn contains(&self, px: [f64; 2], floor: Vec2) -> bool {
        match self {
            Region::Field {
                geometry: g,
                margin,
            } => {
                let (hl, hw) = (g.half_length() + margin, g.width / 2.0 + margin);
                let in_field = floor.x.abs() <= hl && floor.y.abs() <= hw;
                let in_goal = floor.x.abs() <= g.half_length() + g.goal_depth + margin
                    && floor.y.abs() <= g.goal_width / 2.0 + margin;
                in_field || in_goal
            }
            Region::Mask(m) => in_mask(m, px),
            Region::Both(r, m) => r.contains(px, floor) && in_mask(m, px),
        }
    }
}

fn in_mask(m: &GrayImage, px: [f64; 2]) -> bool {
    let (x, y) = (px[0].round(), px[1].round());
    x >= 0.0
        && y >= 0.0
        && (x as u32) < m.width()
        && (y as u32) < m.height()
        && m.get_pixel(x as u32, y as u32).0[0] > 127
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;
    use robosoc_geom::FieldPreset;

    #[test]
    fn the_field_region_holds_the_field_and_goals_and_nothing_beyond_the_margin() {
        let g = FieldPreset::Vsss3v3.geometry();
        let r = Region::field(g, 0.03);
        let px = [0.0, 0.0];
        assert!(r.contains(px, Vec2::new(0.0, 0.0)));
        assert!(r.contains(px, Vec2::new(0.77, 0.67)));
        assert!(!r.contains(px, Vec2::new(0.79, 0.0 + 0.3)));
        assert!(!r.contains(px, Vec2::new(0.0, 0.69)));
        // Inside a goal (10 cm deep, 40 cm wide).
        assert!(r.contains(px, Vec2::new(0.84, 0.1)));
        assert!(!r.contains(px, Vec2::new(0.84, 0.25)));
        assert!(!r.contains(px, Vec2::new(0.89, 0.0)));
    }

    #[test]
    fn a_mask_keeps_its_white_pixels() {
        let mut m = GrayImage::new(4, 3);
        m.put_pixel(2, 1, Luma([255]));
        let r = Region::Mask(m);
        assert!(r.contains([2.2, 0.8], Vec2::ZERO));
        assert!(!r.contains([1.0, 1.0], Vec2::ZERO));
        assert!(!r.contains([-3.0, 1.0], Vec2::ZERO));
        assert!(!r.contains([9.0, 1.0], Vec2::ZERO));
    }
}
