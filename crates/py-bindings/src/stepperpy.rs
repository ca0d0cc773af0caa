//! The stepping core of `irb6.sim.ContactEnv` / `ContactVectorEnv` (`python/irb6/env.py`): a
//! thin skin over [`crate::envs::Env`] (a `firmware_1dof` scenario on the §5.1 axis or a
//! `firmware_3axis` scenario on the three Cartesian axes, one firmware cycle per step, the GIL
//! released). An action of the wrong length is a `ValueError` naming the expected shape.

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sim::SimError;

use std::sync::Arc;

use crate::envs::{Action, Env, OBS_FIELDS, OBS3_FIELDS, Outcome, check_action};
use crate::pool::Pool;
use crate::simpy::{Scenario, sim_err};

/// `(kind, value)` of a fault, `kind` the firmware's `FaultKind` name (`"SpeedLimit"` …).
fn fault_of(o: &Outcome) -> Option<(String, f64)> {
    o.fault.map(|(k, v)| (format!("{k:?}"), v))
}

fn parse_action(s: &str) -> PyResult<Action> {
    Action::parse(s).map_err(PyValueError::new_err)
}

/// One episode stepped from Python (the core of ``irb6.sim.ContactEnv``; use that): a
/// ``firmware_1dof`` or ``firmware_3axis`` scenario. ``reset(seed)`` returns the first
/// observation (order ``fields``); ``step(action)`` returns ``(obs, terminated, truncated,
/// fault, dac_v)`` with ``fault`` ``None`` or ``(kind, value)``.
#[pyclass(module = "irb6")]
pub struct _ContactStepper {
    env: Env,
}

#[pymethods]
impl _ContactStepper {
    #[new]
    #[pyo3(signature = (scenario, action="correction_mm", variant=0, max_step_mm=0.5))]
    fn new(scenario: &Scenario, action: &str, variant: usize, max_step_mm: f64) -> PyResult<Self> {
        let action = parse_action(action)?;
        let env =
            Env::new(scenario.parsed(), action, variant, max_step_mm).map_err(|e| sim_err(&e))?;
        Ok(Self { env })
    }

    /// The fields of a 1-DOF observation vector, in order.
    #[staticmethod]
    fn obs_fields() -> Vec<&'static str> {
        OBS_FIELDS.to_vec()
    }

    /// The fields of a 3-axis observation vector, in order (base axes).
    #[staticmethod]
    fn obs_fields_3axis() -> Vec<&'static str> {
        OBS3_FIELDS.to_vec()
    }

    /// The fields of this environment's observation vector, in order.
    #[getter]
    fn fields(&self) -> Vec<&'static str> {
        self.env.obs_fields().to_vec()
    }

    /// Number of axes stepped: 1 (``firmware_1dof``) or 3 (``firmware_3axis``).
    #[getter]
    fn axes(&self) -> usize {
        self.env.axes()
    }

    /// Number of values of an action.
    #[getter]
    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    /// Cycles of an episode (the scenario's duration).
    #[getter]
    fn episode_cycles(&self) -> usize {
        self.env.episode_cycles()
    }

    /// A new episode with noise seed ``seed``: the first observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let env = &mut self.env;
        let o = py.detach(|| env.reset(seed)).map_err(|e| sim_err(&e))?;
        Ok(PyArray1::from_slice(py, o.obs()))
    }

    /// One cycle with ``action``: ``(obs, terminated, truncated, fault, dac_v)``.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        bool,
        bool,
        Option<(String, f64)>,
        [f64; 5],
    )> {
        let a = action.as_slice()?.to_vec();
        check_action(&a, self.env.action_dim()).map_err(PyValueError::new_err)?;
        let env = &mut self.env;
        let out = py.detach(|| env.step(&a)).map_err(|e| sim_err(&e))?;
        Ok((
            PyArray1::from_slice(py, out.obs()),
            out.terminated,
            out.truncated,
            fault_of(&out),
            out.dac_v,
        ))
    }
}

/// One result slot of a vector step.
type Slot = Result<Outcome, SimError>;

/// A pool slot as a step's slot (a panic or a stopped thread as a `SimError`).
fn slot_of(s: crate::pool::Slot<Slot>) -> Slot {
    s.unwrap_or_else(|e| {
        Err(SimError::Config {
            component: "controller",
            message: e.to_string(),
        })
    })
}

/// ``num_envs`` episodes stepped together in one call with the GIL released, on the calling
/// thread and persistent threads (one per core in all, each owning a fixed slice of the
/// environments) (the core of
/// ``irb6.sim.ContactVectorEnv``; use that). ``reset(seeds)`` returns the ``(N, obs_dim)``
/// observations; ``step(actions, reset_seeds)`` steps every environment whose
/// ``reset_seeds[i]`` is ``None`` and resets the others with that seed, returning ``(obs,
/// terminated, truncated, faults, dac_v)``.
#[pyclass(module = "irb6")]
pub struct _ContactVectorStepper {
    /// The environments, each owned by the calling thread (the first slice) or by one
    /// persistent thread (started here, joined on drop).
    pool: Pool<Env, Slot>,
    /// Values of one action.
    action_dim: usize,
    /// Values of one observation.
    obs_dim: usize,
    /// Axes stepped (1 or 3).
    axes: usize,
}

impl _ContactVectorStepper {
    #[allow(clippy::type_complexity)]
    fn pack<'py>(
        &self,
        py: Python<'py>,
        slots: Vec<Slot>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Vec<bool>,
        Vec<bool>,
        Vec<Option<(String, f64)>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let n = slots.len();
        let k = self.obs_dim;
        let (mut obs, mut dac) = (Vec::with_capacity(n * k), Vec::with_capacity(n * 5));
        let (mut term, mut trunc, mut faults) = (Vec::new(), Vec::new(), Vec::new());
        for s in slots {
            let out = s.map_err(|e| sim_err(&e))?;
            obs.extend_from_slice(out.obs());
            dac.extend_from_slice(&out.dac_v);
            term.push(out.terminated);
            trunc.push(out.truncated);
            faults.push(fault_of(&out));
        }
        let obs = PyArray1::from_vec(py, obs).reshape([n, k])?;
        let dac = PyArray1::from_vec(py, dac).reshape([n, 5])?;
        Ok((obs, term, trunc, faults, dac))
    }
}

#[pymethods]
impl _ContactVectorStepper {
    #[new]
    #[pyo3(signature = (scenario, num_envs, action="correction_mm", variant=0, max_step_mm=0.5))]
    fn new(
        scenario: &Scenario,
        num_envs: usize,
        action: &str,
        variant: usize,
        max_step_mm: f64,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err(
                "num_envs = 0: at least one environment",
            ));
        }
        let action = parse_action(action)?;
        let env =
            Env::new(scenario.parsed(), action, variant, max_step_mm).map_err(|e| sim_err(&e))?;
        let (action_dim, obs_dim, axes) = (env.action_dim(), env.obs_fields().len(), env.axes());
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        let pool = Pool::new(vec![env; num_envs], cores).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("cannot start the stepping threads: {e}"))
        })?;
        Ok(Self {
            pool,
            action_dim,
            obs_dim,
            axes,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.pool.len()
    }

    /// Number of threads stepping the environments (1: on the calling thread).
    #[getter]
    fn threads(&self) -> usize {
        self.pool.threads()
    }

    /// Number of axes stepped: 1 (``firmware_1dof``) or 3 (``firmware_3axis``).
    #[getter]
    fn axes(&self) -> usize {
        self.axes
    }

    /// New episodes, environment ``i`` with noise seed ``seeds[i]``: ``(N, obs_dim)``
    /// observations.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if seeds.len() != self.pool.len() {
            return Err(PyValueError::new_err(format!(
                "{} seeds for {} environments",
                seeds.len(),
                self.pool.len()
            )));
        }
        let pool = &mut self.pool;
        let slots = py.detach(|| pool.run(Arc::new(move |i, e: &mut Env| e.reset(seeds[i]))));
        let slots = slots.into_iter().map(slot_of).collect();
        Ok(self.pack(py, slots)?.0)
    }

    /// Steps every environment with its row of ``actions`` ``(N, action_dim)``, or resets it
    /// where ``reset_seeds[i]`` is a seed: ``(obs, terminated, truncated, faults, dac_v)``.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        reset_seeds: Vec<Option<u64>>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Vec<bool>,
        Vec<bool>,
        Vec<Option<(String, f64)>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let n = self.pool.len();
        let k = self.action_dim;
        let shape = actions.shape();
        if shape != [n, k] || reset_seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "actions of shape {shape:?} and {} reset seeds: expected ({n}, {k}) and {n}",
                reset_seeds.len()
            )));
        }
        let a = actions.as_array().as_standard_layout().into_owned();
        let a = a.as_slice().unwrap_or(&[]).to_vec();
        let pool = &mut self.pool;
        let slots = py.detach(|| {
            pool.run(Arc::new(move |i, e: &mut Env| match reset_seeds[i] {
                Some(s) => e.reset(s),
                None => e.step(&a[i * k..(i + 1) * k]),
            }))
        });
        self.pack(py, slots.into_iter().map(slot_of).collect())
    }
}

/// Registers the stepper classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<_ContactStepper>()?;
    m.add_class::<_ContactVectorStepper>()?;
    Ok(())
}
