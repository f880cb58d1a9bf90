//! `robosoc stereo design`: the catadioptric stereo head designer (§3.9).

use clap::Subcommand;
use std::path::PathBuf;

use crate::failure::{runtime, usage, Failure};

#[derive(Subcommand)]
pub(crate) enum StereoCommand {
    /// Design a one-camera, four-planar-mirror stereo head [eqs 3.14–3.27].
    #[command(
        after_help = "Example:\n  robosoc stereo design --sensor 6.4 --fov 1000 --distance 2000 --phi 60 --eta 40 --figures out/"
    )]
    Design {
        /// Sensor size along the baseline (mm).
        #[arg(long, default_value_t = 6.4)]
        sensor: f64,
        /// Lens focal length (mm); default: the one giving --fov [eq 3.17].
        #[arg(long)]
        focal: Option<f64>,
        /// Field of view wanted at the working distance (mm).
        #[arg(long, default_value_t = 1000.0)]
        fov: f64,
        /// Working distance (mm).
        #[arg(long, default_value_t = 2000.0)]
        distance: f64,
        /// Pixel width (mm).
        #[arg(long, default_value_t = 0.01)]
        pixel: f64,
        /// Pinhole to inner-mirror vertex (mm).
        #[arg(long, default_value_t = 40.0)]
        eta: f64,
        /// Inner mirror angle (degrees).
        #[arg(long, default_value_t = 60.0)]
        phi: f64,
        /// Outer mirror angle (degrees); default: solved for the largest common field of view.
        #[arg(long)]
        alpha: Option<f64>,
        /// Lens width (mm), for the self-occlusion check.
        #[arg(long, default_value_t = 30.0)]
        lens_width: f64,
        /// Pinhole to lens front (mm).
        #[arg(long, default_value_t = 5.0)]
        lens_front: f64,
        /// Write the data of Figs 3.40 and 3.41 (CSV and SVG) into this directory.
        #[arg(long)]
        figures: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

pub(crate) fn cmd_stereo(c: StereoCommand) -> Result<(), Failure> {
    use robosoc_vision::stereo::{csv_to_svg, design, fig_3_40_csv, fig_3_41_csv, StereoInputs};
    let StereoCommand::Design {
        sensor,
        focal,
        fov,
        distance,
        pixel,
        eta,
        phi,
        alpha,
        lens_width,
        lens_front,
        figures,
        json,
    } = c;
    if !(fov.is_finite() && fov > 0.0) {
        return Err(usage("--fov must be a positive number of millimetres"));
    }
    let focal = focal.unwrap_or(sensor * distance / (2.0 * fov));
    let inputs = StereoInputs {
        sensor_mm: sensor,
        focal_mm: focal,
        distance_mm: distance,
        pixel_mm: pixel,
        eta_mm: eta,
        phi_deg: phi,
        alpha_deg: alpha,
        lens_width_mm: lens_width,
        lens_front_mm: lens_front,
    };
    let d = design(inputs).map_err(usage)?;
    if let Some(dir) = &figures {
        std::fs::create_dir_all(dir)
            .map_err(|e| runtime(format!("cannot create {}: {e}", dir.display())))?;
        let f40 = fig_3_40_csv(sensor, distance);
        let f41 = fig_3_41_csv(inputs);
        for (name, data, title) in [
            (
                "fig_3_40",
                &f40,
                "Fig 3.40: field of view (mm) at the working distance against focal length (mm)",
            ),
            (
                "fig_3_41",
                &f41,
                "Fig 3.41: mirror lengths and baseline (mm) against inner mirror angle (deg)",
            ),
        ] {
            for (ext, text) in [("csv", data.clone()), ("svg", csv_to_svg(data, title))] {
                let p = dir.join(format!("{name}.{ext}"));
                std::fs::write(&p, text)
                    .map_err(|e| runtime(format!("cannot write {}: {e}", p.display())))?;
            }
        }
    }
    if json {
        println!(
            "{}",
            serde_json::to_string(&d).map_err(|e| runtime(e.to_string()))?
        );
        return Ok(());
    }
    println!("catadioptric stereo design (thesis §3.9; lengths in mm, angles in degrees)");
    println!("  sensor {sensor} mm, focal {focal:.3} mm (θ = {:.3}°), D = {distance} mm, pixel {pixel} mm", d.theta_deg);
    println!(
        "  field of view at D (eq 3.15)        {:.1}",
        d.fov_estimate_mm
    );
    println!(
        "  common field of the two views at D  {:.1}",
        d.common_fov_mm
    );
    println!(
        "  inner mirror φ = {phi}°, η = {eta}: length (eq 3.22) {:.3}",
        d.inner_mirror_mm
    );
    println!(
        "  outer mirror α = {:.3}°: length (eq 3.23) {:.3}",
        d.inputs.alpha_deg.unwrap_or(f64::NAN),
        d.outer_mirror_mm
    );
    println!(
        "  baseline (eq 3.24, corrected)        {:.3}   (as printed: {:.3})",
        d.baseline_mm, d.baseline_printed_mm
    );
    println!(
        "  depth resolution at D (eq 3.21)      {:.1}",
        d.depth_resolution_mm
    );
    match d.eta_min_mm {
        Some(m) => println!(
            "  self-occlusion (eqs 3.25-3.27): γ = {:.1}°, needs η > {m:.2}: {}",
            d.gamma_deg,
            if d.self_occlusion_ok {
                "ok"
            } else {
                "VIOLATED"
            }
        ),
        None => println!("  self-occlusion: does not apply (φ ≤ 45°)"),
    }
    if let Some(dir) = figures {
        println!("  figure data written to {}", dir.display());
    }
    Ok(())
}
