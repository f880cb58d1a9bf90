use std::f64::consts::{PI, TAU};

/// Normalises an angle to the half-open interval (-π, π].
///
/// Exactly π stays π and exactly -π becomes π, so every direction has one representation.
pub fn normalize_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let mut r = a.rem_euclid(TAU); // [0, 2π)
    if r > PI {
        r -= TAU;
    }
    r
}

/// The signed smallest rotation that takes angle `from` to angle `to`, in (-π, π].
pub fn angle_diff(to: f64, from: f64) -> f64 {
    normalize_angle(to - from)
}

/// Returns the representation of `a` (mod 2π) nearest to `reference`, for unwrapping series.
pub fn unwrap_towards(a: f64, reference: f64) -> f64 {
    reference + angle_diff(a, reference)
}

/// Degrees to radians.
pub fn rad(degrees: f64) -> f64 {
    degrees.to_radians()
}

/// Radians to degrees.
pub fn deg(radians: f64) -> f64 {
    radians.to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn known_values() {
        assert_eq!(normalize_angle(0.0), 0.0);
        assert_eq!(normalize_angle(PI), PI);
        assert_eq!(normalize_angle(-PI), PI);
        assert!((normalize_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!((normalize_angle(rad(359.0)) - rad(-1.0)).abs() < 1e-12);
        // Crossing 359° → 1° is a +2° turn (spec system.md §2.10 item 6).
        assert!((deg(angle_diff(rad(1.0), rad(359.0))) - 2.0).abs() < 1e-9);
        assert!((unwrap_towards(rad(1.0), rad(359.0)) - rad(361.0)).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn normalised_range_and_equivalence(a in -1e4f64..1e4) {
            let n = normalize_angle(a);
            prop_assert!(n > -PI && n <= PI);
            let k = ((a - n) / TAU).round();
            prop_assert!((a - n - k * TAU).abs() < 1e-9);
        }

        #[test]
        fn idempotent(a in -100.0f64..100.0) {
            let n = normalize_angle(a);
            prop_assert_eq!(normalize_angle(n), n);
        }
    }
}
