//! The state every fault of a campaign starts from: a `firmware_3axis` experiment (fig5_8)
//! set up as the runs are (`crate::experiments::rig::start`, with the supervisor's stuck and
//! contact-loss detection on) and run up to the injection time.

use firmware::{Firmware, Mode, StateRecord};
use twin::Twin;
use twin::robot::RobotFile;

use crate::error::SimError;
use crate::experiments::firmware_3axis;
use crate::experiments::rig::{self, Rig, SetupMove, fw_err};
use crate::scenario::{Kind, Scenario, Variant};

/// The state of a `firmware_3axis` experiment at some cycle: twin, firmware and every record
/// so far. Cloned for each fault of a campaign (all faults start from the same state).
#[derive(Debug, Clone)]
pub struct Base {
    pub(super) sc: Scenario,
    pub(super) variant: Variant,
    pub(super) rig: Rig,
    /// every experiment cycle so far: (record, contact normal force N); empty for a
    /// streaming run ([`Base::setup`] + [`Base::step`])
    pub(super) history: Vec<(StateRecord, f64)>,
    /// experiment cycles done
    n: usize,
}

/// Cycles of bit-identical A/D readings that count as a stuck sensor in fault runs (the
/// firmware default is off because a noise-free emulated A/D repeats codes; the twin's JR3
/// has 20 mV noise, ≈ 4 LSB rms).
pub const STUCK_CYCLES: u32 = 12;

/// Cycles of `|F_z| < 2 N` after an established contact that count as a lost contact in
/// fault runs (0.25 s at 120 Hz; the firmware default is off).
pub const CONTACT_LOSS_CYCLES: u32 = 30;

impl Base {
    /// Runs the set-up (joint move to the tool-down pose, rest) and the first variant of `sc`
    /// (kind `firmware_3axis`) up to experiment time `until_s`, with the supervisor's stuck
    /// detection on ([`STUCK_CYCLES`]).
    ///
    /// # Errors
    /// A scenario of another kind, configuration or start-up errors, or a fault before
    /// `until_s`.
    pub fn new(sc: &Scenario, seed: u64, until_s: f64) -> Result<Self, SimError> {
        let mut b = Self::setup(sc, seed)?;
        let n = (until_s / sc.controller_dt_s).round() as usize;
        b.history.reserve(n);
        for _ in 0..n {
            let (rec, c) = b.step()?;
            if rec.mode == Mode::Fault.code() {
                return Err(fw_err(format!(
                    "fault before the injection: {:?}",
                    b.rig.fw.fault_log().last()
                )));
            }
            b.history.push((rec, c));
        }
        Ok(b)
    }

    /// The set-up of [`Base::new`] up to the experiment command (no experiment cycle yet);
    /// drive it with [`Base::step`] (nothing is kept: a streaming run, e.g. the soak).
    ///
    /// # Errors
    /// As [`Base::new`].
    pub fn setup(sc: &Scenario, seed: u64) -> Result<Self, SimError> {
        if sc.kind != Kind::Firmware3axis {
            return Err(fw_err(
                "fault injection runs on firmware_3axis scenarios (e.g. fig5_8)",
            ));
        }
        let v = sc
            .variants
            .first()
            .ok_or_else(|| fw_err("scenario has no variant"))?
            .clone();
        let robot = RobotFile::irb6()?;
        // the §5.2 set-up of the runs, with the supervisor's stuck and contact-loss detection on
        let (mut rig, setup) = rig::start(sc, &robot, seed, &firmware_3axis::RIG, |cfg| {
            cfg.limits.stuck_cycles = STUCK_CYCLES;
            cfg.limits.contact_loss_cycles = CONTACT_LOSS_CYCLES;
        })?;
        if let SetupMove::Fault { .. } = setup {
            return Err(fw_err(format!(
                "set-up move: {:?}",
                rig.fw.fault_log().last()
            )));
        }
        rig.fw
            .command(firmware_3axis::command(sc, &v)?)
            .map_err(fw_err)?;
        Ok(Self {
            sc: sc.clone(),
            variant: v,
            rig,
            history: Vec::new(),
            n: 0,
        })
    }

    /// Experiment time of the next cycle, s.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.n as f64 * self.sc.controller_dt_s
    }

    /// The twin.
    #[must_use]
    pub const fn twin(&self) -> &Twin {
        &self.rig.twin
    }

    /// The firmware.
    #[must_use]
    pub const fn firmware(&self) -> &Firmware {
        &self.rig.fw
    }

    /// The records so far.
    #[must_use]
    pub fn history(&self) -> &[(StateRecord, f64)] {
        &self.history
    }

    /// One experiment cycle (plant to the cycle's time, then the firmware): its record and
    /// the contact normal force, N. Allocates nothing.
    ///
    /// # Errors
    /// Plant errors (the arm leaving its ranges).
    pub fn step(&mut self) -> Result<(StateRecord, f64), SimError> {
        let rec = self.rig.cycle(self.n)?;
        self.n += 1;
        Ok((rec, self.rig.twin.state().contact.normal_n))
    }
}
