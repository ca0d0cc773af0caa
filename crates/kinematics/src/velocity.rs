//! Velocity resolution `dq = (JᵀJ)⁻¹ Jᵀ du` (2.69) by the thesis's Doolittle LU (2.70)–(2.71),
//! on a documented task-space weighting, with a singularity measure and a damped
//! least-squares fallback; plus the motor rates (2.72)–(2.76).

// Index loops mirror the thesis's index notation (2.70).
#![allow(clippy::needless_range_loop)]

use crate::description::Irb6;
use crate::error::{DescriptionError, KinematicsError, check_finite};
use crate::fk::Chain;
use crate::jacobian::JacobianColumns;
use crate::math;

/// Options of [`Irb6::resolve_velocity`].
///
/// **Weighting.** `du = [v (mm/s); ω (rad/s)]` mixes units, so (2.69)'s least-squares answer for
/// a `du` outside the range of the 5-DOF `J` depends on them (errata (2.69)). The project solves
/// the weighted problem `min ‖W (J dq − du)‖²`, `W = diag(1, 1, 1, L, L, L)`: an angular-velocity
/// error of 1 rad/s weighs as much as a linear one of `L` mm/s. `L = 1 mm` is the thesis's
/// unweighted (2.69).
///
/// **Singularity handling.** `μ = √(det(J_wᵀJ_w) / (L⁴ a2² a3² (R² + L²)))` ∈ [0, 1] (exactly
/// so for tool offsets along the approach axis)
/// (`R` = [`Irb6::reach_mm`]) is computed from the LU pivots. Below `manipulability_threshold`
/// the step uses damped least squares `(J_wᵀJ_w + λ² I)⁻¹ J_wᵀ W du` with
/// `λ² = λ_max² (1 − μ/μ0)²` (Nakamura's schedule: continuous with zero slope at `μ = μ0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityConfig {
    rotation_length_mm: f64,
    manipulability_threshold: f64,
    max_damping_mm: f64,
}

impl VelocityConfig {
    /// `L = 500 mm` (≈ half the arm's reach), `μ0 = 1e-3`, `λ_max = 50 mm`. UNVERIFIED choices:
    /// the thesis does not weight (see [`Self::THESIS_UNWEIGHTED`]).
    pub const DEFAULT: Self = Self {
        rotation_length_mm: 500.0,
        manipulability_threshold: 1e-3,
        max_damping_mm: 50.0,
    };
    /// The thesis's (2.69) as printed: mm and rad mixed without weighting (`L = 1 mm`).
    pub const THESIS_UNWEIGHTED: Self = Self {
        rotation_length_mm: 1.0,
        manipulability_threshold: 1e-3,
        max_damping_mm: 50.0,
    };

    /// Validating constructor: `rotation_length_mm > 0`, `0 ≤ manipulability_threshold < 1`,
    /// `max_damping_mm > 0`, all finite.
    pub fn new(
        rotation_length_mm: f64,
        manipulability_threshold: f64,
        max_damping_mm: f64,
    ) -> Result<Self, DescriptionError> {
        for (field, v) in [
            ("velocity.rotation_length_mm", rotation_length_mm),
            (
                "velocity.manipulability_threshold",
                manipulability_threshold,
            ),
            ("velocity.max_damping_mm", max_damping_mm),
        ] {
            if !v.is_finite() {
                return Err(DescriptionError::NonFinite { field, value: v });
            }
        }
        if rotation_length_mm <= 0.0 {
            return Err(DescriptionError::NotPositive {
                field: "velocity.rotation_length_mm",
                value: rotation_length_mm,
            });
        }
        if !(0.0..1.0).contains(&manipulability_threshold) {
            return Err(DescriptionError::OutOfRange {
                field: "velocity.manipulability_threshold",
                value: manipulability_threshold,
                min: 0.0,
                max: 1.0,
            });
        }
        if max_damping_mm <= 0.0 {
            return Err(DescriptionError::NotPositive {
                field: "velocity.max_damping_mm",
                value: max_damping_mm,
            });
        }
        Ok(Self {
            rotation_length_mm,
            manipulability_threshold,
            max_damping_mm,
        })
    }
    /// Weighting length `L`, mm (per rad).
    pub const fn rotation_length_mm(&self) -> f64 {
        self.rotation_length_mm
    }
    /// `μ0`: below it the step is damped.
    pub const fn manipulability_threshold(&self) -> f64 {
        self.manipulability_threshold
    }
    /// `λ_max`, mm.
    pub const fn max_damping_mm(&self) -> f64 {
        self.max_damping_mm
    }
}

impl Default for VelocityConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// How a velocity step was solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Plain least squares by Doolittle LU of `J_wᵀJ_w` (2.70)–(2.71).
    Lu,
    /// Damped least squares near a singularity.
    DampedLeastSquares {
        /// The damping `λ` that was used, mm.
        damping_mm: f64,
    },
}

/// Joint-space result of one velocity step (no motor rates), see
/// [`Irb6::resolve_joint_velocity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointVelocity {
    /// Joint rates, rad/s.
    pub dq_rad_s: [f64; 5],
    /// `det(J_wᵀJ_w)` = product of the LU pivots, mm¹⁰ (0 when a pivot vanished).
    pub det_jtj: f64,
    /// Normalised manipulability `μ` ∈ [0, 1] (see [`VelocityConfig`]).
    pub manipulability: f64,
    /// Which solver produced `dq_rad_s`.
    pub solver: Solver,
}

/// Result of one full velocity step (joint and motor rates), see [`Irb6::resolve_velocity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityStep {
    /// Joint rates, rad/s.
    pub dq_rad_s: [f64; 5],
    /// Motor rates, motor deg/s (2.72)–(2.76).
    pub motor_rates_deg_s: [f64; 5],
    /// `det(J_wᵀJ_w)` = product of the LU pivots, mm¹⁰ (0 when a pivot vanished).
    pub det_jtj: f64,
    /// Normalised manipulability `μ` ∈ [0, 1] (see [`VelocityConfig`]).
    pub manipulability: f64,
    /// Which solver produced `dq_rad_s`.
    pub solver: Solver,
}

/// A 5×5 Doolittle LU decomposition without pivoting, in place (2.70): `A = L U`, `L` unit
/// lower triangular, `U` upper triangular, both stored in one array (row-major).
///
/// No pivoting is needed for the symmetric positive definite `JᵀJ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lu5 {
    lu: [[f64; 5]; 5],
    inv_pivot: [f64; 5],
}

impl Lu5 {
    /// Decomposes `a` (row-major) by (2.70). Fails on a zero or non-finite pivot `u_kk`.
    #[inline]
    pub fn decompose(mut a: [[f64; 5]; 5]) -> Result<Self, KinematicsError> {
        let mut inv_pivot = [0.0; 5];
        for j in 0..5 {
            // Row j of U: u_jk = a_jk − Σ_{s<j} l_js u_sk, k ≥ j.
            for k in j..5 {
                let mut v = a[j][k];
                for s in 0..j {
                    v -= a[j][s] * a[s][k];
                }
                a[j][k] = v;
            }
            // No early exit (it would keep the loop from being unrolled): a zero pivot makes
            // `inv` infinite and is reported after the loop.
            let inv = 1.0 / a[j][j];
            inv_pivot[j] = inv;
            // Column j of L: l_ij = (a_ij − Σ_{s<j} l_is u_sj) / u_jj, i > j.
            for i in j + 1..5 {
                let mut v = a[i][j];
                for s in 0..j {
                    v -= a[i][s] * a[s][j];
                }
                a[i][j] = v * inv;
            }
        }
        Self::checked(a, inv_pivot)
    }

    /// (2.70) for a **symmetric** `a` (such as `JᵀJ`): the same `L` and `U` as
    /// [`decompose`](Self::decompose), computed with half the work, because for symmetric `A`
    /// the Doolittle column `l_ij = (a_ij − Σ l_is u_sj)/u_jj` equals `u_ji / u_jj`. Only the
    /// upper triangle of `a` is read.
    #[inline(always)]
    pub fn decompose_symmetric(mut a: [[f64; 5]; 5]) -> Result<Self, KinematicsError> {
        let mut inv_pivot = [0.0; 5];
        for j in 0..5 {
            for k in j..5 {
                let mut v = a[j][k];
                for s in 0..j {
                    v -= a[j][s] * a[s][k];
                }
                a[j][k] = v;
            }
            let inv = 1.0 / a[j][j];
            inv_pivot[j] = inv;
            for i in j + 1..5 {
                a[i][j] = a[j][i] * inv;
            }
        }
        Self::checked(a, inv_pivot)
    }

    fn checked(a: [[f64; 5]; 5], inv_pivot: [f64; 5]) -> Result<Self, KinematicsError> {
        for (j, &inv) in inv_pivot.iter().enumerate() {
            let piv = a[j][j];
            if piv == 0.0 || !piv.is_finite() || !inv.is_finite() {
                return Err(KinematicsError::ZeroPivot {
                    index: j as u8,
                    value: piv,
                });
            }
        }
        Ok(Self { lu: a, inv_pivot })
    }

    /// The pivots `u_kk`.
    pub fn pivots(&self) -> [f64; 5] {
        core::array::from_fn(|k| self.lu[k][k])
    }

    /// `det A = Π u_kk`.
    #[inline]
    pub fn determinant(&self) -> f64 {
        let l = &self.lu;
        l[0][0] * l[1][1] * l[2][2] * l[3][3] * l[4][4]
    }

    /// Solves `A x = b` by forward (`L y = b`) and back (`U x = y`) substitution, i.e.
    /// `x = U⁻¹ L⁻¹ b` (2.71) without forming the inverses.
    #[inline(always)]
    pub fn solve(&self, b: &[f64; 5]) -> [f64; 5] {
        let l = &self.lu;
        let mut y = *b;
        for i in 1..5 {
            for s in 0..i {
                y[i] -= l[i][s] * y[s];
            }
        }
        for i in (0..5).rev() {
            for s in i + 1..5 {
                y[i] -= l[i][s] * y[s];
            }
            y[i] *= self.inv_pivot[i];
        }
        y
    }

    /// `A⁻¹ = U⁻¹ L⁻¹` (2.71), row-major.
    pub fn inverse(&self) -> [[f64; 5]; 5] {
        let l = &self.lu;
        // L⁻¹ (unit lower) and U⁻¹ (upper) by substitution on the identity.
        let mut li = [[0.0; 5]; 5];
        let mut ui = [[0.0; 5]; 5];
        for c in 0..5 {
            li[c][c] = 1.0;
            for i in c + 1..5 {
                let mut v = 0.0;
                for s in c..i {
                    v -= l[i][s] * li[s][c];
                }
                li[i][c] = v;
            }
            ui[c][c] = 1.0 / l[c][c];
            for i in (0..c).rev() {
                let mut v = 0.0;
                for s in i + 1..=c {
                    v -= l[i][s] * ui[s][c];
                }
                ui[i][c] = v / l[i][i];
            }
        }
        let mut inv = [[0.0; 5]; 5];
        for (i, row) in inv.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                let mut v = 0.0;
                for k in i.max(j)..5 {
                    v += ui[i][k] * li[k][j];
                }
                *x = v;
            }
        }
        inv
    }
}

/// `J_wᵀJ_w` (row-major) and `J_wᵀ W du` for weighting length `L`, from the Jacobian columns
/// (any tool offset).
#[inline]
pub(crate) fn normal_equations(
    cols: &JacobianColumns,
    du: &[f64; 6],
    l_mm: f64,
) -> ([[f64; 5]; 5], [f64; 5]) {
    let w = l_mm * l_mm;
    let col: [[f64; 6]; 5] = core::array::from_fn(|i| {
        let (li, ai) = (&cols.lin[i], &cols.ang[i]);
        [li.x, li.y, li.z, ai.x, ai.y, ai.z]
    });
    let mut a = [[0.0; 5]; 5];
    let mut b = [0.0; 5];
    for i in 0..5 {
        let ci = &col[i];
        for j in i..5 {
            let cj = &col[j];
            let v = ci[0] * cj[0]
                + ci[1] * cj[1]
                + ci[2] * cj[2]
                + w * (ci[3] * cj[3] + ci[4] * cj[4] + ci[5] * cj[5]);
            a[i][j] = v;
            a[j][i] = v;
        }
        b[i] = ci[0] * du[0]
            + ci[1] * du[1]
            + ci[2] * du[2]
            + w * (ci[3] * du[3] + ci[4] * du[4] + ci[5] * du[5]);
    }
    (a, b)
}

/// The same normal equations in closed form when the tool point lies in the arm plane (no
/// lateral tool offset), using the geometric Jacobian's structure: joint axes
/// `z0 = e_z`, `z1 = z2 = z3 = (−s1, c1, 0)`, `z4 = a`, linear columns `X·z1`,
/// `(c1 Δz_k, s1 Δz_k, −Δr_k)` and `0` (pinned against [`normal_equations`] by a unit test).
#[inline(always)]
pub(crate) fn normal_equations_planar(
    irb: &Irb6,
    c: &Chain,
    du: &[f64; 6],
    l_mm: f64,
) -> ([[f64; 5]; 5], [f64; 5]) {
    let w = l_mm * l_mm;
    let t = &c.t;
    let dh = &irb.p.dh;
    let (s1, c1) = (t.s1, t.c1);
    let x = c1 * c.p.x + s1 * c.p.y; // radial coordinate of the tool point
    let pz = c.p.z;
    // Origins (radial, height) of the joint-2, -3, -4 axes: shoulder, elbow, wrist.
    let z_sh = dh.d1_mm;
    let r_el = dh.a2_mm * t.c2();
    let z_el = z_sh - dh.a2_mm * t.s2();
    let r_wr = c.wrist_r;
    let z_wr = z_el - dh.a3_mm * t.s23;
    let dz = [pz - z_sh, pz - z_el, pz - z_wr];
    let dr = [x, x - r_el, x - r_wr];
    let mut a = [[0.0; 5]; 5];
    a[0][0] = x * x + w;
    a[0][4] = -w * t.c234;
    a[4][0] = a[0][4];
    a[4][4] = w;
    for k in 0..3 {
        for m in k..3 {
            let v = dz[k] * dz[m] + dr[k] * dr[m] + w;
            a[k + 1][m + 1] = v;
            a[m + 1][k + 1] = v;
        }
    }
    let (vx, vy, vz) = (du[0], du[1], du[2]);
    let (wx, wy, wz) = (du[3], du[4], du[5]);
    let horiz = c1 * vx + s1 * vy;
    let zh_w = -s1 * wx + c1 * wy;
    let a_w = -c1 * t.s234 * wx - s1 * t.s234 * wy - t.c234 * wz;
    let mut b = [0.0; 5];
    b[0] = x * (-s1 * vx + c1 * vy) + w * wz;
    for k in 0..3 {
        b[k + 1] = dz[k] * horiz - dr[k] * vz + w * zh_w;
    }
    b[4] = w * a_w;
    (a, b)
}

impl Irb6 {
    /// Normal equations, by the closed form when the tool point is in the arm plane.
    #[inline]
    fn normal_equations_for(
        &self,
        c: &Chain,
        du: &[f64; 6],
        l_mm: f64,
    ) -> ([[f64; 5]; 5], [f64; 5]) {
        let t = self.p.tool_offset_mm;
        if t[0] == 0.0 && t[1] == 0.0 {
            normal_equations_planar(self, c, du, l_mm)
        } else {
            normal_equations(&self.jacobian_columns(c), du, l_mm)
        }
    }

    /// `L⁴ a2² a3² (R² + L²)`: the normaliser of the manipulability, mm¹⁰.
    #[inline]
    fn det_reference(&self, l_mm: f64) -> f64 {
        let dh = &self.p.dh;
        let r = self.reach_mm();
        let l2 = l_mm * l_mm;
        l2 * l2 * dh.a2_mm * dh.a2_mm * dh.a3_mm * dh.a3_mm * (r * r + l2)
    }

    /// Closed form of `det(J_wᵀJ_w)` (mm¹⁰), derived in the arm-plane frame where `J_w` splits
    /// into a 3×2 block (joints 1, 5) and a square 3×3 block (joints 2–4):
    ///
    /// `det = L⁴ a2² a3² sin²θ3 (X² + L² sin²θ234)`, with `θ3 = q3 + π/2`,
    /// `θ234 = q2 + q3 + q4 − π/2` and `X` the tool point's radial distance from the base axis.
    ///
    /// Singular exactly when the elbow is stretched or folded (`q3 = ∓90°`), or the tool point
    /// is on the base axis with a vertical approach. Valid when the tool offset lies along the
    /// approach axis (`tool_offset_mm[0] = tool_offset_mm[1] = 0`); `None` otherwise.
    pub fn jtj_determinant_closed_form(
        &self,
        q_rad: &[f64; 5],
        rotation_length_mm: f64,
    ) -> Option<f64> {
        let t = self.p.tool_offset_mm;
        if t[0] != 0.0 || t[1] != 0.0 || !math::all_finite(q_rad) {
            return None;
        }
        let c = self.chain_for_jacobian(q_rad);
        let dh = &self.p.dh;
        let x = c.t.c1 * c.p.x + c.t.s1 * c.p.y;
        let s3 = math::sin_cos(q_rad[2]).1; // sin θ3 = cos q3
        let s234 = c.t.s234;
        let l2 = rotation_length_mm * rotation_length_mm;
        Some(
            l2 * l2
                * dh.a2_mm
                * dh.a2_mm
                * dh.a3_mm
                * dh.a3_mm
                * s3
                * s3
                * (x * x + l2 * s234 * s234),
        )
    }

    /// Normalised manipulability `μ` at `q_rad` (see [`VelocityConfig`]), from the LU pivots.
    pub fn manipulability(
        &self,
        q_rad: &[f64; 5],
        config: &VelocityConfig,
    ) -> Result<f64, KinematicsError> {
        check_finite("q_rad", q_rad)?;
        let c = self.chain_for_jacobian(q_rad);
        let (a, _) = self.normal_equations_for(&c, &[0.0; 6], config.rotation_length_mm);
        let det = Lu5::decompose_symmetric(a)
            .map(|lu| lu.determinant())
            .unwrap_or(0.0);
        Ok(self.mu_from_det(det, config.rotation_length_mm))
    }

    #[inline]
    fn mu_from_det(&self, det: f64, l_mm: f64) -> f64 {
        let r = det.max(0.0) / self.det_reference(l_mm);
        if r.is_finite() { math::sqrt(r) } else { 0.0 }
    }

    /// Joint-space velocity step: Cartesian velocity `du = [vx, vy, vz (mm/s), ωx, ωy, ωz
    /// (rad/s)]` (tool point, base axes) → joint rates (rad/s).
    ///
    /// Solves the weighted (2.69) through the Doolittle LU (2.70)–(2.71) of `J_wᵀJ_w`; reports
    /// `det(J_wᵀJ_w)` from the pivots and the manipulability; near a singularity (or on a zero
    /// pivot) it falls back to damped least squares and says so in [`JointVelocity::solver`].
    /// Defined for every finite `q` (also beyond the linkage dead points, unlike
    /// [`resolve_velocity`](Self::resolve_velocity)). Never returns NaN.
    pub fn resolve_joint_velocity(
        &self,
        q_rad: &[f64; 5],
        du: &[f64; 6],
        config: &VelocityConfig,
    ) -> Result<JointVelocity, KinematicsError> {
        check_finite("q_rad", q_rad)?;
        check_finite("du", du)?;
        let c = self.chain(q_rad);
        self.solve_step(&c, du, config)
    }

    /// One full velocity step: [`resolve_joint_velocity`](Self::resolve_joint_velocity), then the
    /// motor rates (motor deg/s) of (2.72)–(2.76) ([`motor_rates_deg_s`](Self::motor_rates_deg_s)),
    /// sharing the trigonometry. Errors additionally when a screw linkage is at its dead point.
    pub fn resolve_velocity(
        &self,
        q_rad: &[f64; 5],
        du: &[f64; 6],
        config: &VelocityConfig,
    ) -> Result<VelocityStep, KinematicsError> {
        check_finite("q_rad", q_rad)?;
        check_finite("du", du)?;
        let c = self.chain_for_jacobian(q_rad);
        let t = &c.t;
        let gains = self.screw_rate_gains(q_rad, t.sq2, t.cq2, t.s23, t.c23)?;
        let j = self.solve_step(&c, du, config)?;
        let motor = self.apply_motor_rates(gains, &j.dq_rad_s)?;
        Ok(VelocityStep {
            dq_rad_s: j.dq_rad_s,
            motor_rates_deg_s: motor,
            det_jtj: j.det_jtj,
            manipulability: j.manipulability,
            solver: j.solver,
        })
    }

    #[inline]
    fn solve_step(
        &self,
        c: &Chain,
        du: &[f64; 6],
        config: &VelocityConfig,
    ) -> Result<JointVelocity, KinematicsError> {
        let l_mm = config.rotation_length_mm;
        let (a, b) = self.normal_equations_for(c, du, l_mm);
        let lu = Lu5::decompose_symmetric(a);
        let det = match &lu {
            Ok(lu) => lu.determinant(),
            Err(_) => 0.0,
        };
        let mu = self.mu_from_det(det, l_mm);
        let mu0 = config.manipulability_threshold;
        let mut plain = None;
        if let Ok(lu) = &lu {
            if mu >= mu0 {
                let dq = lu.solve(&b);
                if math::all_finite(&dq) {
                    plain = Some(dq);
                }
            }
        }
        let (dq, solver) = match plain {
            Some(dq) => (dq, Solver::Lu),
            None => {
                let ratio = if mu0 > 0.0 { (mu / mu0).min(1.0) } else { 0.0 };
                let lam_max = config.max_damping_mm;
                // λ never below 1e-4 λ_max, so that the damped matrix is safely positive
                // definite even when the plain LU failed at μ ≥ μ0.
                let lam = lam_max * (1.0 - ratio);
                let lam2 = (lam * lam).max(1e-8 * lam_max * lam_max);
                let mut ad = a;
                for (k, row) in ad.iter_mut().enumerate() {
                    row[k] += lam2;
                }
                let lu =
                    Lu5::decompose_symmetric(ad).map_err(|_| KinematicsError::NumericalFailure)?;
                let dq = lu.solve(&b);
                if !math::all_finite(&dq) {
                    return Err(KinematicsError::NumericalFailure);
                }
                (
                    dq,
                    Solver::DampedLeastSquares {
                        damping_mm: math::sqrt(lam2),
                    },
                )
            }
        };
        Ok(JointVelocity {
            dq_rad_s: dq,
            det_jtj: det,
            manipulability: mu,
            solver,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_doolittle_equals_the_general_one() {
        let robot = Irb6::DEFAULT;
        for i in 0..50 {
            let q = [
                0.1 * i as f64,
                0.3 - 0.01 * i as f64,
                0.2,
                -0.5 + 0.02 * i as f64,
                1.0,
            ];
            let c = robot.chain_for_jacobian(&q);
            let (a, _) = normal_equations_planar(&robot, &c, &[0.0; 6], 500.0);
            let g = Lu5::decompose(a).unwrap();
            let s = Lu5::decompose_symmetric(a).unwrap();
            for r in 0..5 {
                for k in 0..5 {
                    let tol = 1e-12 * (1.0 + g.lu[r][k].abs());
                    assert!((g.lu[r][k] - s.lu[r][k]).abs() <= tol, "{r}{k}");
                }
            }
        }
    }

    #[test]
    fn planar_normal_equations_equal_the_generic_ones() {
        let robots = [
            Irb6::DEFAULT,
            Irb6::DEFAULT
                .with_tool_offset_mm([0.0, 0.0, 75.0])
                .unwrap_or(Irb6::DEFAULT),
        ];
        for (k, robot) in robots.into_iter().enumerate() {
            let k = k as u32;
            for i in 0..200 {
                // Deterministic spread of joint angles over (−π, π).
                let f = |m: u32| {
                    (((i * 7919 + m * 104_729 + k) % 6283) as f64) * 1e-3 - crate::math::PI
                };
                let q = [f(1), f(2), f(3), f(4), f(5)];
                let du = [f(6), f(7), f(8), f(9) * 1e-2, f(10) * 1e-2, f(11) * 1e-2];
                let c = robot.chain_for_jacobian(&q);
                for l in [1.0, 500.0] {
                    let (a1, b1) = normal_equations(&robot.jacobian_columns(&c), &du, l);
                    let (a2, b2) = normal_equations_planar(&robot, &c, &du, l);
                    let scale = a1[0][0].abs() + a1[1][1].abs() + 1.0;
                    for r in 0..5 {
                        assert!((b1[r] - b2[r]).abs() <= 1e-9 * (1.0 + b1[r].abs()) * scale);
                        for s in 0..5 {
                            assert!((a1[r][s] - a2[r][s]).abs() <= 1e-12 * scale, "{r}{s}");
                        }
                    }
                }
            }
        }
    }
}
