//! The per-cycle state record (ARCHITECTURE.md "Processes and data"): `#[repr(C)]`, `Copy`,
//! fixed-size numeric fields only, so it can be published zero-copy.

/// Operating mode, integer-coded in [`StateRecord::mode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u32)]
pub enum Mode {
    /// Not started yet (before [`crate::Firmware::startup`]).
    #[default]
    Off = 0,
    /// Holding the current position (LM628 position mode), no motion.
    Idle = 1,
    /// Joint point-to-point move (LM628 position mode, trapezoid).
    JointPtp = 2,
    /// Cartesian point-to-point move through the IK (then as `JointPtp`).
    CartesianPtp = 3,
    /// Cartesian path (line, circle) by velocity control (LM628 velocity mode).
    CartesianPath = 4,
    /// §5.1: 1-DOF force control along z through joint 3 (LM628 position mode).
    ForceZ1Dof = 5,
    /// §5.2: three adaptive impedance axes (LM628 velocity mode), optionally along a path.
    Force3Axis = 6,
    /// The PID external force control baseline (Fig. 5.10), velocity mode.
    PidForce = 7,
    /// Stopping or stopped after [`crate::Firmware::request_stop`] (no fault).
    Stopped = 8,
    /// Stopped by the supervisor; a fault is latched.
    Fault = 9,
}

impl Mode {
    /// The integer code.
    #[must_use]
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// `true` for the force-control modes.
    #[must_use]
    pub const fn is_force(self) -> bool {
        matches!(self, Self::ForceZ1Dof | Self::Force3Axis | Self::PidForce)
    }
}

/// Bits of [`StateRecord::flags`].
pub mod flags {
    /// Contact detected on axis x (3-axis) …
    pub const CONTACT_X: u32 = 1 << 0;
    /// … on y …
    pub const CONTACT_Y: u32 = 1 << 1;
    /// … on z (or the 1-DOF axis).
    pub const CONTACT_Z: u32 = 1 << 2;
    /// The current motion (PTP or path) has finished.
    pub const MOTION_DONE: u32 = 1 << 3;
    /// The velocity resolution used the damped fallback (near a singularity).
    pub const DAMPED: u32 = 1 << 4;
    /// The motors were turned off by the firmware.
    pub const MOTORS_OFF: u32 = 1 << 5;
    /// A stop (smooth/abrupt/motor off) was issued in this cycle.
    pub const STOP_ISSUED: u32 = 1 << 6;
    /// The force-control path (slide/circle) is running.
    pub const PATH_RUNNING: u32 = 1 << 7;
    /// The servo-power enable output (`PortMap::servo_enable_line`) is low: the power
    /// stages are de-energised whatever the LM628s command.
    pub const SERVO_POWER_OFF: u32 = 1 << 8;
}

/// Everything one cycle computed. Axis arrays are `[x, y, z]` in base axes (mm, N); in
/// [`Mode::ForceZ1Dof`] index 2 holds the 1-DOF axis of (4.1)–(4.4) instead (thesis `X`, mm
/// **downwards** from the `q3 = 0` height; force positive = pressing).
///
/// Forces follow one convention: the force **the tool exerts on the environment**, base axes
/// (pressing down on a table gives `F_z < 0`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StateRecord {
    /// Firmware time at the start of this cycle, s (cycle number × period).
    pub time_s: f64,
    /// Joint angles `q` from the read-back motor positions, rad.
    pub q_rad: [f64; 5],
    /// Motor angles `M` read back (RDRP), motor degrees.
    pub motor_deg: [f64; 5],
    /// Tool-point position `X` (FK of `q`), mm, base axes.
    pub x_mm: [f64; 3],
    /// Tool orientation, roll–pitch–yaw `(ψx, ψy, ψz)` of (2.30), rad.
    pub rpy_rad: [f64; 3],
    /// Desired trajectory (path point or approach ramp), mm.
    pub x_desired_mm: [f64; 3],
    /// Control trajectory `XC` sent to the position loop, mm.
    pub xc_mm: [f64; 3],
    /// Adaptive reference `xR` (3.8), mm.
    pub x_ref_mm: [f64; 3],
    /// JR3 reading after scaling, before taring: Fx, Fy, Fz (N), Mz (N·m).
    pub force_raw_n: [f64; 4],
    /// Tared, sign-corrected, gravity-compensated force in base axes, N, and Mz, N·m.
    pub force_n: [f64; 4],
    /// Butterworth-filtered force `F`, N.
    pub force_filtered_n: [f64; 3],
    /// Reference force `fR`, N.
    pub force_ref_n: [f64; 3],
    /// Force error `e = fR − F` (3.3), N.
    pub e_n: [f64; 3],
    /// Reference-model output `em` (3.10), N.
    pub em_n: [f64; 3],
    /// Adaptive `f(t)` (3.38), mm.
    pub f_mm: [f64; 3],
    /// Adaptive `kp(t)`, mm/N.
    pub kp_mm_per_n: [f64; 3],
    /// Adaptive `kd(t)`, mm·s/N.
    pub kd_mm_s_per_n: [f64; 3],
    /// Commanded motor rates (velocity modes) or 0, motor deg/s.
    pub motor_rate_cmd_deg_s: [f64; 5],
    /// Commanded motor positions (position modes: the LTRJ target), motor degrees.
    pub motor_target_deg: [f64; 5],
    /// Normalised manipulability μ of the last velocity resolution (0…1).
    pub manipulability: f64,
    /// Compute time of this cycle measured with the 8253 (latch at start and end), s.
    pub compute_time_s: f64,
    /// Time since the previous cycle's start measured with the 8253, s (0 in the first cycle;
    /// modulo the counter period of 54.9 ms).
    pub period_measured_s: f64,
    /// Cycle number since start-up.
    pub cycle: u64,
    /// Total faults logged since start-up.
    pub faults_total: u64,
    /// [`Mode`] code.
    pub mode: u32,
    /// Latched fault bits (bit = [`crate::FaultKind`] discriminant).
    pub fault_bits: u32,
    /// Faults detected in this cycle (bits as `fault_bits`).
    pub new_fault_bits: u32,
    /// Flags, see [`flags`].
    pub flags: u32,
    /// LM628 velocity words sent this cycle (16.16 counts/sample).
    pub velocity_word: [u32; 5],
    /// LM628 status bytes read back this cycle.
    pub lm628_status: [u32; 5],
    /// The 32 DIO input lines read this cycle (the firmware's own output lines, the
    /// servo-power enable, masked out).
    pub dio_inputs: u32,
    /// Compute time in 8253 ticks (1.19318 MHz).
    pub compute_ticks: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_is_plain_data_without_padding_surprises() {
        // 8-byte fields first, then 4-byte ones, an even number of u32 → no tail padding.
        let f64s = 1 + 5 + 5 + 3 * 5 + 4 * 2 + 3 * 7 + 5 * 2 + 3;
        let u64s = 2;
        let u32s = 4 + 5 + 5 + 2;
        assert_eq!(
            core::mem::size_of::<StateRecord>(),
            8 * (f64s + u64s) + 4 * u32s
        );
        assert_eq!(core::mem::align_of::<StateRecord>(), 8);
        assert_eq!(Mode::Force3Axis.code(), 6);
        assert!(Mode::PidForce.is_force() && !Mode::CartesianPath.is_force());
    }
}
