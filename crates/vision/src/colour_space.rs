//! RGB → YUV / Y'U'V' conversions exactly as the thesis gives them (spec `vision.md` §8.2–8.6).
//!
//! Integer variants offset U and V by +128 so they index 256-entry tables; Y'U'V' keeps its
//! native signed ranges (Y' 0…765, U' −510…510, V' −255…255).

/// Floating YUV, second form of eq 3.7: Y = 0.299R + 0.587G + 0.114B, U = 0.565(B − Y),
/// V = 0.713(R − Y). No offset.
pub fn yuv_float(r: u8, g: u8, b: u8) -> [f64; 3] {
    let (r, g, b) = (r as f64, g as f64, b as f64);
    let y = 0.299 * r + 0.587 * g + 0.114 * b;
    [y, 0.565 * (b - y), 0.713 * (r - y)]
}

/// Floating YUV, matrix form of eq 3.7 (differs from [`yuv_float`] in the third decimal).
pub fn yuv_matrix(r: u8, g: u8, b: u8) -> [f64; 3] {
    let (r, g, b) = (r as f64, g as f64, b as f64);
    [
        0.299 * r + 0.587 * g + 0.114 * b,
        -0.169 * r - 0.331 * g + 0.5 * b,
        0.5 * r - 0.419 * g - 0.081 * b,
    ]
}

/// Integer-division YUV [eq 3.11]: C division truncating toward zero, U and V + 128.
#[inline]
pub fn yuv_div(r: u8, g: u8, b: u8) -> [u8; 3] {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let y = (299 * r + 587 * g + 114 * b) / 1000;
    // Rust's `/` on i32 truncates toward zero, exactly as C does.
    let u = 565 * (b - y) / 1000 + 128;
    let v = 713 * (r - y) / 1000 + 128;
    [y as u8, u as u8, v as u8]
}

/// The posting conversion of Fig 3.15: Y rounded to nearest, U and V floored with the +128
/// offset folded in before dividing.
#[inline]
pub fn yuv_post(r: u8, g: u8, b: u8) -> [u8; 3] {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let y = (299 * r + 587 * g + 114 * b + 500) / 1000;
    let u = (565 * (b - y) + 128_000) / 1000;
    let v = (713 * (r - y) + 128_000) / 1000;
    [y as u8, u as u8, v as u8]
}

/// Shift YUV [eq 3.12]: powers-of-two coefficients and arithmetic (flooring) right shifts,
/// parenthesised as `((18514 (B − Y)) >> 15) + 128`.
#[inline]
pub fn yuv_shift(r: u8, g: u8, b: u8) -> [u8; 3] {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let y = (9798 * r + 19235 * g + 3736 * b) >> 15;
    let u = ((18514 * (b - y)) >> 15) + 128;
    let v = ((23364 * (r - y)) >> 15) + 128;
    [y as u8, u as u8, v as u8]
}

/// The thesis's Y'U'V' [eq 3.13]: Y' = R + G + B, U' = R − 2G + B, V' = R − B.
#[inline]
pub fn yuv_prime(r: u8, g: u8, b: u8) -> [i16; 3] {
    let (r, g, b) = (r as i16, g as i16, b as i16);
    [r + g + b, r - 2 * g + b, r - b]
}

/// Exact inverse of eq 3.13 (spec §8.6): R = (2Y' + U' + 3V')/6, G = (Y' − U')/3,
/// B = (2Y' + U' − 3V')/6.
pub fn yuv_prime_inverse(yp: i16, up: i16, vp: i16) -> [u8; 3] {
    let (y, u, v) = (yp as i32, up as i32, vp as i32);
    [
        ((2 * y + u + 3 * v) / 6).clamp(0, 255) as u8,
        ((y - u) / 3).clamp(0, 255) as u8,
        ((2 * y + u - 3 * v) / 6).clamp(0, 255) as u8,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spec `vision.md` §15.3, every row.
    #[test]
    fn known_answers_15_3() {
        type Row = ([u8; 3], [f64; 3], [u8; 3], [u8; 3], [u8; 3], [i16; 3]);
        let rows: [Row; 6] = [
            (
                [255, 0, 0],
                [76.245, -43.078, 127.452],
                [76, 86, 255],
                [76, 85, 255],
                [76, 85, 255],
                [255, 255, 255],
            ),
            (
                [0, 255, 0],
                [149.685, -84.572, -106.725],
                [149, 44, 22],
                [150, 43, 21],
                [149, 43, 21],
                [255, -510, 0],
            ),
            (
                [0, 0, 255],
                [29.070, 127.650, -20.727],
                [29, 255, 108],
                [29, 255, 107],
                [29, 255, 107],
                [255, 255, -255],
            ),
            (
                [255, 255, 255],
                [255.0, 0.0, 0.0],
                [255, 128, 128],
                [255, 128, 128],
                [255, 128, 128],
                [765, 0, 0],
            ),
            (
                [128, 64, 32],
                [79.488, -26.831, 34.589],
                [79, 102, 162],
                [79, 101, 162],
                [79, 101, 162],
                [224, 32, 96],
            ),
            (
                [0, 0, 0],
                [0.0, 0.0, 0.0],
                [0, 128, 128],
                [0, 128, 128],
                [0, 128, 128],
                [0, 0, 0],
            ),
        ];
        for (rgb, fl, div, post, shift, prime) in rows {
            let [r, g, b] = rgb;
            let f = yuv_float(r, g, b);
            for k in 0..3 {
                assert!((f[k] - fl[k]).abs() < 0.0015, "{rgb:?} float {f:?}");
            }
            assert_eq!(yuv_div(r, g, b), div, "{rgb:?} eq 3.11");
            assert_eq!(yuv_post(r, g, b), post, "{rgb:?} Fig 3.15");
            assert_eq!(yuv_shift(r, g, b), shift, "{rgb:?} eq 3.12");
            assert_eq!(yuv_prime(r, g, b), prime, "{rgb:?} eq 3.13");
            assert_eq!(yuv_prime_inverse(prime[0], prime[1], prime[2]), rgb);
        }
        // The two forms of eq 3.7 differ slightly (spec §8.2 note): pure red.
        assert!((yuv_matrix(255, 0, 0)[1] + 43.095).abs() < 1e-9);
    }

    /// Derived output ranges over all 2^24 inputs (spec §8.5 table), and the Y'U'V' ranges.
    #[test]
    fn exhaustive_ranges() {
        let mut lo = [[255u8; 3]; 3];
        let mut hi = [[0u8; 3]; 3];
        let (mut plo, mut phi) = ([i16::MAX; 3], [i16::MIN; 3]);
        for r in 0..=255u8 {
            for g in 0..=255u8 {
                for b in 0..=255u8 {
                    for (k, v) in [yuv_div(r, g, b), yuv_post(r, g, b), yuv_shift(r, g, b)]
                        .iter()
                        .enumerate()
                    {
                        for c in 0..3 {
                            lo[k][c] = lo[k][c].min(v[c]);
                            hi[k][c] = hi[k][c].max(v[c]);
                        }
                    }
                    let p = yuv_prime(r, g, b);
                    for c in 0..3 {
                        plo[c] = plo[c].min(p[c]);
                        phi[c] = phi[c].max(p[c]);
                    }
                }
            }
        }
        assert_eq!((lo[0], hi[0]), ([0, 1, 2], [255, 255, 255]), "eq 3.11");
        assert_eq!((lo[1], hi[1]), ([0, 0, 0], [255, 255, 255]), "Fig 3.15");
        assert_eq!((lo[2], hi[2]), ([0, 0, 1], [255, 255, 255]), "eq 3.12");
        assert_eq!((plo, phi), ([0, -510, -255], [765, 510, 255]), "eq 3.13");
    }
}
