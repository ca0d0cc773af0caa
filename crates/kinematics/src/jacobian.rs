//! The 6×5 geometric Jacobian, rebuilt from the DH model ((2.67) is garbled, `j24` wrong).

use nalgebra::{Matrix6x5, Vector3};

use crate::description::Irb6;
use crate::error::{KinematicsError, check_finite};
use crate::fk::Chain;

/// Columns of the Jacobian as `(linear mm/rad, angular 1)` vector pairs, base coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JacobianColumns {
    pub lin: [Vector3<f64>; 5],
    pub ang: [Vector3<f64>; 5],
}

impl Irb6 {
    /// Geometric Jacobian columns from the chain: `J_i = [z_{i−1} × (p − o_{i−1}); z_{i−1}]`.
    #[inline]
    pub(crate) fn jacobian_columns(&self, c: &Chain) -> JacobianColumns {
        let t = &c.t;
        let dh = &self.p.dh;
        let p = c.p;
        let (s1, c1) = (t.s1, t.c1);
        // Joint axes: z0 = e_z; z1 = z2 = z3 = (−s1, c1, 0) (joints 2–4 parallel); z4 = a.
        let z0 = Vector3::new(0.0, 0.0, 1.0);
        let zh = Vector3::new(-s1, c1, 0.0);
        let a = c.r.column(2).into_owned();
        // Horizontal-axis cross product z_h × Δ = (c1 Δz, s1 Δz, −(c1 Δx + s1 Δy)).
        let cross_h =
            |dx: f64, dy: f64, dz: f64| Vector3::new(c1 * dz, s1 * dz, -(c1 * dx + s1 * dy));
        // Origins: o1 shoulder, o2 elbow, o3 = o4 wrist centre.
        let o1z = dh.d1_mm;
        let e_r = dh.a2_mm * t.c2(); // elbow radial
        let e_z = o1z - dh.a2_mm * t.s2();
        let w_r = c.wrist_r;
        let w_z = e_z - dh.a3_mm * t.s23;
        let lin = [
            Vector3::new(-p.y, p.x, 0.0),
            cross_h(p.x, p.y, p.z - o1z),
            cross_h(p.x - c1 * e_r, p.y - s1 * e_r, p.z - e_z),
            cross_h(p.x - c1 * w_r, p.y - s1 * w_r, p.z - w_z),
            a.cross(&(p - Vector3::new(c1 * w_r, s1 * w_r, w_z))),
        ];
        JacobianColumns {
            lin,
            ang: [z0, zh, zh, zh, a],
        }
    }

    /// The 6×5 geometric Jacobian at `q_rad`: `[v; ω] = J(q) q̇` with `v` the tool-point
    /// velocity (mm/s) and `ω` the angular velocity (rad/s), both in base coordinates, and `q̇`
    /// in rad/s (2.63)–(2.67).
    ///
    /// Without tool offset: `j14 = −d5 c1 c234`, `j24 = −d5 s1 c234` (the printed (2.67) `j24`
    /// is wrong), `j34 = d5 s234`, `j·5 = 0`, rows 4–6 are the joint axes `e_z`,
    /// `(−s1, c1, 0)` (×3) and the approach vector `a`.
    pub fn jacobian(&self, q_rad: &[f64; 5]) -> Result<Matrix6x5<f64>, KinematicsError> {
        check_finite("q_rad", q_rad)?;
        let c = self.chain_for_jacobian(q_rad);
        Ok(to_matrix(&self.jacobian_columns(&c)))
    }
}

impl Irb6 {
    /// Forward kinematics and the Jacobian in one pass (shared trigonometry), e.g. for a
    /// control cycle that needs both.
    pub fn fk_and_jacobian(
        &self,
        q_rad: &[f64; 5],
    ) -> Result<(crate::fk::Frame, Matrix6x5<f64>), KinematicsError> {
        check_finite("q_rad", q_rad)?;
        let c = self.chain(q_rad);
        let j = to_matrix(&self.jacobian_columns(&c));
        Ok((
            crate::fk::Frame {
                rotation: c.r,
                position_mm: c.p,
            },
            j,
        ))
    }
}

pub(crate) fn to_matrix(cols: &JacobianColumns) -> Matrix6x5<f64> {
    let mut j = Matrix6x5::zeros();
    for i in 0..5 {
        for r in 0..3 {
            j[(r, i)] = cols.lin[i][r];
            j[(r + 3, i)] = cols.ang[i][r];
        }
    }
    j
}
