//! The cycle boundary: what was given between two cycles (and validated then, see
//! [`crate::accept`]) takes effect at the start of the next one, in this order — clear faults,
//! stop, start the new command (gains, LM628 loads, the mode's state), online changes of the
//! running force controller (reference force, impedance, MRAC gains).

use crate::clock::CycleClock;
use crate::command::{Command, External, ExternalAxes, Force1Dof, Force3Axis};
use crate::cycle::values::CycleValues;
use crate::fault::FaultKind;
use crate::firmware::Firmware;
use crate::modes::cartesian_path::CartesianPath;
use crate::modes::external::ExternalRun;
use crate::modes::force_1dof::Force1Dof as Force1Run;
use crate::modes::force_3axis::Force3Axis as Force3Run;
use crate::modes::pid_force::PidForce as PidRun;
use crate::modes::ptp::{self, Ptp};
use crate::modes::{Motion, Ramp};
use crate::record::Mode;
use crate::supervisor::state::Fault;
use hal_isreg::IoBus;
use mrac::{AxisController, Iir};

pub(crate) mod state;

use self::state::{Changes, apply_changes, force3_controller};

impl<K: CycleClock> Firmware<K> {
    /// Applies what is pending, in order: clear faults, stop, the new command, online changes.
    pub(crate) fn apply_pending<B: IoBus + ?Sized>(&mut self, bus: &mut B, cv: &mut CycleValues) {
        let p = &mut self.pending;
        if !p.any && p.cmd.is_none() {
            return;
        }
        p.any = false;
        if core::mem::take(&mut p.clear_faults)
            && (self.program.mode == Mode::Fault || self.supervisor.fault_bits != 0)
        {
            self.clear_latched_faults(bus, cv);
        }
        if let Some(kind) = self.pending.stop.take() {
            self.pending.cmd = None;
            self.stop(bus, cv, kind);
            if self.program.mode != Mode::Fault {
                self.program.mode = Mode::Stopped;
            }
            self.program.motion = Motion::None;
        }
        if let Some((cmd, mode)) = self.pending.cmd.take() {
            if self.program.mode == Mode::Fault {
                // the online changes stay pending
                return;
            }
            self.start_command(bus, cv, cmd, mode);
        }
        let changes = Changes {
            force_ref: self.pending.force_ref.take(),
            impedance: core::mem::take(&mut self.pending.impedance),
            gains: core::mem::take(&mut self.pending.gains),
        };
        apply_changes(&mut self.program.motion, &changes);
    }

    /// `RSTI 0` on every channel (status flags), the latched faults forgotten, the motors
    /// hold their current positions (position gains), servo power back on, mode idle.
    fn clear_latched_faults<B: IoBus + ?Sized>(&mut self, bus: &mut B, cv: &mut CycleValues) {
        for d in &self.io.drivers {
            let _ = d.rsti(bus, 0);
        }
        self.supervisor.clear();
        self.sensor.stuck_cycles = 0;
        let r = self.io.load_gains(bus, &self.cfg, false);
        self.check(bus, cv, r);
        let counts = self.pose.motor_counts;
        self.io.hold_at(bus, &self.cfg, &counts, self.program.cycle);
        self.program.motion = Motion::None;
        // the chips hold the current position again: power back on (explicit clear only)
        self.io.set_servo_power(bus, true);
        self.program.mode = Mode::Idle;
    }

    /// Starts `cmd` (accepted for `mode`): the motion restarts from the measured pose, the
    /// gains of its kind are loaded, then the mode's own start.
    fn start_command<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        cv: &mut CycleValues,
        cmd: Command,
        mode: Mode,
    ) {
        self.program.motion_t_s = 0.0;
        self.history.restart(self.pose.x_mm, self.pose.rotation);
        let force_mode = matches!(
            cmd,
            Command::ForceZ1Dof(_)
                | Command::Force3Axis(_)
                | Command::PidForce(_)
                | Command::External(_)
        );
        let r = self.io.load_gains(bus, &self.cfg, force_mode);
        if !self.check(bus, cv, r) {
            return;
        }
        match cmd {
            Command::JointPtp {
                q_rad,
                speed_fraction,
            } => self.start_ptp(bus, cv, q_rad, speed_fraction, mode),
            // resolved to a joint move when it was given
            Command::CartesianPtp { .. } => {}
            Command::Path(p) => {
                let x = self.pose.x_mm;
                let path = CartesianPath::new(p, x, self.cfg.path.accel_mm_s2);
                self.program.motion = Motion::Path(path);
                self.program.mode = Mode::CartesianPath;
            }
            Command::ForceZ1Dof(f) => {
                let r = self.start_force1(bus, f);
                self.check(bus, cv, r);
            }
            Command::Force3Axis(f) => self.start_force3(f),
            Command::PidForce(p) => {
                self.program.motion = Motion::Pid(PidRun::new(p, self.pose.x_mm));
                self.shown.force_ref_n = [0.0, 0.0, p.reference_z_n];
                self.program.mode = Mode::PidForce;
            }
            Command::External(x) => {
                let r = self.start_external(bus, x);
                self.check(bus, cv, r);
            }
        }
    }

    /// A point-to-point move to `q_rad`: plan, LTRJ position moves, STT.
    fn start_ptp<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        cv: &mut CycleValues,
        q_rad: [f64; 5],
        speed_fraction: f64,
        mode: Mode,
    ) {
        let plan = ptp::plan(
            &self.robot,
            &self.cfg.servo,
            self.io.sample_period,
            &self.pose.motor_counts,
            q_rad,
            speed_fraction,
        );
        let plan = match plan {
            Ok(p) => p,
            Err(f) => return self.supervise(bus, cv, f),
        };
        let (loaded, r) = self.load_ptp(bus, &plan);
        let n = loaded.min(plan.target_deg.len());
        self.shown.motor_target_deg[..n].copy_from_slice(&plan.target_deg[..n]);
        if !self.check(bus, cv, r) {
            return;
        }
        self.program.motion = Motion::Ptp(Ptp {
            target_counts: plan.target_counts,
        });
        self.program.mode = if matches!(mode, Mode::CartesianPtp | Mode::JointPtp) {
            mode
        } else {
            Mode::JointPtp
        };
    }

    /// §5.1: the axis controller at the current `X` (4.1), joint 3's cruise speed.
    fn start_force1<B: IoBus + ?Sized>(&mut self, bus: &mut B, f: Force1Dof) -> Result<(), Fault> {
        let Ok(x0) = self.one_dof.q_rad_to_x_mm(self.pose.q_rad[2]) else {
            return Err(Fault::new(FaultKind::Kinematics, 0.0));
        };
        let mut cfg = f.axis;
        cfg.force_filter = Iir::identity();
        let Ok(axis) = AxisController::new(cfg, x0) else {
            return Err(Fault::new(FaultKind::Controller, 0.0));
        };
        self.start_joint3(bus)?;
        self.program.motion = Motion::Force1(Force1Run::new(axis, x0, f.approach_speed_mm_s));
        self.history.xc_prev_mm = [0.0, 0.0, x0];
        self.program.mode = Mode::ForceZ1Dof;
        Ok(())
    }

    /// External setpoints, holding the current `XC` (the tool point, or the §5.1 `X` with
    /// joint 3's cruise speed loaded) until the first one.
    fn start_external<B: IoBus + ?Sized>(&mut self, bus: &mut B, x: External) -> Result<(), Fault> {
        let mut xc0 = self.pose.x_mm;
        if x.axes == ExternalAxes::OneDofZ {
            let Ok(x0) = self.one_dof.q_rad_to_x_mm(self.pose.q_rad[2]) else {
                return Err(Fault::new(FaultKind::Kinematics, 0.0));
            };
            self.start_joint3(bus)?;
            xc0 = [0.0, 0.0, x0];
            self.history.xc_prev_mm = xc0;
        }
        self.program.motion = Motion::External(ExternalRun::new(x.axes, x.max_step_mm, xc0));
        self.program.mode = Mode::External;
        Ok(())
    }

    /// §5.2: the three-axis law at the current tool point, approaching along the ramp.
    fn start_force3(&mut self, f: Force3Axis) {
        let Some(ctl) = force3_controller(&f, self.pose.x_mm) else {
            return;
        };
        let ramp = Ramp {
            x0_mm: self.pose.x_mm,
            v_mm_s: f.approach_velocity_mm_s,
        };
        let run = Force3Run::new(ctl, ramp, f.path, f.path_delay_s);
        self.program.motion = Motion::Force3(run);
        self.shown.force_ref_n = f.reference_n;
        self.program.mode = Mode::Force3Axis;
    }
}
