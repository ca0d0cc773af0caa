//! The scripted reference run: a fixed sequence of firmware cycles against the ideal
//! [`Plant`] that touches every stage of the control cycle and every force law — start-up and
//! taring, a joint point-to-point move, §5.2 three-axis force control with a slide along y
//! (z adaptive, lateral impedance, path hold), a smooth stop, the PID baseline of Fig. 5.10,
//! a protective stop on the force limit with a fault clear, and §5.1 one-axis force control
//! through joint 3 — and the [`StateDigest`] of every [`firmware::StateRecord`] it produced.
//!
//! It is the "one numeric policy" proof of the workspace: `tools/nostd-replay` (its own
//! workspace, so the firmware, `mrac` and `kinematics` are compiled **without** `std`) prints
//! [`run`]'s digest, and the workspace test `tests/tests/nostd_replay.rs` compares it with the
//! digest of this `std` build. The same bits in both builds means the firmware inside the
//! simulator computes exactly what a `no_std` controller build would.
//!
//! ```
//! let a = testkit::reference::run().unwrap();
//! assert_eq!(a.records(), testkit::reference::RECORDS);
//! assert_eq!(a, testkit::reference::run().unwrap()); // deterministic
//! ```

use firmware::{
    Command, Firmware, FirmwareConfig, Force1Dof, Force3Axis, Mode, Path, PidForce, StateDigest,
    StateRecord, StopKind,
};
use mrac::{Axis, Discretisation, ImpedanceParams, MracConfig, PidGains};

use hal_isreg::trace::{BusAccess, SegmentHeader};

use crate::drive::{DriveError, Driver, PlantDriver, TraceDriver};
use crate::plant::Plant;

/// Joint angles with the tool pointing down (q2 + q3 + q4 = 90°), rad, as in §5.
pub const TOOL_DOWN_RAD: [f64; 5] = [0.0, 0.1, 0.1, core::f64::consts::FRAC_PI_2 - 0.2, 0.0];

/// Records the run produces (a changed sequence must change this constant too).
pub const RECORDS: u64 = 4_390;

/// Why the scripted run could not follow its script (a firmware regression).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceError {
    /// The configuration or the start-up was refused.
    Startup,
    /// A command of the script was refused.
    Command(&'static str),
    /// The plant or the trace failed ([`DriveError`]: a divergence from the trace, a
    /// malformed trace, a full recording buffer).
    Drive(DriveError),
    /// The firmware was not in the expected mode at a checkpoint of the script.
    Mode {
        /// The checkpoint.
        step: &'static str,
        /// The mode code found.
        found: u32,
    },
}

impl core::fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Startup => write!(f, "start-up refused"),
            Self::Command(c) => write!(f, "command refused: {c}"),
            Self::Mode { step, found } => write!(f, "at '{step}' the firmware is in mode {found}"),
            Self::Drive(e) => write!(f, "{e}"),
        }
    }
}

impl core::error::Error for ReferenceError {}

impl From<DriveError> for ReferenceError {
    fn from(e: DriveError) -> Self {
        match e {
            DriveError::Startup => Self::Startup,
            other => Self::Drive(other),
        }
    }
}

/// A started firmware and its driver, with the digest of every cycle so far.
struct Script<'a, 'd> {
    fw: Firmware,
    driver: &'a mut (dyn Driver + 'd),
    digest: StateDigest,
    each: &'a mut dyn FnMut(&StateRecord),
}

impl<'a, 'd> Script<'a, 'd> {
    fn start(
        cfg: FirmwareConfig,
        driver: &'a mut (dyn Driver + 'd),
        digest: StateDigest,
        each: &'a mut dyn FnMut(&StateRecord),
    ) -> Result<Self, ReferenceError> {
        let mut fw = Firmware::new(cfg).map_err(|_| ReferenceError::Startup)?;
        driver.startup(&mut fw)?;
        Ok(Self {
            fw,
            driver,
            digest,
            each,
        })
    }

    fn cycles(&mut self, n: usize) -> Result<(), ReferenceError> {
        for _ in 0..n {
            let rec = self.driver.cycle(&mut self.fw)?;
            self.digest.push(&rec);
            (self.each)(&rec);
        }
        Ok(())
    }

    /// Changes the world, if there is a plant (on a trace the change is in the reads).
    fn world(&mut self, change: impl FnOnce(&mut Plant)) {
        if let Some(p) = self.driver.plant() {
            change(p);
        }
    }

    fn command(&mut self, what: &'static str, cmd: Command) -> Result<(), ReferenceError> {
        self.fw
            .command(cmd)
            .map_err(|_| ReferenceError::Command(what))
    }

    fn expect(&self, step: &'static str, mode: Mode) -> Result<(), ReferenceError> {
        let found = self.fw.record().mode;
        if found == mode.code() {
            Ok(())
        } else {
            Err(ReferenceError::Mode { step, found })
        }
    }
}

/// §5.2 on a 2 N/mm table: joint move, press 40 N and slide 50 mm along y, smooth stop, PID
/// baseline, then a 160 N external load trips the force limit and the fault is cleared.
fn three_axis(s: &mut Script) -> Result<(), ReferenceError> {
    let ptp = Command::JointPtp {
        q_rad: TOOL_DOWN_RAD,
        speed_fraction: 1.0,
    };
    s.command("joint move", ptp)?;
    s.cycles(500)?;
    s.expect("after the joint move", Mode::Idle)?;
    s.world(|p| p.surface_z_mm = Some(p.tool_mm()[2] - 5.0));
    let mut task = Force3Axis::thesis_5_2([0.0, 0.0, -40.0]);
    task.path = Some(Path::Line {
        delta_mm: [0.0, 50.0, 0.0],
        speed_mm_s: 100.0,
    });
    task.path_delay_s = 4.0;
    for a in &mut task.axes {
        a.impedance_method = Discretisation::ExactZoh;
        a.reference_method = Discretisation::ExactZoh;
    }
    s.command("3-axis force control", Command::Force3Axis(task))?;
    s.cycles(120 * 3)?;
    online_changes(s)?;
    s.cycles(120 * 5 - 3 * CHANGES)?;
    s.expect("during the slide", Mode::Force3Axis)?;
    s.fw.request_stop(StopKind::Smooth);
    s.cycles(60)?;
    s.expect("after the stop", Mode::Stopped)?;
    let gains = PidGains::new(0.05, 0.5, 0.0, 50.0, 0.0).map_err(|_| ReferenceError::Startup)?;
    let pid = PidForce {
        gains,
        reference_z_n: -20.0,
        approach_velocity_mm_s: -20.0,
        contact_threshold_n: 1.0,
    };
    s.command("PID baseline", Command::PidForce(pid))?;
    s.cycles(120 * 6)?;
    s.expect("during the PID baseline", Mode::PidForce)?;
    s.world(|p| p.extra_fz_n = -160.0);
    s.cycles(30)?;
    s.expect("after the overload", Mode::Fault)?;
    s.world(|p| p.extra_fz_n = 0.0);
    let _ = s.fw.clear_faults();
    s.cycles(120)?;
    Ok(())
}

/// Online gain and impedance changes during the 3-axis press.
const CHANGES: usize = 40;

/// [`CHANGES`] online changes of the z reference model (ζ, ω) and the x impedance, three
/// cycles apart. With exact (ZOH) discretisation each change evaluates `exp`, `sin`/`cos` or
/// `cosh`/`sinh` and `sqrt` at new arguments: about one in ten such arguments gives a different
/// last bit in the platform's `libm` than in the `libm` crate (measured on glibc), so a build
/// that computed them differently would show in the digest.
fn online_changes(s: &mut Script) -> Result<(), ReferenceError> {
    for k in 0..CHANGES {
        let k_f = k as f64;
        let mrac = MracConfig::THESIS_SEC5_2
            .to_builder()
            .reference_model(0.6 + 0.023 * k_f, 6.0 + 0.37 * k_f)
            .build()
            .map_err(|_| ReferenceError::Command("gain change"))?;
        s.fw.set_gains(Axis::Z, mrac)
            .map_err(|_| ReferenceError::Command("gain change"))?;
        let imp = ImpedanceParams::new(1.0 + 0.011 * k_f, 6.32 - 0.05 * k_f, 10.0 + 0.31 * k_f)
            .map_err(|_| ReferenceError::Command("impedance change"))?;
        s.fw.set_impedance(Axis::X, imp)
            .map_err(|_| ReferenceError::Command("impedance change"))?;
        s.cycles(3)?;
    }
    Ok(())
}

/// §5.1 on a 2 N/mm table 30 mm below the tool: approach at 20 mm/s, press 10 N, then 15 N.
fn one_dof(s: &mut Script) -> Result<(), ReferenceError> {
    s.world(|p| p.surface_z_mm = Some(p.tool_mm()[2] - 30.0));
    s.command(
        "1-DOF force control",
        Command::ForceZ1Dof(Force1Dof::thesis_5_1()),
    )?;
    s.cycles(1_500)?;
    s.expect("during 1-DOF force control", Mode::ForceZ1Dof)?;
    s.fw.set_force_reference_n([0.0, 0.0, -15.0])
        .map_err(|_| ReferenceError::Command("1-DOF reference change"))?;
    s.cycles(500)?;
    Ok(())
}

/// Runs the whole script against the ideal plant and returns the digest of every record
/// (both firmware instances, in order).
///
/// # Errors
/// [`ReferenceError`] when the firmware does not follow the script (a regression).
pub fn run() -> Result<StateDigest, ReferenceError> {
    run_observed(&mut |_| {})
}

/// [`run`], showing every record to `each` as well.
///
/// # Errors
/// [`ReferenceError`] when the firmware does not follow the script (a regression).
pub fn run_observed(each: &mut dyn FnMut(&StateRecord)) -> Result<StateDigest, ReferenceError> {
    run_driven(&mut PlantDriver::new(), each)
}

/// [`run`], logging the bus traffic of every firmware entry (each start-up and cycle) into
/// `log` (at least [`SEGMENT_CAPACITY`] accesses) and passing each as one trace segment to
/// `sink`, in order: concatenated, the segments are the trace [`replay`] reads.
///
/// # Errors
/// [`ReferenceError`]; [`DriveError::Overflow`] inside it if `log` is too small.
pub fn record(
    log: &mut [BusAccess],
    sink: &mut dyn FnMut(&SegmentHeader, &[BusAccess]),
) -> Result<StateDigest, ReferenceError> {
    run_driven(&mut PlantDriver::recording(log, sink), &mut |_| {})
}

/// The script against a recorded trace instead of the plant (no plant, no devices): every
/// read is served from `trace` (concatenated segments of [`record`], or of a real bus), every
/// write is checked against it; `buf` (at least [`SEGMENT_CAPACITY`] accesses) holds one
/// decoded segment. Returns the digest of the replayed records, which equals [`run`]'s when
/// the trace is the plant's and the firmware computes the same bits.
///
/// # Errors
/// [`ReferenceError::Drive`] with the segment and the first divergence, a malformed or short
/// trace, or trailing segments; [`ReferenceError`] otherwise.
pub fn replay(trace: &[u8], buf: &mut [BusAccess]) -> Result<StateDigest, ReferenceError> {
    run_driven(&mut TraceDriver::new(trace, buf), &mut |_| {})
}

/// The most accesses of one segment of the script (the start-up is the longest), and the
/// size the buffers of [`record`] and [`replay`] need.
pub const SEGMENT_CAPACITY: usize = 65_536;

fn run_driven(
    driver: &mut dyn Driver,
    each: &mut dyn FnMut(&StateRecord),
) -> Result<StateDigest, ReferenceError> {
    let digest = {
        let cfg = FirmwareConfig::thesis_5_2();
        let mut s = Script::start(cfg, driver, StateDigest::new(), each)?;
        three_axis(&mut s)?;
        s.digest
    };
    let digest = {
        let mut one = Script::start(FirmwareConfig::thesis_5_1(), driver, digest, each)?;
        one_dof(&mut one)?;
        one.digest
    };
    driver.finish()?;
    Ok(digest)
}
