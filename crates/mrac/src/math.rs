//! Transcendental functions, always through the `libm` crate (with and without `std`): one
//! numeric policy for every core crate, so the firmware inside the host simulator computes the
//! same bits as a `no_std` build (pinned by `tools/nostd-replay` and the workspace test that
//! compares its hash).

pub(crate) use libm::{cos, cosh, exp, expm1 as exp_m1, sin, sinh, sqrt, tan};

/// Values below this magnitude are flushed to zero in decaying states. Decaying states of a
/// long-running loop (reference model, filter states in free motion, impedance velocity at
/// rest) otherwise end in subnormal numbers, whose arithmetic is up to ~100× slower on x86 —
/// real-time jitter. No physical quantity in N, mm, s is this small.
pub(crate) const FLUSH_BELOW: f64 = 1e-200;

/// `x`, or 0 if `|x| < FLUSH_BELOW`.
#[inline]
pub(crate) fn flush(x: f64) -> f64 {
    if x.abs() < FLUSH_BELOW { 0.0 } else { x }
}

/// `e^{A t}` of the companion matrix `A = [[0, 1], [-w2, -c]]` (the form of (3.1) and (3.11)),
/// returned row-major as `[[p11, p12], [p21, p22]]`.
///
/// Closed form: with `s = -c/2` and `d = s^2 - w2`, `(A - sI)^2 = d I`, so
/// `e^{At} = e^{st} (ch I + sh (A - sI))` with `ch = cosh(sqrt(d) t)`, `sh = sinh(sqrt(d) t)/sqrt(d)`
/// (trigonometric for `d < 0`, a series when `|d| t^2` is tiny, exact at critical damping).
pub(crate) fn expm_companion(w2: f64, c: f64, t: f64) -> [[f64; 2]; 2] {
    let s = -0.5 * c;
    let d = s * s - w2;
    let x = d * t * t;
    let (ch, sh) = if x.abs() < 1e-6 {
        // ch = 1 + x/2 + x^2/24, sh/t = 1 + x/6 + x^2/120 (error < 1e-20 relative)
        (
            1.0 + x * (0.5 + x / 24.0),
            t * (1.0 + x * (1.0 / 6.0 + x / 120.0)),
        )
    } else if d > 0.0 {
        let r = sqrt(d);
        (cosh(r * t), sinh(r * t) / r)
    } else {
        let r = sqrt(-d);
        (cos(r * t), sin(r * t) / r)
    };
    let g = exp(s * t);
    // A - sI = [[-s, 1], [-w2, -c - s]]
    [
        [g * (ch - s * sh), g * sh],
        [g * (-w2 * sh), g * (ch + (-c - s) * sh)],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: 40-term Taylor series of e^{At} with scaling and squaring.
    fn expm_series(w2: f64, c: f64, t: f64) -> [[f64; 2]; 2] {
        let n = 10;
        let h = t / f64::from(1 << n);
        let a = [[0.0, h], [-w2 * h, -c * h]];
        let mut sum = [[1.0, 0.0], [0.0, 1.0]];
        let mut term = [[1.0, 0.0], [0.0, 1.0]];
        for k in 1..40 {
            let mut nt = [[0.0; 2]; 2];
            for i in 0..2 {
                for j in 0..2 {
                    nt[i][j] = (term[i][0] * a[0][j] + term[i][1] * a[1][j]) / f64::from(k);
                }
            }
            term = nt;
            for i in 0..2 {
                for j in 0..2 {
                    sum[i][j] += term[i][j];
                }
            }
        }
        for _ in 0..n {
            let mut sq = [[0.0; 2]; 2];
            for i in 0..2 {
                for j in 0..2 {
                    sq[i][j] = sum[i][0] * sum[0][j] + sum[i][1] * sum[1][j];
                }
            }
            sum = sq;
        }
        sum
    }

    #[test]
    fn companion_exponential_matches_series_in_all_damping_regimes() {
        // under-, critically, over-damped and near-critical cases
        for &(w2, c, t) in &[
            (10.0, 6.32, 0.0049),
            (400.0, 40.0, 0.01),
            (100.0 * 100.0, 300.0, 0.003),
            (10.0, 1.0, 0.2),
            (10.0, 6.324_555_320_336_759, 0.05),
            (74.0, 6.32, 1.0),
        ] {
            let e = expm_companion(w2, c, t);
            let r = expm_series(w2, c, t);
            for i in 0..2 {
                for j in 0..2 {
                    let scale = 1.0 + r[i][j].abs();
                    assert!(
                        (e[i][j] - r[i][j]).abs() < 1e-11 * scale,
                        "w2={w2} c={c} t={t} [{i}][{j}] {} vs {}",
                        e[i][j],
                        r[i][j]
                    );
                }
            }
        }
    }
}
