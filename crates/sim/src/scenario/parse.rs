//! Validation of a scenario's TOML into a [`Scenario`]: every field checked against its range,
//! every error located (file, line, field, value, unit, reason). One function per table, called
//! in the order the tables are checked (the first error is the one reported).

use std::path::Path;

use toml::Spanned;

use super::check::{Ctx, list6, pos};
use super::raw::{RawController, RawScenario, RawSurface};
use super::task::{parse_robustness, parse_task};
use super::{
    AdaptiveRobustness, BUILTIN, FirmwareSettings, ForceFilter, ForceLaw, Joint, Kind, Plot,
    Scenario, Variant,
};
use crate::error::{SimError, num6};

/// The validated `[controller]` table.
struct Controller {
    impedance: [f64; 3],
    zeta: f64,
    omega: f64,
    fr: f64,
    dt: f64,
    steps: Vec<(f64, f64)>,
    noise: f64,
    robustness: AdaptiveRobustness,
}

/// The validated `[approach]` table and the surface's position, stiffness and damping.
struct Approach {
    start: f64,
    speed: f64,
    xe: f64,
    ke: f64,
    de: f64,
}

/// The kind's plant settings: the chapter-4 joint, the plant step, the firmware settings.
struct Plant {
    joint: Joint,
    plant_dt: f64,
    firmware: Option<FirmwareSettings>,
}

/// The surface's optional tilt and friction.
struct SurfaceExtras {
    tilt: f64,
    mu: f64,
    visc: f64,
    stick: f64,
    kt: f64,
}

/// The TOML itself (syntax and schema: [`SimError::Parse`] with line and column).
fn parse_toml(cx: &Ctx<'_>) -> Result<RawScenario, SimError> {
    let (file, text) = (cx.file, cx.text);
    toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |s| {
            let line = cx.line(&s);
            let start = s.start.min(text.len());
            let col = start - text[..start].rfind('\n').map_or(0, |p| p + 1) + 1;
            (line, col)
        });
        SimError::Parse {
            file: file.to_owned(),
            line,
            column,
            message: e.message().to_owned(),
        }
    })
}

/// `[controller]`: impedance, reference model, reference force and its steps, period, noise,
/// robustness.
fn controller(cx: &Ctx<'_>, c: &RawController, duration_s: f64) -> Result<Controller, SimError> {
    let impedance = cx.check3(&c.impedance, "controller.impedance")?;
    let zeta = cx.check(&c.zeta, "controller.zeta", "1", pos, "must be > 0")?;
    let omega = cx.check(
        &c.omega_rad_s,
        "controller.omega_rad_s",
        "rad/s",
        pos,
        "must be > 0",
    )?;
    let fr = cx.check(
        &c.reference_force_n,
        "controller.reference_force_n",
        "N",
        |x| x.abs() <= 220.0,
        "must be within the JR3 range ±220 N",
    )?;
    let dt = cx.check(
        &c.dt_s,
        "controller.dt_s",
        "s",
        |x| (1e-5..=0.05).contains(&x),
        "must be in [1e-5, 0.05] s",
    )?;
    let mut steps = Vec::new();
    let mut last_t = 0.0;
    for (i, s) in c.force_steps.iter().enumerate() {
        let [t, f] = s.get_ref().0;
        let bad = |reason| SimError::Invalid {
            file: cx.file.to_owned(),
            line: cx.line(&s.span()),
            field: format!("controller.force_steps[{i}]"),
            value: list6(&[t, f]),
            unit: "[s, N]",
            reason,
        };
        if !(t.is_finite() && f.is_finite()) || t <= last_t || t >= duration_s {
            return Err(bad("times must be finite, increasing and inside the run"));
        }
        if f.abs() > 220.0 {
            return Err(bad("force must be within the JR3 range ±220 N"));
        }
        last_t = t;
        steps.push((t, f));
    }
    let noise = match &c.force_noise_n_rms {
        Some(v) => cx.check(
            v,
            "controller.force_noise_n_rms",
            "N",
            |x| x >= 0.0,
            "must be ≥ 0",
        )?,
        None => 0.0,
    };
    let robustness = parse_robustness(cx, c)?;
    Ok(Controller {
        impedance,
        zeta,
        omega,
        fr,
        dt,
        steps,
        noise,
        robustness,
    })
}

/// `[approach]` and the surface's position, stiffness and damping.
fn approach(cx: &Ctx<'_>, raw: &RawScenario) -> Result<Approach, SimError> {
    let start = cx.check(
        &raw.approach.start_mm,
        "approach.start_mm",
        "mm",
        |x| x.abs() < 600.0,
        "must be inside the 1-DOF stroke (|x| < 600 mm)",
    )?;
    let speed = cx.check(
        &raw.approach.speed_mm_s,
        "approach.speed_mm_s",
        "mm/s",
        |x| x > 0.0 && x <= 500.0,
        "must be in (0, 500] mm/s",
    )?;
    let xe = cx.check(
        &raw.surface.position_mm,
        "surface.position_mm",
        "mm",
        |x| x.abs() < 600.0,
        "must be inside the 1-DOF stroke (|x| < 600 mm)",
    )?;
    if xe <= start {
        return Err(SimError::Invalid {
            file: cx.file.to_owned(),
            line: cx.line(&raw.surface.position_mm.span()),
            field: "surface.position_mm".into(),
            value: num6(xe),
            unit: "mm",
            reason: "the surface must lie ahead of approach.start_mm (contact at X > XE)",
        });
    }
    let ke = cx.check(
        &raw.surface.stiffness_n_per_mm,
        "surface.stiffness_n_per_mm",
        "N/mm",
        pos,
        "must be > 0",
    )?;
    let de = match &raw.surface.damping_n_s_per_mm {
        Some(v) => cx.check(
            v,
            "surface.damping_n_s_per_mm",
            "N·s/mm",
            |x| x >= 0.0,
            "must be ≥ 0",
        )?,
        None => 0.0,
    };
    Ok(Approach {
        start,
        speed,
        xe,
        ke,
        de,
    })
}

/// A required table that is missing.
fn missing(cx: &Ctx<'_>, table: &str, why: &'static str) -> SimError {
    SimError::Invalid {
        file: cx.file.to_owned(),
        line: 1,
        field: table.to_owned(),
        value: "(missing)".into(),
        unit: "table",
        reason: why,
    }
}

/// The kind's plant tables: `[joint]` (chapter 4) or `[firmware]` (firmware kinds).
fn plant(cx: &Ctx<'_>, raw: &RawScenario, start: f64, dt: f64) -> Result<Plant, SimError> {
    let (joint, plant_dt, firmware) = match raw.kind {
        Kind::Chapter4 => {
            let j = raw
                .joint
                .as_ref()
                .ok_or_else(|| missing(cx, "joint", "chapter4 scenarios need a [joint] table"))?;
            let plant_dt = cx.check(
                &j.plant_dt_s,
                "joint.plant_dt_s",
                "s",
                |x| x >= MIN_PLANT_DT_S && x <= dt,
                "must be in [1e-06 s, controller.dt_s]",
            )?;
            let ratio = dt / plant_dt;
            if (ratio - ratio.round()).abs() > 1e-9 * ratio {
                return Err(SimError::Invalid {
                    file: cx.file.to_owned(),
                    line: cx.line(&j.plant_dt_s.span()),
                    field: "joint.plant_dt_s".into(),
                    value: num6(plant_dt),
                    unit: "s",
                    reason: "must divide controller.dt_s into an integer number of steps",
                });
            }
            (j.model, plant_dt, None)
        }
        Kind::Firmware1dof | Kind::Firmware3axis => {
            if start != 0.0 {
                return Err(SimError::Invalid {
                    file: cx.file.to_owned(),
                    line: cx.line(&raw.approach.start_mm.span()),
                    field: "approach.start_mm".into(),
                    value: num6(start),
                    unit: "mm",
                    reason: "the firmware starts at its home pose, X = 0 (thesis X downwards)",
                });
            }
            let f = raw.firmware.as_ref().ok_or_else(|| {
                missing(cx, "firmware", "firmware scenarios need a [firmware] table")
            })?;
            let plant_dt = cx.check(
                &f.plant_dt_s,
                "firmware.plant_dt_s",
                "s",
                |x| (1e-6..=50e-6).contains(&x),
                "must be in [1, 50] µs (AD2S90 emulation step)",
            )?;
            let gain = |v: &Spanned<f64>, field: &str| {
                cx.check(
                    v,
                    field,
                    "LM628 units",
                    |x| (0.0..=65535.0).contains(&x) && x.fract() == 0.0,
                    "must be an integer in 0..=65535",
                )
                .map(|x| x as u16)
            };
            let settings = FirmwareSettings {
                plant_dt_s: plant_dt,
                lm628_kp: gain(&f.lm628_kp, "firmware.lm628_kp")?,
                lm628_kd: gain(&f.lm628_kd, "firmware.lm628_kd")?,
                filter: f.filter.unwrap_or(ForceFilter::Designed),
            };
            (Joint::Model, plant_dt, Some(settings))
        }
    };
    Ok(Plant {
        joint,
        plant_dt,
        firmware,
    })
}

/// The `[[variant]]` tables over `base` (the scenario's own values; one variant if none).
fn variants(cx: &Ctx<'_>, raw: &RawScenario, base: Variant) -> Result<Vec<Variant>, SimError> {
    let mut variants = Vec::new();
    for (i, v) in raw.variant.iter().enumerate() {
        let p = |f: &str| format!("variant[{i}].{f}");
        let mut x = base.clone();
        x.label.clone_from(&v.label);
        if let Some(j) = &v.joint {
            x.joint = *j.get_ref();
        }
        if let Some(s) = &v.speed_mm_s {
            x.speed_mm_s = cx.check(
                s,
                &p("speed_mm_s"),
                "mm/s",
                |x| x > 0.0 && x <= 500.0,
                "must be in (0, 500] mm/s",
            )?;
        }
        if let Some(s) = &v.impedance {
            x.impedance = cx.check3(s, &p("impedance"))?;
        }
        if let Some(s) = &v.zeta {
            x.zeta = cx.check(s, &p("zeta"), "1", pos, "must be > 0")?;
        }
        if let Some(s) = &v.omega_rad_s {
            x.omega_rad_s = cx.check(s, &p("omega_rad_s"), "rad/s", pos, "must be > 0")?;
        }
        if let Some(l) = &v.law {
            x.law = *l.get_ref();
        }
        variants.push(x);
    }
    if variants.is_empty() {
        variants.push(base);
    }
    Ok(variants)
}

/// The surface's optional tilt and friction.
fn surface_extras(cx: &Ctx<'_>, sf: &RawSurface) -> Result<SurfaceExtras, SimError> {
    let opt = |v: &Option<Spanned<f64>>,
               field: &str,
               unit: &'static str,
               ok: fn(f64) -> bool,
               reason: &'static str,
               default: f64| match v {
        Some(v) => cx.check(v, field, unit, ok, reason),
        None => Ok(default),
    };
    let tilt = opt(
        &sf.tilt_deg,
        "surface.tilt_deg",
        "deg",
        |x| x.abs() <= 30.0,
        "must be within ±30°",
        0.0,
    )?;
    let mu = opt(
        &sf.friction_coefficient,
        "surface.friction_coefficient",
        "1",
        |x| (0.0..=2.0).contains(&x),
        "must be in [0, 2]",
        0.0,
    )?;
    let visc = opt(
        &sf.viscous_n_s_per_mm,
        "surface.viscous_n_s_per_mm",
        "N·s/mm",
        |x| x >= 0.0,
        "must be ≥ 0",
        0.0,
    )?;
    let stick = opt(
        &sf.stick_speed_mm_s,
        "surface.stick_speed_mm_s",
        "mm/s",
        pos,
        "must be > 0",
        1.0,
    )?;
    let kt = opt(
        &sf.stick_stiffness_n_per_mm,
        "surface.stick_stiffness_n_per_mm",
        "N/mm",
        |x| (0.0..=1000.0).contains(&x),
        "must be in [0, 1000] N/mm",
        0.0,
    )?;
    Ok(SurfaceExtras {
        tilt,
        mu,
        visc,
        stick,
        kt,
    })
}

/// The smallest plant step of the chapter-4 joint model, s.
const MIN_PLANT_DT_S: f64 = 1e-6;

/// The longest title, characters (it goes into every plot and summary).
pub(super) const MAX_TITLE_CHARS: usize = 200;

/// The title: at most [`MAX_TITLE_CHARS`] characters, one line.
fn title(cx: &Ctx<'_>, t: &Spanned<String>) -> Result<String, SimError> {
    let s = t.get_ref();
    let n = s.chars().count();
    let reason = if n > MAX_TITLE_CHARS {
        "must be at most 200 characters"
    } else if s.contains(['\n', '\r']) {
        "must be one line"
    } else {
        return Ok(s.clone());
    };
    Err(SimError::Invalid {
        file: cx.file.to_owned(),
        line: cx.line(&t.span()),
        field: "title".into(),
        value: format!("({n} characters)"),
        unit: "text",
        reason,
    })
}

/// `[task]`: required by `firmware_3axis`, rejected elsewhere.
fn task(cx: &Ctx<'_>, raw: &RawScenario) -> Result<Option<super::Task3>, SimError> {
    let task = match (raw.kind, &raw.task) {
        (Kind::Firmware3axis, Some(t)) => Some(parse_task(cx, t)?),
        (Kind::Firmware3axis, None) => {
            return Err(missing(
                cx,
                "task",
                "firmware_3axis scenarios need a [task] table",
            ));
        }
        (_, Some(t)) => {
            return Err(SimError::Invalid {
                file: cx.file.to_owned(),
                line: cx.line(&t.reference_n.span()),
                field: "task".into(),
                value: "(table)".into(),
                unit: "table",
                reason: "[task] belongs to firmware_3axis scenarios only",
            });
        }
        (_, None) => None,
    };
    Ok(task)
}

/// `[impact]`: `firmware_1dof` only.
fn impact(cx: &Ctx<'_>, raw: &RawScenario) -> Result<Option<mrac::ImpactConfig>, SimError> {
    let impact = match &raw.impact {
        None => None,
        Some(sp) => {
            let line = cx.line(&sp.span());
            let r = sp.get_ref();
            if raw.kind != Kind::Firmware1dof {
                return Err(SimError::Invalid {
                    file: cx.file.to_owned(),
                    line,
                    field: "impact".into(),
                    value: "(table)".into(),
                    unit: "table",
                    reason: "[impact] belongs to firmware_1dof scenarios only",
                });
            }
            let model = mrac::ImpactModel { b: r.b.0, a: r.a.0 };
            Some(
                mrac::ImpactConfig::new(model, r.window_s, r.fade_s, r.gain).map_err(|e| {
                    SimError::Invalid {
                        file: cx.file.to_owned(),
                        line,
                        field: "impact".into(),
                        value: format!(
                            "b = {}, a = {}, window_s = {}, fade_s = {}, gain = {}",
                            list6(&r.b.0),
                            list6(&r.a.0),
                            num6(r.window_s),
                            num6(r.fade_s),
                            num6(r.gain)
                        ),
                        unit: "N/(mm/s), s",
                        reason: impact_reason(&e),
                    }
                })?,
            )
        }
    };
    Ok(impact)
}

impl Scenario {
    /// Parses scenario text; `file` names it in errors, `name` is the scenario name.
    ///
    /// # Errors
    /// [`SimError::Parse`] for TOML/schema errors, [`SimError::Invalid`] for bad values.
    pub fn parse(text: &str, file: &str, name: &str) -> Result<Self, SimError> {
        let cx = Ctx { file, text };
        let raw = parse_toml(&cx)?;
        let duration_s = cx.check(
            &raw.duration_s,
            "duration_s",
            "s",
            |x| x > 0.0 && x <= 600.0,
            "must be in (0, 600] s",
        )?;
        super::fields::reject_unused(&cx, &raw)?;
        let Controller {
            impedance,
            zeta,
            omega,
            fr,
            dt,
            steps,
            noise,
            robustness,
        } = controller(&cx, &raw.controller, duration_s)?;
        let Approach {
            start,
            speed,
            xe,
            ke,
            de,
        } = approach(&cx, &raw)?;
        let Plant {
            joint,
            plant_dt,
            firmware,
        } = plant(&cx, &raw, start, dt)?;
        let base = Variant {
            label: String::from("run"),
            joint,
            speed_mm_s: speed,
            impedance,
            zeta,
            omega_rad_s: omega,
            law: ForceLaw::Adaptive,
        };
        let variants = variants(&cx, &raw, base)?;
        let SurfaceExtras {
            tilt,
            mu,
            visc,
            stick,
            kt,
        } = surface_extras(&cx, &raw.surface)?;
        let task = task(&cx, &raw)?;
        let impact = impact(&cx, &raw)?;
        let faults = super::faults::parse_faults(file, text, &raw.faults, duration_s)?;
        let title = title(&cx, &raw.title)?;
        Ok(Self {
            name: name.to_owned(),
            title,
            kind: raw.kind,
            duration_s,
            seed: raw.seed.unwrap_or(1),
            plots: raw
                .plots
                .unwrap_or_else(|| vec![Plot::Force, Plot::Position, Plot::Adaptive, Plot::Error]),
            reference_force_n: fr,
            force_steps: steps,
            controller_dt_s: dt,
            plant_dt_s: plant_dt,
            force_noise_n_rms: noise,
            robustness,
            start_mm: start,
            surface_mm: xe,
            surface_stiffness_n_per_mm: ke,
            surface_damping_n_s_per_mm: de,
            surface_tilt_deg: tilt,
            friction_coefficient: mu,
            viscous_n_s_per_mm: visc,
            stick_speed_mm_s: stick,
            stick_stiffness_n_per_mm: kt,
            variants,
            firmware,
            task,
            impact,
            faults,
        })
    }

    /// A built-in scenario by name, or a file by path.
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`], [`SimError::Io`] or the parse/validation errors.
    pub fn load(name_or_path: &str) -> Result<Self, SimError> {
        if let Some((n, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, &format!("scenarios/{n}.toml"), n);
        }
        let path = Path::new(name_or_path);
        if path.symlink_metadata().is_ok() {
            let text = super::file::read_scenario_file(path)?;
            let name = path.file_stem().map_or_else(
                || "scenario".to_owned(),
                |s| s.to_string_lossy().into_owned(),
            );
            return Self::parse(&text, &path.display().to_string(), &name);
        }
        Err(SimError::UnknownScenario {
            name: name_or_path.to_owned(),
            available: BUILTIN
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

/// The reason text of an `[impact]` table `mrac` rejected.
fn impact_reason(e: &mrac::ConfigError) -> &'static str {
    use mrac::{ConfigError as E, Param as P};
    match e {
        E::UnstableModel { .. } => "impact model has a pole on or outside the unit circle",
        E::NonFinite { .. } => "all values must be finite",
        E::NotPositive { .. } => "window_s must be > 0",
        E::OutOfRange {
            param: P::ImpactFade,
            ..
        } => "fade_s must be in [0, window_s]",
        E::OutOfRange { .. } => "gain must be in [0, 2]",
        _ => "rejected by mrac::ImpactConfig",
    }
}
