//! `irb6.sim.replay`: the bus replay of the simulator (`sim::replay`, as `sim replay`) from
//! Python. A thin skin: the recording is read and replayed by `sim::replay` with the GIL
//! released; this file only converts the arguments and the verdict (or the open-loop what-if
//! comparison, as numpy arrays).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::errors::ScenarioError;
use crate::simpy::{Scenario, from_py, sim_err};

/// The changes of `changes`: a dict `{path: value}` (values as in `Scenario.set`) or a list
/// of `"PATH=VALUE"` strings (as `sim replay --set`).
fn changes_of(changes: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<(String, toml::Value)>> {
    let Some(obj) = changes else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    if let Ok(d) = obj.cast::<PyDict>() {
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let val = from_py(&v, &k)?;
            out.push((k, val));
        }
        return Ok(out);
    }
    if obj.is_instance_of::<PyString>() {
        return Err(ScenarioError::new_err(
            "changes: a dict {path: value} or a list of \"PATH=VALUE\" strings, not one string",
        ));
    }
    for (i, item) in obj.try_iter()?.enumerate() {
        let s: String = item?.extract().map_err(|_| {
            ScenarioError::new_err(format!("changes[{i}]: expected a \"PATH=VALUE\" string"))
        })?;
        let (k, v) = s.split_once('=').ok_or_else(|| {
            ScenarioError::new_err(format!("changes[{i}] = {s:?}: expected PATH=VALUE"))
        })?;
        out.push((
            k.trim().to_owned(),
            sim::scenario::edit::parse_value(v.trim()),
        ));
    }
    Ok(out)
}

/// The scenario the recording ran: `scenario` (a `Scenario`, a built-in name or a TOML
/// path), else the built-in named in the recording.
fn base_scenario(scenario: Option<&Bound<'_, PyAny>>, recorded: &str) -> PyResult<Scenario> {
    match scenario {
        None => Scenario::load(recorded),
        Some(s) => match s.extract::<Scenario>() {
            Ok(sc) => Ok(sc),
            Err(_) => Scenario::load(&s.extract::<String>().map_err(|_| {
                ScenarioError::new_err(
                    "scenario: a Scenario, a built-in name or a path to a TOML file",
                )
            })?),
        },
    }
}

/// The verdict of a checked replay as a dict.
fn verdict_dict<'py>(py: Python<'py>, v: &sim::replay::Verdict) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("identical", v.identical())?;
    d.set_item("segments", v.segments)?;
    d.set_item("accesses", v.accesses)?;
    d.set_item("records", v.records)?;
    d.set_item("digests", v.digests.clone())?;
    let div = match &v.divergence {
        None => None,
        Some(x) => {
            let dd = PyDict::new(py);
            dd.set_item("variant", x.variant)?;
            dd.set_item("kind", x.kind.name())?;
            dd.set_item("cycle", x.cycle)?;
            dd.set_item("time_s", x.time_s)?;
            let a = x.access.as_ref();
            dd.set_item("index", a.map(|a| a.index))?;
            dd.set_item("port", a.map(|a| a.port))?;
            dd.set_item("expected", a.map(|a| a.expected.clone()))?;
            dd.set_item("actual", a.map(|a| a.actual.clone()))?;
            dd.set_item("fields", x.fields.clone())?;
            let read = match &x.read {
                None => None,
                Some(r) => {
                    let rd = PyDict::new(py);
                    rd.set_item("index", r.index)?;
                    rd.set_item("port", r.port)?;
                    rd.set_item("expected", r.expected.clone())?;
                    rd.set_item("actual", r.actual.clone())?;
                    Some(rd)
                }
            };
            dd.set_item("read", read)?;
            dd.set_item("message", x.to_string())?;
            Some(dd)
        }
    };
    d.set_item("divergence", div)?;
    Ok(d)
}

/// An `(N, W)` array of `rows`.
fn matrix<'py, T: numpy::Element + Copy, const W: usize>(
    py: Python<'py>,
    rows: impl Iterator<Item = [T; W]>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let v: Vec<Vec<T>> = rows.map(|r| r.to_vec()).collect();
    if v.is_empty() {
        return PyArray1::<T>::from_vec(py, Vec::new()).reshape([0, W]);
    }
    Ok(PyArray2::from_vec2(py, &v)?)
}

/// The open-loop comparison as a dict of per-cycle numpy arrays.
fn what_if_dict<'py>(
    py: Python<'py>,
    w: &sim::replay::WhatIf,
    files: Vec<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let c = &w.cycles;
    d.set_item("open_loop", true)?;
    d.set_item(
        "identical",
        !c.iter().any(sim::replay::WhatIfCycle::differs),
    )?;
    d.set_item("first_differences", w.first_differences())?;
    d.set_item("misaligned", w.misaligned.clone())?;
    let col = |f: &dyn Fn(&sim::replay::WhatIfCycle) -> u64| c.iter().map(f).collect::<Vec<_>>();
    d.set_item(
        "variant",
        PyArray1::from_vec(py, col(&|x| x.variant as u64)),
    )?;
    d.set_item("cycle", PyArray1::from_vec(py, col(&|x| x.cycle as u64)))?;
    d.set_item(
        "t_s",
        PyArray1::from_vec(py, c.iter().map(|x| x.t_s).collect()),
    )?;
    d.set_item("xc_mm_recorded", matrix(py, c.iter().map(|x| x.xc_mm[0]))?)?;
    d.set_item("xc_mm_what_if", matrix(py, c.iter().map(|x| x.xc_mm[1]))?)?;
    d.set_item(
        "velocity_word_recorded",
        matrix(py, c.iter().map(|x| x.velocity_word[0]))?,
    )?;
    d.set_item(
        "velocity_word_what_if",
        matrix(py, c.iter().map(|x| x.velocity_word[1]))?,
    )?;
    d.set_item(
        "contact_z",
        PyArray1::from_vec(py, c.iter().map(|x| x.contact_z).collect()),
    )?;
    d.set_item(
        "differs",
        PyArray1::from_vec(
            py,
            c.iter().map(sim::replay::WhatIfCycle::differs).collect(),
        ),
    )?;
    let paths = PyList::empty(py);
    for p in files {
        paths.append(p.display().to_string())?;
    }
    d.set_item("files", paths)?;
    Ok(d)
}

/// Replays the bus recording `path` (a `run.mcap` of `sim run --record-bus`); see
/// `irb6.sim.replay`.
#[pyfunction]
#[pyo3(signature = (path, changes=None, scenario=None, out_dir=None))]
fn _replay<'py>(
    py: Python<'py>,
    path: PathBuf,
    changes: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    out_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let changes = changes_of(changes)?;
    let rec = py
        .detach(|| sim::replay::read_recording(&path))
        .map_err(|e| sim_err(&e))?;
    let base = base_scenario(scenario, &rec.scenario)?;
    if changes.is_empty() {
        let sc = base.parsed().clone();
        let v = py
            .detach(|| sim::replay::replay(&rec, &sc))
            .map_err(|e| sim_err(&e))?;
        return verdict_dict(py, &v);
    }
    let changed = base.with_changes(&changes)?.parsed().clone();
    let described: Vec<String> = changes.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let (w, files) = py
        .detach(|| -> Result<_, sim::SimError> {
            let w = sim::replay::what_if(&rec, &changed)?;
            let files = match &out_dir {
                Some(d) => sim::replay::write_what_if(&w, &described.join(" "), d)?,
                None => Vec::new(),
            };
            Ok((w, files))
        })
        .map_err(|e| sim_err(&e))?;
    what_if_dict(py, &w, files)
}

/// Registers the replay function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_replay, m)?)?;
    Ok(())
}
