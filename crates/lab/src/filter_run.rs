//! `robosoc filter run`: one of the tracking filters over numbers read from standard input, for
//! comparisons with other implementations (`bench/filterpy_compare.py` runs filterpy's
//! `GHFilter` / `GHKFilter` on the same sequences).

use robosoc_geom::Vec2;
use robosoc_track::{AngleFilter, FilterParams, GhFilter, GhkFilter};
use serde::Serialize;

/// Which filter to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilterKind {
    /// g-h (alpha-beta), constant velocity [eqs 5.4–5.9].
    Gh,
    /// g-h-k, constant acceleration [eqs 5.18–5.21].
    Ghk,
    /// g-h on an angle, wrapped to ±180° [§5.4].
    Angle,
}

impl FilterKind {
    /// The names the command line uses, in order.
    pub const NAMES: [&'static str; 3] = ["gh", "ghk", "angle"];

    /// The value called `name` (one of [`FilterKind::NAMES`]).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "gh" => Some(FilterKind::Gh),
            "ghk" => Some(FilterKind::Ghk),
            "angle" => Some(FilterKind::Angle),
            _ => None,
        }
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Filter.
    pub kind: FilterKind,
    /// Gains.
    pub params: FilterParams,
    /// Sample time (s).
    pub dt: f64,
    /// Values per measurement: 1 (scalar) or 2 (a 2-D vector).
    pub dim: usize,
    /// Explicit initial state (x0, v0, a0; per component for 2-D); `None` starts on the first
    /// measurement.
    pub initial: Option<[Vec<f64>; 3]>,
    /// Angles in degrees on input and output (angle filter only).
    pub degrees: bool,
    /// Keep only the state after the last measurement.
    pub last_only: bool,
}

/// The filter's outputs after each measurement.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RunOutput {
    /// Filtered value per step (each a `dim`-vector).
    pub x: Vec<Vec<f64>>,
    /// Filtered velocity.
    pub v: Vec<Vec<f64>>,
    /// Filtered acceleration (zero for g-h).
    pub a: Vec<Vec<f64>>,
    /// Prior the residual was formed against.
    pub prior: Vec<Vec<f64>>,
    /// One-step-ahead prediction.
    pub prediction: Vec<Vec<f64>>,
}

/// Parses whitespace- or comma-separated numbers; the error names the bad token.
pub fn parse_numbers(text: &str) -> crate::Result<Vec<f64>> {
    text.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .enumerate()
        .map(|(i, t)| {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!("input value {} ('{t}') is not a finite number", i + 1).into()
                })
        })
        .collect()
}

enum Any {
    Gh1(GhFilter<f64>),
    Gh2(GhFilter<Vec2>),
    Ghk1(GhkFilter<f64>),
    Ghk2(GhkFilter<Vec2>),
    Angle(AngleFilter),
}

/// Runs the filter over `values` (`dim` numbers per measurement).
pub fn run(spec: &RunSpec, values: &[f64]) -> crate::Result<RunOutput> {
    if spec.dim != 1 && spec.dim != 2 {
        return Err(format!("--dim must be 1 or 2, got {}", spec.dim).into());
    }
    if spec.kind == FilterKind::Angle && spec.dim != 1 {
        return Err("the angle filter is scalar (--dim 1)".into());
    }
    if !values.len().is_multiple_of(spec.dim) {
        return Err(format!(
            "{} values do not make whole {}-D measurements",
            values.len(),
            spec.dim
        )
        .into());
    }
    if !(spec.dt.is_finite() && spec.dt > 0.0) {
        return Err(format!("--dt must be positive, got {}", spec.dt).into());
    }
    let p = spec.params;
    if !(p.g.is_finite() && p.h.is_finite() && p.k.is_finite()) {
        return Err("gains must be finite numbers".into());
    }
    let scale = if spec.degrees && spec.kind == FilterKind::Angle {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    };
    let init = |k: usize| -> crate::Result<Option<(f64, Vec2)>> {
        match &spec.initial {
            None => Ok(None),
            Some(s) => {
                let v = &s[k];
                match (spec.dim, v.len()) {
                    (1, 1) => Ok(Some((v[0] * scale, Vec2::ZERO))),
                    (2, 2) => Ok(Some((0.0, Vec2::new(v[0], v[1])))),
                    (d, n) => Err(format!(
                        "initial state needs {d} value(s) per quantity, got {n}"
                    )
                    .into()),
                }
            }
        }
    };
    let (x0, v0, a0) = (init(0)?, init(1)?, init(2)?);
    let mut f = match (spec.kind, spec.dim, x0, v0, a0) {
        (FilterKind::Gh, 1, Some(x), Some(v), _) => {
            Any::Gh1(GhFilter::with_state(x.0, v.0, p.g, p.h, spec.dt))
        }
        (FilterKind::Gh, 1, ..) => Any::Gh1(GhFilter::new(p.g, p.h, spec.dt)),
        (FilterKind::Gh, _, Some(x), Some(v), _) => {
            Any::Gh2(GhFilter::with_state(x.1, v.1, p.g, p.h, spec.dt))
        }
        (FilterKind::Gh, ..) => Any::Gh2(GhFilter::new(p.g, p.h, spec.dt)),
        (FilterKind::Ghk, 1, Some(x), Some(v), Some(a)) => {
            Any::Ghk1(GhkFilter::with_state(x.0, v.0, a.0, p, spec.dt))
        }
        (FilterKind::Ghk, 1, ..) => Any::Ghk1(GhkFilter::new(p, spec.dt)),
        (FilterKind::Ghk, _, Some(x), Some(v), Some(a)) => {
            Any::Ghk2(GhkFilter::with_state(x.1, v.1, a.1, p, spec.dt))
        }
        (FilterKind::Ghk, ..) => Any::Ghk2(GhkFilter::new(p, spec.dt)),
        (FilterKind::Angle, _, Some(x), Some(v), _) => {
            Any::Angle(AngleFilter::with_state(x.0, v.0, p.g, p.h, spec.dt))
        }
        (FilterKind::Angle, ..) => Any::Angle(AngleFilter::new(p.g, p.h, spec.dt)),
    };
    let mut out = RunOutput::default();
    let s1 = |x: f64| vec![x];
    let s2 = |v: Vec2| vec![v.x, v.y];
    let n = values.len() / spec.dim;
    for (i, m) in values.chunks_exact(spec.dim).enumerate() {
        if spec.last_only && i + 1 < n {
            match &mut f {
                Any::Gh1(f) => {
                    f.update(m[0]);
                }
                Any::Gh2(f) => {
                    f.update(Vec2::new(m[0], m[1]));
                }
                Any::Ghk1(f) => {
                    f.update(m[0]);
                }
                Any::Ghk2(f) => {
                    f.update(Vec2::new(m[0], m[1]));
                }
                Any::Angle(f) => {
                    f.update(m[0] * scale);
                }
            }
            continue;
        }
        match &mut f {
            Any::Gh1(f) => {
                f.update(m[0]);
                out.x.push(s1(f.value()));
                out.v.push(s1(f.velocity()));
                out.a.push(s1(0.0));
                out.prior.push(s1(f.prior()));
                out.prediction.push(s1(f.prediction()));
            }
            Any::Gh2(f) => {
                f.update(Vec2::new(m[0], m[1]));
                out.x.push(s2(f.value()));
                out.v.push(s2(f.velocity()));
                out.a.push(vec![0.0, 0.0]);
                out.prior.push(s2(f.prior()));
                out.prediction.push(s2(f.prediction()));
            }
            Any::Ghk1(f) => {
                f.update(m[0]);
                out.x.push(s1(f.value()));
                out.v.push(s1(f.velocity()));
                out.a.push(s1(f.acceleration()));
                out.prior.push(s1(f.prior()));
                out.prediction.push(s1(f.prediction()));
            }
            Any::Ghk2(f) => {
                f.update(Vec2::new(m[0], m[1]));
                out.x.push(s2(f.value()));
                out.v.push(s2(f.velocity()));
                out.a.push(s2(f.acceleration()));
                out.prior.push(s2(f.prior()));
                out.prediction.push(s2(f.prediction()));
            }
            Any::Angle(f) => {
                f.update(m[0] * scale);
                out.x.push(s1(f.value() / scale));
                out.v.push(s1(f.velocity() / scale));
                out.a.push(s1(0.0));
                out.prior.push(s1(f.prior() / scale));
                out.prediction.push(s1(f.prediction() / scale));
            }
        }
    }
    Ok(out)
}

/// The outputs as a text table, one line per measurement.
pub fn text(out: &RunOutput) -> String {
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.10}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut s = String::from("n\tx\tv\ta\tprediction\n");
    for i in 0..out.x.len() {
        s.push_str(&format!(
            "{}\t{}\t{}\t{}\t{}\n",
            i + 1,
            fmt(&out.x[i]),
            fmt(&out.v[i]),
            fmt(&out.a[i]),
            fmt(&out.prediction[i])
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_series_through_the_command_path() {
        let spec = RunSpec {
            kind: FilterKind::Gh,
            params: FilterParams::gh(0.6, 2.0 / 3.0),
            dt: 1.0,
            dim: 1,
            initial: Some([vec![160.0], vec![1.0], vec![0.0]]),
            degrees: false,
            last_only: false,
        };
        let y = parse_numbers(
            "158.0 164.2 160.3 159.9 162.1 164.6 169.6 167.4 166.4 171.0 171.2 172.6",
        )
        .unwrap();
        let o = run(&spec, &y).unwrap();
        assert!((o.x[11][0] - 172.6286839929).abs() < 1e-9);
        assert!((o.v[11][0] - 1.7315614651).abs() < 1e-9);
        let last = run(
            &RunSpec {
                last_only: true,
                ..spec
            },
            &y,
        )
        .unwrap();
        assert_eq!((last.x.len(), last.x[0][0]), (1, o.x[11][0]));
    }

    #[test]
    fn angle_in_degrees_and_bad_input() {
        let spec = RunSpec {
            kind: FilterKind::Angle,
            params: FilterParams::gh(0.6, 0.4),
            dt: 1.0,
            dim: 1,
            initial: Some([vec![170.0], vec![0.0], vec![0.0]]),
            degrees: true,
            last_only: false,
        };
        let o = run(&spec, &parse_numbers("175, 179, -178, -174, -170").unwrap()).unwrap();
        assert!((o.x[2][0] + 178.4).abs() < 1e-9 && (o.v[4][0] - 4.16).abs() < 1e-9);
        assert!(parse_numbers("1 2 x3")
            .unwrap_err()
            .to_string()
            .contains("value 3 ('x3')"));
        assert!(parse_numbers("1 nan").is_err());
        let two = RunSpec { dim: 2, ..spec };
        assert!(run(&two, &[1.0, 2.0])
            .unwrap_err()
            .to_string()
            .contains("scalar"));
        let odd = RunSpec {
            kind: FilterKind::Gh,
            ..two
        };
        assert!(run(&odd, &[1.0, 2.0, 3.0])
            .unwrap_err()
            .to_string()
            .contains("whole"));
    }
}
