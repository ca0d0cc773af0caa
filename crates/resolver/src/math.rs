//! Small, allocation-free numeric helpers: floor/round without `std`, a fast exact-to-rounding
//! `sin`/`cos` with quadrant reduction, and a fixed-size matrix exponential used for the exact
//! discretisation of the converter's linear part.

use core::f64::consts::FRAC_PI_2;

/// Largest magnitude for which [`floor_i64`] is exact (well inside the `i64` range).
pub(crate) const FLOOR_LIMIT: f64 = 4.0e18;

/// `floor(x)` as an integer, for finite `|x| < FLOOR_LIMIT` (saturates outside, 0 for NaN).
#[inline]
pub(crate) fn floor_i64(x: f64) -> i64 {
    if x.is_nan() {
        return 0;
    }
    let x = clamp_sym(x, FLOOR_LIMIT);
    let i = x as i64;
    if (i as f64) > x { i - 1 } else { i }
}

/// `x` limited to `[−m, m]` (`m ≥ 0`); never panics (unlike `f64::clamp`), NaN passes.
#[inline(always)]
pub(crate) fn clamp_sym(x: f64, m: f64) -> f64 {
    if x > m {
        m
    } else if x < -m {
        -m
    } else {
        x
    }
}

/// `round(x)` (ties away from zero are irrelevant here) as an integer.
#[inline]
pub(crate) fn round_i64(x: f64) -> i64 {
    floor_i64(x + 0.5)
}

// Taylor coefficients 1/n! with alternating signs; |r| ≤ π/4 keeps the truncation below 1e-16.
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const S9: f64 = 1.0 / 362_880.0;
const S11: f64 = -1.0 / 39_916_800.0;
const S13: f64 = 1.0 / 6_227_020_800.0;
const S15: f64 = -1.0 / 1_307_674_368_000.0;
const C2: f64 = -1.0 / 2.0;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40_320.0;
const C10: f64 = -1.0 / 3_628_800.0;
const C12: f64 = 1.0 / 479_001_600.0;
const C14: f64 = -1.0 / 87_178_291_200.0;
const C16: f64 = 1.0 / 20_922_789_888_000.0;

/// `(sin r, cos r)` for `|r| ≤ π/4` by Taylor polynomials (error < 2e-16), evaluated in
/// Estrin form for instruction-level parallelism.
#[inline(always)]
fn sincos_reduced(r: f64) -> (f64, f64) {
    let y = r * r;
    let y2 = y * y;
    let y4 = y2 * y2;
    let s01 = 1.0 + S3 * y;
    let s23 = S5 + S7 * y;
    let s45 = S9 + S11 * y;
    let s67 = S13 + S15 * y;
    let s = r * ((s01 + y2 * s23) + y4 * (s45 + y2 * s67));
    let c01 = 1.0 + C2 * y;
    let c23 = C4 + C6 * y;
    let c45 = C8 + C10 * y;
    let c67 = C12 + C14 * y;
    let c = (c01 + y2 * c23) + y4 * ((c45 + y2 * c67) + y4 * C16);
    (s, c)
}

/// Rotates `(sin r, cos r)` by `k` quarter turns.
#[inline]
fn quadrant(k: i64, s: f64, c: f64) -> (f64, f64) {
    match k.rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `(sin, cos)` of an angle given in 12-bit LSB (4096 LSB = one turn). Exact quadrant
/// reduction in LSB (1024 LSB per quarter turn), then polynomials; valid for `|x| < 2^52`.
#[inline(always)]
pub(crate) fn sincos_lsb(x_lsb: f64) -> (f64, f64) {
    let k = round_i64(x_lsb * (1.0 / 1024.0));
    let r = (x_lsb - (k as f64) * 1024.0) * (FRAC_PI_2 / 1024.0);
    let (s, c) = sincos_reduced(r);
    quadrant(k, s, c)
}

// Cody–Waite split of π/2 for the radian reduction.
const PIO2_HI: f64 = FRAC_PI_2;
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

/// `(sin, cos)` of an angle in radians (quadrant reduction with a two-part π/2); accurate to
/// ~1e-16 relative near zero and ~|x|·1e-32 absolute from the reduction, for `|x| < 1e12`.
#[inline]
pub(crate) fn sincos_rad(x: f64) -> (f64, f64) {
    let k = round_i64(x * (1.0 / FRAC_PI_2));
    let kf = k as f64;
    let r = (x - kf * PIO2_HI) - kf * PIO2_LO;
    let (s, c) = sincos_reduced(r);
    quadrant(k, s, c)
}

/// 5×5 matrix.
pub(crate) type M5 = [[f64; 5]; 5];

fn mat_mul(a: &M5, b: &M5) -> M5 {
    let mut c = [[0.0; 5]; 5];
    for i in 0..5 {
        for k in 0..5 {
            let aik = a[i][k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..5 {
                c[i][j] += aik * b[k][j];
            }
        }
    }
    c
}

fn norm_inf(a: &M5) -> f64 {
    let mut n: f64 = 0.0;
    for row in a {
        let s: f64 = row.iter().map(|x| x.abs()).sum();
        n = n.max(s);
    }
    n
}

/// Matrix exponential `e^M` by scaling and squaring with an 18-term Taylor series
/// (the scaled norm is ≤ 0.5, so the truncation is below 1e-19 relative). The caller balances
/// `M` so its entries are O(1). Finite input gives finite output.
pub(crate) fn expm5(m: &M5) -> M5 {
    let n = norm_inf(m);
    let mut s = 0u32;
    let mut scale = 1.0;
    while n * scale > 0.5 && s < 60 {
        scale *= 0.5;
        s += 1;
    }
    let mut a = *m;
    for row in a.iter_mut() {
        for x in row.iter_mut() {
            *x *= scale;
        }
    }
    // Horner form of the Taylor series: I + A(I + A/2(I + A/3(...))).
    let mut e = [[0.0; 5]; 5];
    for (i, row) in e.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for k in (1..=18).rev() {
        let mut t = mat_mul(&a, &e);
        let inv = 1.0 / f64::from(k);
        for (i, row) in t.iter_mut().enumerate() {
            for x in row.iter_mut() {
                *x *= inv;
            }
            row[i] += 1.0;
        }
        e = t;
    }
    for _ in 0..s {
        e = mat_mul(&e, &e);
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_matches_libm() {
        for &x in &[
            -3.5,
            -3.0,
            -2.999,
            -0.1,
            0.0,
            0.1,
            2.0,
            2.5,
            1e15 + 0.5,
            -1e15 - 0.5,
        ] {
            assert_eq!(floor_i64(x), libm::floor(x) as i64, "x = {x}");
        }
        assert_eq!(floor_i64(f64::NAN), 0);
    }

    #[test]
    fn sincos_matches_libm() {
        let mut x = -20_000.0;
        while x < 20_000.0 {
            let (s, c) = sincos_lsb(x);
            let r = x * core::f64::consts::TAU / 4096.0;
            assert!((s - libm::sin(r)).abs() < 1e-14, "sin at {x}");
            assert!((c - libm::cos(r)).abs() < 1e-14, "cos at {x}");
            let (s2, c2) = sincos_rad(x * 1e-3);
            assert!(
                (s2 - libm::sin(x * 1e-3)).abs() < 1e-14,
                "sin rad at {x}: {}",
                s2 - libm::sin(x * 1e-3)
            );
            assert!(
                (c2 - libm::cos(x * 1e-3)).abs() < 1e-14,
                "cos rad at {x}: {}",
                c2 - libm::cos(x * 1e-3)
            );
            x += 0.731;
        }
    }

    #[test]
    fn expm_of_rotation_generator() {
        // e^{[0 -w; w 0] t} is a rotation by w t.
        let mut m = [[0.0; 5]; 5];
        m[0][1] = -3.0;
        m[1][0] = 3.0;
        let e = expm5(&m);
        assert!((e[0][0] - libm::cos(3.0)).abs() < 1e-13);
        assert!((e[1][0] - libm::sin(3.0)).abs() < 1e-13);
        assert!((e[2][2] - 1.0).abs() < 1e-15);
    }
}
