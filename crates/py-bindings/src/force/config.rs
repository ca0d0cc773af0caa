//! `AxisConfig`: every `mrac::AxisConfig` field from Python, with named options.

use mrac::{
    AdaptationMode, Bounds, ContactConfig, ContactLatch, ContactPolarity, Discretisation, FLawSign,
    FreeMotion, Iir, ImpedanceParams, MracGains, ReferenceChange,
};
use numpy::PyArrayMethods;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::array::as_f64;
use crate::errors::{InputError, config_err};
use numpy::PyUntypedArrayMethods;

pub(super) fn choice<T: Copy>(name: &str, value: &str, options: &[(&str, T)]) -> PyResult<T> {
    options
        .iter()
        .find(|(k, _)| *k == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = options.iter().map(|(k, _)| *k).collect();
            InputError::new_err(format!("`{name}` must be one of {names:?}, got {value:?}"))
        })
}

pub(super) fn name_of<T: PartialEq>(value: T, options: &[(&'static str, T)]) -> &'static str {
    options
        .iter()
        .find(|(_, v)| *v == value)
        .map_or("?", |(k, _)| k)
}

pub(super) const DISCRETISATION: [(&str, Discretisation); 2] = [
    ("euler", Discretisation::Euler),
    ("exact_zoh", Discretisation::ExactZoh),
];
pub(super) const F_SIGN: [(&str, FLawSign); 2] = [
    ("derived", FLawSign::Derived),
    ("as_printed", FLawSign::AsPrinted),
];
pub(super) const LATCH: [(&str, ContactLatch); 2] = [
    ("latched", ContactLatch::Latched),
    ("rearm", ContactLatch::Rearm),
];
pub(super) const POLARITY: [(&str, ContactPolarity); 3] = [
    ("magnitude", ContactPolarity::Magnitude),
    ("positive", ContactPolarity::Positive),
    ("negative", ContactPolarity::Negative),
];
pub(super) const ADAPTATION: [(&str, AdaptationMode); 2] = [
    ("adaptive", AdaptationMode::Adaptive),
    ("off", AdaptationMode::Off),
];
pub(super) const FREE_MOTION: [(&str, FreeMotion); 2] = [
    ("track_reference", FreeMotion::TrackReference),
    ("filter", FreeMotion::Filter),
];
pub(super) const REFERENCE_CHANGE: [(&str, ReferenceChange); 2] = [
    ("shift", ReferenceChange::Shift),
    ("step", ReferenceChange::Step),
];
pub(super) const GAINS: [(&str, MracGains); 3] = [
    ("sec4", MracGains::THESIS_SEC4),
    ("sec5_2", MracGains::THESIS_SEC5_2),
    ("fig5_8", MracGains::THESIS_FIG5_8),
];

pub(super) fn bounds(name: &str, v: Option<(f64, f64)>, default: Bounds) -> PyResult<Bounds> {
    let _ = name;
    Ok(v.map_or(default, |(low, high)| Bounds { low, high }))
}

pub(super) fn filter_of(obj: &Bound<'_, PyAny>) -> PyResult<Iir> {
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

impl AxisConfig {
    /// A configuration built in Rust (the kp/kd bounds are reported as unbounded by
    /// ``to_dict``: the crate has no getter for them; the controller uses `inner`'s own).
    pub(crate) const fn from_inner(inner: mrac::AxisConfig) -> Self {
        Self {
            inner,
            kp_bounds: Bounds::UNBOUNDED,
            kd_bounds: Bounds::UNBOUNDED,
        }
    }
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
pub(super) fn _axis_config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<AxisConfig> {
    let b = d.py().get_type::<AxisConfig>().call((), Some(d))?;
    Ok(*b.cast::<AxisConfig>()?.get())
}
