//! `irb6.Scenario`: the simulator crate (`crates/sim`) from Python — load a scenario by name
//! or path, change any field (validated by the simulator's own parser), run it with the GIL
//! released, get the traces as numpy arrays and the same metrics JSON the `sim` CLI writes.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{ScenarioError, SimError as PySimError};

/// The Python exception of a simulator error (`ScenarioError` for scenario problems).
pub(crate) fn sim_err(e: &sim::SimError) -> PyErr {
    match e {
        sim::SimError::Io { .. }
        | sim::SimError::Parse { .. }
        | sim::SimError::Invalid { .. }
        | sim::SimError::UnknownScenario { .. }
        | sim::SimError::Change { .. } => ScenarioError::new_err(e.to_string()),
        _ => PySimError::new_err(e.to_string()),
    }
}

fn to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, to_py(py, v)?)?;
    }
    Ok(d)
}

/// A Python value as a TOML value of a scenario field (`path` names it in errors).
pub(crate) fn from_py(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(obj.extract()?));
    }
    if let Ok(f) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = obj.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let sub = format!("{path}.{k}");
            t.insert(k, from_py(&v, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>()
        || obj.is_instance_of::<PyTuple>()
        || obj.hasattr("__array__")?
    {
        let mut a = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            a.push(from_py(&x?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    Err(ScenarioError::new_err(format!(
        "`{path}`: cannot store a {} in a scenario",
        obj.get_type().name()?
    )))
}

/// A simulator scenario (``crates/sim/scenarios/*.toml``, or any TOML file): immutable-style
/// value object holding the validated TOML text.
///
/// ``Scenario.load(name_or_path)``, ``Scenario.from_toml(text, name)``; ``get(path)`` /
/// ``set(path, value)`` on dotted field paths (``"controller.zeta"``, ``"surface.position_mm"``,
/// ``"variant.1.speed_mm_s"``) -- every change is re-validated by the simulator's parser and a
/// rejected change raises ``ScenarioError`` (naming the field, value and unit) and leaves the
/// scenario unchanged; ``replace({path: value, ...})`` returns a changed copy;
/// ``run(seed=None, out_dir=None)`` runs it. Picklable (for Dask).
#[pyclass(module = "irb6", from_py_object)]
#[derive(Clone)]
pub struct Scenario {
    text: String,
    name: String,
    parsed: sim::scenario::Scenario,
}

impl Scenario {
    fn parse(text: String, file: &str, name: &str) -> PyResult<Self> {
        let parsed = sim::scenario::Scenario::parse(&text, file, name).map_err(|e| sim_err(&e))?;
        Ok(Self {
            text,
            name: name.to_owned(),
            parsed,
        })
    }

    fn table(&self) -> PyResult<toml::Value> {
        self.text
            .parse::<toml::Table>()
            .map(toml::Value::Table)
            .map_err(|e| ScenarioError::new_err(e.to_string()))
    }

    /// The parsed scenario.
    pub(crate) const fn parsed(&self) -> &sim::scenario::Scenario {
        &self.parsed
    }

    /// Dotted-path changes through the simulator's `sim::scenario::edit` (the same code `sim sweep` uses).
    pub(crate) fn with_changes(&self, changes: &[(String, toml::Value)]) -> PyResult<Self> {
        let text = sim::scenario::edit::apply_changes(&self.text, &self.name, changes)
            .map_err(|e| sim_err(&e))?;
        Self::parse(text, &format!("{} (modified)", self.name), &self.name)
    }
}

#[pymethods]
impl Scenario {
    /// A built-in scenario by name (see ``Scenario.builtins()``) or a TOML file by path.
    #[staticmethod]
    pub(crate) fn load(name_or_path: &str) -> PyResult<Self> {
        let sc = sim::scenario::Scenario::load(name_or_path).map_err(|e| sim_err(&e))?;
        let text = match sim::scenario::BUILTIN
            .iter()
            .find(|(n, _)| *n == name_or_path)
        {
            Some((_, t)) => (*t).to_owned(),
            None => std::fs::read_to_string(name_or_path)
                .map_err(|e| ScenarioError::new_err(format!("{name_or_path}: {e}")))?,
        };
        Ok(Self {
            text,
            name: sc.name.clone(),
            parsed: sc,
        })
    }

    /// A scenario from TOML text (validated); ``name`` names it in outputs and errors.
    #[staticmethod]
    #[pyo3(signature = (text, name="scenario"))]
    fn from_toml(text: &str, name: &str) -> PyResult<Self> {
        Self::parse(text.to_owned(), name, name)
    }

    /// Names of the built-in scenarios.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        sim::scenario::BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// Scenario name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
    /// Plot/summary title.
    #[getter]
    fn title(&self) -> &str {
        &self.parsed.title
    }
    /// Simulated time per variant, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.parsed.duration_s
    }
    /// Controller period, s.
    #[getter]
    fn controller_dt_s(&self) -> f64 {
        self.parsed.controller_dt_s
    }
    /// Default seed of the noise streams.
    #[getter]
    fn seed(&self) -> u64 {
        self.parsed.seed
    }
    /// Labels of the variants (one run each).
    #[getter]
    fn variants(&self) -> Vec<String> {
        self.parsed
            .variants
            .iter()
            .map(|v| v.label.clone())
            .collect()
    }
    /// The expected adaptive position (3.7) ``xE + fR/kE``, mm.
    #[getter]
    fn expected_f_mm(&self) -> f64 {
        self.parsed.expected_f_mm()
    }
    /// The (validated) TOML text.
    #[getter]
    fn toml(&self) -> &str {
        &self.text
    }

    /// The scenario as nested dicts/lists (the TOML structure).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match self.table()? {
            toml::Value::Table(t) => table_to_py(py, &t),
            _ => Err(ScenarioError::new_err("scenario is not a table")),
        }
    }

    /// The value at a dotted field path, e.g. ``"controller.zeta"``.
    fn get<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        let src = sim::scenario::edit::ScenarioSource {
            text: self.text.clone(),
            file: self.name.clone(),
            name: self.name.clone(),
        };
        let v = src.get(path).map_err(|e| sim_err(&e))?;
        v.map_or_else(
            || Err(ScenarioError::new_err(format!("no field `{path}`"))),
            |v| to_py(py, &v),
        )
    }

    /// Sets the field at a dotted path (validated; unchanged on error).
    fn set(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = from_py(value, path)?;
        *self = self.with_changes(&[(path.to_owned(), v)])?;
        Ok(())
    }

    /// A copy with several fields changed: ``sc.replace({"controller.zeta": 1.5})``.
    fn replace(&self, changes: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut c = Vec::new();
        for (k, v) in changes.iter() {
            let k: String = k.extract()?;
            let val = from_py(&v, &k)?;
            c.push((k, val));
        }
        self.with_changes(&c)
    }

    /// Runs every variant (GIL released) with ``seed`` (default: the scenario's). With
    /// ``out_dir`` it also writes what the CLI writes (``metrics.json``, one CSV per variant,
    /// the PNG plots, and the ``run.mcap`` recording that Foxglove opens) there. Returns a dict: ``name``, ``seed``, ``metrics_json`` (the text of
    /// the CLI's ``metrics.json``), ``summary``, ``files`` (paths written), and ``variants``:
    /// a list of ``{"label", "traces"}`` with ``traces`` a dict of ``(N,)`` arrays, one per
    /// controller cycle: ``t_s, fr_n, force_n, force_filtered_n, fr_minus_em_n, e_n, em_n,
    /// e_dot_n_s, em_dot_n_s, f_mm, kp_mm_per_n, kd_mm_s_per_n, xr_mm, xc_mm, xm_mm``
    /// (float64) and ``in_contact`` (bool). ``irb6.sim.run`` adds the parsed metrics.
    ///
    /// ``record_bus=True`` (with ``out_dir``, firmware scenarios) also records every port
    /// access of the firmware in ``run.mcap``, as ``sim run --record-bus``: the recording
    /// ``irb6.sim.replay`` replays.
    #[pyo3(signature = (seed=None, out_dir=None, record_bus=false))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
        out_dir: Option<PathBuf>,
        record_bus: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if record_bus && out_dir.is_none() {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "record_bus=True needs out_dir: the bus trace is recorded in out_dir/run.mcap",
            ));
        }
        let sc = self.parsed.clone();
        let seed = seed.unwrap_or(sc.seed);
        let (res, files) = py
            .detach(move || -> Result<_, sim::SimError> {
                match &out_dir {
                    Some(d) => {
                        let r = sim::outputs::run_to_dir_bus(
                            &sc,
                            seed,
                            d,
                            &mut |_| {},
                            &mut (),
                            record_bus,
                        )?;
                        Ok((r.result, r.files))
                    }
                    None => Ok((sim::experiments::run(&sc, seed, &mut |_| {})?, Vec::new())),
                }
            })
            .map_err(|e| sim_err(&e))?;
        result_dict(py, &res, &files)
    }

    /// Pickle support: rebuilt from the TOML text.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f = py.import("irb6._irb6")?.getattr("_scenario_from_toml")?;
        (f, (self.text.clone(), self.name.clone()))
            .into_pyobject(py)
            .map(Bound::into_any)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.parsed == other.parsed
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, title={:?}, variants={:?})",
            self.name,
            self.parsed.title,
            self.variants()
        )
    }
}

/// The dict of a run (``Scenario.run``, ``irb6.sim.run``): ``name``, ``seed``,
/// ``metrics_json``, ``summary``, ``files`` and ``variants`` (label, traces).
pub(crate) fn result_dict<'py>(
    py: Python<'py>,
    res: &sim::experiments::RunResult,
    files: &[PathBuf],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &res.scenario.name)?;
    d.set_item("seed", res.seed)?;
    d.set_item("metrics_json", res.metrics_json())?;
    d.set_item("summary", res.summary())?;
    d.set_item(
        "files",
        files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    let vars = PyList::empty(py);
    for v in &res.variants {
        let r = &v.rows;
        let t = PyDict::new(py);
        macro_rules! col {
            ($($f:ident),*) => {$(
                t.set_item(stringify!($f), PyArray1::from_vec(py, r.iter().map(|x| x.$f).collect()))?;
            )*};
        }
        col!(
            t_s,
            fr_n,
            force_n,
            force_filtered_n,
            fr_minus_em_n,
            e_n,
            em_n,
            e_dot_n_s,
            em_dot_n_s,
            f_mm,
            kp_mm_per_n,
            kd_mm_s_per_n,
            xr_mm,
            xc_mm,
            xm_mm
        );
        t.set_item(
            "in_contact",
            PyArray1::from_vec(py, r.iter().map(|x| x.in_contact).collect()),
        )?;
        let vd = PyDict::new(py);
        vd.set_item("label", &v.variant.label)?;
        vd.set_item("traces", t)?;
        vars.append(vd)?;
    }
    d.set_item("variants", vars)?;
    Ok(d)
}

/// Rebuilds a ``Scenario`` from its TOML text (used by pickling).
#[pyfunction]
fn _scenario_from_toml(text: &str, name: &str) -> PyResult<Scenario> {
    Scenario::parse(text.to_owned(), name, name)
}

/// Registers the simulator classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_function(wrap_pyfunction!(_scenario_from_toml, m)?)?;
    Ok(())
}
