//! Scalar math used by the whole crate, always through the `libm` crate (with and without
//! `std`), so that host and microcontroller builds give bit-identical results. Every function
//! here is total (NaN in, NaN out); callers validate.

#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}
#[inline(always)]
pub(crate) fn acos(x: f64) -> f64 {
    libm::acos(x)
}
#[inline(always)]
pub(crate) fn asin(x: f64) -> f64 {
    libm::asin(x)
}
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
#[inline(always)]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// π as used everywhere in the crate.
pub(crate) const PI: f64 = core::f64::consts::PI;
/// Degrees per radian.
pub(crate) const DEG_PER_RAD: f64 = 180.0 / PI;
/// Radians per degree.
pub(crate) const RAD_PER_DEG: f64 = PI / 180.0;

/// Wraps an angle into (−π, π].
#[inline]
pub(crate) fn wrap_pi(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let two_pi = 2.0 * PI;
    // Euclidean remainder without `std`: a − 2π·floor((a + π)/(2π)).
    let k = libm::floor((a + PI) / two_pi);
    let mut r = a - two_pi * k;
    if r <= -PI {
        r += two_pi;
    }
    if r > PI {
        r -= two_pi;
    }
    r
}

/// True when every element is finite.
#[inline]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Index of the first non-finite element.
#[inline]
pub(crate) fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}
