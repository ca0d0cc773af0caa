//! Exact small-angle rotations and the cached `sin`/`cos` of the counter angle (the hot path
//! avoids a full `sincos` per step).

use super::*;

/// `(sin ε, cos ε)` for `|ε| ≤ 0.05 LSB` (7.7e-5 rad): `ε − ε³/6`, `1 − ε²/2 + ε⁴/24`,
/// truncation < 1e-22.
#[inline(always)]
pub(super) fn tiny_rotation(eps_lsb: f64) -> (f64, f64) {
    let e = eps_lsb * RAD_PER_LSB;
    let e2 = e * e;
    (
        e * (1.0 - e2 * (1.0 / 6.0)),
        1.0 - e2 * (0.5 - e2 * (1.0 / 24.0)),
    )
}

/// `(sin, cos)` of `φ + ε` from `(s, c) = (sin φ, cos φ)` for `|ε| ≤ 0.05 LSB` (7.7e-5 rad):
/// the rotation by `sin ε = e − e³/6`, `cos ε = 1 − e²/2` (`e = ε·2π/4096`), as
/// `(s + c e) − e² (s/2 + c e/6)` and `(c − s e) − e² (c/2 − s e/6)`, with the powers of
/// `2π/4096` folded into the coefficients (which do not depend on `ε`), so that only three
/// operations follow `ε`. The dropped `e⁴/24` term of `cos ε` is < 1.5e-18 (under 1/70 ulp
/// of a unit-vector component), the `sin ε` truncation < 1e-22. Returns the rotated pair
/// with `phi` unset (0) and `fresh` 0.
#[inline(always)]
pub(super) fn tiny_rotate(s: f64, c: f64, eps_lsb: f64) -> SinCosCache {
    const R: f64 = RAD_PER_LSB;
    const R2_HALF: f64 = 0.5 * RAD_PER_LSB * RAD_PER_LSB;
    const R3_SIXTH: f64 = RAD_PER_LSB * RAD_PER_LSB * RAD_PER_LSB / 6.0;
    let eps2 = eps_lsb * eps_lsb;
    SinCosCache {
        phi: 0.0,
        s: (s + (c * R) * eps_lsb) - eps2 * (s * R2_HALF + (c * R3_SIXTH) * eps_lsb),
        c: (c - (s * R) * eps_lsb) - eps2 * (c * R2_HALF - (s * R3_SIXTH) * eps_lsb),
        fresh: 0,
    }
}

/// `(sin x, cos x)` for `|x| ≤ 0.2` rad (one step's rotation; ≤ 0.118 rad at the VCO limit and
/// 20 kHz): Taylor to x⁷ / x⁸, truncation < 1.5e-12 at 0.2 rad and < 1.3e-14 at 0.118 rad
/// (≤ 1e-9 LSB in the error), Estrin form.
#[inline(always)]
pub(super) fn sincos_small(x: f64) -> (f64, f64) {
    let y = x * x;
    let y2 = y * y;
    let s = x * ((1.0 - y * (1.0 / 6.0)) + y2 * (1.0 / 120.0 - y * (1.0 / 5040.0)));
    let c = (1.0 - y * 0.5) + y2 * ((1.0 / 24.0 - y * (1.0 / 720.0)) + y2 * (1.0 / 40_320.0));
    (s, c)
}

/// Remembers `sin φ, cos φ` of the last evaluated angle (the predictor's `φ1` is usually the
/// next step's `φ0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SinCosCache {
    pub(super) phi: f64,
    pub(super) s: f64,
    pub(super) c: f64,
    /// Rotations since the last full evaluation.
    pub(super) fresh: u32,
}

impl SinCosCache {
    pub(super) const fn new() -> Self {
        Self {
            phi: 0.0,
            s: 0.0,
            c: 1.0,
            fresh: 0,
        }
    }

    #[inline(always)]
    pub(super) fn get(&mut self, phi: f64) -> (f64, f64) {
        let d = phi - self.phi;
        if d == 0.0 {
            return (self.s, self.c);
        }
        if d.abs() <= 0.05 && self.fresh < 4096 {
            // Tiny rotation; re-synchronised with a full evaluation every 4096 uses.
            let (se, ce) = tiny_rotation(d);
            let (s, c) = (self.s * ce + self.c * se, self.c * ce - self.s * se);
            *self = Self {
                phi,
                s,
                c,
                fresh: self.fresh + 1,
            };
        } else {
            let (s, c) = sincos_lsb(phi);
            *self = Self {
                phi,
                s,
                c,
                fresh: 0,
            };
        }
        (self.s, self.c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_helpers_match_libm() {
        let mut x = -0.2;
        while x <= 0.2 {
            let (s, c) = sincos_small(x);
            assert!(
                (s - libm::sin(x)).abs() < 2e-12 && (c - libm::cos(x)).abs() < 2e-12,
                "{x}"
            );
            x += 0.001;
        }
        let mut e = -0.05;
        while e <= 0.05 {
            let (s, c) = tiny_rotation(e);
            let r = e * RAD_PER_LSB;
            assert!(
                (s - libm::sin(r)).abs() < 1e-18 && (c - libm::cos(r)).abs() < 1e-16,
                "{e}"
            );
            e += 0.001;
        }
    }

    #[test]

    fn sincos_cache_stays_exact_over_many_small_rotations() {
        let mut cache = SinCosCache::new();
        let mut phi = 123.456;
        let mut worst: f64 = 0.0;
        for k in 0..100_000u32 {
            phi += 0.049 * if k % 3 == 0 { -1.0 } else { 1.0 };
            let (s, c) = cache.get(phi);
            let (s_ref, c_ref) = sincos_lsb(phi);
            worst = worst.max((s - s_ref).abs()).max((c - c_ref).abs());
        }
        // ≤ 4096 rotations between re-synchronisations, each rounding ~1e-16: < 1e-12
        // (8e-10 LSB of error at most).
        assert!(worst < 1e-12, "drift {worst}");
    }

    #[test]

    fn tiny_rotate_matches_libm() {
        // The envelope fast path's cache update: (sin, cos)(φ + ε) for |ε| ≤ 0.05 LSB.
        for &phi in &[0.0, 0.3, 1.0, 2.5, -2.0, 3.1] {
            let (s, c) = (libm::sin(phi), libm::cos(phi));
            let mut e = -0.05;
            while e <= 0.05 {
                let r = tiny_rotate(s, c, e);
                let x = phi + e * RAD_PER_LSB;
                assert!(
                    (r.s - libm::sin(x)).abs() < 4e-16 && (r.c - libm::cos(x)).abs() < 4e-16,
                    "{phi} {e}"
                );
                e += 0.0025;
            }
        }
    }
}
