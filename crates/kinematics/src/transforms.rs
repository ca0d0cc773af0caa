//! Motor ↔ joint transforms (2.5)–(2.19), (2.58)–(2.62) and the motor-rate transforms
//! (2.72)–(2.76).
//!
//! Motor angles `M` are motor-shaft degrees (as in the thesis). Joint angles are the thesis's
//! `q` (zero at Fig. 2.9); the `_deg` functions take/return degrees, the others radians.

use crate::description::{Irb6, ScrewLinkage};
use crate::error::{KinematicsError, check_finite};
use crate::math::{self, DEG_PER_RAD, PI, RAD_PER_DEG};

impl ScrewLinkage {
    /// Linkage angle ψ (rad) for screw length `l` (mm), (2.9)/(2.14) with the `l²` numerator
    /// (erratum of (2.9)). `Err(length)` when the `acos` argument leaves [−1, 1].
    #[inline]
    pub(crate) fn psi_rad(&self, l_mm: f64) -> Result<f64, f64> {
        let x = (l_mm * l_mm - self.sum_sq_mm2()) / (-self.two_ad_mm2());
        if (-1.0..=1.0).contains(&x) && l_mm >= 0.0 {
            Ok(math::acos(x))
        } else {
            Err(l_mm)
        }
    }

    /// Screw length (mm) for linkage angle ψ given as (cos ψ), the law of cosines.
    #[inline]
    pub(crate) fn length_mm_from_cos(&self, cos_psi: f64) -> f64 {
        math::sqrt(self.sum_sq_mm2() - self.two_ad_mm2() * cos_psi)
    }
}

#[inline]
fn reach_error(joint: u8, l: &ScrewLinkage, length_mm: f64) -> KinematicsError {
    KinematicsError::ScrewOutOfReach {
        joint,
        length_mm,
        min_mm: l.min_length_mm(),
        max_mm: l.max_length_mm(),
    }
}

/// `ψ = q + ψ0` must stay strictly inside (0, π): there the screw length is a strictly
/// increasing function of ψ and joint → motor is invertible.
#[inline]
fn check_psi(joint: u8, psi_rad: f64) -> Result<(), KinematicsError> {
    if psi_rad > 0.0 && psi_rad < PI {
        Ok(())
    } else {
        Err(KinematicsError::LinkageDeadPoint {
            joint,
            psi_deg: psi_rad * DEG_PER_RAD,
        })
    }
}

impl Irb6 {
    /// Motor angles (motor degrees) → joint angles (rad): (2.5), (2.8)–(2.10), (2.13)–(2.16),
    /// (2.17), (2.19).
    ///
    /// Errors: non-finite input; a screw length outside its linkage's reach.
    pub fn motor_deg_to_joint_rad(&self, m_deg: &[f64; 5]) -> Result<[f64; 5], KinematicsError> {
        check_finite("m_deg", m_deg)?;
        let g = &self.p.gears;
        let lk = &self.p.linkage;
        // (2.5)
        let q1 = -m_deg[0] / g.k1_motor_deg_per_joint_deg * RAD_PER_DEG;
        // (2.8)–(2.10): q2 = ψ2 + φ2 + Ω2 − 180° = ψ2 − ψ20
        let l2 = m_deg[1] / g.k2_motor_deg_per_mm + lk.joint2.l0_mm();
        let psi2 = lk
            .joint2
            .psi_rad(l2)
            .map_err(|l| reach_error(2, &lk.joint2, l))?;
        let q2 = psi2 - lk.joint2.psi0_rad();
        // (2.13)–(2.16): q3 = ψ3 + φ3 − q2 − 90° = ψ3 − ψ30 − q2
        let l3 = m_deg[2] / g.k3_motor_deg_per_mm + lk.joint3.l0_mm();
        let psi3 = lk
            .joint3
            .psi_rad(l3)
            .map_err(|l| reach_error(3, &lk.joint3, l))?;
        let q23 = psi3 - lk.joint3.psi0_rad();
        let q3 = q23 - q2;
        // (2.17): the wrist pitch is absolute, q2 + q3 + q4 = −M4/128
        let q234 = -m_deg[3] / g.k4_motor_deg_per_joint_deg * RAD_PER_DEG;
        let q4 = q234 - q23;
        // (2.19)
        let q5 =
            m_deg[4] / g.k5_motor_deg_per_joint_deg * RAD_PER_DEG + g.k5b_wrist_coupling * q234;
        let q = [q1, q2, q3, q4, q5];
        if math::all_finite(&q) {
            Ok(q)
        } else {
            Err(KinematicsError::NumericalFailure)
        }
    }

    /// Motor angles (motor degrees) → joint angles (degrees). See
    /// [`motor_deg_to_joint_rad`](Self::motor_deg_to_joint_rad).
    pub fn motor_to_joint_deg(&self, m_deg: &[f64; 5]) -> Result<[f64; 5], KinematicsError> {
        self.motor_deg_to_joint_rad(m_deg)
            .map(|q| q.map(|x| x * DEG_PER_RAD))
    }

    /// Joint angles (rad) → motor angles (motor degrees): (2.58)–(2.62), errata of (2.59)
    /// (`79519.52`) and (2.60) (`69020.61`, `188.78`) resolved through the linkage constants.
    ///
    /// Errors: non-finite input; a linkage at or past its dead point (`q2 + ψ20` or
    /// `q2 + q3 + ψ30` outside (0°, 180°)).
    pub fn joint_rad_to_motor_deg(&self, q_rad: &[f64; 5]) -> Result<[f64; 5], KinematicsError> {
        check_finite("q_rad", q_rad)?;
        let g = &self.p.gears;
        let lk = &self.p.linkage;
        let [q1, q2, q3, q4, q5] = *q_rad;
        let q23 = q2 + q3;
        let q234 = q23 + q4;
        let psi2 = q2 + lk.joint2.psi0_rad();
        check_psi(2, psi2)?;
        let psi3 = q23 + lk.joint3.psi0_rad();
        check_psi(3, psi3)?;
        let (_, c2) = math::sin_cos(psi2);
        let (_, c3) = math::sin_cos(psi3);
        let m = [
            // (2.58)
            -g.k1_motor_deg_per_joint_deg * q1 * DEG_PER_RAD,
            // (2.59) corrected
            g.k2_motor_deg_per_mm * (lk.joint2.length_mm_from_cos(c2) - lk.joint2.l0_mm()),
            // (2.60) corrected
            g.k3_motor_deg_per_mm * (lk.joint3.length_mm_from_cos(c3) - lk.joint3.l0_mm()),
            // (2.61)
            -g.k4_motor_deg_per_joint_deg * q234 * DEG_PER_RAD,
            // (2.62)
            g.k5_motor_deg_per_joint_deg * (q5 - g.k5b_wrist_coupling * q234) * DEG_PER_RAD,
        ];
        if math::all_finite(&m) {
            Ok(m)
        } else {
            Err(KinematicsError::NumericalFailure)
        }
    }

    /// Joint angles (degrees) → motor angles (motor degrees). See
    /// [`joint_rad_to_motor_deg`](Self::joint_rad_to_motor_deg).
    pub fn joint_to_motor_deg(&self, q_deg: &[f64; 5]) -> Result<[f64; 5], KinematicsError> {
        check_finite("q_deg", q_deg)?;
        self.joint_rad_to_motor_deg(&q_deg.map(|x| x * RAD_PER_DEG))
    }

    /// Motor rates (motor deg/s) from joint rates (rad/s) at `q_rad`: the analytic derivative
    /// of [`joint_rad_to_motor_deg`](Self::joint_rad_to_motor_deg), i.e. (2.72)–(2.76) made
    /// unit-consistent: `dM1 = −158·(180/π)·dq1`, `dM2 = k2 · (2a'd' sin ψ2 / 2 l2) · dq2`,
    /// `dM3 = k3 · (2a'd' sin ψ3 / 2 l3) · (dq2 + dq3)`, `dM4 = −128·(180/π)·(dq2+dq3+dq4)`,
    /// `dM5 = 76·(180/π)·(dq5 − k5B (dq2+dq3+dq4))`.
    pub fn motor_rates_deg_s(
        &self,
        q_rad: &[f64; 5],
        dq_rad_s: &[f64; 5],
    ) -> Result<[f64; 5], KinematicsError> {
        check_finite("q_rad", q_rad)?;
        check_finite("dq_rad_s", dq_rad_s)?;
        let (s2, c2) = math::sin_cos(q_rad[1]);
        let (s23, c23) = math::sin_cos(q_rad[1] + q_rad[2]);
        self.motor_rates_from_trig(q_rad, s2, c2, s23, c23, dq_rad_s)
    }

    /// Motor rates given `sin/cos q2` and `sin/cos (q2 + q3)` (shared with the Jacobian).
    #[inline]
    pub(crate) fn motor_rates_from_trig(
        &self,
        q_rad: &[f64; 5],
        sq2: f64,
        cq2: f64,
        sq23: f64,
        cq23: f64,
        dq: &[f64; 5],
    ) -> Result<[f64; 5], KinematicsError> {
        let gains = self.screw_rate_gains(q_rad, sq2, cq2, sq23, cq23)?;
        self.apply_motor_rates(gains, dq)
    }

    /// `dl/dψ = 2a'd' sin ψ / (2 l)` (mm/rad) of both screws; independent of the joint rates, so
    /// the velocity step computes it while the LU runs.
    #[inline(always)]
    pub(crate) fn screw_rate_gains(
        &self,
        q_rad: &[f64; 5],
        sq2: f64,
        cq2: f64,
        sq23: f64,
        cq23: f64,
    ) -> Result<(f64, f64), KinematicsError> {
        let lk = &self.p.linkage;
        check_psi(2, q_rad[1] + lk.joint2.psi0_rad())?;
        check_psi(3, q_rad[1] + q_rad[2] + lk.joint3.psi0_rad())?;
        let (j2, j3) = (&lk.joint2, &lk.joint3);
        // ψ = q + ψ0 by angle addition (no extra trig).
        let cos_psi2 = cq2 * j2.cos_psi0() - sq2 * j2.sin_psi0();
        let sin_psi2 = sq2 * j2.cos_psi0() + cq2 * j2.sin_psi0();
        let cos_psi3 = cq23 * j3.cos_psi0() - sq23 * j3.sin_psi0();
        let sin_psi3 = sq23 * j3.cos_psi0() + cq23 * j3.sin_psi0();
        let l2 = j2.length_mm_from_cos(cos_psi2);
        let l3 = j3.length_mm_from_cos(cos_psi3);
        Ok((
            0.5 * j2.two_ad_mm2() * sin_psi2 / l2,
            0.5 * j3.two_ad_mm2() * sin_psi3 / l3,
        ))
    }

    /// (2.72)–(2.76), unit-consistent, from the screw gains and the joint rates (rad/s).
    #[inline(always)]
    pub(crate) fn apply_motor_rates(
        &self,
        (dl2, dl3): (f64, f64),
        dq: &[f64; 5],
    ) -> Result<[f64; 5], KinematicsError> {
        let g = &self.p.gears;
        let dq23 = dq[1] + dq[2];
        let dq234 = dq23 + dq[3];
        let r = [
            -g.k1_motor_deg_per_joint_deg * DEG_PER_RAD * dq[0],
            g.k2_motor_deg_per_mm * dl2 * dq[1],
            g.k3_motor_deg_per_mm * dl3 * dq23,
            -g.k4_motor_deg_per_joint_deg * DEG_PER_RAD * dq234,
            g.k5_motor_deg_per_joint_deg * DEG_PER_RAD * (dq[4] - g.k5b_wrist_coupling * dq234),
        ];
        if math::all_finite(&r) {
            Ok(r)
        } else {
            Err(KinematicsError::NumericalFailure)
        }
    }

    /// Checks `q_rad` against the joint ranges and the linkage dead points (the placeholder
    /// ranges of docs/reference/hardware.md allow `q2 + q3 < −50.54°`, where joint 3's linkage folds over).
    pub fn check_joint_limits(&self, q_rad: &[f64; 5]) -> Result<(), KinematicsError> {
        check_finite("q_rad", q_rad)?;
        let l = &self.p.limits;
        for (j, &v) in q_rad.iter().enumerate() {
            if v < l.min_rad[j] || v > l.max_rad[j] {
                return Err(KinematicsError::JointLimit {
                    joint: j as u8 + 1,
                    value_rad: v,
                    min_rad: l.min_rad[j],
                    max_rad: l.max_rad[j],
                });
            }
        }
        check_psi(2, q_rad[1] + self.p.linkage.joint2.psi0_rad())?;
        check_psi(3, q_rad[1] + q_rad[2] + self.p.linkage.joint3.psi0_rad())?;
        Ok(())
    }

    /// True when [`check_joint_limits`](Self::check_joint_limits) passes.
    pub fn within_limits(&self, q_rad: &[f64; 5]) -> bool {
        self.check_joint_limits(q_rad).is_ok()
    }
}
