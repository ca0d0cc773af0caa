//! The thesis's 1-DOF chain (4.1)–(4.4): joint 3 alone moves the tool along z (joint 2 at 0,
//! wrist pitch held absolute by the parallelogram), used by the §4/§5.1 experiments.
//!
//! `X` is the tool's displacement `a3 sin q3` in mm; with `q2 = 0` and `q2 + q3 + q4`
//! constant it is the *downward* displacement from the home height (`p_z` of (2.28) falls by
//! `a3 sin q3`). Motor angles are **motor radians** here, as in (4.2)–(4.3).
//!
//! [`printed`] has the equations exactly as printed (with their errata, for comparison);
//! [`OneDof`] is the corrected chain, consistent with the full model of [`Irb6`].

use crate::description::{Irb6, ScrewLinkage};
use crate::error::KinematicsError;
use crate::math::{self, PI, RAD_PER_DEG};

/// (4.1)–(4.4) as printed. Known errata (SPEC): the constants are chapter-2 constants in
/// motor radians (`0.79 ≈ 180/(72π) = 0.7958`, truncated; `108994.3 ≈ 69020.61·(72π/180)²`,
/// `125550.1 ≈ 79504.58·(72π/180)²`), `273.3` should be `237.3 ≈ 188.78·72π/180`, the
/// `1.545 rad` offset is inconsistent with (4.1)/(4.4) (`ψ30 = 0.882 rad` would be), and
/// (4.3) never subtracts it, so (4.3)∘(4.2) maps 0 mm to ≈ 649 mm.
pub mod printed {
    use super::*;

    /// `670` of (4.1)/(4.4), mm.
    pub const A3_MM: f64 = 670.0;
    /// `108994.3` of (4.2), mm²·(motor rad/mm)².
    pub const K_4_2: f64 = 108994.3;
    /// `125550.1` of (4.2).
    pub const C_4_2: f64 = 125550.1;
    /// `1.545` of (4.2), rad.
    pub const OFFSET_4_2_RAD: f64 = 1.545;
    /// `273.3` of (4.2), motor rad (transposed digits of 237.3).
    pub const L0_4_2: f64 = 273.3;
    /// `0.79` of (4.3), mm per motor rad (truncated 0.7958).
    pub const MM_PER_MOTOR_RAD_4_3: f64 = 0.79;
    /// `188.8` of (4.3), mm.
    pub const L0_4_3_MM: f64 = 188.8;
    /// `79504.6` of (4.3), mm².
    pub const C_4_3_MM2: f64 = 79504.6;
    /// `69020.61` of (4.3), mm².
    pub const K_4_3_MM2: f64 = 69020.61;

    /// (4.1) `qc = asin(Xc / 670)`, rad.
    pub fn x_mm_to_q_rad(x_mm: f64) -> Result<f64, KinematicsError> {
        asin_checked(x_mm, A3_MM)
    }
    /// (4.2) `Mc = √(−108994.3 cos(qc + 1.545) + 125550.1) − 273.3`, motor rad.
    pub fn q_rad_to_motor_rad(q_rad: f64) -> Result<f64, KinematicsError> {
        finite("q_rad", q_rad)?;
        let (_, c) = math::sin_cos(q_rad + OFFSET_4_2_RAD);
        Ok(math::sqrt(-K_4_2 * c + C_4_2) - L0_4_2)
    }
    /// (4.3) `qm = acos(((0.79 Mm + 188.8)² − 79504.6) / (−69020.61))`, rad.
    pub fn motor_rad_to_q_rad(m_rad: f64) -> Result<f64, KinematicsError> {
        finite("m_rad", m_rad)?;
        let l = MM_PER_MOTOR_RAD_4_3 * m_rad + L0_4_3_MM;
        let x = (l * l - C_4_3_MM2) / -K_4_3_MM2;
        if !(-1.0..=1.0).contains(&x) || l < 0.0 {
            let reach = |s: f64| math::sqrt(C_4_3_MM2 + s * K_4_3_MM2);
            return Err(KinematicsError::ScrewOutOfReach {
                joint: 3,
                length_mm: l,
                min_mm: reach(-1.0),
                max_mm: reach(1.0),
            });
        }
        Ok(math::acos(x))
    }
    /// (4.4) `Xm = 670 sin qm`, mm.
    pub fn q_rad_to_x_mm(q_rad: f64) -> Result<f64, KinematicsError> {
        finite("q_rad", q_rad)?;
        Ok(A3_MM * math::sin_cos(q_rad).0)
    }
    /// (4.1) then (4.2).
    pub fn x_mm_to_motor_rad(x_mm: f64) -> Result<f64, KinematicsError> {
        q_rad_to_motor_rad(x_mm_to_q_rad(x_mm)?)
    }
    /// (4.3) then (4.4).
    pub fn motor_rad_to_x_mm(m_rad: f64) -> Result<f64, KinematicsError> {
        q_rad_to_x_mm(motor_rad_to_q_rad(m_rad)?)
    }
}

fn finite(input: &'static str, v: f64) -> Result<(), KinematicsError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::NonFinite {
            input,
            index: 0,
            value: v,
        })
    }
}

fn asin_checked(x_mm: f64, a_mm: f64) -> Result<f64, KinematicsError> {
    finite("x_mm", x_mm)?;
    let s = x_mm / a_mm;
    if !(-1.0..=1.0).contains(&s) {
        return Err(KinematicsError::OutOfStroke {
            x_mm,
            max_abs_mm: a_mm,
        });
    }
    Ok(math::asin(s))
}

/// The corrected 1-DOF chain, built from a robot description: joint 3's linkage (2.13)–(2.16)
/// with `q2 = 0` (so `ψ3 = q3 + ψ30`), the forearm length `a3`, and motor radians
/// (`M[rad] = k3·π/180 · (l3 − l30)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneDof {
    a3_mm: f64,
    motor_rad_per_mm: f64,
    linkage: ScrewLinkage,
}

impl OneDof {
    /// The chain of `robot` (its `a3`, `k3` and joint-3 linkage).
    pub fn new(robot: &Irb6) -> Self {
        Self {
            a3_mm: robot.dh().a3_mm,
            motor_rad_per_mm: robot.gears().k3_motor_deg_per_mm * RAD_PER_DEG,
            linkage: robot.linkage().joint3,
        }
    }
    /// Motor radians per mm of screw travel (`72π/180 = 1.2566` by default).
    pub fn motor_rad_per_mm(&self) -> f64 {
        self.motor_rad_per_mm
    }
    /// (4.1) `q = asin(X / a3)`, rad.
    pub fn x_mm_to_q_rad(&self, x_mm: f64) -> Result<f64, KinematicsError> {
        asin_checked(x_mm, self.a3_mm)
    }
    /// (4.4) `X = a3 sin q`, mm.
    pub fn q_rad_to_x_mm(&self, q_rad: f64) -> Result<f64, KinematicsError> {
        finite("q_rad", q_rad)?;
        Ok(self.a3_mm * math::sin_cos(q_rad).0)
    }
    /// Corrected (4.2): `M = κ (√(a'²+d'² − 2a'd' cos(q + ψ30)) − l30)`, motor rad.
    pub fn q_rad_to_motor_rad(&self, q_rad: f64) -> Result<f64, KinematicsError> {
        finite("q_rad", q_rad)?;
        let psi = q_rad + self.linkage.psi0_rad();
        if !(psi > 0.0 && psi < PI) {
            return Err(KinematicsError::LinkageDeadPoint {
                joint: 3,
                psi_deg: psi / RAD_PER_DEG,
            });
        }
        let (_, c) = math::sin_cos(psi);
        Ok(self.motor_rad_per_mm * (self.linkage.length_mm_from_cos(c) - self.linkage.l0_mm()))
    }
    /// Corrected (4.3): `q = acos(((M/κ + l30)² − (a'²+d'²)) / (−2a'd')) − ψ30`, rad.
    pub fn motor_rad_to_q_rad(&self, m_rad: f64) -> Result<f64, KinematicsError> {
        finite("m_rad", m_rad)?;
        let l = m_rad / self.motor_rad_per_mm + self.linkage.l0_mm();
        let psi =
            self.linkage
                .psi_rad(l)
                .map_err(|length_mm| KinematicsError::ScrewOutOfReach {
                    joint: 3,
                    length_mm,
                    min_mm: self.linkage.min_length_mm(),
                    max_mm: self.linkage.max_length_mm(),
                })?;
        Ok(psi - self.linkage.psi0_rad())
    }
    /// Corrected (4.1)+(4.2): displacement (mm) → motor angle (motor rad).
    pub fn x_mm_to_motor_rad(&self, x_mm: f64) -> Result<f64, KinematicsError> {
        self.q_rad_to_motor_rad(self.x_mm_to_q_rad(x_mm)?)
    }
    /// Corrected (4.3)+(4.4): motor angle (motor rad) → displacement (mm).
    pub fn motor_rad_to_x_mm(&self, m_rad: f64) -> Result<f64, KinematicsError> {
        self.q_rad_to_x_mm(self.motor_rad_to_q_rad(m_rad)?)
    }
}

impl Default for OneDof {
    fn default() -> Self {
        Self::new(&Irb6::DEFAULT)
    }
}
