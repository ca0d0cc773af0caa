//! The adaptive impedance force controllers of the `mrac` crate from Python.

use mrac::{
    AdaptationMode, Bounds, ContactConfig, ContactLatch, ContactPolarity, Discretisation, FLawSign,
    FreeMotion, Iir, ImpedanceParams, MracGains, ReferenceChange,
};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::array::as_f64;
use crate::errors::{ForceControlConfigError, InputError, config_err, fault_err};
use numpy::PyUntypedArrayMethods;

/// Names of the float fields of an axis snapshot, in the column order of
/// ``AxisState.as_array()`` and of the traces of ``run``.
pub const STATE_FIELDS: [&str; 16] = [
    "xc_mm",
    "xc_velocity_mm_s",
    "x_ref_mm",
    "x_desired_mm",
    "f0_mm",
    "force_raw_n",
    "force_n",
    "reference_force_n",
    "e_n",
    "e_dot_n_s",
    "em_n",
    "em_dot_n_s",
    "q_n",
    "f_mm",
    "kp_mm_per_n",
    "kd_mm_s_per_n",
];

/// The fault bits of ``AxisState.faults`` (latched until ``clear_faults``).
pub const FAULT_BITS: [(&str, u8); 5] = [
    ("non_finite_force", 1),
    ("non_finite_dt", 2),
    ("non_positive_dt", 4),
    ("non_finite_state", 8),
    ("non_finite_setpoint", 16),
];

fn state_floats(s: &mrac::AxisState) -> [f64; 16] {
    [
        s.xc_mm,
        s.xc_velocity_mm_s,
        s.x_ref_mm,
        s.x_desired_mm,
        s.f0_mm,
        s.force_raw_n,
        s.force_n,
        s.reference_force_n,
        s.e_n,
        s.e_dot_n_s,
        s.em_n,
        s.em_dot_n_s,
        s.q_n,
        s.f_mm,
        s.kp_mm_per_n,
        s.kd_mm_s_per_n,
    ]
}

fn choice<T: Copy>(name: &str, value: &str, options: &[(&str, T)]) -> PyResult<T> {
    options
        .iter()
        .find(|(k, _)| *k == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = options.iter().map(|(k, _)| *k).collect();
            InputError::new_err(format!("`{name}` must be one of {names:?}, got {value:?}"))
        })
}

fn name_of<T: PartialEq>(value: T, options: &[(&'static str, T)]) -> &'static str {
    options
        .iter()
        .find(|(_, v)| *v == value)
        .map_or("?", |(k, _)| k)
}

const DISCRETISATION: [(&str, Discretisation); 2] = [
    ("euler", Discretisation::Euler),
    ("exact_zoh", Discretisation::ExactZoh),
];
const F_SIGN: [(&str, FLawSign); 2] = [
    ("derived", FLawSign::Derived),
    ("as_printed", FLawSign::AsPrinted),
];
const LATCH: [(&str, ContactLatch); 2] = [
    ("latched", ContactLatch::Latched),
    ("rearm", ContactLatch::Rearm),
];
const POLARITY: [(&str, ContactPolarity); 3] = [
    ("magnitude", ContactPolarity::Magnitude),
    ("positive", ContactPolarity::Positive),
    ("negative", ContactPolarity::Negative),
];
const ADAPTATION: [(&str, AdaptationMode); 2] = [
    ("adaptive", AdaptationMode::Adaptive),
    ("off", AdaptationMode::Off),
];
const FREE_MOTION: [(&str, FreeMotion); 2] = [
    ("track_reference", FreeMotion::TrackReference),
    ("filter", FreeMotion::Filter),
];
const REFERENCE_CHANGE: [(&str, ReferenceChange); 2] = [
    ("shift", ReferenceChange::Shift),
    ("step", ReferenceChange::Step),
];
const GAINS: [(&str, MracGains); 3] = [
    ("sec4", MracGains::THESIS_SEC4),
    ("sec5_2", MracGains::THESIS_SEC5_2),
    ("fig5_8", MracGains::THESIS_FIG5_8),
];

fn bounds(name: &str, v: Option<(f64, f64)>, default: Bounds) -> PyResult<Bounds> {
    let _ = name;
    Ok(v.map_or(default, |(low, high)| Bounds { low, high }))
}

fn filter_of(obj: &Bound<'_, PyAny>) -> PyResult<Iir> {
    if let Ok(s) = obj.extract::<String>() {
        return match s.as_str() {
            "identity" | "none" => Ok(Iir::identity()),
            "thesis_5_1" => Ok(Iir::thesis_5_1()),
            "thesis_5_2" => Ok(Iir::thesis_5_2()),
            _ => Err(InputError::new_err(format!(
                "`force_filter` must be \"identity\", \"thesis_5_1\", \"thesis_5_2\" or a (b, a) pair, got {s:?}"
            ))),
        };
    }
    let (b, a): (Bound<'_, PyAny>, Bound<'_, PyAny>) = obj.extract().map_err(|_| {
        InputError::new_err("`force_filter` must be a name or a (b, a) pair of coefficient arrays")
    })?;
    let b = as_f64(&b, "force_filter b")?;
    let a = as_f64(&a, "force_filter a")?;
    if b.ndim() != 1 || a.ndim() != 1 {
        return Err(InputError::new_err(
            "`force_filter` coefficients must be 1-D arrays",
        ));
    }
    let (b, a) = (b.to_vec()?, a.to_vec()?);
    Iir::from_coefficients(&b, &a).map_err(config_err)
}

/// Configuration of one axis of the adaptive impedance force controller (Fig. 3.4).
///
/// ``AxisConfig(preset="sec4", **overrides)``. Presets: ``"sec4"`` (the section 4
/// simulation: impedance m = 1, b = 6.32, k = 10, section 4 gains, zeta = 1,
/// omega = 20 rad/s, fR = 10 N, no force filter, Euler), ``"sec5_1"`` (as sec4 with the
/// printed filter (5.1)), ``"sec5_2"`` (section 5.2 gains, omega = 10 rad/s, filter (5.2),
/// fR = 40 N). Keyword overrides (units in the names):
///
/// - impedance (3.1): ``mass_n_s2_per_mm`` (N s^2/mm), ``damping_n_s_per_mm`` (N s/mm),
///   ``stiffness_n_per_mm`` (N/mm);
///   ``impedance_method`` / ``reference_method``: ``"euler"`` or ``"exact_zoh"``;
/// - adaptive laws (3.38): ``gains`` (preset ``"sec4"``, ``"sec5_2"``, ``"fig5_8"``), then
///   ``a1`` mm/(N s), ``a2`` mm/N, ``b1`` mm/(N^3 s), ``b2`` mm/N^3, ``c1`` mm s/N^3,
///   ``c2`` mm s^2/N^3, ``wp`` (-), ``wd_s`` s; reference model (3.10) ``zeta``,
///   ``omega_rad_s``; ``kp0_mm_per_n``, ``kd0_mm_s_per_n``; integrator bounds
///   ``f_bounds_mm``, ``kp_bounds_mm_per_n``, ``kd_bounds_mm_s_per_n`` as ``(low, high)``;
///   ``f_sign``: ``"derived"`` (stable, default) or ``"as_printed"`` (the erratum);
/// - contact detector: ``contact_on_n``, ``contact_off_n`` (N), ``contact_latch``
///   (``"latched"``/``"rearm"``), ``contact_polarity`` (``"magnitude"``/``"positive"``/
///   ``"negative"``);
/// - ``force_filter``: ``"identity"``, ``"thesis_5_1"``, ``"thesis_5_2"`` or ``(b, a)``;
/// - ``adaptation`` (``"adaptive"``/``"off"``), ``free_motion``
///   (``"track_reference"``/``"filter"``), ``reference_change`` (``"shift"``/``"step"``),
///   ``reference_force_n`` (N).
///
/// Invalid values (e.g. violating the Lyapunov condition (3.31) ``wp/wd < 2 zeta omega``)
/// raise ``ForceControlConfigError`` with the Rust message; unknown option names raise
/// ``InputError``. ``AxisConfig(**cfg.to_dict())`` rebuilds ``cfg``.
#[pyclass(module = "irb6", frozen, from_py_object)]
#[derive(Clone, Copy)]
pub struct AxisConfig {
    pub(crate) inner: mrac::AxisConfig,
    kp_bounds: Bounds,
    kd_bounds: Bounds,
}

#[pymethods]
impl AxisConfig {
    #[new]
    #[pyo3(signature = (preset="sec4", *, mass_n_s2_per_mm=None, damping_n_s_per_mm=None,
        stiffness_n_per_mm=None, impedance_method=None, reference_method=None, gains=None,
        a1=None, a2=None, b1=None, b2=None, c1=None, c2=None, wp=None, wd_s=None, zeta=None,
        omega_rad_s=None, kp0_mm_per_n=None, kd0_mm_s_per_n=None, f_bounds_mm=None,
        kp_bounds_mm_per_n=None, kd_bounds_mm_s_per_n=None, f_sign=None, contact_on_n=None,
        contact_off_n=None, contact_latch=None, contact_polarity=None, force_filter=None,
        adaptation=None, free_motion=None, reference_change=None, reference_force_n=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        preset: &str,
        mass_n_s2_per_mm: Option<f64>,
        damping_n_s_per_mm: Option<f64>,
        stiffness_n_per_mm: Option<f64>,
        impedance_method: Option<&str>,
        reference_method: Option<&str>,
        gains: Option<&str>,
        a1: Option<f64>,
        a2: Option<f64>,
        b1: Option<f64>,
        b2: Option<f64>,
        c1: Option<f64>,
        c2: Option<f64>,
        wp: Option<f64>,
        wd_s: Option<f64>,
        zeta: Option<f64>,
        omega_rad_s: Option<f64>,
        kp0_mm_per_n: Option<f64>,
        kd0_mm_s_per_n: Option<f64>,
        f_bounds_mm: Option<(f64, f64)>,
        kp_bounds_mm_per_n: Option<(f64, f64)>,
        kd_bounds_mm_s_per_n: Option<(f64, f64)>,
        f_sign: Option<&str>,
        contact_on_n: Option<f64>,
        contact_off_n: Option<f64>,
        contact_latch: Option<&str>,
        contact_polarity: Option<&str>,
        force_filter: Option<&Bound<'_, PyAny>>,
        adaptation: Option<&str>,
        free_motion: Option<&str>,
        reference_change: Option<&str>,
        reference_force_n: Option<f64>,
    ) -> PyResult<Self> {
        let base = match preset {
            "sec4" => mrac::AxisConfig::thesis_sec4(),
            "sec5_1" => mrac::AxisConfig::thesis_sec5_1(),
            "sec5_2" => mrac::AxisConfig::thesis_sec5_2(),
            other => {
                return Err(InputError::new_err(format!(
                    "`preset` must be \"sec4\", \"sec5_1\" or \"sec5_2\", got {other:?}"
                )));
            }
        };
        let mut c = base;
        let imp = base.impedance;
        c.impedance = ImpedanceParams::new(
            mass_n_s2_per_mm.unwrap_or(imp.mass_n_s2_per_mm()),
            damping_n_s_per_mm.unwrap_or(imp.damping_n_s_per_mm()),
            stiffness_n_per_mm.unwrap_or(imp.stiffness_n_per_mm()),
        )
        .map_err(config_err)?;
        if let Some(m) = impedance_method {
            c.impedance_method = choice("impedance_method", m, &DISCRETISATION)?;
        }
        if let Some(m) = reference_method {
            c.reference_method = choice("reference_method", m, &DISCRETISATION)?;
        }
        let m = base.mrac;
        let mut g = match gains {
            Some(name) => choice("gains", name, &GAINS)?,
            None => m.gains(),
        };
        g.a1 = a1.unwrap_or(g.a1);
        g.a2 = a2.unwrap_or(g.a2);
        g.b1 = b1.unwrap_or(g.b1);
        g.b2 = b2.unwrap_or(g.b2);
        g.c1 = c1.unwrap_or(g.c1);
        g.c2 = c2.unwrap_or(g.c2);
        g.wp = wp.unwrap_or(g.wp);
        g.wd = wd_s.unwrap_or(g.wd);
        // Every preset has unbounded integrators (the crate has no getter for the kp/kd
        // bounds, so they are carried here).
        let fb = bounds("f_bounds_mm", f_bounds_mm, m.f_bounds_mm())?;
        let kpb = bounds("kp_bounds_mm_per_n", kp_bounds_mm_per_n, Bounds::UNBOUNDED)?;
        let kdb = bounds(
            "kd_bounds_mm_s_per_n",
            kd_bounds_mm_s_per_n,
            Bounds::UNBOUNDED,
        )?;
        let sign = match f_sign {
            Some(s) => choice("f_sign", s, &F_SIGN)?,
            None => m.f_sign(),
        };
        c.mrac = m
            .to_builder()
            .gains(g)
            .reference_model(
                zeta.unwrap_or(m.zeta()),
                omega_rad_s.unwrap_or(m.omega_rad_s()),
            )
            .initial_gains(
                kp0_mm_per_n.unwrap_or(m.kp0_mm_per_n()),
                kd0_mm_s_per_n.unwrap_or(m.kd0_mm_s_per_n()),
            )
            .integrator_bounds(fb, kpb, kdb)
            .f_sign(sign)
            .build()
            .map_err(config_err)?;
        let cc = base.contact;
        c.contact = ContactConfig::new(
            contact_on_n.unwrap_or(cc.on_threshold_n()),
            contact_off_n.unwrap_or(cc.off_threshold_n()),
            match contact_latch {
                Some(s) => choice("contact_latch", s, &LATCH)?,
                None => cc.latch(),
            },
            match contact_polarity {
                Some(s) => choice("contact_polarity", s, &POLARITY)?,
                None => cc.polarity(),
            },
        )
        .map_err(config_err)?;
        if let Some(f) = force_filter {
            c.force_filter = filter_of(f)?;
        }
        if let Some(s) = adaptation {
            c.adaptation = choice("adaptation", s, &ADAPTATION)?;
        }
        if let Some(s) = free_motion {
            c.free_motion = choice("free_motion", s, &FREE_MOTION)?;
        }
        if let Some(s) = reference_change {
            c.reference_change = choice("reference_change", s, &REFERENCE_CHANGE)?;
        }
        if let Some(f) = reference_force_n {
            if !f.is_finite() {
                return Err(config_err(mrac::ConfigError::NonFinite {
                    param: mrac::Param::ReferenceForce,
                    value: f,
                }));
            }
            c.reference_force_n = f;
        }
        Ok(Self {
            inner: c,
            kp_bounds: kpb,
            kd_bounds: kdb,
        })
    }

    /// Every setting as keyword arguments of the constructor (``AxisConfig(**d)`` rebuilds
    /// it); ``force_filter`` is ``(b, a)`` lists.
    #[allow(clippy::wrong_self_convention)] // the Python name
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner;
        let d = PyDict::new(py);
        d.set_item("mass_n_s2_per_mm", c.impedance.mass_n_s2_per_mm())?;
        d.set_item("damping_n_s_per_mm", c.impedance.damping_n_s_per_mm())?;
        d.set_item("stiffness_n_per_mm", c.impedance.stiffness_n_per_mm())?;
        d.set_item(
            "impedance_method",
            name_of(c.impedance_method, &DISCRETISATION),
        )?;
        d.set_item(
            "reference_method",
            name_of(c.reference_method, &DISCRETISATION),
        )?;
        let m = &c.mrac;
        let g = m.gains();
        for (k, v) in [
            ("a1", g.a1),
            ("a2", g.a2),
            ("b1", g.b1),
            ("b2", g.b2),
            ("c1", g.c1),
            ("c2", g.c2),
            ("wp", g.wp),
            ("wd_s", g.wd),
            ("zeta", m.zeta()),
            ("omega_rad_s", m.omega_rad_s()),
            ("kp0_mm_per_n", m.kp0_mm_per_n()),
            ("kd0_mm_s_per_n", m.kd0_mm_s_per_n()),
        ] {
            d.set_item(k, v)?;
        }
        let fb = m.f_bounds_mm();
        d.set_item("f_bounds_mm", (fb.low, fb.high))?;
        d.set_item(
            "kp_bounds_mm_per_n",
            (self.kp_bounds.low, self.kp_bounds.high),
        )?;
        d.set_item(
            "kd_bounds_mm_s_per_n",
            (self.kd_bounds.low, self.kd_bounds.high),
        )?;
        d.set_item("f_sign", name_of(m.f_sign(), &F_SIGN))?;
        d.set_item("contact_on_n", c.contact.on_threshold_n())?;
        d.set_item("contact_off_n", c.contact.off_threshold_n())?;
        d.set_item("contact_latch", name_of(c.contact.latch(), &LATCH))?;
        d.set_item("contact_polarity", name_of(c.contact.polarity(), &POLARITY))?;
        d.set_item(
            "force_filter",
            (c.force_filter.b().to_vec(), c.force_filter.a().to_vec()),
        )?;
        d.set_item("adaptation", name_of(c.adaptation, &ADAPTATION))?;
        d.set_item("free_motion", name_of(c.free_motion, &FREE_MOTION))?;
        d.set_item(
            "reference_change",
            name_of(c.reference_change, &REFERENCE_CHANGE),
        )?;
        d.set_item("reference_force_n", c.reference_force_n)?;
        Ok(d)
    }

    /// A copy with some settings changed: ``cfg.replace(a1=0.2)``.
    #[pyo3(signature = (**overrides))]
    fn replace<'py>(
        &self,
        py: Python<'py>,
        overrides: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = self.to_dict(py)?;
        if let Some(o) = overrides {
            d.update(o.as_mapping())?;
        }
        py.get_type::<Self>().call((), Some(&d))
    }

    /// Pickle support: rebuilt from ``to_dict()``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let cls = py.import("irb6._irb6")?.getattr("_axis_config_from_dict")?;
        (cls, (self.to_dict(py)?,))
            .into_pyobject(py)
            .map(Bound::into_any)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("AxisConfig(**{})", self.to_dict(py)?.repr()?))
    }
}

/// Rebuilds an ``AxisConfig`` from ``AxisConfig.to_dict()`` (used by pickling).
#[pyfunction]
fn _axis_config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<AxisConfig> {
    let b = d.py().get_type::<AxisConfig>().call((), Some(d))?;
    Ok(*b.cast::<AxisConfig>()?.get())
}

/// Snapshot of one axis after a step (units in the names). ``as_array()`` gives the 16 float
/// fields in the order of ``STATE_FIELDS``.
///
/// ``xc_mm`` is the control trajectory for the position loop (always finite); ``x_ref_mm``
/// the adaptive reference (3.8); ``f0_mm`` the latched contact position; ``force_raw_n`` /
/// ``force_n`` the measured / filtered force; ``e_n = fR - F`` (3.3) and ``e_dot_n_s``;
/// ``em_n``, ``em_dot_n_s`` the reference model (3.10); ``q_n`` the adaptation signal;
/// ``f_mm``, ``kp_mm_per_n``, ``kd_mm_s_per_n`` the adaptive parameters (3.38);
/// ``in_contact``; ``rejected`` (this step was refused, output held); ``faults`` the latched
/// fault bits (see ``FAULT_BITS``).
#[pyclass(module = "irb6", frozen, get_all)]
#[derive(Clone, Copy)]
pub struct AxisState {
    xc_mm: f64,
    xc_velocity_mm_s: f64,
    x_ref_mm: f64,
    x_desired_mm: f64,
    f0_mm: f64,
    force_raw_n: f64,
    force_n: f64,
    reference_force_n: f64,
    e_n: f64,
    e_dot_n_s: f64,
    em_n: f64,
    em_dot_n_s: f64,
    q_n: f64,
    f_mm: f64,
    kp_mm_per_n: f64,
    kd_mm_s_per_n: f64,
    in_contact: bool,
    rejected: bool,
    faults: u8,
}

impl From<mrac::AxisState> for AxisState {
    fn from(s: mrac::AxisState) -> Self {
        Self {
            xc_mm: s.xc_mm,
            xc_velocity_mm_s: s.xc_velocity_mm_s,
            x_ref_mm: s.x_ref_mm,
            x_desired_mm: s.x_desired_mm,
            f0_mm: s.f0_mm,
            force_raw_n: s.force_raw_n,
            force_n: s.force_n,
            reference_force_n: s.reference_force_n,
            e_n: s.e_n,
            e_dot_n_s: s.e_dot_n_s,
            em_n: s.em_n,
            em_dot_n_s: s.em_dot_n_s,
            q_n: s.q_n,
            f_mm: s.f_mm,
            kp_mm_per_n: s.kp_mm_per_n,
            kd_mm_s_per_n: s.kd_mm_s_per_n,
            in_contact: s.in_contact,
            rejected: s.rejected,
            faults: s.faults.0,
        }
    }
}

impl AxisState {
    fn floats(&self) -> [f64; 16] {
        [
            self.xc_mm,
            self.xc_velocity_mm_s,
            self.x_ref_mm,
            self.x_desired_mm,
            self.f0_mm,
            self.force_raw_n,
            self.force_n,
            self.reference_force_n,
            self.e_n,
            self.e_dot_n_s,
            self.em_n,
            self.em_dot_n_s,
            self.q_n,
            self.f_mm,
            self.kp_mm_per_n,
            self.kd_mm_s_per_n,
        ]
    }
}

#[pymethods]
impl AxisState {
    /// The 16 float fields as a float64 array ``(16,)``, order ``STATE_FIELDS``.
    fn as_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.floats())
    }
    /// Names of the latched faults.
    #[getter]
    fn fault_names(&self) -> Vec<&'static str> {
        fault_names(self.faults)
    }
    fn __repr__(&self) -> String {
        format!(
            "AxisState(xc_mm={}, force_n={}, e_n={}, f_mm={}, kp_mm_per_n={}, kd_mm_s_per_n={}, in_contact={}, rejected={}, faults={})",
            self.xc_mm,
            self.force_n,
            self.e_n,
            self.f_mm,
            self.kp_mm_per_n,
            self.kd_mm_s_per_n,
            self.in_contact,
            self.rejected,
            self.faults
        )
    }
}

/// Names of the fault bits set in ``flags``.
#[pyfunction]
pub fn fault_names(flags: u8) -> Vec<&'static str> {
    FAULT_BITS
        .iter()
        .filter(|(_, b)| flags & b != 0)
        .map(|(n, _)| *n)
        .collect()
}

/// `obj` as a `(N,)` (or `(len,)`) float64 vector; anything else is an `InputError`.
pub(crate) fn f64_vec(
    obj: &Bound<'_, PyAny>,
    name: &str,
    len: Option<usize>,
) -> PyResult<Vec<f64>> {
    let a = as_f64(obj, name)?;
    if a.ndim() != 1 || len.is_some_and(|l| a.len() != l) {
        return Err(InputError::new_err(format!(
            "`{name}` must have shape ({},), got {:?}",
            len.map_or("N".to_string(), |l| l.to_string()),
            a.shape()
        )));
    }
    a.to_vec().map_err(|e| InputError::new_err(e.to_string()))
}

fn rows3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = as_f64(obj, name)?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(InputError::new_err(format!(
            "`{name}` must have shape (N, 3), got {shape:?}"
        )));
    }
    a.to_vec().map_err(|e| InputError::new_err(e.to_string()))
}

fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let v = f64_vec(obj, name, Some(3))?;
    Ok([v[0], v[1], v[2]])
}

/// Traces of a run: `(N,)` (or `(N, 3)`) arrays per field.
struct Traces {
    floats: [Vec<f64>; 16],
    in_contact: Vec<bool>,
    rejected: Vec<bool>,
    faults: Vec<u8>,
}

impl Traces {
    fn with_capacity(n: usize) -> Self {
        Self {
            floats: core::array::from_fn(|_| Vec::with_capacity(n)),
            in_contact: Vec::with_capacity(n),
            rejected: Vec::with_capacity(n),
            faults: Vec::with_capacity(n),
        }
    }
    fn push(&mut self, s: &mrac::AxisState) {
        for (v, x) in self.floats.iter_mut().zip(state_floats(s)) {
            v.push(x);
        }
        self.in_contact.push(s.in_contact);
        self.rejected.push(s.rejected);
        self.faults.push(s.faults.0);
    }
    fn into_dict<'py>(self, py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in STATE_FIELDS.iter().zip(self.floats) {
            d.set_item(name, PyArray1::from_vec(py, v).reshape(shape.to_vec())?)?;
        }
        d.set_item(
            "in_contact",
            PyArray1::from_vec(py, self.in_contact).reshape(shape.to_vec())?,
        )?;
        d.set_item(
            "rejected",
            PyArray1::from_vec(py, self.rejected).reshape(shape.to_vec())?,
        )?;
        d.set_item(
            "faults",
            PyArray1::from_vec(py, self.faults).reshape(shape.to_vec())?,
        )?;
        Ok(d)
    }
}

/// One axis of the adaptive impedance force controller (Kamnik 1995, Fig. 3.4), at rest in
/// free motion at ``x0_mm``: ``AxisController(config: AxisConfig, x0_mm: float)``.
///
/// Each cycle: measured force (N) in, control position ``XC`` (mm) out, with a full
/// ``AxisState`` snapshot. A NaN/inf force or ``dt_s <= 0`` does not raise: as in the
/// controller, the step is rejected (``rejected = True``), nothing is integrated, the
/// previous ``XC`` is held and the fault is latched in ``faults`` until ``clear_faults()``.
#[pyclass(module = "irb6")]
pub struct AxisController {
    inner: mrac::AxisController,
    config: AxisConfig,
}

#[pymethods]
impl AxisController {
    #[new]
    fn new(config: AxisConfig, x0_mm: f64) -> PyResult<Self> {
        if !x0_mm.is_finite() {
            return Err(InputError::new_err(format!(
                "`x0_mm` must be finite, got {x0_mm}"
            )));
        }
        mrac::AxisController::new(config.inner, x0_mm)
            .map(|inner| Self { inner, config })
            .map_err(config_err)
    }

    /// One step with the stored desired position: force ``force_n`` (N), time step ``dt_s``.
    fn step(&mut self, force_n: f64, dt_s: f64) -> AxisState {
        self.inner.step(force_n, dt_s).into()
    }

    /// One step with a new desired free-motion position ``x_desired_mm`` (mm).
    fn step_tracking(&mut self, force_n: f64, x_desired_mm: f64, dt_s: f64) -> AxisState {
        self.inner.step_tracking(force_n, x_desired_mm, dt_s).into()
    }

    /// One step with the contact state decided outside (instead of the axis's detector).
    fn step_with_contact(&mut self, force_n: f64, dt_s: f64, in_contact: bool) -> AxisState {
        self.inner
            .step_with_contact(force_n, dt_s, in_contact)
            .into()
    }

    /// Runs ``N`` steps on a recorded force trace ``force_n`` ``(N,)`` (N) with time step
    /// ``dt_s`` (s) and optionally a desired trajectory ``x_desired_mm`` ``(N,)`` (open loop:
    /// the force does not react to ``XC``), with the GIL released. Returns a dict of ``(N,)``
    /// arrays: the ``STATE_FIELDS`` floats, ``in_contact``/``rejected`` (bool), ``faults``
    /// (uint8). Equal to calling ``step``/``step_tracking`` ``N`` times.
    #[pyo3(signature = (force_n, dt_s, x_desired_mm=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        force_n: &Bound<'py, PyAny>,
        dt_s: f64,
        x_desired_mm: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let f = f64_vec(force_n, "force_n", None)?;
        let x = match x_desired_mm {
            Some(x) => Some(f64_vec(x, "x_desired_mm", Some(f.len()))?),
            None => None,
        };
        let n = f.len();
        let mut c = self.inner;
        let tr = py.detach(|| {
            let mut tr = Traces::with_capacity(n);
            for k in 0..n {
                let s = match &x {
                    Some(x) => c.step_tracking(f[k], x[k], dt_s),
                    None => c.step(f[k], dt_s),
                };
                tr.push(&s);
            }
            (tr, c)
        });
        self.inner = tr.1;
        tr.0.into_dict(py, &[n])
    }

    /// Change the reference force ``fR`` online (N). ``ForceControlFault`` if not finite.
    fn set_reference_force_n(&mut self, reference_force_n: f64) -> PyResult<()> {
        self.inner
            .set_reference_force_n(reference_force_n)
            .map_err(fault_err)
    }

    /// Set the desired free-motion position (mm) used by ``step``. ``ForceControlFault`` if
    /// not finite.
    fn set_desired_position_mm(&mut self, x_desired_mm: f64) -> PyResult<()> {
        self.inner
            .set_desired_position_mm(x_desired_mm)
            .map_err(fault_err)
    }

    /// Change the impedance M (N s^2/mm), B (N s/mm), K (N/mm) online (bumpless).
    fn set_impedance(
        &mut self,
        mass_n_s2_per_mm: f64,
        damping_n_s_per_mm: f64,
        stiffness_n_per_mm: f64,
    ) -> PyResult<()> {
        let p = ImpedanceParams::new(mass_n_s2_per_mm, damping_n_s_per_mm, stiffness_n_per_mm)
            .map_err(config_err)?;
        self.inner.set_impedance(p);
        Ok(())
    }

    /// Back to free motion at ``x0_mm`` (mm): zero integrals, filters reset, faults kept.
    fn reset(&mut self, x0_mm: f64) -> PyResult<()> {
        if !x0_mm.is_finite() {
            return Err(InputError::new_err(format!(
                "`x0_mm` must be finite, got {x0_mm}"
            )));
        }
        self.inner.reset(x0_mm);
        Ok(())
    }

    /// Clear the latched faults.
    fn clear_faults(&mut self) {
        self.inner.clear_faults();
    }

    /// The last snapshot.
    #[getter]
    fn state(&self) -> AxisState {
        self.inner.state().into()
    }
    /// Whether in contact.
    #[getter]
    fn in_contact(&self) -> bool {
        self.inner.in_contact()
    }
    /// Latched fault bits.
    #[getter]
    fn faults(&self) -> u8 {
        self.inner.faults().0
    }
    /// The configuration given at construction.
    #[getter]
    fn config(&self) -> AxisConfig {
        self.config
    }
}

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

/// `(b, a)` filter coefficients.
pub type Coefficients<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Digital Butterworth low-pass design (bilinear transform with pre-warping, as
/// ``scipy.signal.butter(order, cutoff_hz, fs=fs_hz)``): returns ``(b, a)`` float64 arrays
/// of ``order + 1`` coefficients, ``a[0] = 1``. ``order`` 1..8, ``0 < cutoff_hz < fs_hz/2``
/// (Hz), else ``ForceControlConfigError``.
#[pyfunction]
pub fn butterworth<'py>(
    py: Python<'py>,
    order: i64,
    cutoff_hz: f64,
    fs_hz: f64,
) -> PyResult<Coefficients<'py>> {
    let order = usize::try_from(order).map_err(|_| {
        ForceControlConfigError::new_err(format!(
            "filter order must be in 1..={}, got {order}",
            mrac::MAX_ORDER
        ))
    })?;
    let f = mrac::Butterworth::lowpass(order, cutoff_hz, fs_hz).map_err(config_err)?;
    Ok((
        PyArray1::from_slice(py, f.b()),
        PyArray1::from_slice(py, f.a()),
    ))
}

/// Filters ``x`` ``(N,)`` through the IIR filter ``(b, a)`` of the controller (direct form
/// II transposed, zero initial state), as ``scipy.signal.lfilter(b, a, x)``. Coefficients
/// are normalised by ``a[0]``; at most 9 each. Bad coefficients raise
/// ``ForceControlConfigError``.
#[pyfunction]
pub fn iir_filter<'py>(
    py: Python<'py>,
    b: &Bound<'py, PyAny>,
    a: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let pair = PyTuple::new(py, [b, a])?;
    let mut f = filter_of(pair.as_any())?;
    let x = f64_vec(x, "x", None)?;
    let y = py.detach(|| x.iter().map(|&v| f.step(v)).collect::<Vec<f64>>());
    Ok(PyArray1::from_vec(py, y))
}

/// Registers the force-control classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<AxisConfig>()?;
    m.add_class::<AxisState>()?;
    m.add_class::<AxisController>()?;
    m.add_class::<CartesianState>()?;
    m.add_class::<CartesianForceController>()?;
    m.add("STATE_FIELDS", STATE_FIELDS)?;
    m.add("FAULT_BITS", FAULT_BITS.to_vec())?;
    m.add_function(wrap_pyfunction!(butterworth, m)?)?;
    m.add_function(wrap_pyfunction!(iir_filter, m)?)?;
    m.add_function(wrap_pyfunction!(fault_names, m)?)?;
    m.add_function(wrap_pyfunction!(_axis_config_from_dict, m)?)?;
    Ok(())
}
