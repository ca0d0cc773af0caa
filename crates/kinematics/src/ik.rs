//! Analytic inverse kinematics (2.33)–(2.57) with all branches, reachability and joint limits.

use nalgebra::{Matrix3, Vector3};

use crate::description::Irb6;
use crate::error::{KinematicsError, check_finite};
use crate::fk::{Frame, Pose};
use crate::math::{self, PI};

/// Largest allowed component of the approach vector normal to the arm plane (dimensionless,
/// ≈ rad). Poses built from printed, rounded numbers need some slack; 1e-6 ≈ 0.2 arc-seconds.
pub const IK_ORIENTATION_TOLERANCE: f64 = 1e-6;
/// Flange and wrist both closer than this to the base axis (mm) → [`KinematicsError::OnBaseAxis`].
pub const IK_BASE_AXIS_TOLERANCE_MM: f64 = 1e-9;
/// Largest allowed deviation of `RᵀR` from the identity for an IK target (dimensionless).
pub const IK_ROTATION_TOLERANCE: f64 = 1e-6;
/// `|cos θ3|` may exceed 1 by this much (rounding at the workspace boundary) and is clamped.
const COS_Q3_SLACK: f64 = 1e-12;

/// Joint-1 branch: does the arm face the target (`Front`) or reach over backwards (`Back`,
/// `q1 + π`)?
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shoulder {
    /// The wrist centre lies in front of the base axis (positive radial distance).
    Front,
    /// Joint 1 turned by π; the arm reaches the target over the base axis.
    Back,
}

/// Elbow branch (the two solutions of (2.51)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Elbow {
    /// Elbow above the shoulder–wrist line (the home pose's branch): front `q3 > −90°`,
    /// back `q3 < −90°`.
    Up,
    /// Elbow below the shoulder–wrist line.
    Down,
}

/// One IK branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Branch {
    /// Joint-1 branch.
    pub shoulder: Shoulder,
    /// Elbow branch.
    pub elbow: Elbow,
}

impl Branch {
    /// The home pose's branch (front, elbow up).
    pub const HOME: Self = Self {
        shoulder: Shoulder::Front,
        elbow: Elbow::Up,
    };
    /// The four branches in the order [`IkSolutions`] stores them.
    pub const ALL: [Self; 4] = [
        Self {
            shoulder: Shoulder::Front,
            elbow: Elbow::Up,
        },
        Self {
            shoulder: Shoulder::Front,
            elbow: Elbow::Down,
        },
        Self {
            shoulder: Shoulder::Back,
            elbow: Elbow::Up,
        },
        Self {
            shoulder: Shoulder::Back,
            elbow: Elbow::Down,
        },
    ];
}

/// One IK solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles (thesis convention, (2.57) applied), each in (−π, π], rad.
    pub q_rad: [f64; 5],
    /// Which branch this is.
    pub branch: Branch,
    /// Whether [`Irb6::check_joint_limits`] accepts `q_rad`.
    pub within_limits: bool,
}

/// All IK solutions of a pose (fixed capacity 4, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolutions {
    solutions: [IkSolution; 4],
    count: usize,
}

impl IkSolutions {
    /// The solutions, in [`Branch::ALL`] order.
    pub fn as_slice(&self) -> &[IkSolution] {
        &self.solutions[..self.count]
    }
    /// Number of solutions (4 for every reachable pose; both elbows coincide on the workspace
    /// boundary).
    pub fn len(&self) -> usize {
        self.count
    }
    /// True when there is no solution (never returned by [`Irb6::ik`], which errors instead).
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
    /// Iterator over the solutions.
    pub fn iter(&self) -> core::slice::Iter<'_, IkSolution> {
        self.as_slice().iter()
    }
    /// The solution of one branch.
    pub fn branch(&self, b: Branch) -> Option<&IkSolution> {
        self.iter().find(|s| s.branch == b)
    }
    /// The solution within limits that is nearest to `q_ref_rad` (sum of squared wrapped joint
    /// differences).
    pub fn nearest(&self, q_ref_rad: &[f64; 5]) -> Option<&IkSolution> {
        let mut best: Option<(&IkSolution, f64)> = None;
        for s in self.iter().filter(|s| s.within_limits) {
            let d: f64 = (0..5)
                .map(|j| {
                    let e = math::wrap_pi(s.q_rad[j] - q_ref_rad[j]);
                    e * e
                })
                .sum();
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((s, d));
            }
        }
        best.map(|(s, _)| s)
    }
}

impl<'a> IntoIterator for &'a IkSolutions {
    type Item = &'a IkSolution;
    type IntoIter = core::slice::Iter<'a, IkSolution>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl Irb6 {
    /// The IK branch that joint angles `q_rad` belong to.
    pub fn branch_of(&self, q_rad: &[f64; 5]) -> Branch {
        let c = self.chain(q_rad);
        let shoulder = if c.wrist_r >= 0.0 {
            Shoulder::Front
        } else {
            Shoulder::Back
        };
        // θ3 = q3 + π/2 ∈ (0, π) ⇔ sin θ3 = cos q3 > 0.
        let theta3_positive = math::sin_cos(q_rad[2]).1 > 0.0;
        let up = match shoulder {
            Shoulder::Front => theta3_positive,
            Shoulder::Back => !theta3_positive,
        };
        Branch {
            shoulder,
            elbow: if up { Elbow::Up } else { Elbow::Down },
        }
    }

    /// All IK solutions of a pose given as position + RPY.
    pub fn ik(&self, pose: &Pose) -> Result<IkSolutions, KinematicsError> {
        check_finite("pose.position_mm", &pose.position_mm)?;
        check_finite("pose.rpy_rad", &pose.rpy_rad)?;
        self.ik_frame(&pose.to_frame())
    }

    /// All IK solutions of a tool frame (rotation `[n o a]`, position mm), (2.33)–(2.57).
    ///
    /// Errors: non-finite input; a rotation that is not orthonormal; the tool point and wrist
    /// on the base axis ([`KinematicsError::OnBaseAxis`]); an approach vector outside the arm
    /// plane ([`KinematicsError::OrientationNotAchievable`]); a wrist centre out of reach
    /// ([`KinematicsError::OutOfWorkspace`]). Solutions outside the joint ranges are returned
    /// with `within_limits = false`.
    pub fn ik_frame(&self, target: &Frame) -> Result<IkSolutions, KinematicsError> {
        check_finite("frame.rotation", target.rotation.as_slice())?;
        check_finite("frame.position_mm", target.position_mm.as_slice())?;
        let r: &Matrix3<f64> = &target.rotation;
        let dev = (r.transpose() * r - Matrix3::identity()).abs().max();
        if dev.is_nan() || dev > IK_ROTATION_TOLERANCE {
            return Err(KinematicsError::NotARotation { deviation: dev });
        }
        let dh = &self.p.dh;
        let n = r.column(0).into_owned();
        let o = r.column(1).into_owned();
        let a = r.column(2).into_owned();
        // Flange point: remove the tool offset.
        let t = self.p.tool_offset_mm;
        let pf: Vector3<f64> = target.position_mm - (n * t[0] + o * t[1] + a * t[2]);
        // Wrist centre (joint-4 axis): p = p_w + d5 a (2.28).
        let pw: Vector3<f64> = pf - a * dh.d5_mm;
        // q1 (2.38) from whichever point lies farther from the base axis (both lie in the arm
        // plane for a reachable pose).
        let rf = math::hypot(pf.x, pf.y);
        let rw = math::hypot(pw.x, pw.y);
        if rf <= IK_BASE_AXIS_TOLERANCE_MM && rw <= IK_BASE_AXIS_TOLERANCE_MM {
            return Err(KinematicsError::OnBaseAxis { radius_mm: rf });
        }
        let q1_base = if rw >= rf {
            math::atan2(pw.y, pw.x)
        } else {
            math::atan2(pf.y, pf.x)
        };
        let (s1, c1) = math::sin_cos(q1_base);
        // d33 = 0: the approach vector must lie in the arm plane (r33 of (2.35)).
        let out_of_plane = a.y * c1 - a.x * s1;
        if out_of_plane.is_nan() || out_of_plane.abs() > IK_ORIENTATION_TOLERANCE {
            return Err(KinematicsError::OrientationNotAchievable {
                out_of_plane,
                tolerance: IK_ORIENTATION_TOLERANCE,
            });
        }
        // (2.45): θ234 (DH angle) for q1_base; for q1_base + π it changes sign.
        let th234_base = -math::atan2(a.x * c1 + a.y * s1, -a.z);
        let (s234_base, _) = math::sin_cos(th234_base);
        // (2.46): b1 (radial wrist distance) for q1_base; the front shoulder has b1 ≥ 0.
        let b1_base = pf.x * c1 + pf.y * s1 + dh.d5_mm * s234_base;
        let q1_front = if b1_base >= 0.0 {
            q1_base
        } else {
            q1_base + PI
        };
        let (s1, c1) = if b1_base >= 0.0 { (s1, c1) } else { (-s1, -c1) };
        let (a2, a3) = (dh.a2_mm, dh.a3_mm);
        let mut out = IkSolutions {
            solutions: [IkSolution {
                q_rad: [0.0; 5],
                branch: Branch::HOME,
                within_limits: false,
            }; 4],
            count: 0,
        };
        for shoulder in [Shoulder::Front, Shoulder::Back] {
            let (q1, s1, c1) = match shoulder {
                Shoulder::Front => (q1_front, s1, c1),
                Shoulder::Back => (q1_front + PI, -s1, -c1),
            };
            // (2.42)
            let q5 = -math::atan2(n.y * c1 - n.x * s1, -o.y * c1 + o.x * s1);
            // (2.45)
            let th234 = -math::atan2(a.x * c1 + a.y * s1, -a.z);
            let (s234, c234) = math::sin_cos(th234);
            // (2.46)
            let b1 = pf.x * c1 + pf.y * s1 + dh.d5_mm * s234;
            let b2 = dh.d1_mm - pf.z - dh.d5_mm * c234;
            // (2.50) with the corrected cosine law (2.48): b² = a2² + a3² + 2 a2 a3 cos θ3
            let b_sq = b1 * b1 + b2 * b2;
            let mut cos3 = (b_sq - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
            if cos3.is_nan() || cos3.abs() > 1.0 + COS_Q3_SLACK {
                return Err(KinematicsError::OutOfWorkspace {
                    wrist_distance_mm: math::sqrt(b_sq),
                    min_mm: (a2 - a3).abs(),
                    max_mm: a2 + a3,
                });
            }
            cos3 = cos3.clamp(-1.0, 1.0);
            let th3_abs = math::acos(cos3);
            for elbow in [Elbow::Up, Elbow::Down] {
                // Front: Up ⇔ θ3 > 0; Back mirrors the arm plane.
                let positive = matches!(
                    (shoulder, elbow),
                    (Shoulder::Front, Elbow::Up) | (Shoulder::Back, Elbow::Down)
                );
                let th3 = if positive { th3_abs } else { -th3_abs };
                let (s3, c3) = math::sin_cos(th3);
                // (2.55) with the corrected (2.53) (`a3 sin q3`)
                let th2 = math::atan2(
                    a2 * b2 + a3 * b2 * c3 - a3 * b1 * s3,
                    a3 * b2 * s3 + a2 * b1 + a3 * b1 * c3,
                );
                // (2.56)
                let th4 = th234 - th2 - th3;
                // (2.57)
                let q = [
                    math::wrap_pi(q1),
                    math::wrap_pi(th2 + PI / 2.0),
                    math::wrap_pi(th3 - PI / 2.0),
                    math::wrap_pi(th4 + PI / 2.0),
                    math::wrap_pi(q5),
                ];
                if !math::all_finite(&q) {
                    return Err(KinematicsError::NumericalFailure);
                }
                out.solutions[out.count] = IkSolution {
                    q_rad: q,
                    branch: Branch { shoulder, elbow },
                    within_limits: self.within_limits(&q),
                };
                out.count += 1;
            }
        }
        Ok(out)
    }

    /// The IK solution of one branch, checked against the joint ranges.
    pub fn ik_branch(&self, pose: &Pose, branch: Branch) -> Result<[f64; 5], KinematicsError> {
        let sols = self.ik(pose)?;
        let s = sols
            .branch(branch)
            .ok_or(KinematicsError::NoSolutionWithinLimits)?;
        self.check_joint_limits(&s.q_rad)?;
        Ok(s.q_rad)
    }

    /// The IK solution within the joint ranges nearest to `q_ref_rad` (e.g. the current joint
    /// angles).
    pub fn ik_nearest(
        &self,
        pose: &Pose,
        q_ref_rad: &[f64; 5],
    ) -> Result<IkSolution, KinematicsError> {
        check_finite("q_ref_rad", q_ref_rad)?;
        let sols = self.ik(pose)?;
        sols.nearest(q_ref_rad)
            .copied()
            .ok_or(KinematicsError::NoSolutionWithinLimits)
    }
}
