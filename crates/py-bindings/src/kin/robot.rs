//! `Robot`: a validated IRb 6 description with FK, Jacobian, IK, velocity resolution and the
//! motor/joint transforms, scalar and batched.

use kinematics::{
    DhLengths, GearRatios, Irb6, JointLimits, KinematicsError, LinkageConstants, Pose, RobotParams,
    Solver, VelocityConfig as KVelocityConfig,
};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::VelocityConfig;
use super::velocity::VelocityStep;
use crate::array::{self, Rows, common_n, out, out_bool, rows};
use crate::errors::{InputError, desc_err, kin_row_err};
use crate::par::arr;

/// The IK branch labels, in the order of the branch axis of ``Robot.ik``:
/// ``(shoulder, elbow)`` = front/up (the home pose's), front/down, back/up, back/down.
pub const IK_BRANCHES: [(&str, &str); 4] = [
    ("front", "up"),
    ("front", "down"),
    ("back", "up"),
    ("back", "down"),
];

/// A validated ASEA IRb 6 kinematic description (Kamnik 1995, section 2.3-2.4).
///
/// Units: lengths mm; joint angles ``q`` rad (zero at Fig. 2.9: upper arm vertical, forearm
/// and tool horizontal forward); motor angles motor degrees; rates per second.
///
/// ``Robot()`` is the project default (DH ``d1 = 700, a2 = 450, a3 = 670, d5 = 95`` mm, no
/// tool offset, the thesis gear ratios, recomputed linkage constants, placeholder joint
/// ranges). Every keyword overrides one parameter; the result is validated
/// (``DescriptionError`` names the offending field):
///
/// ``d1_mm, a2_mm, a3_mm, d5_mm``: DH lengths of Table 2.1; ``tool_offset_mm``: tool point in
/// the flange frame (n, o, a axes); ``joint_min_rad`` / ``joint_max_rad``: 5 joint limits;
/// ``linkage``: ``"recomputed"`` (default, motor 0 <=> joint 0) or ``"thesis_printed"``
/// ((2.10)/(2.16)); ``k1 ... k5, k5b``: gear ratios of (2.5)-(2.19) (motor deg per joint deg,
/// or per mm of screw for ``k2``, ``k3``; ``k5b`` the wrist coupling).
///
/// Every method takes one vector (shape ``(5,)`` / ``(6,)``) or a batch ``(N, 5)`` /
/// ``(N, 6)`` of float64 (lists and integer arrays are converted); batches run with the
/// GIL released, split over all cores. Wrong shapes, non-numeric dtypes and NaN/inf raise
/// ``InputError``; kinematic refusals raise the ``KinematicsError`` subclasses, naming the
/// failing row of a batch.
#[pyclass(module = "irb6", frozen)]
#[derive(Clone, Copy)]
pub struct Robot {
    pub(crate) inner: Irb6,
}

fn default_cfg(config: Option<VelocityConfig>) -> KVelocityConfig {
    config.map_or(KVelocityConfig::DEFAULT, |c| c.inner)
}

fn pose_of(p: &[f64]) -> Pose {
    Pose {
        position_mm: [p[0], p[1], p[2]],
        rpy_rad: [p[3], p[4], p[5]],
    }
}

/// Row kernel of ``Robot.fk_jacobian``: `T` (16, row-major) and `J` (30, row-major) of one
/// configuration `q` (5 values, rad).
///
/// # Errors
/// The kinematics error of this row.
#[inline]
pub fn fk_jacobian_row(
    r: &Irb6,
    q: &[f64],
    t: &mut [f64],
    j: &mut [f64],
) -> Result<(), KinematicsError> {
    let (f, jac) = r.fk_and_jacobian(&arr(q))?;
    row_mat(&f.to_homogeneous(), t);
    row_mat(&jac, j);
    Ok(())
}

/// Row kernel of ``Robot.resolve_velocity`` (`motor = true`) / ``resolve_joint_velocity``:
/// from `q` (5, rad) and `du` (6, mm/s and rad/s) it writes `dq` (5, rad/s), the motor rates
/// (5, motor deg/s; untouched when `motor` is false), `det(J_w^T J_w)`, `mu` and the damping
/// (mm, 0 for the plain LU solve).
///
/// # Errors
/// The kinematics error of this row.
#[inline]
pub fn velocity_row(
    r: &Irb6,
    cfg: &KVelocityConfig,
    motor: bool,
    q: &[f64],
    du: &[f64],
    [dq, m, det, mu, damp]: [&mut [f64]; 5],
) -> Result<(), KinematicsError> {
    let (q, du) = (arr::<5>(q), arr::<6>(du));
    let (d, s, dt, mn) = if motor {
        let s = r.resolve_velocity(&q, &du, cfg)?;
        m.copy_from_slice(&s.motor_rates_deg_s);
        (s.dq_rad_s, s.solver, s.det_jtj, s.manipulability)
    } else {
        let s = r.resolve_joint_velocity(&q, &du, cfg)?;
        (s.dq_rad_s, s.solver, s.det_jtj, s.manipulability)
    };
    dq.copy_from_slice(&d);
    det[0] = dt;
    mu[0] = mn;
    damp[0] = match s {
        Solver::Lu => 0.0,
        Solver::DampedLeastSquares { damping_mm } => damping_mm,
    };
    Ok(())
}

pub(super) fn row_mat<const R: usize, const C: usize>(
    m: &kinematics::nalgebra::SMatrix<f64, R, C>,
    o: &mut [f64],
) {
    for r in 0..R {
        for c in 0..C {
            o[r * C + c] = m[(r, c)];
        }
    }
}

#[pymethods]
impl Robot {
    #[new]
    #[pyo3(signature = (*, d1_mm=None, a2_mm=None, a3_mm=None, d5_mm=None, tool_offset_mm=None,
        joint_min_rad=None, joint_max_rad=None, linkage="recomputed", k1=None, k2=None, k3=None,
        k4=None, k5=None, k5b=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        d1_mm: Option<f64>,
        a2_mm: Option<f64>,
        a3_mm: Option<f64>,
        d5_mm: Option<f64>,
        tool_offset_mm: Option<[f64; 3]>,
        joint_min_rad: Option<[f64; 5]>,
        joint_max_rad: Option<[f64; 5]>,
        linkage: &str,
        k1: Option<f64>,
        k2: Option<f64>,
        k3: Option<f64>,
        k4: Option<f64>,
        k5: Option<f64>,
        k5b: Option<f64>,
    ) -> PyResult<Self> {
        let d = DhLengths::DEFAULT;
        let g = GearRatios::THESIS;
        let l = JointLimits::PLACEHOLDER;
        let linkage = match linkage {
            "recomputed" => LinkageConstants::recomputed(),
            "thesis_printed" => LinkageConstants::thesis_printed(),
            other => {
                return Err(InputError::new_err(format!(
                    "`linkage` must be \"recomputed\" or \"thesis_printed\", got {other:?}"
                )));
            }
        };
        let params = RobotParams {
            dh: DhLengths {
                d1_mm: d1_mm.unwrap_or(d.d1_mm),
                a2_mm: a2_mm.unwrap_or(d.a2_mm),
                a3_mm: a3_mm.unwrap_or(d.a3_mm),
                d5_mm: d5_mm.unwrap_or(d.d5_mm),
            },
            tool_offset_mm: tool_offset_mm.unwrap_or([0.0; 3]),
            gears: GearRatios {
                k1_motor_deg_per_joint_deg: k1.unwrap_or(g.k1_motor_deg_per_joint_deg),
                k2_motor_deg_per_mm: k2.unwrap_or(g.k2_motor_deg_per_mm),
                k3_motor_deg_per_mm: k3.unwrap_or(g.k3_motor_deg_per_mm),
                k4_motor_deg_per_joint_deg: k4.unwrap_or(g.k4_motor_deg_per_joint_deg),
                k5_motor_deg_per_joint_deg: k5.unwrap_or(g.k5_motor_deg_per_joint_deg),
                k5b_wrist_coupling: k5b.unwrap_or(g.k5b_wrist_coupling),
            },
            linkage,
            limits: JointLimits {
                min_rad: joint_min_rad.unwrap_or(l.min_rad),
                max_rad: joint_max_rad.unwrap_or(l.max_rad),
            },
        };
        Irb6::new(params)
            .map(|inner| Self { inner })
            .map_err(desc_err)
    }

    /// DH lengths ``{"d1_mm", "a2_mm", "a3_mm", "d5_mm"}``, mm.
    #[getter]
    fn dh_mm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.inner.dh();
        let m = PyDict::new(py);
        m.set_item("d1_mm", d.d1_mm)?;
        m.set_item("a2_mm", d.a2_mm)?;
        m.set_item("a3_mm", d.a3_mm)?;
        m.set_item("d5_mm", d.d5_mm)?;
        Ok(m)
    }
    /// Tool point in the flange frame (n, o, a), mm.
    #[getter]
    fn tool_offset_mm(&self) -> [f64; 3] {
        self.inner.tool_offset_mm()
    }
    /// Lower joint limits, rad.
    #[getter]
    fn joint_min_rad(&self) -> [f64; 5] {
        self.inner.limits().min_rad
    }
    /// Upper joint limits, rad.
    #[getter]
    fn joint_max_rad(&self) -> [f64; 5] {
        self.inner.limits().max_rad
    }
    /// Gear ratios ``{"k1", "k2", "k3", "k4", "k5", "k5b"}`` (motor deg per joint deg; per mm
    /// of screw travel for k2, k3; k5b dimensionless).
    #[getter]
    fn gears<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.inner.gears();
        let m = PyDict::new(py);
        m.set_item("k1", g.k1_motor_deg_per_joint_deg)?;
        m.set_item("k2", g.k2_motor_deg_per_mm)?;
        m.set_item("k3", g.k3_motor_deg_per_mm)?;
        m.set_item("k4", g.k4_motor_deg_per_joint_deg)?;
        m.set_item("k5", g.k5_motor_deg_per_joint_deg)?;
        m.set_item("k5b", g.k5b_wrist_coupling)?;
        Ok(m)
    }
    /// Linkage constant set: ``"recomputed"``, ``"thesis_printed"`` (or ``"custom"``).
    #[getter]
    fn linkage(&self) -> &'static str {
        let l = self.inner.linkage();
        if l == LinkageConstants::recomputed() {
            "recomputed"
        } else if l == LinkageConstants::thesis_printed() {
            "thesis_printed"
        } else {
            "custom"
        }
    }
    /// Largest distance of the tool point from the shoulder, ``a2 + a3 + d5 + |tool|``, mm.
    #[getter]
    fn reach_mm(&self) -> f64 {
        self.inner.reach_mm()
    }

    /// The keyword arguments that rebuild this robot: ``Robot(**r.params())``.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.dh_mm(py)?;
        m.set_item("tool_offset_mm", self.tool_offset_mm())?;
        m.set_item("joint_min_rad", self.joint_min_rad())?;
        m.set_item("joint_max_rad", self.joint_max_rad())?;
        let linkage = self.linkage();
        if linkage == "custom" {
            return Err(InputError::new_err(
                "custom linkage constants cannot be expressed as keyword arguments",
            ));
        }
        m.set_item("linkage", linkage)?;
        for (k, v) in self.gears(py)?.iter() {
            m.set_item(k, v)?;
        }
        Ok(m)
    }

    /// Pickle support (e.g. for multiprocessing / Dask): rebuilt from ``params()``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f = py.import("irb6._irb6")?.getattr("_robot_from_params")?;
        (f, (self.params(py)?,))
            .into_pyobject(py)
            .map(Bound::into_any)
    }

    fn __repr__(&self) -> String {
        let d = self.inner.dh();
        format!(
            "Robot(d1_mm={}, a2_mm={}, a3_mm={}, d5_mm={}, tool_offset_mm={:?}, linkage={:?})",
            d.d1_mm,
            d.a2_mm,
            d.a3_mm,
            d.d5_mm,
            self.inner.tool_offset_mm(),
            self.linkage()
        )
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    /// Forward kinematics (2.28)-(2.30): joint angles ``q_rad`` ``(5,)``/``(N, 5)`` rad ->
    /// pose ``[x, y, z, psi_z, psi_y, psi_x]`` ``(6,)``/``(N, 6)``: tool point in mm, RPY in
    /// rad (``R = Rot(z, psi_z) Rot(y, psi_y) Rot(x, psi_x)``; at gimbal lock, e.g. the home
    /// pose, ``psi_z = 0``). ``out``: an optional preallocated C-contiguous float64 array of
    /// the result's shape, written in place and returned (saves the allocation in loops).
    #[pyo3(signature = (q_rad, out=None))]
    fn fk(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        out: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        self.map_out(py, q_rad, out, &[6], |r, q, o| {
            let p = r.fk(&arr(q))?;
            o[..3].copy_from_slice(&p.position_mm);
            o[3..].copy_from_slice(&p.rpy_rad);
            Ok(())
        })
    }

    /// Forward kinematics as homogeneous matrices ``T5`` (with the tool offset), mm:
    /// ``(4, 4)``/``(N, 4, 4)``, columns ``n, o, a, p``. ``out``: as in ``fk``.
    #[pyo3(signature = (q_rad, out=None))]
    fn fk_matrix(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        out: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        self.map_out(py, q_rad, out, &[4, 4], |r, q, o| {
            row_mat(&r.fk_matrix(&arr(q))?, o);
            Ok(())
        })
    }

    /// The 6x5 geometric Jacobian ``[v; w] = J(q) dq`` (v tool-point velocity mm/s, w angular
    /// velocity rad/s, base axes; dq rad/s): ``(6, 5)``/``(N, 6, 5)``, linear rows in mm/rad.
    /// ``out``: as in ``fk``.
    #[pyo3(signature = (q_rad, out=None))]
    fn jacobian(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        out: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        self.map_out(py, q_rad, out, &[6, 5], |r, q, o| {
            row_mat(&r.jacobian(&arr(q))?, o);
            Ok(())
        })
    }

    /// Forward kinematics and Jacobian in one pass (shared trigonometry):
    /// ``(T, J)`` with ``T`` ``(4, 4)``/``(N, 4, 4)`` (mm) and ``J`` ``(6, 5)``/``(N, 6, 5)``.
    /// ``out``: an optional ``(T, J)`` pair of preallocated arrays, written in place.
    #[pyo3(signature = (q_rad, out=None))]
    fn fk_jacobian(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        out: Option<(Bound<'_, PyAny>, Bound<'_, PyAny>)>,
    ) -> PyResult<(Py<PyAny>, Py<PyAny>)> {
        let q = rows(q_rad, "q_rad", 5)?;
        let r = self.inner;
        let kernel = |[q]: [&[f64]; 1], [t, j]: [&mut [f64]; 2]| fk_jacobian_row(&r, q, t, j);
        if let Some((ot, oj)) = out {
            let mut wt = array::out_arg(&ot, "out[0]", &array::shape_of(q.batched, q.n, &[4, 4]))?;
            let mut wj = array::out_arg(&oj, "out[1]", &array::shape_of(q.batched, q.n, &[6, 5]))?;
            let (st, sj) = (array::out_slice(&mut wt)?, array::out_slice(&mut wj)?);
            array::run_into(py, q.n, [&q], [(st, 16), (sj, 30)], kernel, |e| {
                kin_row_err(e, q.batched)
            })?;
            return Ok((ot.unbind(), oj.unbind()));
        }
        let [t, j] = array::run(py, q.n, [&q], [16, 30], kernel, |e| {
            kin_row_err(e, q.batched)
        })?;
        Ok((
            array::out(py, t, q.batched, q.n, &[4, 4])?,
            array::out(py, j, q.batched, q.n, &[6, 5])?,
        ))
    }

    /// Inverse kinematics (2.33)-(2.57), all four branches: pose ``(6,)``/``(N, 6)``
    /// ``[x, y, z (mm), psi_z, psi_y, psi_x (rad)]`` -> ``(q_rad, within_limits)`` with
    /// ``q_rad`` ``(4, 5)``/``(N, 4, 5)`` rad in the branch order of ``IK_BRANCHES``
    /// (front/up, front/down, back/up, back/down) and ``within_limits`` ``(4,)``/``(N, 4)``
    /// bool. Unreachable poses raise ``UnreachableError``.
    fn ik(&self, py: Python<'_>, pose: &Bound<'_, PyAny>) -> PyResult<(Py<PyAny>, Py<PyAny>)> {
        let p = rows(pose, "pose", 6)?;
        let r = self.inner;
        let [q, w] = array::run(
            py,
            p.n,
            [&p],
            [20, 4],
            |[p], [q, w]| {
                let sols = r.ik(&pose_of(p))?;
                q.fill(f64::NAN);
                for s in sols.iter() {
                    let Some(k) = kinematics::Branch::ALL.iter().position(|b| *b == s.branch)
                    else {
                        continue;
                    };
                    q[k * 5..k * 5 + 5].copy_from_slice(&s.q_rad);
                    w[k] = f64::from(u8::from(s.within_limits));
                }
                Ok::<(), KinematicsError>(())
            },
            |e| kin_row_err(e, p.batched),
        )?;
        Ok((
            out(py, q, p.batched, p.n, &[4, 5])?,
            out_bool(py, &w, p.batched, p.n, &[4])?,
        ))
    }

    /// The IK solution within the joint ranges nearest to ``q_ref_rad`` (e.g. the current
    /// joints): pose ``(6,)``/``(N, 6)``, ``q_ref_rad`` ``(5,)`` (broadcast) or ``(N, 5)`` ->
    /// ``q_rad`` ``(5,)``/``(N, 5)``. ``UnreachableError`` if no branch is within limits.
    fn ik_nearest(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        q_ref_rad: &Bound<'_, PyAny>,
    ) -> PyResult<Py<PyAny>> {
        let p = rows(pose, "pose", 6)?;
        let qr = rows(q_ref_rad, "q_ref_rad", 5)?;
        let (n, batched) = common_n(&[(&p, "pose"), (&qr, "q_ref_rad")])?;
        let r = self.inner;
        let [o] = array::run(
            py,
            n,
            [&p, &qr],
            [5],
            |[p, qr], [o]| {
                let s = r.ik_nearest(&pose_of(p), &arr(qr))?;
                o.copy_from_slice(&s.q_rad);
                Ok::<(), KinematicsError>(())
            },
            |e| kin_row_err(e, batched),
        )?;
        out(py, o, batched, n, &[5])
    }

    /// Joint angles (rad) -> motor angles (motor degrees), (2.58)-(2.62): ``(5,)``/``(N, 5)``.
    /// ``LinkageError`` beyond a screw linkage's dead point.
    fn joint_to_motor(&self, py: Python<'_>, q_rad: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.map5(py, q_rad, "q_rad", |r, x| r.joint_rad_to_motor_deg(x))
    }

    /// Motor angles (motor degrees) -> joint angles (rad), (2.5)-(2.19): ``(5,)``/``(N, 5)``.
    /// ``LinkageError`` when a screw length leaves its linkage's reach.
    fn motor_to_joint(&self, py: Python<'_>, motor_deg: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.map5(py, motor_deg, "motor_deg", |r, x| {
            r.motor_deg_to_joint_rad(x)
        })
    }

    /// Motor rates (motor deg/s) from joint rates ``dq_rad_s`` (rad/s) at ``q_rad``,
    /// (2.72)-(2.76) made unit-consistent: ``(5,)``/``(N, 5)`` (either input may be a single
    /// vector, broadcast).
    fn motor_rates(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        dq_rad_s: &Bound<'_, PyAny>,
    ) -> PyResult<Py<PyAny>> {
        let q = rows(q_rad, "q_rad", 5)?;
        let dq = rows(dq_rad_s, "dq_rad_s", 5)?;
        let (n, batched) = common_n(&[(&q, "q_rad"), (&dq, "dq_rad_s")])?;
        let r = self.inner;
        let [o] = array::run(
            py,
            n,
            [&q, &dq],
            [5],
            |[q, dq], [o]| {
                o.copy_from_slice(&r.motor_rates_deg_s(&arr(q), &arr(dq))?);
                Ok::<(), KinematicsError>(())
            },
            |e| kin_row_err(e, batched),
        )?;
        out(py, o, batched, n, &[5])
    }

    /// One full velocity step: Cartesian velocity ``du = [vx, vy, vz (mm/s), wx, wy, wz
    /// (rad/s)]`` of the tool point at ``q_rad`` -> joint and motor rates, by the weighted
    /// (2.69) through the Doolittle LU (2.70)-(2.71) of ``J_w^T J_w``, damped near
    /// singularities. ``q_rad`` ``(5,)``/``(N, 5)``, ``du`` ``(6,)``/``(N, 6)`` (a single
    /// vector is broadcast). Returns a ``VelocityStep``. ``LinkageError`` at a linkage dead
    /// point.
    #[pyo3(signature = (q_rad, du, config=None))]
    fn resolve_velocity(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        du: &Bound<'_, PyAny>,
        config: Option<VelocityConfig>,
    ) -> PyResult<VelocityStep> {
        self.velocity(py, q_rad, du, config, true)
    }

    /// Joint-space velocity step (no motor rates; defined for every finite ``q``, also beyond
    /// the linkage dead points): as ``resolve_velocity`` with ``motor_rates_deg_s = None``.
    #[pyo3(signature = (q_rad, du, config=None))]
    fn resolve_joint_velocity(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        du: &Bound<'_, PyAny>,
        config: Option<VelocityConfig>,
    ) -> PyResult<VelocityStep> {
        self.velocity(py, q_rad, du, config, false)
    }

    /// Normalised manipulability ``mu`` in [0, 1] at ``q_rad`` (float or ``(N,)``).
    #[pyo3(signature = (q_rad, config=None))]
    fn manipulability(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        config: Option<VelocityConfig>,
    ) -> PyResult<Py<PyAny>> {
        let q = rows(q_rad, "q_rad", 5)?;
        let (r, cfg) = (self.inner, default_cfg(config));
        let [o] = array::run(
            py,
            q.n,
            [&q],
            [1],
            |[q], [o]| {
                o[0] = r.manipulability(&arr(q), &cfg)?;
                Ok::<(), KinematicsError>(())
            },
            |e| kin_row_err(e, q.batched),
        )?;
        out(py, o, q.batched, q.n, &[])
    }

    /// Raises ``JointLimitError`` (or ``LinkageError`` at a linkage dead point) if ``q_rad``
    /// (or any row of a batch) is outside the joint ranges.
    fn check_joint_limits(&self, py: Python<'_>, q_rad: &Bound<'_, PyAny>) -> PyResult<()> {
        let q = rows(q_rad, "q_rad", 5)?;
        let r = self.inner;
        array::run(
            py,
            q.n,
            [&q],
            [],
            |[q], []| r.check_joint_limits(&arr(q)),
            |e| kin_row_err(e, q.batched),
        )?;
        Ok(())
    }

    /// Whether ``q_rad`` is within the joint ranges: bool, or ``(N,)`` bool for a batch
    /// (NaN rows are ``False``).
    fn within_limits(&self, py: Python<'_>, q_rad: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let q = rows(q_rad, "q_rad", 5)?;
        let r = self.inner;
        let [o] = array::run(
            py,
            q.n,
            [&q],
            [1],
            |[q], [o]| {
                o[0] = f64::from(u8::from(r.within_limits(&arr(q))));
                Ok::<(), KinematicsError>(())
            },
            |e| kin_row_err(e, q.batched),
        )?;
        out_bool(py, &o, q.batched, q.n, &[])
    }
}

impl Robot {
    /// One input of 5, one output of shape `tail`, optionally into `out`.
    fn map_out(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        out_arr: Option<&Bound<'_, PyAny>>,
        tail: &[usize],
        f: impl Fn(&Irb6, &[f64], &mut [f64]) -> Result<(), KinematicsError> + Sync + Send,
    ) -> PyResult<Py<PyAny>> {
        let q = rows(q_rad, "q_rad", 5)?;
        let r = self.inner;
        let w: usize = tail.iter().product();
        let kernel = |[q]: [&[f64]; 1], [o]: [&mut [f64]; 1]| f(&r, q, o);
        if let Some(o) = out_arr {
            let mut rw = array::out_arg(o, "out", &array::shape_of(q.batched, q.n, tail))?;
            let s = array::out_slice(&mut rw)?;
            array::run_into(py, q.n, [&q], [(s, w)], kernel, |e| {
                kin_row_err(e, q.batched)
            })?;
            return Ok(o.clone().unbind());
        }
        let [v] = array::run(py, q.n, [&q], [w], kernel, |e| kin_row_err(e, q.batched))?;
        out(py, v, q.batched, q.n, tail)
    }

    fn map5(
        &self,
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        name: &str,
        f: impl Fn(&Irb6, &[f64; 5]) -> Result<[f64; 5], KinematicsError> + Sync + Send,
    ) -> PyResult<Py<PyAny>> {
        let x = rows(x, name, 5)?;
        let r = self.inner;
        let [o] = array::run(
            py,
            x.n,
            [&x],
            [5],
            |[x], [o]| {
                o.copy_from_slice(&f(&r, &arr(x))?);
                Ok(())
            },
            |e| kin_row_err(e, x.batched),
        )?;
        out(py, o, x.batched, x.n, &[5])
    }

    fn velocity(
        &self,
        py: Python<'_>,
        q_rad: &Bound<'_, PyAny>,
        du: &Bound<'_, PyAny>,
        config: Option<VelocityConfig>,
        motor: bool,
    ) -> PyResult<VelocityStep> {
        let q: Rows<'_> = rows(q_rad, "q_rad", 5)?;
        let d = rows(du, "du", 6)?;
        let (n, batched) = common_n(&[(&q, "q_rad"), (&d, "du")])?;
        let (r, cfg) = (self.inner, default_cfg(config));
        let [dq, m, det, mu, damp] = array::run(
            py,
            n,
            [&q, &d],
            [5, if motor { 5 } else { 0 }, 1, 1, 1],
            |[q, du], [dq, m, det, mu, damp]| {
                velocity_row(&r, &cfg, motor, q, du, [dq, m, det, mu, damp])
            },
            |e| kin_row_err(e, batched),
        )?;
        let damped = PyArray1::from_vec(
            py,
            damp.to_vec()
                .map_err(|e| InputError::new_err(format!("internal: {e}")))?
                .iter()
                .map(|&x| if x > 0.0 { 1.0 } else { 0.0 })
                .collect(),
        );
        Ok(VelocityStep {
            dq_rad_s: out(py, dq, batched, n, &[5])?,
            motor_rates_deg_s: if motor {
                out(py, m, batched, n, &[5])?
            } else {
                py.None()
            },
            det_jtj: out(py, det, batched, n, &[])?,
            manipulability: out(py, mu, batched, n, &[])?,
            damped: out_bool(py, &damped, batched, n, &[])?,
            damping_mm: out(py, damp, batched, n, &[])?,
        })
    }
}
