//! The `firasim` profile against the recordings of the real FIRASim in `shared/data/firasim`:
//! the fit reproduces the preset's numbers and every recorded experiment replays within the
//! targets. Skips with a message where `../shared` is absent (a user's machine).

use robosoc_lab::calibrate::{self, load_traces};
use robosoc_sim::RobotProfile;
use std::path::PathBuf;

fn traces() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/firasim");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("skipping: {} is absent (FIRASim recordings)", dir.display());
        None
    }
}

#[test]
fn the_firasim_preset_replays_every_recording_within_the_targets() {
    let Some(dir) = traces() else { return };
    let (_, report) = calibrate::calibrate(&dir, &RobotProfile::firasim(), false).unwrap();
    assert_eq!(report.experiments.len(), 20);
    for e in &report.experiments {
        assert!(e.within_targets, "{e:?}");
    }
    // The wall, the push and the 2 s runs end where FIRASim's do, within 3 cm.
    let end = |n: &str| {
        report
            .experiments
            .iter()
            .find(|e| e.name == n)
            .and_then(|e| e.position_error)
            .unwrap()
    };
    for n in [
        "a_step_60",
        "a_step_rev30",
        "f_wall_30",
        "e_kick_50",
        "c_arc_40_20",
    ] {
        assert!(end(n) < 0.03, "{n}: {} m", end(n));
    }
}

#[test]
fn fitting_the_recordings_gives_the_preset() {
    let Some(dir) = traces() else { return };
    let (fitted, report) = calibrate::calibrate(&dir, &RobotProfile::thesis(), true).unwrap();
    let preset = RobotProfile::firasim();
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 0.01 * b.abs().max(1e-3),
            "{what}: fitted {a}, preset {b}"
        );
    };
    let (f, p) = (fitted.robot.ramp.unwrap(), preset.robot.ramp.unwrap());
    close(f.paired, p.paired, "paired");
    close(f.single, p.single, "single");
    close(f.opposed, p.opposed, "opposed");
    close(f.brake, p.brake, "brake");
    close(
        fitted.robot.wheel_base,
        preset.robot.wheel_base,
        "wheel base",
    );
    close(fitted.robot.spin_track.unwrap(), 0.085, "spin track");
    assert_eq!(fitted.robot.command_delay_steps, 1);
    close(
        fitted.ball.rolling_deceleration,
        0.0756,
        "rolling deceleration",
    );
    close(fitted.ball.placed_retention, 0.7122, "placed retention");
    close(
        fitted.ball.wall_restitution,
        preset.ball.wall_restitution,
        "restitution",
    );
    assert!(!report.fitted.is_empty());
}

#[test]
fn the_thesis_plant_is_far_from_firasim() {
    // The reason for the profile: our old plant accelerates several times faster.
    let Some(dir) = traces() else { return };
    let (_, report) = calibrate::calibrate(&dir, &RobotProfile::thesis(), false).unwrap();
    let bad = report
        .experiments
        .iter()
        .filter(|e| !e.within_targets)
        .count();
    assert!(
        bad >= 10,
        "only {bad} experiments off with the thesis plant"
    );
}

#[test]
fn broken_traces_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let e = load_traces(dir.path()).unwrap_err();
    assert!(e.to_string().contains("no .csv traces"), "{e}");
    std::fs::write(dir.path().join("a.csv"), "t_ms,x\n0,1\n").unwrap();
    let e = load_traces(dir.path()).unwrap_err();
    assert!(e.to_string().contains("no column 'y'"), "{e}");
    let mut text = String::from(
        "t_ms,frame,x,y,theta,vx,vy,vtheta,ball_x,ball_y,ball_z,ball_vx,ball_vy,wheel_left,wheel_right\n",
    );
    for i in 0..12 {
        text.push_str(&format!(
            "{},0,0,0,0,0,0,0,0,0,0,0,0,0,{}\n",
            i * 16,
            if i == 5 { "x" } else { "0" }
        ));
    }
    std::fs::write(dir.path().join("a.csv"), text).unwrap();
    let e = load_traces(dir.path()).unwrap_err();
    assert!(e.to_string().contains("a:7: 'x' is not a number"), "{e}");
}
