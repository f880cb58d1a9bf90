//! The synthetic camera draws objects where the ground truth says.

use robosoc_geom::{FieldPreset, Pose, RobotId, Side, Vec2, WorldState};
use robosoc_sim::{Camera, CameraConfig, PhysicsParams, Simulator};

fn world(ball: Vec2, robot: Pose) -> WorldState {
    let ids = [RobotId::new(Side::Home, 1), RobotId::new(Side::Away, 2)];
    let mut sim = Simulator::new(
        FieldPreset::Vsss3v3.geometry(),
        PhysicsParams::default(),
        &ids,
    );
    sim.place_ball(ball, Vec2::ZERO);
    sim.place_robot(ids[0], robot);
    sim.place_robot(ids[1], Pose::new(-0.4, -0.3, 2.0));
    sim.state()
}

fn camera(cfg: CameraConfig) -> Camera {
    Camera::new(
        cfg,
        &FieldPreset::Vsss3v3.geometry(),
        0.075,
        0.0427 / 2.0,
        5,
    )
    .unwrap()
}

/// Centroid of the pixels close to a colour, inside a window around `near`.
fn centroid(
    img: &image::RgbImage,
    colour: [u8; 3],
    near: [f64; 2],
    radius: f64,
    tol: i32,
) -> (f64, f64, usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (x, y, p) in img.enumerate_pixels() {
        if (x as f64 - near[0]).hypot(y as f64 - near[1]) > radius {
            continue;
        }
        // Compare chromaticity-ish: each channel within tol after scaling by brightness.
        let s: i32 = p.0.iter().map(|&v| v as i32).sum();
        let cs: i32 = colour.iter().map(|&v| v as i32).sum();
        if s * 2 < cs {
            continue;
        }
        let ok = (0..3).all(|k| ((p.0[k] as i32 * cs) / s.max(1) - colour[k] as i32).abs() < tol);
        if ok {
            sx += x as f64;
            sy += y as f64;
            n += 1;
        }
    }
    (sx / n as f64, sy / n as f64, n)
}

#[test]
fn ball_centroid_matches_projected_truth() {
    let mut cam = camera(CameraConfig::ideal());
    for &(x, y) in &[(0.0, 0.0), (0.31, -0.17), (-0.52, 0.44), (0.6, 0.5)] {
        let w = world(Vec2::new(x, y), Pose::new(0.0, -0.5, 0.3));
        let f = cam.render(&w, None);
        let truth = f.truth.ball_pixel;
        let (cx, cy, n) = centroid(&f.image, [255, 125, 15], truth, 15.0, 40);
        assert!(n > 50, "ball pixels found: {n}");
        let err = (cx - truth[0]).hypot(cy - truth[1]);
        assert!(err < 0.5, "ball at ({x}, {y}): centroid off by {err:.3} px");
    }
}

#[test]
fn jacket_patches_are_where_the_pose_says() {
    let mut cam = camera(CameraConfig::ideal());
    for &theta in &[0.0, 0.8, 2.5, -1.9] {
        let w = world(Vec2::new(0.5, 0.5), Pose::new(0.2, 0.1, theta));
        let f = cam.render(&w, None);
        let rt = f
            .truth
            .robots
            .iter()
            .find(|r| r.id == RobotId::new(Side::Home, 1))
            .unwrap();
        let (tx, ty, tn) = centroid(&f.image, [30, 80, 235], rt.team_patch_pixel, 12.0, 30);
        let (ix, iy, inn) = centroid(&f.image, [230, 40, 200], rt.id_patch_pixel, 12.0, 30);
        assert!(tn > 60 && inn > 60, "patch pixels {tn} {inn}");
        let et = (tx - rt.team_patch_pixel[0]).hypot(ty - rt.team_patch_pixel[1]);
        let ei = (ix - rt.id_patch_pixel[0]).hypot(iy - rt.id_patch_pixel[1]);
        assert!(
            et < 0.5 && ei < 0.5,
            "θ={theta}: patch errors {et:.2} {ei:.2} px"
        );
        // The joining line gives the heading back (image y points down).
        let heading = (-(iy - ty)).atan2(ix - tx);
        let d = robosoc_geom::angle_diff(heading, theta);
        assert!(d.abs() < 0.03, "heading error {d}");
    }
}

#[test]
fn imperfections_are_on_by_default_and_deterministic() {
    let w = world(Vec2::new(0.1, 0.1), Pose::new(0.2, 0.1, 0.0));
    let mut a = camera(CameraConfig::default());
    let mut b = camera(CameraConfig::default());
    let fa = a.render(&w, None);
    let fb = b.render(&w, None);
    assert_eq!(fa.image, fb.image, "same seed, same frame");
    let mut ideal = camera(CameraConfig::ideal());
    let fi = ideal.render(&w, None);
    let diff = fa
        .image
        .as_raw()
        .iter()
        .zip(fi.image.as_raw())
        .filter(|(x, y)| x != y)
        .count();
    assert!(
        diff > fa.image.as_raw().len() / 2,
        "noise touches most pixels ({diff})"
    );
    // Flicker: the next frame has a different overall brightness.
    let mut w2 = w.clone();
    w2.frame += 1;
    let f2 = a.render(&w2, None);
    let mean = |img: &image::RgbImage| {
        img.as_raw().iter().map(|&v| v as f64).sum::<f64>() / img.as_raw().len() as f64
    };
    assert!((mean(&fa.image) - mean(&f2.image)).abs() > 0.01);
}

#[test]
fn interlacing_scatters_moving_objects_between_fields() {
    let cfg = CameraConfig {
        interlaced: true,
        ..CameraConfig::ideal()
    };
    let mut cam = camera(cfg);
    let before = world(Vec2::new(0.0, 0.0), Pose::new(0.2, 0.1, 0.0));
    let mut now = before.clone();
    now.frame += 1;
    now.ball.pos = Vec2::new(0.05, 0.0); // 5 cm in one frame: 3 m/s
    let f = cam.render(&now, Some(&before));
    let old_px = cam.project(Vec2::new(0.0, 0.0), 0.0427 / 2.0);
    let new_px = f.truth.ball_pixel;
    let row_has_ball = |row: u32, x: f64| {
        let p = f.image.get_pixel(x.round() as u32, row);
        p.0[0] > 150 && p.0[2] < 80
    };
    let r = new_px[1].round() as u32;
    let (even, odd) = if r.is_multiple_of(2) {
        (r, r + 1)
    } else {
        (r - 1, r)
    };
    // Even rows (odd lines) still show the ball where it was; odd rows where it is now.
    assert!(row_has_ball(even, old_px[0]) && !row_has_ball(even, new_px[0]));
    assert!(row_has_ball(odd, new_px[0]) && !row_has_ball(odd, old_px[0]));
}

#[test]
fn barrel_distortion_moves_pixels_towards_the_centre_and_truth_follows() {
    let cfg = CameraConfig {
        barrel_k1: -0.1,
        ..CameraConfig::ideal()
    };
    let mut cam = camera(cfg);
    let w = world(Vec2::new(0.6, 0.45), Pose::new(0.0, -0.5, 0.0));
    let f = cam.render(&w, None);
    let t = f.truth.ball_pixel;
    let undistorted = cam
        .model()
        .project_undistorted(Vec2::new(0.6, 0.45), 0.0427 / 2.0);
    assert!(t[0] < undistorted[0] - 3.0, "distortion pulls inwards");
    let (cx, cy, n) = centroid(&f.image, [255, 125, 15], t, 15.0, 40);
    assert!(n > 30);
    let e = (cx - t[0]).hypot(cy - t[1]);
    assert!(
        e < 1.0,
        "distorted ball centroid off by {e} px ({cx},{cy}) vs {t:?}"
    );
}

#[test]
fn motion_blur_smears_along_the_path() {
    let cfg = CameraConfig {
        motion_blur_samples: 8,
        exposure: 1.0,
        ..CameraConfig::ideal()
    };
    let mut cam = camera(cfg);
    let before = world(Vec2::new(0.0, 0.0), Pose::new(0.2, 0.1, 0.0));
    let mut now = before.clone();
    now.frame += 1;
    now.ball.pos = Vec2::new(0.06, 0.0);
    let blurred = cam.render(&now, Some(&before));
    let sharp = camera(CameraConfig::ideal()).render(&now, None);
    let count = |img: &image::RgbImage| {
        img.pixels()
            .filter(|p| p.0[0] as i32 - p.0[2] as i32 > 40)
            .count()
    };
    let (b, s) = (count(&blurred.image), count(&sharp.image));
    assert!(b > s + 100, "blurred {b} px, sharp {s} px");
}

#[test]
fn bad_configuration_is_rejected() {
    let field = FieldPreset::Vsss3v3.geometry();
    let bad = CameraConfig {
        width: 4,
        ..CameraConfig::default()
    };
    assert!(Camera::new(bad, &field, 0.075, 0.02, 0)
        .err()
        .unwrap()
        .to_string()
        .contains("resolution"));
    let bad = CameraConfig {
        barrel_k1: 3.0,
        ..CameraConfig::default()
    };
    assert!(Camera::new(bad, &field, 0.075, 0.02, 0).is_err());
}
