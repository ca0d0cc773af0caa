//! The validated robot description: DH lengths, tool offset, gear ratios, screw-linkage
//! constants and joint ranges.

use crate::error::DescriptionError;
use crate::math::{self, RAD_PER_DEG};

/// Denavit–Hartenberg lengths of Table 2.1, mm.
///
/// The thesis gives them only as symbols; `a3 = 670 mm` follows from (4.1)/(4.4), the other
/// three are the project's documented estimates (SPEC "Values this project uses", UNVERIFIED).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhLengths {
    /// Base height `d1` (joint 1 offset along z0), mm.
    pub d1_mm: f64,
    /// Upper-arm length `a2` (joint 2 → joint 3), mm.
    pub a2_mm: f64,
    /// Forearm length `a3` (joint 3 → wrist pitch joint 4), mm.
    pub a3_mm: f64,
    /// Wrist-to-flange distance `d5` along the approach vector, mm.
    pub d5_mm: f64,
}

impl DhLengths {
    /// `d1 = 700, a2 = 450, a3 = 670, d5 = 95` mm.
    pub const DEFAULT: Self = Self {
        d1_mm: 700.0,
        a2_mm: 450.0,
        a3_mm: 670.0,
        d5_mm: 95.0,
    };
}

/// Transmission constants of the motor → joint transforms (2.5)–(2.19). Motor angles are in
/// motor degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearRatios {
    /// `q1 = −M1 / k1` (2.5): motor degrees per joint-1 degree (158).
    pub k1_motor_deg_per_joint_deg: f64,
    /// `l2 = M2 / k2 + l20` (2.8): motor degrees per mm of screw travel (72, i.e. 5 mm/rev).
    pub k2_motor_deg_per_mm: f64,
    /// `l3 = M3 / k3 + l30` (2.13): motor degrees per mm of screw travel (72).
    pub k3_motor_deg_per_mm: f64,
    /// `q4 = −M4 / k4 − q3 − q2` (2.17): motor degrees per joint-4 degree (128).
    pub k4_motor_deg_per_joint_deg: f64,
    /// `q5 = M5 / k5 + k5B (q4 + q3 + q2)` (2.19): motor degrees per joint-5 degree (76).
    pub k5_motor_deg_per_joint_deg: f64,
    /// Wrist coupling `k5B` of (2.18)–(2.19) (1.6842, as printed; dimensionless).
    pub k5b_wrist_coupling: f64,
}

impl GearRatios {
    /// The thesis's ratios (2.5)–(2.19).
    pub const THESIS: Self = Self {
        k1_motor_deg_per_joint_deg: 158.0,
        k2_motor_deg_per_mm: 72.0,
        k3_motor_deg_per_mm: 72.0,
        k4_motor_deg_per_joint_deg: 128.0,
        k5_motor_deg_per_joint_deg: 76.0,
        k5b_wrist_coupling: 1.6842,
    };
}

/// One screw linkage (joint 2: Fig. 2.7, joint 3: Fig. 2.8): a triangle with two fixed sides
/// `a'`, `d'` and the screw `l` between their ends, so `l² = a'² + d'² − 2 a' d' cos ψ`
/// (law of cosines, (2.7)/(2.12)), and the joint angle is `ψ − ψ0` (joint 3: absolute forearm
/// angle `q2 + q3 = ψ3 − ψ30`, (2.16)).
///
/// Stored as the numbers the thesis prints: `a'² + d'²`, `2 a' d'`, `ψ0` and the screw length at
/// joint zero `l0`. Construct with [`ScrewLinkage::new`] (validating) or take one of the sets
/// of [`LinkageConstants`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScrewLinkage {
    sum_sq_mm2: f64,
    two_ad_mm2: f64,
    psi0_deg: f64,
    l0_mm: f64,
    // Caches (derived from psi0_deg).
    psi0_rad: f64,
    cos_psi0: f64,
    sin_psi0: f64,
}

impl ScrewLinkage {
    /// Validating constructor: `a'² + d'²` and `2 a' d'` in mm², `ψ0` in degrees, `l0` in mm.
    ///
    /// Requires finite values, `0 < 2a'd' ≤ a'² + d'²`, `0° < ψ0 < 180°`, and `l0` within the
    /// triangle's reach `[√(a'²+d'²−2a'd'), √(a'²+d'²+2a'd')]`.
    pub fn new(
        sum_sq_mm2: f64,
        two_ad_mm2: f64,
        psi0_deg: f64,
        l0_mm: f64,
    ) -> Result<Self, DescriptionError> {
        for (field, v) in [
            ("linkage.sum_sq_mm2", sum_sq_mm2),
            ("linkage.two_ad_mm2", two_ad_mm2),
            ("linkage.psi0_deg", psi0_deg),
            ("linkage.l0_mm", l0_mm),
        ] {
            if !v.is_finite() {
                return Err(DescriptionError::NonFinite { field, value: v });
            }
        }
        if sum_sq_mm2 <= 0.0 {
            return Err(DescriptionError::NotPositive {
                field: "linkage.sum_sq_mm2",
                value: sum_sq_mm2,
            });
        }
        if two_ad_mm2 <= 0.0 || two_ad_mm2 > sum_sq_mm2 {
            return Err(DescriptionError::OutOfRange {
                field: "linkage.two_ad_mm2",
                value: two_ad_mm2,
                min: 0.0,
                max: sum_sq_mm2,
            });
        }
        if psi0_deg <= 0.0 || psi0_deg >= 180.0 {
            return Err(DescriptionError::OutOfRange {
                field: "linkage.psi0_deg",
                value: psi0_deg,
                min: 0.0,
                max: 180.0,
            });
        }
        let min = math::sqrt(sum_sq_mm2 - two_ad_mm2);
        let max = math::sqrt(sum_sq_mm2 + two_ad_mm2);
        if !(l0_mm > min && l0_mm < max) {
            return Err(DescriptionError::OutOfRange {
                field: "linkage.l0_mm",
                value: l0_mm,
                min,
                max,
            });
        }
        let psi0_rad = psi0_deg * RAD_PER_DEG;
        let (sin_psi0, cos_psi0) = math::sin_cos(psi0_rad);
        Ok(Self {
            sum_sq_mm2,
            two_ad_mm2,
            psi0_deg,
            l0_mm,
            psi0_rad,
            cos_psi0,
            sin_psi0,
        })
    }

    /// From the triangle's sides `a'`, `d'` (mm) and `ψ0` (deg), with `l0` recomputed by the law
    /// of cosines so that the motor angle 0 maps to joint angle 0 exactly.
    pub fn from_sides(a_mm: f64, d_mm: f64, psi0_deg: f64) -> Result<Self, DescriptionError> {
        if !(a_mm.is_finite() && a_mm > 0.0) {
            return Err(DescriptionError::NotPositive {
                field: "linkage.a_mm",
                value: a_mm,
            });
        }
        if !(d_mm.is_finite() && d_mm > 0.0) {
            return Err(DescriptionError::NotPositive {
                field: "linkage.d_mm",
                value: d_mm,
            });
        }
        let sum_sq = a_mm * a_mm + d_mm * d_mm;
        let two_ad = 2.0 * a_mm * d_mm;
        let (_, c) = math::sin_cos(psi0_deg * RAD_PER_DEG);
        let l0 = math::sqrt(sum_sq - two_ad * c);
        Self::new(sum_sq, two_ad, psi0_deg, l0)
    }

    /// `a'² + d'²`, mm².
    pub const fn sum_sq_mm2(&self) -> f64 {
        self.sum_sq_mm2
    }
    /// `2 a' d'`, mm².
    pub const fn two_ad_mm2(&self) -> f64 {
        self.two_ad_mm2
    }
    /// Linkage angle at joint zero `ψ0`, degrees.
    pub const fn psi0_deg(&self) -> f64 {
        self.psi0_deg
    }
    /// Screw length at motor angle zero `l0`, mm.
    pub const fn l0_mm(&self) -> f64 {
        self.l0_mm
    }
    /// Shortest screw length the triangle allows (`ψ = 0`), mm.
    pub fn min_length_mm(&self) -> f64 {
        math::sqrt(self.sum_sq_mm2 - self.two_ad_mm2)
    }
    /// Longest screw length the triangle allows (`ψ = 180°`), mm.
    pub fn max_length_mm(&self) -> f64 {
        math::sqrt(self.sum_sq_mm2 + self.two_ad_mm2)
    }
    pub(crate) const fn psi0_rad(&self) -> f64 {
        self.psi0_rad
    }
    pub(crate) const fn cos_psi0(&self) -> f64 {
        self.cos_psi0
    }
    pub(crate) const fn sin_psi0(&self) -> f64 {
        self.sin_psi0
    }

    /// Built from literals whose caches were computed offline (pinned by a test).
    #[allow(clippy::too_many_arguments)]
    const fn from_literals(
        sum_sq_mm2: f64,
        two_ad_mm2: f64,
        psi0_deg: f64,
        l0_mm: f64,
        psi0_rad: f64,
        cos_psi0: f64,
        sin_psi0: f64,
    ) -> Self {
        Self {
            sum_sq_mm2,
            two_ad_mm2,
            psi0_deg,
            l0_mm,
            psi0_rad,
            cos_psi0,
            sin_psi0,
        }
    }
}

/// The primary dimensions of the two screw linkages as printed in (2.6) and (2.11), mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkagePrimaryDimensions {
    /// Joint 2: `b2` (155 mm); `a2' = √(b2² + c2²)`, `φ2 = atan(b2/c2)`.
    pub b2_mm: f64,
    /// Joint 2: `c2` (188.3 mm).
    pub c2_mm: f64,
    /// Joint 2: `e2` (135.8 mm); `d2' = √(e2² + f2²)`, `Ω2 = atan(e2/f2)`.
    pub e2_mm: f64,
    /// Joint 2: `f2` (40 mm).
    pub f2_mm: f64,
    /// Joint 3: `b3` (155 mm); `a3' = √(c3² + b3²)`, `φ3 = atan(b3/c3)`.
    pub b3_mm: f64,
    /// Joint 3: `c3` (188.3 mm).
    pub c3_mm: f64,
    /// Joint 3: `d3'` (141.5 mm).
    pub d3_mm: f64,
}

impl LinkagePrimaryDimensions {
    /// The thesis's numbers (2.6), (2.11).
    pub const THESIS: Self = Self {
        b2_mm: 155.0,
        c2_mm: 188.3,
        e2_mm: 135.8,
        f2_mm: 40.0,
        b3_mm: 155.0,
        c3_mm: 188.3,
        d3_mm: 141.5,
    };
}

/// The constants of both screw linkages (joints 2 and 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkageConstants {
    /// Joint 2 linkage (2.6)–(2.10).
    pub joint2: ScrewLinkage,
    /// Joint 3 linkage (2.11)–(2.16).
    pub joint3: ScrewLinkage,
}

impl LinkageConstants {
    /// Recomputed from the primary dimensions (2.6)/(2.11) at full precision, with `l0` from the
    /// law of cosines, so that motor angles 0 ⇔ joint angles 0 (the project's default).
    ///
    /// Equal to `from_dimensions(&LinkagePrimaryDimensions::THESIS)` (pinned by a test):
    /// `a2'² + d2'² = 79523.53`, `2a2'd2' = 69054.026`, `ψ20 = 66.9527°`, `l20 = 229.1059`;
    /// `a3'² + d3'² = 79504.14`, `2a3'd3' = 69020.614`, `ψ30 = 50.5403°`, `l30 = 188.7833`.
    pub const fn recomputed() -> Self {
        Self {
            joint2: ScrewLinkage::from_literals(
                79523.53,
                69054.02597675535,
                66.95272113134627,
                229.10593619546393,
                1.1685454269115751,
                0.39149057013851835,
                0.9201821197418573,
            ),
            joint3: ScrewLinkage::from_literals(
                79504.14,
                69020.61350212703,
                50.54034105543226,
                188.78331494070125,
                0.8820953564981588,
                0.6355347739505126,
                0.7720722447411711,
            ),
        }
    }

    /// The thesis's printed numbers, corrected per the errata: joint 2 from (2.10)
    /// (`79519.52`, `69054.02`, `66.95°`, `229.1`; (2.59)'s `80377.94` rejected), joint 3 from
    /// (2.16) (`79504.58`, `69020.61`, `50.54°`, `188.78`; (2.60)'s `69054.02`/`188.68`
    /// rejected). With these, motor angle 0 gives `q2 ≈ 0.0039°`, `q3 ≈ −0.0015°`.
    pub const fn thesis_printed() -> Self {
        Self {
            joint2: ScrewLinkage::from_literals(
                79519.52,
                69054.02,
                66.95,
                229.1,
                1.1684979342102038,
                0.39153427163160753,
                0.9201635257593656,
            ),
            joint3: ScrewLinkage::from_literals(
                79504.58,
                69020.61,
                50.54,
                188.78,
                0.8820894039579341,
                0.6355393697303464,
                0.7720684616811867,
            ),
        }
    }

    /// Recompute both linkages from primary dimensions: `ψ20 = 180° − Ω2 − φ2` (2.7),
    /// `ψ30 = 90° − φ3` (2.12), `l0` by the law of cosines.
    pub fn from_dimensions(d: &LinkagePrimaryDimensions) -> Result<Self, DescriptionError> {
        let a2 = math::hypot(d.b2_mm, d.c2_mm);
        let d2 = math::hypot(d.e2_mm, d.f2_mm);
        let omega2 = math::atan2(d.e2_mm, d.f2_mm) / RAD_PER_DEG;
        let phi2 = math::atan2(d.b2_mm, d.c2_mm) / RAD_PER_DEG;
        let psi20 = 180.0 - omega2 - phi2;
        let a3 = math::hypot(d.c3_mm, d.b3_mm);
        let phi3 = math::atan2(d.b3_mm, d.c3_mm) / RAD_PER_DEG;
        let psi30 = 90.0 - phi3;
        Ok(Self {
            joint2: ScrewLinkage::from_sides(a2, d2, psi20)?,
            joint3: ScrewLinkage::from_sides(a3, d.d3_mm, psi30)?,
        })
    }
}

impl Default for LinkageConstants {
    fn default() -> Self {
        Self::recomputed()
    }
}

/// Joint ranges, rad (joint angles of the motor→joint transforms, zero at Fig. 2.9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower limits `q_min`, rad.
    pub min_rad: [f64; 5],
    /// Upper limits `q_max`, rad.
    pub max_rad: [f64; 5],
}

impl JointLimits {
    /// docs/reference/hardware.md §3 placeholders (UNVERIFIED): J1 ±170°, J2 ±40°, J3 −25°/+40°, J4 ±90°,
    /// J5 ±180°.
    pub const PLACEHOLDER: Self = Self {
        min_rad: [
            -170.0 * RAD_PER_DEG,
            -40.0 * RAD_PER_DEG,
            -25.0 * RAD_PER_DEG,
            -90.0 * RAD_PER_DEG,
            -180.0 * RAD_PER_DEG,
        ],
        max_rad: [
            170.0 * RAD_PER_DEG,
            40.0 * RAD_PER_DEG,
            40.0 * RAD_PER_DEG,
            90.0 * RAD_PER_DEG,
            180.0 * RAD_PER_DEG,
        ],
    };
}

/// Every parameter of the robot, unvalidated (plain data). Turn it into an [`Irb6`] with
/// [`Irb6::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotParams {
    /// DH lengths, mm.
    pub dh: DhLengths,
    /// Tool point in the flange frame (x = n, y = o, z = a axis of `T5`), mm.
    pub tool_offset_mm: [f64; 3],
    /// Motor → joint transmission constants.
    pub gears: GearRatios,
    /// Screw-linkage constants of joints 2 and 3.
    pub linkage: LinkageConstants,
    /// Joint ranges, rad.
    pub limits: JointLimits,
}

impl RobotParams {
    /// The project's defaults: [`DhLengths::DEFAULT`], no tool offset, [`GearRatios::THESIS`],
    /// [`LinkageConstants::recomputed`], [`JointLimits::PLACEHOLDER`].
    pub const DEFAULT: Self = Self {
        dh: DhLengths::DEFAULT,
        tool_offset_mm: [0.0; 3],
        gears: GearRatios::THESIS,
        linkage: LinkageConstants::recomputed(),
        limits: JointLimits::PLACEHOLDER,
    };
}

impl Default for RobotParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A validated ASEA IRb 6 description. All kinematics are methods of this type.
///
/// Lengths in mm; joint angles `q` in rad (the `_deg` transform helpers aside), zero at the pose
/// of Fig. 2.9 (upper arm vertical, forearm and tool horizontal forward); motor angles in motor
/// degrees, as in the thesis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Irb6 {
    pub(crate) p: RobotParams,
}

impl Irb6 {
    /// The default robot ([`RobotParams::DEFAULT`]).
    pub const DEFAULT: Self = Self {
        p: RobotParams::DEFAULT,
    };

    /// Validates `params`: every value finite; DH lengths `a2, a3 > 0`, `d1, d5 ≥ 0`;
    /// gear ratios `≠ 0` (`k5B` any finite); linkage constants as [`ScrewLinkage::new`];
    /// each joint range non-empty.
    pub fn new(params: RobotParams) -> Result<Self, DescriptionError> {
        let dh = params.dh;
        for (field, v, strict) in [
            ("dh.d1_mm", dh.d1_mm, false),
            ("dh.a2_mm", dh.a2_mm, true),
            ("dh.a3_mm", dh.a3_mm, true),
            ("dh.d5_mm", dh.d5_mm, false),
        ] {
            if !v.is_finite() {
                return Err(DescriptionError::NonFinite { field, value: v });
            }
            if v < 0.0 || (strict && v == 0.0) {
                return Err(DescriptionError::NotPositive { field, value: v });
            }
        }
        for (i, &v) in params.tool_offset_mm.iter().enumerate() {
            if !v.is_finite() {
                const NAMES: [&str; 3] = [
                    "tool_offset_mm[0]",
                    "tool_offset_mm[1]",
                    "tool_offset_mm[2]",
                ];
                return Err(DescriptionError::NonFinite {
                    field: NAMES[i],
                    value: v,
                });
            }
        }
        let g = params.gears;
        for (field, v) in [
            (
                "gears.k1_motor_deg_per_joint_deg",
                g.k1_motor_deg_per_joint_deg,
            ),
            ("gears.k2_motor_deg_per_mm", g.k2_motor_deg_per_mm),
            ("gears.k3_motor_deg_per_mm", g.k3_motor_deg_per_mm),
            (
                "gears.k4_motor_deg_per_joint_deg",
                g.k4_motor_deg_per_joint_deg,
            ),
            (
                "gears.k5_motor_deg_per_joint_deg",
                g.k5_motor_deg_per_joint_deg,
            ),
        ] {
            if !v.is_finite() {
                return Err(DescriptionError::NonFinite { field, value: v });
            }
            if v <= 0.0 {
                return Err(DescriptionError::NotPositive { field, value: v });
            }
        }
        if !g.k5b_wrist_coupling.is_finite() {
            return Err(DescriptionError::NonFinite {
                field: "gears.k5b_wrist_coupling",
                value: g.k5b_wrist_coupling,
            });
        }
        for l in [params.linkage.joint2, params.linkage.joint3] {
            // A `ScrewLinkage` can only be built validated; re-check in case the limits of
            // `ScrewLinkage::new` ever tighten.
            ScrewLinkage::new(l.sum_sq_mm2, l.two_ad_mm2, l.psi0_deg, l.l0_mm)?;
        }
        for j in 0..5 {
            let (lo, hi) = (params.limits.min_rad[j], params.limits.max_rad[j]);
            const MIN: [&str; 5] = [
                "limits.min_rad[0]",
                "limits.min_rad[1]",
                "limits.min_rad[2]",
                "limits.min_rad[3]",
                "limits.min_rad[4]",
            ];
            const MAX: [&str; 5] = [
                "limits.max_rad[0]",
                "limits.max_rad[1]",
                "limits.max_rad[2]",
                "limits.max_rad[3]",
                "limits.max_rad[4]",
            ];
            if !lo.is_finite() {
                return Err(DescriptionError::NonFinite {
                    field: MIN[j],
                    value: lo,
                });
            }
            if !hi.is_finite() {
                return Err(DescriptionError::NonFinite {
                    field: MAX[j],
                    value: hi,
                });
            }
            if lo > hi {
                return Err(DescriptionError::EmptyJointRange {
                    joint: j as u8 + 1,
                    min_rad: lo,
                    max_rad: hi,
                });
            }
        }
        Ok(Self { p: params })
    }

    /// All parameters (copy).
    pub const fn params(&self) -> RobotParams {
        self.p
    }
    /// DH lengths, mm.
    pub const fn dh(&self) -> DhLengths {
        self.p.dh
    }
    /// Tool point in the flange frame, mm.
    pub const fn tool_offset_mm(&self) -> [f64; 3] {
        self.p.tool_offset_mm
    }
    /// Gear ratios.
    pub const fn gears(&self) -> GearRatios {
        self.p.gears
    }
    /// Screw-linkage constants.
    pub const fn linkage(&self) -> LinkageConstants {
        self.p.linkage
    }
    /// Joint ranges, rad.
    pub const fn limits(&self) -> JointLimits {
        self.p.limits
    }

    /// Same robot with another tool offset (flange frame, mm).
    pub fn with_tool_offset_mm(self, tool_offset_mm: [f64; 3]) -> Result<Self, DescriptionError> {
        Self::new(RobotParams {
            tool_offset_mm,
            ..self.p
        })
    }
    /// Same robot with other linkage constants (e.g. [`LinkageConstants::thesis_printed`]).
    pub fn with_linkage(self, linkage: LinkageConstants) -> Result<Self, DescriptionError> {
        Self::new(RobotParams { linkage, ..self.p })
    }
    /// Same robot with other joint ranges.
    pub fn with_limits(self, limits: JointLimits) -> Result<Self, DescriptionError> {
        Self::new(RobotParams { limits, ..self.p })
    }
    /// Same robot with other DH lengths.
    pub fn with_dh(self, dh: DhLengths) -> Result<Self, DescriptionError> {
        Self::new(RobotParams { dh, ..self.p })
    }

    /// Largest distance of the tool point from the shoulder, `a2 + a3 + d5 + |tool|`, mm.
    pub fn reach_mm(&self) -> f64 {
        let t = self.p.tool_offset_mm;
        let tool = if t == [0.0; 3] {
            0.0
        } else {
            math::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
        };
        self.p.dh.a2_mm + self.p.dh.a3_mm + self.p.dh.d5_mm + tool
    }
}

impl Default for Irb6 {
    fn default() -> Self {
        Self::DEFAULT
    }
}
