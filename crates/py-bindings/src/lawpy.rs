//! `irb6.sim.run(scenario, controller=...)`: a Python force law in the firmware's loop. A thin
//! skin over `sim::experiments::stepping::run_with_law`: the firmware runs its external mode
//! (sensing, limits and the whole supervisor as in the built-in §5.1 mode) and calls the
//! Python callable inside each cycle; the run gives the same traces, metrics and files as
//! `sim run`. The callable needs the GIL, so this run holds it (unlike `Scenario.run`).

use std::path::PathBuf;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::experiments::external_law::{DEFAULT_MAX_STEP_MM, LawObservation};

use crate::errors::SimError as PySimError;
use crate::force::AxisConfig;
use crate::simpy::{Scenario, result_dict, sim_err};

/// The observation dict of one cycle (module `irb6.sim`, ``run(controller=...)``).
fn observation<'py>(
    py: Python<'py>,
    variant: usize,
    o: &LawObservation,
    tool_velocity_mm_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let i = &o.inputs;
    d.set_item("variant", variant)?;
    d.set_item("t_s", i.t_s)?;
    d.set_item("dt_s", i.dt_s)?;
    d.set_item("force_filtered_n", -i.force_filtered_n[2])?;
    d.set_item("force_raw_n", -i.force_n[2])?;
    d.set_item("reference_force_n", o.reference_force_n)?;
    d.set_item("xc_mm", i.xc_mm[2])?;
    d.set_item("tool_mm", o.tool_mm)?;
    d.set_item("tool_velocity_mm_s", tool_velocity_mm_s)?;
    d.set_item("in_contact", o.in_contact)?;
    Ok(d)
}

/// The fault of a variant as a dict (``kind``, ``name``, ``value``, ``t_s``, ``message``).
fn fault_dict<'py>(
    py: Python<'py>,
    f: &sim::experiments::external_law::LawFault,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", format!("{:?}", f.kind))?;
    d.set_item("name", f.kind.name())?;
    d.set_item("value", f.value)?;
    d.set_item("t_s", f.t_s)?;
    d.set_item("message", &f.message)?;
    Ok(d)
}

/// Runs ``scenario`` (a ``firmware_1dof`` scenario) with ``controller`` as its force law: see
/// ``irb6.sim.run``. Returns the dict of ``Scenario.run`` plus, per variant, ``fault``
/// (``None`` or a dict ``kind, name, value, t_s, message``).
/// Where a law run with `out_dir` records `run.mcap` until the folder is written: a hidden
/// file beside `dir` (its name, the process id).
fn staging_mcap(dir: &std::path::Path) -> PathBuf {
    let name = dir
        .file_name()
        .map_or_else(|| "out".to_owned(), |n| n.to_string_lossy().into_owned());
    dir.with_file_name(format!(".{name}.law-{}.mcap", std::process::id()))
}

#[pyfunction]
#[pyo3(signature = (scenario, controller, seed=None, out_dir=None, max_step_mm=DEFAULT_MAX_STEP_MM))]
fn _run_with_controller<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    controller: Bound<'py, PyAny>,
    seed: Option<u64>,
    out_dir: Option<PathBuf>,
    max_step_mm: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if !controller.is_callable() {
        return Err(PyTypeError::new_err(format!(
            "controller: expected a callable (observation dict -> XC in mm), got a {}",
            controller.get_type().name()?
        )));
    }
    let sc = scenario.parsed().clone();
    let seed = seed.unwrap_or(sc.seed);
    // the first exception of the callable (with where it happened); the law then returns NaN,
    // which the firmware rejects, so the run stops at once
    let mut raised: Option<(PyErr, usize, f64)> = None;
    let mut prev_tool: Option<(usize, f64)> = None;
    let mut law = |i: usize, o: &LawObservation| -> [f64; 3] {
        if raised.is_some() {
            return [f64::NAN; 3];
        }
        let v = match prev_tool {
            Some((j, x)) if j == i => (o.tool_mm - x) / o.inputs.dt_s,
            _ => 0.0,
        };
        prev_tool = Some((i, o.tool_mm));
        let r =
            observation(py, i, o, v)
                .and_then(|d| controller.call1((d,)))
                .and_then(|x| {
                    x.extract::<f64>().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "the controller returned a {}: expected a float, XC on the axis X in mm",
                        x.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string())
                    ))
                })
                });
        match r {
            Ok(xc) => [0.0, 0.0, xc],
            Err(e) => {
                raised = Some((e, i, o.inputs.t_s));
                [f64::NAN; 3]
            }
        }
    };
    let out = match &out_dir {
        Some(dir) => {
            // `RunResult::write` replaces `dir` atomically: the recording is made beside it and
            // moved in after
            let tmp = staging_mcap(dir);
            let mut rec = sim::outputs::record::Recorder::start(
                &tmp,
                &sc,
                seed,
                sim::outputs::record::RecordConfig::default(),
            )
            .map_err(|e| sim_err(&e))?;
            let r = sim::experiments::stepping::run_with_law(
                &sc,
                seed,
                max_step_mm,
                &mut rec,
                &mut law,
            );
            let stats = rec.finish();
            let out = r.and_then(|r| {
                let stats = stats?;
                let mut files = r.result.write(dir)?;
                let mcap = dir.join("run.mcap");
                std::fs::rename(&stats.path, &mcap).map_err(|e| sim::SimError::Output {
                    path: mcap.clone(),
                    message: e.to_string(),
                })?;
                files.push(mcap);
                Ok((r, files))
            });
            if out.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            out
        }
        None => sim::experiments::stepping::run_with_law(&sc, seed, max_step_mm, &mut (), &mut law)
            .map(|r| (r, Vec::new())),
    };
    if let Some((e, i, t)) = raised {
        let err = PySimError::new_err(format!(
            "the controller raised in variant {i} at t = {t:.4} s: {e}"
        ));
        err.set_cause(py, Some(e));
        return Err(err);
    }
    let (res, files) = out.map_err(|e| sim_err(&e))?;
    let d = result_dict(py, &res.result, &files)?;
    let vars = d
        .get_item("variants")?
        .ok_or_else(|| PySimError::new_err("no variants"))?;
    let vars = vars.cast::<PyList>()?;
    for (v, f) in vars.iter().zip(&res.faults) {
        let f = f.as_ref().map(|f| fault_dict(py, f)).transpose()?;
        v.set_item("fault", f)?;
    }
    Ok(d)
}

/// The §5.1 law of variant ``variant`` as the firmware's built-in mode runs it: its
/// ``AxisConfig`` (Euler integration, impact compensation as the scenario says, the force
/// filter the identity because the firmware filters the force before the law) and the
/// approach speed, mm/s. ``AxisController(cfg, x0_mm).step_tracking(force_n, x0_mm +
/// speed * (t_s + dt_s), dt_s).xc_mm`` is then the built-in law's ``XC``.
#[pyfunction]
#[pyo3(signature = (scenario, variant=0))]
fn _law_config(scenario: &Scenario, variant: usize) -> PyResult<(AxisConfig, f64)> {
    let (cfg, speed) = crate::envs::law_of(scenario.parsed(), variant).map_err(|e| sim_err(&e))?;
    Ok((AxisConfig::from_inner(cfg), speed))
}

/// Registers `_run_with_controller` and `_law_config`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_run_with_controller, m)?)?;
    m.add_function(wrap_pyfunction!(_law_config, m)?)?;
    Ok(())
}
