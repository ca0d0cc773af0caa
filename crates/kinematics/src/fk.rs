//! Forward kinematics: `T5 = A1…A5` in closed form (2.28) plus the tool offset, and the
//! roll–pitch–yaw orientation (2.29)–(2.32).

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::description::Irb6;
use crate::error::{KinematicsError, check_finite};
use crate::math::{self, PI};

/// Sines and cosines of the DH angles `θ = q + offset` (2.20), computed once per call.
///
/// `θ2 = q2 − π/2`, `θ23 = q2 + q3`, `θ234 = q2 + q3 + q4 − π/2`; the π/2 shifts are applied by
/// identities (`sin(x − π/2) = −cos x`), so the home pose is exact.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trig {
    pub s1: f64,
    pub c1: f64,
    /// sin/cos of q2 (joint angle, not DH angle).
    pub sq2: f64,
    pub cq2: f64,
    /// sin/cos of θ23 = q2 + q3.
    pub s23: f64,
    pub c23: f64,
    /// sin/cos of θ234.
    pub s234: f64,
    pub c234: f64,
    pub s5: f64,
    pub c5: f64,
}

impl Trig {
    #[inline]
    pub(crate) fn new(q: &[f64; 5]) -> Self {
        let (s1, c1) = math::sin_cos(q[0]);
        let (sq2, cq2) = math::sin_cos(q[1]);
        let q23 = q[1] + q[2];
        let (s23, c23) = math::sin_cos(q23);
        let (sq234, cq234) = math::sin_cos(q23 + q[3]);
        let (s5, c5) = math::sin_cos(q[4]);
        Self {
            s1,
            c1,
            sq2,
            cq2,
            s23,
            c23,
            s234: -cq234,
            c234: sq234,
            s5,
            c5,
        }
    }
    /// sin θ2 = sin(q2 − π/2) = −cos q2.
    #[inline]
    pub(crate) fn s2(&self) -> f64 {
        -self.cq2
    }
    /// cos θ2 = cos(q2 − π/2) = sin q2.
    #[inline]
    pub(crate) fn c2(&self) -> f64 {
        self.sq2
    }
}

/// Flange/tool frame quantities shared by FK and the Jacobian (base coordinates, mm).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Chain {
    pub t: Trig,
    /// Rotation `[n o a]` of `T5`.
    pub r: Matrix3<f64>,
    /// Tool point, mm.
    pub p: Vector3<f64>,
    /// Radial distance of the wrist centre (joint-4 axis) from the base axis in the arm plane,
    /// `a2 cos θ2 + a3 cos θ23` (signed), mm.
    pub wrist_r: f64,
}

impl Irb6 {
    #[inline]
    pub(crate) fn chain(&self, q: &[f64; 5]) -> Chain {
        let t = Trig::new(q);
        let dh = &self.p.dh;
        let (c1, s1, c5, s5) = (t.c1, t.s1, t.c5, t.s5);
        let (s234, c234) = (t.s234, t.c234);
        // (2.28)
        let n = Vector3::new(
            c1 * c234 * c5 + s1 * s5,
            s1 * c234 * c5 - c1 * s5,
            -s234 * c5,
        );
        let o = Vector3::new(
            s1 * c5 - c1 * c234 * s5,
            -c1 * c5 - s1 * c234 * s5,
            s234 * s5,
        );
        let a = Vector3::new(-c1 * s234, -s1 * s234, -c234);
        let wrist_r = dh.a2_mm * t.c2() + dh.a3_mm * t.c23;
        let rad = wrist_r - dh.d5_mm * s234;
        let pz = dh.d1_mm - dh.d5_mm * c234 - dh.a2_mm * t.s2() - dh.a3_mm * t.s23;
        let mut p = Vector3::new(c1 * rad, s1 * rad, pz);
        let tool = self.p.tool_offset_mm;
        if tool != [0.0; 3] {
            p += n * tool[0] + o * tool[1] + a * tool[2];
        }
        Chain {
            t,
            r: Matrix3::from_columns(&[n, o, a]),
            p,
            wrist_r,
        }
    }

    /// The chain without `n`, `o` (the `q5` trigonometry) when the tool offset has no lateral
    /// part: all the Jacobian needs. `r` then holds only the approach column (others zero).
    #[inline(always)]
    pub(crate) fn chain_for_jacobian(&self, q: &[f64; 5]) -> Chain {
        let tool = self.p.tool_offset_mm;
        if tool[0] != 0.0 || tool[1] != 0.0 {
            return self.chain(q);
        }
        let (s1, c1) = math::sin_cos(q[0]);
        let (sq2, cq2) = math::sin_cos(q[1]);
        let q23 = q[1] + q[2];
        let (s23, c23) = math::sin_cos(q23);
        let (sq234, cq234) = math::sin_cos(q23 + q[3]);
        let t = Trig {
            s1,
            c1,
            sq2,
            cq2,
            s23,
            c23,
            s234: -cq234,
            c234: sq234,
            s5: 0.0,
            c5: 1.0,
        };
        let dh = &self.p.dh;
        let a = Vector3::new(-c1 * t.s234, -s1 * t.s234, -t.c234);
        let wrist_r = dh.a2_mm * t.c2() + dh.a3_mm * t.c23;
        let d5 = dh.d5_mm + tool[2];
        let rad = wrist_r - d5 * t.s234;
        let pz = dh.d1_mm - d5 * t.c234 - dh.a2_mm * t.s2() - dh.a3_mm * t.s23;
        let z = Vector3::zeros();
        Chain {
            t,
            r: Matrix3::from_columns(&[z, z, a]),
            p: Vector3::new(c1 * rad, s1 * rad, pz),
            wrist_r,
        }
    }

    /// Forward kinematics of the tool point as a [`Frame`] (rotation `[n o a]` of `T5` (2.28)
    /// and position in mm). `q_rad` are the thesis's joint angles; (2.20) is applied inside.
    pub fn fk_frame(&self, q_rad: &[f64; 5]) -> Result<Frame, KinematicsError> {
        check_finite("q_rad", q_rad)?;
        let c = self.chain(q_rad);
        Ok(Frame {
            rotation: c.r,
            position_mm: c.p,
        })
    }

    /// Forward kinematics as position (mm) + RPY (rad), (2.28)–(2.30).
    pub fn fk(&self, q_rad: &[f64; 5]) -> Result<Pose, KinematicsError> {
        self.fk_frame(q_rad).map(|f| f.to_pose())
    }

    /// `T5` (with the tool offset) as a homogeneous 4×4 matrix, mm.
    pub fn fk_matrix(&self, q_rad: &[f64; 5]) -> Result<Matrix4<f64>, KinematicsError> {
        self.fk_frame(q_rad).map(|f| f.to_homogeneous())
    }
}

/// A rigid frame in base coordinates: rotation `[n o a]` and position in mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Rotation matrix, columns `n`, `o`, `a` (2.27).
    pub rotation: Matrix3<f64>,
    /// Origin, mm.
    pub position_mm: Vector3<f64>,
}

impl Frame {
    /// The homogeneous 4×4 matrix `[[R, p], [0, 1]]` (2.27), mm.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.position_mm);
        m
    }

    /// As a nalgebra isometry (translation in mm).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(self.rotation);
        Isometry3::from_parts(
            Translation3::from(self.position_mm),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// From a nalgebra isometry (translation in mm).
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            rotation: *iso.rotation.to_rotation_matrix().matrix(),
            position_mm: iso.translation.vector,
        }
    }

    /// Position + RPY (2.30).
    pub fn to_pose(&self) -> Pose {
        Pose {
            position_mm: [self.position_mm.x, self.position_mm.y, self.position_mm.z],
            rpy_rad: rotation_to_rpy(&self.rotation),
        }
    }
}

/// A tool pose: position (mm) and roll–pitch–yaw angles (rad) in base coordinates.
///
/// `rpy_rad = [ψz, ψy, ψx]` (the thesis's R, P, Y) with `R = Rot(z,ψz) Rot(y,ψy) Rot(x,ψx)`
/// (2.29): rotations about the *fixed* base axes x, then y, then z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Tool point `[x, y, z]`, mm.
    pub position_mm: [f64; 3],
    /// `[ψz, ψy, ψx]`, rad.
    pub rpy_rad: [f64; 3],
}

impl Pose {
    /// The pose as a [`Frame`] (rotation from (2.32)).
    pub fn to_frame(&self) -> Frame {
        Frame {
            rotation: rpy_to_rotation(&self.rpy_rad),
            position_mm: Vector3::from(self.position_mm),
        }
    }
}

/// Below this `cos ψy` (= `√(nx² + ny²)`) the RPY extraction uses the gimbal-lock convention.
pub const RPY_GIMBAL_LOCK_EPS: f64 = 1e-12;

/// RPY → rotation matrix, (2.32): `R = Rot(z,ψz) Rot(y,ψy) Rot(x,ψx)`, `rpy_rad = [ψz, ψy, ψx]`.
pub fn rpy_to_rotation(rpy_rad: &[f64; 3]) -> Matrix3<f64> {
    let (sz, cz) = math::sin_cos(rpy_rad[0]);
    let (sy, cy) = math::sin_cos(rpy_rad[1]);
    let (sx, cx) = math::sin_cos(rpy_rad[2]);
    Matrix3::new(
        cz * cy,
        cz * sy * sx - sz * cx,
        cz * sy * cx + sz * sx,
        sz * cy,
        sz * sy * sx + cz * cx,
        sz * sy * cx - cz * sx,
        -sy,
        cy * sx,
        cy * cx,
    )
}

/// Rotation matrix → RPY `[ψz, ψy, ψx]` (rad) by the atan2 extraction (2.30), with
/// `ψy = atan2(−nz, √(nx² + ny²))` ∈ [−π/2, π/2].
///
/// **Gimbal lock** (`cos ψy ≤` [`RPY_GIMBAL_LOCK_EPS`], pitch ±90°, which includes the home
/// pose): only `ψx ± ψz` is defined. Convention: `ψz = 0`, `ψy = ±π/2` exactly, and `ψx`
/// carries the whole rotation about the vertical, `ψx = atan2(−ay, oy)` ((2.30) with `ψz = 0`).
/// Angles are returned in (−π, π].
pub fn rotation_to_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let (nx, ny, nz) = (r[(0, 0)], r[(1, 0)], r[(2, 0)]);
    let (ox, oy) = (r[(0, 1)], r[(1, 1)]);
    let (ax, ay) = (r[(0, 2)], r[(1, 2)]);
    let cy = math::hypot(nx, ny);
    let (psi_z, psi_y) = if cy <= RPY_GIMBAL_LOCK_EPS {
        (0.0, if nz < 0.0 { PI / 2.0 } else { -PI / 2.0 })
    } else {
        (math::atan2(ny, nx), math::atan2(-nz, cy))
    };
    let (sz, cz) = math::sin_cos(psi_z);
    let psi_x = math::atan2(-ay * cz + ax * sz, oy * cz - ox * sz);
    [canonical(psi_z), psi_y, canonical(psi_x)]
}

/// Maps −π (and −0) to π (and 0) so printed angles are stable.
#[inline]
fn canonical(a: f64) -> f64 {
    let a = math::wrap_pi(a);
    if a <= -PI {
        PI
    } else if a == 0.0 {
        0.0
    } else {
        a
    }
}
