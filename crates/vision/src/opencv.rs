//! OpenCV's camera calibration files: the camera matrix and distortion coefficients as
//! `cv::FileStorage` writes them (YAML, `!!opencv-matrix`, the key names of OpenCV's
//! calibration sample: `camera_matrix`, `distortion_coefficients`) or as JSON
//! (`{"camera_matrix": [[…], […], […]], "dist_coeffs": […]}`, what `json.dump` of NumPy's
//! `tolist()` gives), so a lens calibrated in OpenCV is used here and ours there.

use crate::calibrate::Lens;
use crate::Error;
use std::path::Path;

fn bad(p: &Path, why: impl Into<String>) -> Error {
    Error::file("OpenCV calibration", p, why.into())
}

/// The numbers of the `data: [ … ]` list that follows `key:` in FileStorage YAML.
fn yaml_matrix(text: &str, key: &str) -> Option<Vec<f64>> {
    let at = text.find(&format!("{key}:"))?;
    let rest = &text[at..];
    let data = rest.find("data:")?;
    let open = rest[data..].find('[')? + data;
    let close = rest[open..].find(']')? + open;
    rest[open + 1..close]
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok())
        .collect()
}

/// Reads a lens from an OpenCV calibration file (`.json`, or FileStorage `.yml` / `.yaml`).
pub fn read(p: &Path) -> Result<Lens, Error> {
    let text = std::fs::read_to_string(p)
        .map_err(|e| Error::unreadable("cannot read the OpenCV calibration", p, e))?;
    let (k, d): (Vec<f64>, Vec<f64>) = if p.extension().and_then(|e| e.to_str()) == Some("json") {
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(p, e.to_string()))?;
        let nums = |key: &[&str]| -> Option<Vec<f64>> {
            let x = key.iter().find_map(|k| v.get(*k))?;
            let flat: Vec<&serde_json::Value> = match x.as_array()?.first()?.as_array() {
                Some(_) => x
                    .as_array()?
                    .iter()
                    .flat_map(|r| r.as_array())
                    .flatten()
                    .collect(),
                None => x.as_array()?.iter().collect(),
            };
            flat.iter().map(|n| n.as_f64()).collect()
        };
        (
            nums(&["camera_matrix", "K", "mtx"])
                .ok_or_else(|| bad(p, "no camera_matrix (3 × 3 numbers)"))?,
            nums(&["dist_coeffs", "distortion_coefficients", "D", "dist"])
                .ok_or_else(|| bad(p, "no dist_coeffs (4 or 5 numbers)"))?,
        )
    } else {
        (
            yaml_matrix(&text, "camera_matrix")
                .ok_or_else(|| bad(p, "no camera_matrix !!opencv-matrix with its data"))?,
            yaml_matrix(&text, "distortion_coefficients").ok_or_else(|| {
                bad(
                    p,
                    "no distortion_coefficients !!opencv-matrix with its data",
                )
            })?,
        )
    };
    if k.len() != 9 {
        return Err(bad(
            p,
            format!("the camera matrix has {} numbers, not 9", k.len()),
        ));
    }
    let m = [[k[0], k[1], k[2]], [k[3], k[4], k[5]], [k[6], k[7], k[8]]];
    Lens::from_opencv(m, &d).map_err(|e| bad(p, e.to_string()))
}

/// Writes a lens as FileStorage YAML (`.yml` / `.yaml`) or JSON (`.json`), with the image
/// size it was fitted on.
pub fn write(p: &Path, lens: &Lens, width: u32, height: u32) -> Result<(), Error> {
    let (k, d) = lens.opencv();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let flat: Vec<f64> = k.iter().flatten().copied().collect();
    let text = if p.extension().and_then(|e| e.to_str()) == Some("json") {
        serde_json::json!({
            "image_width": width,
            "image_height": height,
            "camera_matrix": k,
            "dist_coeffs": d,
        })
        .to_string()
            + "\n"
    } else {
        format!(
            "%YAML:1.0\n---\nimage_width: {width}\nimage_height: {height}\n\
             camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]\n\
             distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ {} ]\n",
            list(&flat),
            list(&d)
        )
    };
    std::fs::write(p, text).map_err(|e| Error::unreadable("cannot write", p, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_and_json_round_trip_and_bad_files_are_named() {
        let d = std::env::temp_dir().join(format!("robosoc-opencv-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let lens = Lens {
            k1: -0.21,
            k2: 0.05,
            k3: -0.004,
            p1: 0.001,
            p2: -0.0007,
            cx: 512.3,
            cy: 370.1,
            ..Lens::ideal(1047, 730)
        };
        for name in ["c.yml", "c.json"] {
            let p = d.join(name);
            write(&p, &lens, 1047, 730).unwrap();
            assert_eq!(read(&p).unwrap(), lens, "{name}");
        }
        // As OpenCV's own sample writes it (numbers with trailing dots, lines wrapped).
        let p = d.join("cv.yaml");
        std::fs::write(
            &p,
            "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   \
             data: [ 6.5746697944293521e+02, 0., 3.1950000000000000e+02, 0.,\n       \
             6.5746697944293521e+02, 2.3950000000000000e+02, 0., 0., 1. ]\n\
             distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   \
             data: [ -4.1802327176423804e-01, 5.0715244063187526e-01, 0., 0.,\n       \
             -5.7843597214487474e-01 ]\n",
        )
        .unwrap();
        let l = read(&p).unwrap();
        assert!(
            (l.fx - 657.466979).abs() < 1e-6 && (l.k3 + 0.578436).abs() < 1e-6,
            "{l:?}"
        );
        let p = d.join("bad.json");
        std::fs::write(
            &p,
            r#"{"camera_matrix": [[1, 0, 2], [0, 1, 3]], "dist_coeffs": [0, 0, 0, 0]}"#,
        )
        .unwrap();
        let err = read(&p).unwrap_err().to_string();
        assert!(
            err.contains("6 numbers, not 9") && err.contains("bad.json"),
            "{err}"
        );
    }
}
