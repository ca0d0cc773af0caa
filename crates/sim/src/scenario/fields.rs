//! Fields a scenario kind does not use are rejected for that kind (located), never accepted
//! and silently ignored: e.g. `controller.force_noise_n_rms` in a firmware scenario (the JR3
//! noise there is the twin's), the table's tilt and friction outside `firmware_3axis`.

use std::ops::Range;

use super::Kind;
use super::check::Ctx;
use super::raw::RawScenario;
use crate::error::SimError;

/// Which kinds use a field.
#[derive(Clone, Copy)]
enum Used {
    Chapter4,
    Firmware,
    Firmware3axis,
    NotFirmware3axis,
}

impl Used {
    const fn by(self, k: Kind) -> bool {
        match self {
            Self::Chapter4 => matches!(k, Kind::Chapter4),
            Self::Firmware => !matches!(k, Kind::Chapter4),
            Self::Firmware3axis => matches!(k, Kind::Firmware3axis),
            Self::NotFirmware3axis => !matches!(k, Kind::Firmware3axis),
        }
    }

    const fn reason(self) -> &'static str {
        match self {
            Self::Chapter4 => "is used by chapter4 scenarios only; remove it for this kind",
            Self::Firmware => {
                "is used by firmware_1dof and firmware_3axis scenarios only; remove it for this kind"
            }
            Self::Firmware3axis => {
                "is used by firmware_3axis scenarios only; remove it for this kind"
            }
            Self::NotFirmware3axis => {
                "is not used by firmware_3axis scenarios (their force reference is task.reference_n); remove it"
            }
        }
    }
}

/// Rejects the first field present in `raw` that its kind does not use.
///
/// # Errors
/// [`SimError::Invalid`] naming the field, its line and the kinds that use it.
pub(super) fn reject_unused(cx: &Ctx<'_>, raw: &RawScenario) -> Result<(), SimError> {
    let c = &raw.controller;
    let s = &raw.surface;
    let mut present: Vec<(String, Range<usize>, Used)> = Vec::new();
    let mut add = |field: &str, span: Option<Range<usize>>, used: Used| {
        if let Some(span) = span {
            present.push((field.to_owned(), span, used));
        }
    };
    add(
        "controller.force_noise_n_rms",
        c.force_noise_n_rms.as_ref().map(toml::Spanned::span),
        Used::Chapter4,
    );
    add(
        "controller.force_steps",
        c.force_steps.first().map(toml::Spanned::span),
        Used::NotFirmware3axis,
    );
    for (field, v) in [
        ("surface.tilt_deg", &s.tilt_deg),
        ("surface.friction_coefficient", &s.friction_coefficient),
        ("surface.viscous_n_s_per_mm", &s.viscous_n_s_per_mm),
        ("surface.stick_speed_mm_s", &s.stick_speed_mm_s),
        (
            "surface.stick_stiffness_n_per_mm",
            &s.stick_stiffness_n_per_mm,
        ),
    ] {
        add(
            field,
            v.as_ref().map(toml::Spanned::span),
            Used::Firmware3axis,
        );
    }
    add(
        "joint",
        raw.joint.as_ref().map(|j| j.plant_dt_s.span()),
        Used::Chapter4,
    );
    add(
        "firmware",
        raw.firmware.as_ref().map(|f| f.plant_dt_s.span()),
        Used::Firmware,
    );
    for (i, v) in raw.variant.iter().enumerate() {
        add(
            &format!("variant[{i}].joint"),
            v.joint.as_ref().map(toml::Spanned::span),
            Used::Chapter4,
        );
        add(
            &format!("variant[{i}].law"),
            v.law.as_ref().map(toml::Spanned::span),
            Used::Firmware3axis,
        );
    }
    match present.into_iter().find(|(_, _, u)| !u.by(raw.kind)) {
        None => Ok(()),
        Some((field, span, used)) => Err(SimError::Parse {
            file: cx.file.to_owned(),
            line: cx.line(&span),
            column: cx.column(&span),
            message: format!(
                "field `{field}` is not used by {} scenarios: it {}",
                kind_name(raw.kind),
                used.reason()
            ),
        }),
    }
}

const fn kind_name(k: Kind) -> &'static str {
    match k {
        Kind::Chapter4 => "chapter4",
        Kind::Firmware1dof => "firmware_1dof",
        Kind::Firmware3axis => "firmware_3axis",
    }
}
