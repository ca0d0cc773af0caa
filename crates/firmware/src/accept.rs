//! Commands given between cycles: validated at once (an error changes nothing), then pending
//! until the next cycle boundary ([`crate::boundary`]). A Cartesian point-to-point target is
//! resolved here by the IK (2.33)–(2.56), against the current joints.

use hal_isreg::lm628::StopKind;
use mrac::{AxisController, ImpedanceParams, MracConfig};

use crate::clock::CycleClock;
use crate::command::{
    Axis, Command, External, ExternalAxes, Force1Dof, Force3Axis, PidForce, finite, fraction,
};
use crate::error::CommandError;
use crate::firmware::Firmware;
use crate::path::Path;
use crate::record::Mode;

impl<K: CycleClock> Firmware<K> {
    fn check_can_command(&self) -> Result<(), CommandError> {
        if !self.program.started {
            return Err(CommandError::NotStarted);
        }
        if self.program.mode == Mode::Fault || self.supervisor.fault_bits != 0 {
            return Err(CommandError::FaultLatched);
        }
        let busy_pending = self.pending.cmd.is_some();
        if busy_pending || !matches!(self.program.mode, Mode::Idle | Mode::Stopped) {
            return Err(CommandError::Busy);
        }
        Ok(())
    }

    /// Gives a motion or force-control task; it starts at the next cycle. Only accepted in
    /// [`Mode::Idle`] or [`Mode::Stopped`] with no fault latched.
    ///
    /// # Errors
    /// [`CommandError`] (nothing changed).
    pub fn command(&mut self, cmd: Command) -> Result<(), CommandError> {
        self.check_can_command()?;
        let accepted = match cmd {
            Command::JointPtp {
                q_rad,
                speed_fraction,
            } => {
                self.check_joint_ptp(q_rad, speed_fraction)?;
                (cmd, Mode::JointPtp)
            }
            Command::CartesianPtp {
                pose,
                speed_fraction,
            } => {
                fraction(speed_fraction)?;
                let sol = self
                    .robot
                    .ik_nearest(&pose, &self.pose.q_rad)
                    .map_err(CommandError::Kinematics)?;
                self.check_workspace_cmd(pose.position_mm)?;
                // resolved now, against the current joints: a joint move at the boundary
                let joint = Command::JointPtp {
                    q_rad: sol.q_rad,
                    speed_fraction,
                };
                (joint, Mode::CartesianPtp)
            }
            Command::Path(p) => {
                self.check_path(&p)?;
                (cmd, Mode::CartesianPath)
            }
            Command::ForceZ1Dof(f) => {
                self.check_force1(&f)?;
                (cmd, Mode::ForceZ1Dof)
            }
            Command::Force3Axis(f) => {
                self.check_force3(&f)?;
                (cmd, Mode::Force3Axis)
            }
            Command::PidForce(p) => {
                self.check_pid(&p)?;
                (cmd, Mode::PidForce)
            }
            Command::External(x) => {
                self.check_external(&x)?;
                (cmd, Mode::External)
            }
        };
        self.pending.cmd = Some(accepted);
        Ok(())
    }

    fn check_joint_ptp(&self, q_rad: [f64; 5], speed_fraction: f64) -> Result<(), CommandError> {
        fraction(speed_fraction)?;
        for &q in &q_rad {
            finite("q_rad", q)?;
        }
        self.robot
            .check_joint_limits(&q_rad)
            .map_err(CommandError::Kinematics)?;
        self.robot
            .joint_rad_to_motor_deg(&q_rad)
            .map_err(CommandError::Kinematics)?;
        Ok(())
    }

    fn check_path(&self, p: &Path) -> Result<(), CommandError> {
        p.validate(self.cfg.limits.max_tcp_speed_mm_s)?;
        self.check_workspace_cmd(p.end_point_mm(self.pose.x_mm))
    }

    fn check_force1(&self, f: &Force1Dof) -> Result<(), CommandError> {
        let max = self.cfg.limits.max_tcp_speed_mm_s;
        finite("approach_speed_mm_s", f.approach_speed_mm_s)?;
        if !(f.approach_speed_mm_s >= 0.0 && f.approach_speed_mm_s <= max) {
            return Err(CommandError::OutOfRange {
                field: "approach_speed_mm_s",
                value: f.approach_speed_mm_s,
                min: 0.0,
                max,
            });
        }
        let q2 = self.pose.q_rad[1];
        if q2.abs() > 1e-3 {
            return Err(CommandError::OneDofNeedsJoint2AtZero { q2_rad: q2 });
        }
        AxisController::new(f.axis, 0.0).map_err(CommandError::Controller)?;
        Ok(())
    }

    fn check_force3(&self, f: &Force3Axis) -> Result<(), CommandError> {
        for &v in f.reference_n.iter().chain(f.approach_velocity_mm_s.iter()) {
            finite("force3", v)?;
        }
        self.check_reference_range("reference_n", f.reference_n)?;
        let speed = libm::sqrt(f.approach_velocity_mm_s.iter().map(|v| v * v).sum());
        if speed > self.cfg.limits.max_tcp_speed_mm_s {
            return Err(CommandError::OutOfRange {
                field: "approach_velocity_mm_s",
                value: speed,
                min: 0.0,
                max: self.cfg.limits.max_tcp_speed_mm_s,
            });
        }
        if !(f.path_delay_s.is_finite() && f.path_delay_s >= 0.0) {
            return Err(CommandError::OutOfRange {
                field: "path_delay_s",
                value: f.path_delay_s,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        if let Some(p) = f.path {
            p.validate(self.cfg.limits.max_tcp_speed_mm_s)?;
        }
        for a in &f.axes {
            AxisController::new(*a, 0.0).map_err(CommandError::Controller)?;
        }
        Ok(())
    }

    fn check_pid(&self, p: &PidForce) -> Result<(), CommandError> {
        let max = self.cfg.limits.max_tcp_speed_mm_s;
        finite("reference_z_n", p.reference_z_n)?;
        self.check_reference_range("reference_z_n", [0.0, 0.0, p.reference_z_n])?;
        finite("approach_velocity_mm_s", p.approach_velocity_mm_s)?;
        if !(p.contact_threshold_n.is_finite() && p.contact_threshold_n >= 0.0) {
            return Err(CommandError::OutOfRange {
                field: "contact_threshold_n",
                value: p.contact_threshold_n,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        if p.approach_velocity_mm_s.abs() > max {
            return Err(CommandError::OutOfRange {
                field: "approach_velocity_mm_s",
                value: p.approach_velocity_mm_s,
                min: -max,
                max,
            });
        }
        Ok(())
    }

    fn check_external(&self, x: &External) -> Result<(), CommandError> {
        if !(x.max_step_mm.is_finite() && x.max_step_mm > 0.0) {
            return Err(CommandError::OutOfRange {
                field: "max_step_mm",
                value: x.max_step_mm,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let q2 = self.pose.q_rad[1];
        if x.axes == ExternalAxes::OneDofZ && q2.abs() > 1e-3 {
            return Err(CommandError::OneDofNeedsJoint2AtZero { q2_rad: q2 });
        }
        Ok(())
    }

    fn check_workspace_cmd(&self, p: [f64; 3]) -> Result<(), CommandError> {
        let l = &self.cfg.limits;
        for k in 0..3 {
            if !(p[k] >= l.workspace_min_mm[k] && p[k] <= l.workspace_max_mm[k]) {
                return Err(CommandError::OutsideWorkspace {
                    axis: k as u8,
                    value_mm: p[k],
                });
            }
        }
        Ok(())
    }

    /// A reference force beyond the supervisor's force limit would only end in a protective
    /// stop: it is rejected when given (each component, N).
    fn check_reference_range(
        &self,
        field: &'static str,
        fr_n: [f64; 3],
    ) -> Result<(), CommandError> {
        let lim = self.cfg.limits.force_limit_n;
        match fr_n.iter().find(|f| !(f.abs() <= lim)) {
            Some(&f) => Err(CommandError::OutOfRange {
                field,
                value: f,
                min: -lim,
                max: lim,
            }),
            None => Ok(()),
        }
    }

    fn check_force_mode(&self) -> Result<(), CommandError> {
        if !self.program.started {
            return Err(CommandError::NotStarted);
        }
        let pending_force = matches!(
            self.pending.cmd,
            Some((
                Command::ForceZ1Dof(_) | Command::Force3Axis(_) | Command::PidForce(_),
                _
            ))
        );
        if self.program.mode.is_force() || pending_force {
            Ok(())
        } else {
            Err(CommandError::WrongMode)
        }
    }

    /// Changes the reference force online (Fig. 5.4: 10 → 5 → 12 N), base axes (force the tool
    /// exerts on the environment), N. In [`Mode::ForceZ1Dof`] the pressing force is
    /// `−fr_n[2]`; in [`Mode::PidForce`] only `fr_n[2]` is used. Applied at the next cycle; the
    /// reference model shifts so the force moves along its course without a jump.
    ///
    /// # Errors
    /// [`CommandError::WrongMode`] outside force control, [`CommandError::NonFinite`].
    pub fn set_force_reference_n(&mut self, fr_n: [f64; 3]) -> Result<(), CommandError> {
        self.check_force_mode()?;
        for &f in &fr_n {
            finite("force_reference_n", f)?;
        }
        self.check_reference_range("force_reference_n", fr_n)?;
        self.pending.force_ref = Some(fr_n);
        self.pending.any = true;
        Ok(())
    }

    /// Changes the impedance M, B, K of one axis online (bumpless). In [`Mode::ForceZ1Dof`]
    /// use [`Axis::Z`]. Along a force-control path, x and y change the lateral impedance.
    ///
    /// # Errors
    /// [`CommandError::WrongMode`] outside force control.
    pub fn set_impedance(
        &mut self,
        axis: Axis,
        params: ImpedanceParams,
    ) -> Result<(), CommandError> {
        self.check_force_mode()?;
        self.pending.impedance[axis as usize] = Some(params);
        self.pending.any = true;
        Ok(())
    }

    /// Changes the MRAC configuration (gains, reference model) of one axis online; the
    /// adaptive integrals are kept, so `XC` does not jump.
    ///
    /// # Errors
    /// [`CommandError::WrongMode`] outside force control.
    pub fn set_gains(&mut self, axis: Axis, mrac: MracConfig) -> Result<(), CommandError> {
        self.check_force_mode()?;
        self.pending.gains[axis as usize] = Some(mrac);
        self.pending.any = true;
        Ok(())
    }

    /// Requests a stop at the next cycle (no fault): every channel gets the LTRJ stop bit
    /// (smooth, abrupt or motor off) and STT; the mode becomes [`Mode::Stopped`], which
    /// accepts new commands. Before start-up it does nothing.
    pub fn request_stop(&mut self, kind: StopKind) {
        if self.program.started {
            self.pending.stop = Some(kind);
            self.pending.any = true;
            self.pending.cmd = None;
        }
    }

    /// The external control point `XC` for the next cycle, mm (base axes; for
    /// [`ExternalAxes::OneDofZ`] `xc_mm[2]` is the §5.1 axis `X`). Used by the next cycle
    /// only; a cycle without one holds the last. Not checked here: a non-finite, too large
    /// (`max_step_mm`) or out-of-range setpoint becomes that cycle's fault
    /// ([`crate::Command::External`]), so it stops the robot like any other fault.
    ///
    /// # Errors
    /// [`CommandError::WrongMode`] unless [`Mode::External`] runs or is pending.
    pub fn set_external_setpoint(&mut self, xc_mm: [f64; 3]) -> Result<(), CommandError> {
        let pending = matches!(self.pending.cmd, Some((Command::External(_), _)));
        if !(pending || self.program.mode == Mode::External) {
            return Err(CommandError::WrongMode);
        }
        self.pending.external_mm = Some(xc_mm);
        Ok(())
    }

    /// Clears latched faults at the next cycle: `RSTI 0` on every channel (status flags), the
    /// motors hold their current positions again, the servo-power enable is raised again, the
    /// mode becomes [`Mode::Idle`]. A fault
    /// whose cause persists is detected again in that cycle.
    ///
    /// # Errors
    /// [`CommandError::NotStarted`].
    pub fn clear_faults(&mut self) -> Result<(), CommandError> {
        if !self.program.started {
            return Err(CommandError::NotStarted);
        }
        self.pending.clear_faults = true;
        self.pending.any = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::command::{Command, Force3Axis};
    use crate::error::CommandError;
    use crate::path::Path;
    use crate::record::Mode;
    use crate::{Firmware, FirmwareConfig, StopKind};
    use hal_isreg::XtBus;

    fn started(cfg: FirmwareConfig) -> (Firmware, XtBus) {
        let mut bus = XtBus::with_defaults();
        let mut fw = Firmware::new(cfg).unwrap();
        fw.startup(&mut bus).unwrap();
        bus.sample();
        (fw, bus)
    }

    #[test]
    fn an_out_of_range_or_nan_reference_is_rejected_and_the_old_one_kept() {
        let (mut fw, mut bus) = started(FirmwareConfig::thesis_5_2());
        let lim = fw.config().limits.force_limit_n;
        let task = Force3Axis::thesis_5_2([0.0, 0.0, -(lim + 1.0)]);
        assert!(matches!(
            fw.command(Command::Force3Axis(task)),
            Err(CommandError::OutOfRange {
                field: "reference_n",
                ..
            })
        ));
        fw.command(Command::Force3Axis(Force3Axis::thesis_5_2([
            0.0, 0.0, -40.0,
        ])))
        .unwrap();
        fw.cycle(&mut bus);
        bus.sample();
        for bad in [
            [0.0, 0.0, -1e6],
            [lim * 1.01, 0.0, 0.0],
            [0.0, f64::INFINITY, 0.0],
        ] {
            assert!(matches!(
                fw.set_force_reference_n(bad),
                Err(CommandError::OutOfRange {
                    field: "force_reference_n",
                    ..
                }) | Err(CommandError::NonFinite { .. })
            ));
        }
        assert!(matches!(
            fw.set_force_reference_n([f64::NAN, 0.0, 0.0]),
            Err(CommandError::NonFinite { .. })
        ));
        // the limit itself is accepted
        assert_eq!(fw.set_force_reference_n([0.0, 0.0, -lim]), Ok(()));
        let rec = *fw.cycle(&mut bus);
        assert_eq!(rec.force_ref_n, [0.0, 0.0, -lim]);
        assert_eq!(rec.mode, Mode::Force3Axis.code());
    }

    #[test]
    fn commands_are_validated_and_need_a_started_idle_firmware() {
        let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
        let ptp = Command::JointPtp {
            q_rad: [0.0; 5],
            speed_fraction: 0.5,
        };
        assert_eq!(fw.command(ptp), Err(CommandError::NotStarted));
        let mut bus = XtBus::with_defaults();
        fw.startup(&mut bus).unwrap();
        let bad = Command::JointPtp {
            q_rad: [0.0, 0.0, 3.0, 0.0, 0.0],
            speed_fraction: 0.5,
        };
        assert!(matches!(fw.command(bad), Err(CommandError::Kinematics(_))));
        let nan = Command::JointPtp {
            q_rad: [f64::NAN, 0.0, 0.0, 0.0, 0.0],
            speed_fraction: 0.5,
        };
        assert!(matches!(
            fw.command(nan),
            Err(CommandError::NonFinite { .. })
        ));
        let slow = Command::JointPtp {
            q_rad: [0.0; 5],
            speed_fraction: 0.0,
        };
        assert!(matches!(
            fw.command(slow),
            Err(CommandError::OutOfRange { .. })
        ));
        let far = Command::Path(Path::Line {
            delta_mm: [0.0, 0.0, 5000.0],
            speed_mm_s: 10.0,
        });
        assert!(matches!(
            fw.command(far),
            Err(CommandError::OutsideWorkspace { axis: 2, .. })
        ));
        assert_eq!(
            fw.set_force_reference_n([0.0, 0.0, -10.0]),
            Err(CommandError::WrongMode)
        );
        fw.command(ptp).unwrap();
        assert_eq!(fw.command(ptp), Err(CommandError::Busy));
        // the force reference is refused until a force mode is pending or running
        let f = Command::Force3Axis(crate::Force3Axis::thesis_5_2([0.0, 0.0, f64::NAN]));
        fw.request_stop(StopKind::Smooth);
        fw.cycle(&mut bus);
        assert_eq!(fw.mode(), Mode::Stopped);
        assert!(matches!(fw.command(f), Err(CommandError::NonFinite { .. })));
        // 1-DOF needs joint 2 at zero
        fw.pose.q_rad[1] = 0.1;
        assert!(matches!(
            fw.command(Command::ForceZ1Dof(crate::Force1Dof::thesis_5_1())),
            Err(CommandError::OneDofNeedsJoint2AtZero { .. })
        ));
    }
}
