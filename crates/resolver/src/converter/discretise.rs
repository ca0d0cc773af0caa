//! Exact (ZOH) discretisation of the converter's linear loop and the `sin` residual of its
//! phase detector (see the parent module's "Discretisation").

use super::*;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Discretisation {
    pub(super) dt_s: f64,
    /// State transition of `[v, z, φ]`.
    pub(super) phi: [[f64; 3]; 3],
    /// Response to the held input `u0`.
    pub(super) gam: [f64; 3],
    /// Response to the input slope `r`.
    pub(super) lam: [f64; 3],
    /// `exp(−dt/t2)`.
    pub(super) alpha: f64,
    /// `1/dt`.
    pub(super) inv_dt: f64,
    /// `Λ/dt` (response to a ramp that changes the error by 1 LSB over the step).
    pub(super) lam_dt: [f64; 3],
    /// `Γ − Λ/dt`.
    pub(super) gam_minus_lam_dt: [f64; 3],
    /// Row giving the velocity-extrapolated end angle `φ̂ = φ + dt (v + c z)`.
    pub(super) phi_hat_row: [f64; 3],
    /// `phi_hat_row[..2] / L`: the predicted rotation `φ̂ − φ` in radians directly from `v, z`.
    pub(super) rot_row_rad: [f64; 2],
    /// Columns `v`, `z` of `Φ + (Λ/dt)·phi_hat_row` (the envelope fast path's increment form).
    pub(super) inc_vz: [[f64; 2]; 3],
    /// `Γ · integrator_offset_lsb` (set by [`Discretisation::with_offset`]; 0 from
    /// [`discretise`]).
    pub(super) gam_off: [f64; 3],
}

impl Discretisation {
    /// The same discretisation with the integrator offset's constant response `Γ·offset`.
    pub(super) fn with_offset(mut self, offset_lsb: f64) -> Self {
        self.gam_off = [
            self.gam[0] * offset_lsb,
            self.gam[1] * offset_lsb,
            self.gam[2] * offset_lsb,
        ];
        self
    }
}

/// Exact discretisation of the small-signal closed loop with first-order-hold input.
pub(super) fn discretise(ka: f64, t1: f64, t2: f64, dt: f64) -> Discretisation {
    let c = ka * (t1 - t2);
    // Augmented continuous system over [v, z, φ, u, r]: v' = Ka(u−φ), z' = (u−φ−z)/t2,
    // φ' = v + c z, u' = r, r' = 0.
    let mut m: M5 = [[0.0; 5]; 5];
    m[0][2] = -ka;
    m[0][3] = ka;
    m[1][1] = -1.0 / t2;
    m[1][2] = -1.0 / t2;
    m[1][3] = 1.0 / t2;
    m[2][0] = 1.0;
    m[2][1] = c;
    m[3][4] = 1.0;
    // Balance with D = diag(dt, 1, 1, 1, dt) so all entries of D (M dt) D⁻¹ are O(1).
    let d = [dt, 1.0, 1.0, 1.0, dt];
    let mut mb = [[0.0; 5]; 5];
    for i in 0..5 {
        for j in 0..5 {
            mb[i][j] = m[i][j] * dt * d[i] / d[j];
        }
    }
    let eb = expm5(&mb);
    let e = |i: usize, j: usize| eb[i][j] * d[j] / d[i];
    let mut phi = [[0.0; 3]; 3];
    for (i, row) in phi.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = e(i, j);
        }
    }
    Discretisation {
        dt_s: dt,
        phi,
        gam: [e(0, 3), e(1, 3), e(2, 3)],
        lam: [e(0, 4), e(1, 4), e(2, 4)],
        alpha: libm::exp(-dt / t2),
        inv_dt: 1.0 / dt,
        lam_dt: [e(0, 4) / dt, e(1, 4) / dt, e(2, 4) / dt],
        gam_minus_lam_dt: [
            e(0, 3) - e(0, 4) / dt,
            e(1, 3) - e(1, 4) / dt,
            e(2, 3) - e(2, 4) / dt,
        ],
        phi_hat_row: [dt, dt * c, 1.0],
        rot_row_rad: [dt * RAD_PER_LSB, dt * c * RAD_PER_LSB],
        inc_vz: core::array::from_fn(|i| {
            [
                e(i, 0) + e(i, 4) / dt * dt,
                e(i, 1) + e(i, 4) / dt * (dt * c),
            ]
        }),
        gam_off: [0.0; 3],
    }
}

/// `n(δ) = δ − L sin(δ/L)`: the part of the error the linear model gets wrong (LSB).
#[inline(always)]
pub(super) fn residual_lsb(delta_lsb: f64) -> f64 {
    let x = delta_lsb * (1.0 / LSB_PER_RAD);
    if x.abs() < 0.1 {
        // x − sin x = x³/6 − x⁵/120 + x⁷/5040 − x⁹/362880 (+ O(x¹¹) < 3e-19).
        let x2 = x * x;
        LSB_PER_RAD
            * x
            * x2
            * (1.0 / 6.0 + x2 * (-1.0 / 120.0 + x2 * (1.0 / 5040.0 - x2 * (1.0 / 362_880.0))))
    } else {
        delta_lsb - LSB_PER_RAD * sincos_lsb(delta_lsb).0
    }
}

/// `(n(δ), κ(δ))` with `κ = 1 − cos(δ/L)`, the deficit of the multipliers' slope.
#[inline(always)]
pub(super) fn residual_and_deficit(delta_lsb: f64) -> (f64, f64) {
    let x = delta_lsb * (1.0 / LSB_PER_RAD);
    if x.abs() < 0.1 {
        let x2 = x * x;
        let n = LSB_PER_RAD
            * x
            * x2
            * (1.0 / 6.0 + x2 * (-1.0 / 120.0 + x2 * (1.0 / 5040.0 - x2 * (1.0 / 362_880.0))));
        // 1 − cos x = x²/2 − x⁴/24 + x⁶/720 − x⁸/40320 (+ O(x¹⁰) < 3e-17).
        let k = x2 * (0.5 + x2 * (-1.0 / 24.0 + x2 * (1.0 / 720.0 - x2 * (1.0 / 40_320.0))));
        (n, k)
    } else {
        let (s, c) = sincos_lsb(delta_lsb);
        (delta_lsb - LSB_PER_RAD * s, 1.0 - c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residual_series_matches_direct() {
        for &d in &[1e-3, 1.0, 10.0, 60.0, 65.0, -64.0, 200.0, 2047.0, 5000.0] {
            let direct = d - LSB_PER_RAD * libm::sin(d / LSB_PER_RAD);
            assert!(
                (residual_lsb(d) - direct).abs() < 1e-9 * (1.0 + direct.abs()),
                "{d}"
            );
        }
    }

    #[test]

    fn discretisation_matches_scipy_expm() {
        // scipy.linalg.expm of the augmented [v, z, φ, u, r] system, Rev D, dt = 50 µs
        // (crates/resolver/tools/reference.py).
        let reference: [[f64; 5]; 3] = [
            [
                9.962_794_962_438_12e-1,
                -8.493_365_015_435_696,
                -1.479_264_559_344_911_7e2,
                1.479_264_559_344_911_5e2,
                3.720_503_756_188_05e-3,
            ],
            [
                -1.155_963_797_580_049_8e-5,
                5.475_749_387_614_16e-1,
                -4.203_133_467_969_992e-1,
                4.203_133_467_969_991_6e-1,
                1.155_963_797_580_049_8e-5,
            ],
            [
                4.938_783_918_753_043e-5,
                1.031_057_557_251_298_7e-1,
                9.647_721_770_685_549e-1,
                3.522_782_293_144_507e-2,
                6.121_608_124_695_74e-7,
            ],
        ];
        let d = discretise(LoopGain::DatasheetRevD.ka(), 1e-3, 90e-6, 50e-6);
        for (i, row) in reference.iter().enumerate() {
            let got = [d.phi[i][0], d.phi[i][1], d.phi[i][2], d.gam[i], d.lam[i]];
            for (j, &r) in row.iter().enumerate() {
                assert!(
                    (got[j] - r).abs() <= 1e-11 * r.abs().max(1e-3),
                    "({i},{j}): {} vs {r}",
                    got[j]
                );
            }
        }
    }

    #[test]

    fn phi_column_plus_gamma_is_the_identity_column() {
        // Type-1 loop: u = φ = const is an equilibrium, so Φ[·][2] + Γ = (0, 0, 1) (what the
        // envelope fast path's increment form relies on).
        for &dt in &[1e-6, 20e-6, 50e-6] {
            let d = discretise(LoopGain::DatasheetRevD.ka(), 1e-3, 90e-6, dt);
            for i in 0..3 {
                let want = if i == 2 { 1.0 } else { 0.0 };
                let scale = d.phi[i][2].abs().max(1.0);
                assert!(
                    (d.phi[i][2] + d.gam[i] - want).abs() < 1e-12 * scale,
                    "{dt} {i}"
                );
            }
        }
    }

    #[test]

    fn discretisation_composes() {
        // Φ(2dt) = Φ(dt)², Γ/Λ follow the semigroup rule; checks the expm and the balancing.
        let (ka, t1, t2) = (LoopGain::DatasheetRevD.ka(), 1e-3, 90e-6);
        let a = discretise(ka, t1, t2, 25e-6);
        let b = discretise(ka, t1, t2, 50e-6);
        for i in 0..3 {
            for j in 0..3 {
                let sq: f64 = (0..3).map(|k| a.phi[i][k] * a.phi[k][j]).sum();
                assert!((sq - b.phi[i][j]).abs() < 1e-9 * (1.0 + b.phi[i][j].abs()));
            }
        }
    }
}
