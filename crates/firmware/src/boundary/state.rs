//! The commands and changes waiting for the cycle boundary ([`Pending`]).
use hal_isreg::lm628::StopKind;
use mrac::{
    AdaptationMode, CartesianContact, CartesianForceController, Discretisation, Iir,
    ImpedanceParams, LateralLaw, MracConfig,
};

use crate::command::{Axis, Command, Force3Axis};
use crate::modes::Motion;
use crate::record::Mode;

/// What waits for the next cycle boundary.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Pending {
    /// A validated command and the mode it runs in.
    pub(crate) cmd: Option<(Command, Mode)>,
    /// A new reference force, N.
    pub(crate) force_ref: Option<[f64; 3]>,
    /// New impedances per axis.
    pub(crate) impedance: [Option<ImpedanceParams>; 3],
    /// New MRAC configurations per axis.
    pub(crate) gains: [Option<MracConfig>; 3],
    /// A requested stop.
    pub(crate) stop: Option<StopKind>,
    /// Clear latched faults.
    pub(crate) clear_faults: bool,
    /// The external setpoint for the next cycle, mm (taken by the mode step).
    pub(crate) external_mm: Option<[f64; 3]>,
    /// Something other than `cmd` is set (saves looking at every slot each cycle).
    pub(crate) any: bool,
}

/// The online changes taken at one boundary.
pub(super) struct Changes {
    /// A new reference force `fR`, N.
    pub(super) force_ref: Option<[f64; 3]>,
    /// New impedance parameters per axis.
    pub(super) impedance: [Option<ImpedanceParams>; 3],
    /// New MRAC gains per axis.
    pub(super) gains: [Option<MracConfig>; 3],
}

/// The §5.2 law of task `f` at the tool point `x_mm`: the firmware filters the force itself
/// (identity filters), `fR` per axis from `reference_n`; along a path x, y are
/// impedance-only around the path point (`LateralLaw::PathImpedance`, Euler), else adaptive
/// with z's contact decision.
pub(crate) fn force3_controller(
    f: &Force3Axis,
    x_mm: [f64; 3],
) -> Option<CartesianForceController> {
    let mut axes_cfg = f.axes;
    for (k, c) in axes_cfg.iter_mut().enumerate() {
        c.force_filter = Iir::identity();
        c.reference_force_n = f.reference_n[k];
        if f.path.is_some() && k < 2 {
            c.adaptation = AdaptationMode::Off;
        }
    }
    let lateral = match f.path {
        None => LateralLaw::Adaptive,
        Some(_) => LateralLaw::PathImpedance {
            impedance: f.lateral_impedance,
            method: Discretisation::Euler,
        },
    };
    CartesianForceController::with_lateral_law(axes_cfg, x_mm, CartesianContact::CommonZ, lateral)
        .ok()
}

impl Force3Axis {
    /// The §5.2 law of this task at rest at the tool point `x_mm`, as the firmware's
    /// `Force3Axis` mode builds it (identity force filters: the firmware filters the force
    /// itself; `fR` per axis from `reference_n`; the lateral law by `path`), for running it
    /// outside the firmware (e.g. in front of the external-setpoint mode). `None` if the
    /// configuration is refused.
    #[must_use]
    pub fn controller(&self, x_mm: [f64; 3]) -> Option<CartesianForceController> {
        force3_controller(self, x_mm)
    }
}

/// The online changes on the running force controller (per axis: reference, impedance, gains).
pub(super) fn apply_changes(motion: &mut Motion, c: &Changes) {
    match motion {
        Motion::Force1(m) => {
            if let Some(fr) = c.force_ref {
                let _ = m.axis.set_reference_force_n(-fr[2]);
            }
            if let Some(p) = c.impedance[2] {
                m.axis.set_impedance(p);
            }
            if let Some(g) = c.gains[2] {
                m.axis.set_mrac(g);
            }
        }
        Motion::Force3(m) => {
            for (k, axis) in [Axis::X, Axis::Y, Axis::Z].into_iter().enumerate() {
                if let Some(fr) = c.force_ref {
                    let _ = m.ctl.axis_mut(axis).set_reference_force_n(fr[k]);
                }
                if let Some(p) = c.impedance[k] {
                    m.ctl.set_impedance(axis, p);
                }
                if let Some(g) = c.gains[k] {
                    m.ctl.axis_mut(axis).set_mrac(g);
                }
            }
        }
        Motion::Pid(m) => {
            if let Some(fr) = c.force_ref {
                m.task.reference_z_n = fr[2];
            }
        }
        _ => {}
    }
}
