//! `CartesianForceController`: the section 5.2 three-axis law (and its snapshot).

use mrac::{Discretisation, ImpedanceParams};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::args::{f64_vec, rows3, vec3};
use super::axis::Traces;
use super::config::AxisConfig;
use super::config::choice;
use super::state::AxisState;
use crate::errors::{InputError, config_err, fault_err};

/// Snapshot of the three axes: ``axes`` (x, y, z ``AxisState``), ``xc_mm`` ``(3,)`` float64
/// (the control position), ``faults`` (union), ``as_array()`` ``(3, 16)``.
#[pyclass(module = "irb6", frozen)]
pub struct CartesianState {
    axes: [AxisState; 3],
}

#[pymethods]
impl CartesianState {
    /// The x, y, z snapshots.
    #[getter]
    fn axes(&self) -> (AxisState, AxisState, AxisState) {
        (self.axes[0], self.axes[1], self.axes[2])
    }
    /// Control trajectory ``XC = (x, y, z)``, mm, ``(3,)``.
    #[getter]
    fn xc_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(
            py,
            &[self.axes[0].xc_mm, self.axes[1].xc_mm, self.axes[2].xc_mm],
        )
    }
    /// Union of the latched fault bits of the three axes.
    #[getter]
    fn faults(&self) -> u8 {
        self.axes[0].faults | self.axes[1].faults | self.axes[2].faults
    }
    /// ``(3, 16)`` float64: one row per axis, columns ``STATE_FIELDS``.
    fn as_array<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<f64> = self.axes.iter().flat_map(AxisState::floats).collect();
        Ok(PyArray1::from_vec(py, v).reshape([3, 16])?.into_any())
    }
    fn __repr__(&self) -> String {
        format!(
            "CartesianState(xc_mm=[{}, {}, {}], force_n=[{}, {}, {}], faults={})",
            self.axes[0].xc_mm,
            self.axes[1].xc_mm,
            self.axes[2].xc_mm,
            self.axes[0].force_n,
            self.axes[1].force_n,
            self.axes[2].force_n,
            self.faults()
        )
    }
}

fn cart_state(s: &mrac::CartesianState) -> CartesianState {
    CartesianState {
        axes: [s.axes[0].into(), s.axes[1].into(), s.axes[2].into()],
    }
}

/// The section 5.2 three-axis force controller, one axis controller per Cartesian axis:
/// ``CartesianForceController(configs, x0_mm, contact="common_z", lateral_impedance=None)``
/// with ``configs`` one ``AxisConfig`` (used for all three) or a sequence of three, ``x0_mm``
/// ``(3,)`` mm, and ``contact`` ``"common_z"`` (the z detector decides for all axes) or
/// ``"per_axis"``.
///
/// The lateral law: with ``lateral_impedance=None`` x and y are adaptive axes like z (Fig. 5.6,
/// holding a force vector). With ``lateral_impedance=(m, b, k)`` (N s^2/mm, N s/mm, N/mm) the
/// section 5.2 law along a path (Figs. 5.5, 5.7-5.9): z stays adaptive and decides contact; x,
/// y run the impedance (3.1) around a path point, ``XC = x_path + XP`` with
/// ``M XP'' + B XP' + K XP = fR - F`` (Euler), stepped only in contact; the x, y desired
/// position of the first contact sample is held (``hold_xy_mm``) until ``step_along_path``
/// is given a path point. The firmware's 3-axis mode runs this same code.
///
/// A non-finite force component or a bad ``dt_s`` rejects the whole vector (all axes hold
/// and latch the fault).
#[pyclass(module = "irb6")]
pub struct CartesianForceController {
    inner: mrac::CartesianForceController,
}

#[pymethods]
impl CartesianForceController {
    #[new]
    #[pyo3(signature = (configs, x0_mm, contact="common_z", lateral_impedance=None))]
    fn new(
        configs: &Bound<'_, PyAny>,
        x0_mm: &Bound<'_, PyAny>,
        contact: &str,
        lateral_impedance: Option<(f64, f64, f64)>,
    ) -> PyResult<Self> {
        let cfgs: [mrac::AxisConfig; 3] = if let Ok(c) = configs.extract::<AxisConfig>() {
            [c.inner; 3]
        } else {
            let v: Vec<AxisConfig> = configs.extract().map_err(|_| {
                InputError::new_err("`configs` must be an AxisConfig or a sequence of three")
            })?;
            if v.len() != 3 {
                return Err(InputError::new_err(format!(
                    "`configs` must hold 3 AxisConfig (x, y, z), got {}",
                    v.len()
                )));
            }
            [v[0].inner, v[1].inner, v[2].inner]
        };
        let x0 = vec3(x0_mm, "x0_mm")?;
        if let Some(i) = x0.iter().position(|x| !x.is_finite()) {
            return Err(InputError::new_err(format!(
                "`x0_mm[{i}]` must be finite, got {}",
                x0[i]
            )));
        }
        let contact = choice(
            "contact",
            contact,
            &[
                ("common_z", mrac::CartesianContact::CommonZ),
                ("per_axis", mrac::CartesianContact::PerAxis),
            ],
        )?;
        let law = match lateral_impedance {
            None => mrac::LateralLaw::Adaptive,
            Some((m, b, k)) => mrac::LateralLaw::PathImpedance {
                impedance: ImpedanceParams::new(m, b, k).map_err(config_err)?,
                method: Discretisation::Euler,
            },
        };
        mrac::CartesianForceController::with_lateral_law(cfgs, x0, contact, law)
            .map(|inner| Self { inner })
            .map_err(config_err)
    }

    /// One step: forces ``forces_n`` ``(3,)`` (N), time step ``dt_s`` (s).
    fn step(&mut self, forces_n: &Bound<'_, PyAny>, dt_s: f64) -> PyResult<CartesianState> {
        let f = vec3(forces_n, "forces_n")?;
        Ok(cart_state(&self.inner.step(f, dt_s)))
    }

    /// One step with a new desired position ``x_desired_mm`` ``(3,)`` (mm).
    fn step_tracking(
        &mut self,
        forces_n: &Bound<'_, PyAny>,
        x_desired_mm: &Bound<'_, PyAny>,
        dt_s: f64,
    ) -> PyResult<CartesianState> {
        let f = vec3(forces_n, "forces_n")?;
        let x = vec3(x_desired_mm, "x_desired_mm")?;
        Ok(cart_state(&self.inner.step_tracking(f, x, dt_s)))
    }

    /// One step with a new desired position ``x_desired_mm`` ``(3,)`` (mm) and, with the
    /// path law (``lateral_impedance`` given), the x, y path point ``path_point_mm`` ``(2,)``
    /// (mm) to follow once in contact (``None``: stay at the hold point). Before contact the
    /// path point is ignored; without the path law this is ``step_tracking``.
    #[pyo3(signature = (forces_n, x_desired_mm, dt_s, path_point_mm=None))]
    fn step_along_path(
        &mut self,
        forces_n: &Bound<'_, PyAny>,
        x_desired_mm: &Bound<'_, PyAny>,
        dt_s: f64,
        path_point_mm: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<CartesianState> {
        let f = vec3(forces_n, "forces_n")?;
        let x = vec3(x_desired_mm, "x_desired_mm")?;
        let point = match path_point_mm {
            Some(p) => {
                let v = f64_vec(p, "path_point_mm", Some(2))?;
                Some([v[0], v[1]])
            }
            None => None,
        };
        Ok(cart_state(
            &self.inner.step_along_path(f, x, dt_s, |_| point),
        ))
    }

    /// ``N`` steps on recorded forces ``forces_n`` ``(N, 3)`` (N), optional desired
    /// positions ``x_desired_mm`` ``(N, 3)`` (mm), GIL released: a dict of ``(N, 3)`` arrays
    /// (fields as ``AxisController.run``).
    #[pyo3(signature = (forces_n, dt_s, x_desired_mm=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        forces_n: &Bound<'py, PyAny>,
        dt_s: f64,
        x_desired_mm: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let f = rows3(forces_n, "forces_n")?;
        let n = f.len() / 3;
        let x = match x_desired_mm {
            Some(x) => {
                let x = rows3(x, "x_desired_mm")?;
                if x.len() != f.len() {
                    return Err(InputError::new_err(format!(
                        "`x_desired_mm` has {} rows, `forces_n` has {n}",
                        x.len() / 3
                    )));
                }
                Some(x)
            }
            None => None,
        };
        let mut c = self.inner;
        let (tr, c) = py.detach(|| {
            let mut tr = Traces::with_capacity(3 * n);
            for k in 0..n {
                let fk = [f[3 * k], f[3 * k + 1], f[3 * k + 2]];
                let s = match &x {
                    Some(x) => c.step_tracking(fk, [x[3 * k], x[3 * k + 1], x[3 * k + 2]], dt_s),
                    None => c.step(fk, dt_s),
                };
                for a in &s.axes {
                    tr.push(a);
                }
            }
            (tr, c)
        });
        self.inner = c;
        tr.into_dict(py, &[n, 3])
    }

    /// Change the reference forces online, ``(3,)`` N. ``ForceControlFault`` if not finite.
    fn set_reference_forces_n(&mut self, forces_n: &Bound<'_, PyAny>) -> PyResult<()> {
        let f = vec3(forces_n, "forces_n")?;
        self.inner.set_reference_forces_n(f).map_err(fault_err)
    }

    /// Set the desired free-motion position, ``(3,)`` mm. ``ForceControlFault`` if not
    /// finite.
    fn set_desired_position_mm(&mut self, x_mm: &Bound<'_, PyAny>) -> PyResult<()> {
        let x = vec3(x_mm, "x_mm")?;
        self.inner.set_desired_position_mm(x).map_err(fault_err)
    }

    /// Change one axis's impedance online: ``axis`` 0/1/2 (x/y/z), M (N s^2/mm),
    /// B (N s/mm), K (N/mm); with the path law x, y change the lateral impedance.
    fn set_impedance(
        &mut self,
        axis: usize,
        mass_n_s2_per_mm: f64,
        damping_n_s_per_mm: f64,
        stiffness_n_per_mm: f64,
    ) -> PyResult<()> {
        let a = match axis {
            0 => mrac::Axis::X,
            1 => mrac::Axis::Y,
            2 => mrac::Axis::Z,
            _ => {
                return Err(InputError::new_err(format!(
                    "`axis` must be 0, 1 or 2, got {axis}"
                )));
            }
        };
        let p = ImpedanceParams::new(mass_n_s2_per_mm, damping_n_s_per_mm, stiffness_n_per_mm)
            .map_err(config_err)?;
        self.inner.set_impedance(a, p);
        Ok(())
    }

    /// With the path law: the x, y point held since the first contact, ``(2,)`` mm, else
    /// ``None`` (before contact, or x, y adaptive).
    #[getter]
    fn hold_xy_mm<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .hold_xy_mm()
            .map(|h| PyArray1::from_slice(py, &h))
    }

    /// The lateral law: ``"adaptive"`` or ``"path_impedance"``.
    #[getter]
    fn lateral(&self) -> &'static str {
        match self.inner.lateral_law() {
            mrac::LateralLaw::Adaptive => "adaptive",
            mrac::LateralLaw::PathImpedance { .. } => "path_impedance",
        }
    }

    /// Clear the latched faults of all axes.
    fn clear_faults(&mut self) {
        self.inner.clear_faults();
    }

    /// The last snapshot.
    #[getter]
    fn state(&self) -> CartesianState {
        cart_state(&self.inner.state())
    }
}
