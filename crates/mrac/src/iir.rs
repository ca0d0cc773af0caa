//! IIR filters in direct form II transposed, and Butterworth low-pass design by the bilinear
//! transform with pre-warping. Fixed maximum order, no allocation.

use crate::error::{ConfigError, Param, positive};
use crate::math::{cos, flush, sin, sqrt, tan};

/// Largest supported filter order.
pub const MAX_ORDER: usize = 8;

/// An IIR filter `H(z) = (b0 + b1 z⁻¹ + … + bN z⁻ᴺ) / (1 + a1 z⁻¹ + … + aN z⁻ᴺ)`, direct
/// form II transposed, order `N ≤ MAX_ORDER`.
///
/// ```
/// use mrac::Iir;
/// let mut f = Iir::thesis_5_1();
/// // the printed (5.1) coefficients are rounded: their DC gain is 1.032, not 1
/// assert!((f.dc_gain() - 1.032).abs() < 5e-4);
/// let y = f.step(1.0);
/// assert_eq!(y, 0.0004);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iir {
    order: usize,
    b: [f64; MAX_ORDER + 1],
    a: [f64; MAX_ORDER + 1],
    s: [f64; MAX_ORDER],
}

impl Iir {
    /// A filter from coefficient slices of equal length `N + 1` (`1 ≤ N + 1 ≤ MAX_ORDER + 1`);
    /// both are divided by `a[0]`. State zero.
    ///
    /// # Errors
    /// [`ConfigError::FilterCoefficients`] for bad lengths or `a[0] == 0`,
    /// [`ConfigError::NonFinite`] naming [`Param::FilterCoefficients`].
    pub fn from_coefficients(b: &[f64], a: &[f64]) -> Result<Self, ConfigError> {
        let bad = ConfigError::FilterCoefficients {
            b_len: b.len(),
            a_len: a.len(),
        };
        if b.is_empty() || b.len() != a.len() || b.len() > MAX_ORDER + 1 {
            return Err(bad);
        }
        for &v in b.iter().chain(a.iter()) {
            if !v.is_finite() {
                return Err(ConfigError::NonFinite {
                    param: Param::FilterCoefficients,
                    value: v,
                });
            }
        }
        let a0 = a[0];
        if a0 == 0.0 {
            return Err(bad);
        }
        let mut f = Self {
            order: b.len() - 1,
            b: [0.0; MAX_ORDER + 1],
            a: [0.0; MAX_ORDER + 1],
            s: [0.0; MAX_ORDER],
        };
        for i in 0..b.len() {
            f.b[i] = b[i] / a0;
            f.a[i] = a[i] / a0;
        }
        Ok(f)
    }

    /// The printed (5.1) force filter of §5.1 (1 DOF, 4.9 ms cycle), verbatim:
    /// `b = [0.0004 0.0012 0.0012 0.0004]`, `a = [1 −2.6923 2.4301 −0.7347]`.
    #[must_use]
    pub fn thesis_5_1() -> Self {
        Self::from_coefficients(
            &[0.0004, 0.0012, 0.0012, 0.0004],
            &[1.0, -2.6923, 2.4301, -0.7347],
        )
        .unwrap_or_else(|_| Self::identity())
    }

    /// The printed (5.2) force filter of §5.2 (3 DOF, 120 Hz), verbatim:
    /// `b = [0.0018 0.0053 0.0053 0.0018]`, `a = [1 −2.4778 2.083 −0.5915]`.
    #[must_use]
    pub fn thesis_5_2() -> Self {
        Self::from_coefficients(
            &[0.0018, 0.0053, 0.0053, 0.0018],
            &[1.0, -2.4778, 2.083, -0.5915],
        )
        .unwrap_or_else(|_| Self::identity())
    }

    /// The pass-through filter `H = 1` (order 0).
    #[must_use]
    pub const fn identity() -> Self {
        let mut b = [0.0; MAX_ORDER + 1];
        let mut a = [0.0; MAX_ORDER + 1];
        b[0] = 1.0;
        a[0] = 1.0;
        Self {
            order: 0,
            b,
            a,
            s: [0.0; MAX_ORDER],
        }
    }

    /// Order `N`.
    #[must_use]
    pub const fn order(&self) -> usize {
        self.order
    }

    /// Numerator `b0..bN` (normalised, `a0 = 1`).
    #[must_use]
    pub fn b(&self) -> &[f64] {
        &self.b[..=self.order]
    }

    /// Denominator `1, a1..aN`.
    #[must_use]
    pub fn a(&self) -> &[f64] {
        &self.a[..=self.order]
    }

    /// Filter one sample (direct form II transposed):
    /// `y = b0 x + s0`, `s_i = b_{i+1} x − a_{i+1} y + s_{i+1}` (states below 1e-200 are
    /// flushed to 0 so a decaying filter never runs on slow subnormal numbers).
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let n = self.order;
        let y = self.b[0] * x + if n > 0 { self.s[0] } else { 0.0 };
        for i in 0..n {
            let next = if i + 1 < n { self.s[i + 1] } else { 0.0 };
            self.s[i] = flush(self.b[i + 1] * x - self.a[i + 1] * y + next);
        }
        y
    }

    /// The internal state (for save/restore).
    #[must_use]
    pub const fn state(&self) -> [f64; MAX_ORDER] {
        self.s
    }

    /// Restore a state saved by [`Self::state`].
    pub fn set_state(&mut self, s: [f64; MAX_ORDER]) {
        self.s = s;
    }

    /// Zero state.
    pub fn reset(&mut self) {
        self.s = [0.0; MAX_ORDER];
    }

    /// Put the filter at its steady state for a constant input `x` (output `dc_gain()·x`), so
    /// that it starts without a transient. Ignored for non-finite `x` or a DC pole.
    pub fn reset_to(&mut self, x: f64) {
        let g = self.dc_gain();
        if !(x.is_finite() && g.is_finite()) {
            return;
        }
        let y = g * x;
        let n = self.order;
        let mut next = 0.0;
        for i in (0..n).rev() {
            self.s[i] = self.b[i + 1] * x - self.a[i + 1] * y + next;
            next = self.s[i];
        }
    }

    /// Gain at DC, `Σb / Σa` (∞ or NaN for a pole at `z = 1`).
    #[must_use]
    pub fn dc_gain(&self) -> f64 {
        let sb: f64 = self.b().iter().sum();
        let sa: f64 = self.a().iter().sum();
        sb / sa
    }

    /// `|H(e^{jΩ})|` at `frequency_hz` for `sample_rate_hz`.
    #[must_use]
    pub fn magnitude(&self, frequency_hz: f64, sample_rate_hz: f64) -> f64 {
        let w = 2.0 * core::f64::consts::PI * frequency_hz / sample_rate_hz;
        let eval = |c: &[f64]| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, &ck) in c.iter().enumerate() {
                #[allow(clippy::cast_precision_loss)]
                let ph = -w * k as f64;
                re += ck * cos(ph);
                im += ck * sin(ph);
            }
            sqrt(re * re + im * im)
        };
        eval(self.b()) / eval(self.a())
    }
}

impl Default for Iir {
    fn default() -> Self {
        Self::identity()
    }
}

#[derive(Clone, Copy)]
struct Cx {
    re: f64,
    im: f64,
}

impl Cx {
    fn mul(self, o: Self) -> Self {
        Self {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }
    fn div(self, o: Self) -> Self {
        let d = o.re * o.re + o.im * o.im;
        Self {
            re: (self.re * o.re + self.im * o.im) / d,
            im: (self.im * o.re - self.re * o.im) / d,
        }
    }
}

/// Butterworth low-pass design.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Butterworth;

impl Butterworth {
    /// Design a digital Butterworth low-pass of `order` with −3 dB at `cutoff_hz` for
    /// `sample_rate_hz`: analog prototype with the pre-warped cut-off
    /// `ωa = 2 fs tan(π fc/fs)`, poles `ωa e^{jπ(2k+N+1)/(2N)}`, bilinear transform
    /// `s = 2 fs (z − 1)/(z + 1)` (all zeros at `z = −1`), gain normalised to 1 at DC.
    /// The same algorithm as MATLAB/scipy `butter(N, fc, fs=fs)`.
    ///
    /// # Errors
    /// [`ConfigError::FilterOrder`], [`ConfigError::CutoffAboveNyquist`], or a
    /// non-positive/non-finite frequency naming [`Param::CutoffFrequency`]/[`Param::SampleRate`].
    pub fn lowpass(order: usize, cutoff_hz: f64, sample_rate_hz: f64) -> Result<Iir, ConfigError> {
        if order == 0 || order > MAX_ORDER {
            return Err(ConfigError::FilterOrder {
                order,
                max: MAX_ORDER,
            });
        }
        positive(Param::CutoffFrequency, cutoff_hz)?;
        positive(Param::SampleRate, sample_rate_hz)?;
        if cutoff_hz >= 0.5 * sample_rate_hz {
            return Err(ConfigError::CutoffAboveNyquist {
                cutoff_hz,
                sample_rate_hz,
            });
        }
        let pi = core::f64::consts::PI;
        let fs2 = 2.0 * sample_rate_hz;
        let wa = fs2 * tan(pi * cutoff_hz / sample_rate_hz);
        // denominator polynomial in z^-1: prod (1 - z_k z^-1)
        let mut den = [Cx { re: 0.0, im: 0.0 }; MAX_ORDER + 1];
        den[0] = Cx { re: 1.0, im: 0.0 };
        #[allow(clippy::cast_precision_loss)]
        let nf = order as f64;
        for k in 0..order {
            #[allow(clippy::cast_precision_loss)]
            let th = pi * (2.0 * k as f64 + nf + 1.0) / (2.0 * nf);
            let p = Cx {
                re: wa * cos(th),
                im: wa * sin(th),
            };
            let z = Cx {
                re: fs2 + p.re,
                im: p.im,
            }
            .div(Cx {
                re: fs2 - p.re,
                im: -p.im,
            });
            // multiply den by (1 - z x)
            for i in (1..=k + 1).rev() {
                let t = den[i - 1].mul(z);
                den[i] = Cx {
                    re: den[i].re - t.re,
                    im: den[i].im - t.im,
                };
            }
        }
        let mut a = [0.0; MAX_ORDER + 1];
        let mut b = [0.0; MAX_ORDER + 1];
        let mut binom = 1.0;
        let mut sum_a = 0.0;
        for i in 0..=order {
            a[i] = den[i].re;
            sum_a += a[i];
            b[i] = binom;
            #[allow(clippy::cast_precision_loss)]
            {
                binom = binom * (nf - i as f64) / (i as f64 + 1.0);
            }
        }
        // unity DC gain: H(1) = gain * 2^N / sum(a)
        let gain = sum_a / f64::from(1u32 << order);
        for v in b.iter_mut().take(order + 1) {
            *v *= gain;
        }
        Iir::from_coefficients(&b[..=order], &a[..=order])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_form_matches_difference_equation() {
        let mut f = Iir::thesis_5_2();
        let (b, a) = (
            [0.0018, 0.0053, 0.0053, 0.0018],
            [1.0, -2.4778, 2.083, -0.5915],
        );
        let xs: [f64; 12] = [1.0, 0.5, -2.0, 3.0, 0.0, 0.0, 1.0, 7.0, -1.0, 2.0, 2.0, 2.0];
        let mut ys = [0.0f64; 12];
        for n in 0..xs.len() {
            let mut y = 0.0;
            for k in 0..4 {
                if n >= k {
                    y += b[k] * xs[n - k];
                    if k > 0 {
                        y -= a[k] * ys[n - k];
                    }
                }
            }
            ys[n] = y;
            assert!((f.step(xs[n]) - y).abs() < 1e-15);
        }
    }

    #[test]
    fn steady_state_reset_has_no_transient() {
        let mut f = Butterworth::lowpass(3, 5.0, 120.0).unwrap();
        f.reset_to(40.0);
        for _ in 0..50 {
            assert!((f.step(40.0) - 40.0).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_designs_are_rejected() {
        assert_eq!(
            Butterworth::lowpass(0, 5.0, 120.0),
            Err(ConfigError::FilterOrder { order: 0, max: 8 })
        );
        assert!(matches!(
            Butterworth::lowpass(3, 60.0, 120.0),
            Err(ConfigError::CutoffAboveNyquist { .. })
        ));
        assert!(matches!(
            Butterworth::lowpass(3, -1.0, 120.0),
            Err(ConfigError::NotPositive {
                param: Param::CutoffFrequency,
                ..
            })
        ));
        assert!(matches!(
            Iir::from_coefficients(&[1.0], &[0.0]),
            Err(ConfigError::FilterCoefficients { .. })
        ));
        assert!(matches!(
            Iir::from_coefficients(&[1.0, 2.0], &[1.0]),
            Err(ConfigError::FilterCoefficients { .. })
        ));
    }
}
