#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
// `!(x <= limit)` is deliberate: it is true for NaN, so a NaN never passes a limit check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// fixed 3- and 5-element axis/motor loops index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]
//! # firmware — the control program of the 1995 IRb 6 PC controller
//!
//! The program that ran on the 486: start-up of the I/O boards, the modes (idle, joint and
//! Cartesian point-to-point, Cartesian path, 1-DOF and 3-axis adaptive force control, the PID
//! baseline), **one control cycle** exactly as docs/architecture.md's data flow, and the safety
//! supervisor. It composes [`kinematics`], [`mrac`] and the [`hal_isreg`] drivers and sees the
//! world only through the bytes it reads and writes on an [`hal_isreg::IoBus`] — the emulated
//! XT bus of `hal-isreg` or a real one. `no_std`, no allocation, no panic on input.
//!
//! ## Main types
//! | item | what |
//! |---|---|
//! | [`FirmwareConfig`] ([`FirmwareConfig::thesis_5_1`], [`FirmwareConfig::thesis_5_2`]) | channel map, servo gains per mode (no `ki` in force modes), cycle period, sensor/tool, path, supervisor limits; validated |
//! | [`Firmware`] | [`Firmware::startup`], [`Firmware::cycle`] → [`StateRecord`], commands |
//! | [`Command`] ([`Path`], [`Force1Dof`], [`Force3Axis`], [`PidForce`]) | the motion/force tasks |
//! | [`StateRecord`] | `#[repr(C)]`, `Copy`, fixed-size per-cycle record (units in field docs) |
//! | [`FaultKind`], [`Reaction`], [`FaultLog`] | supervisor faults, their reactions, the ring log |
//! | [`CycleClock`], [`PitClock`] | the cycle's compute time through the 8253, as the thesis did |
//!
//! ## Where things are: one file per stage of the cycle and per mode
//! | file | what | thesis |
//! |---|---|---|
//! | `cycle/` | the sequence of one cycle (read it first) | docs/architecture.md "One control cycle" |
//! | `boundary/` | pending commands and online changes, applied at the cycle boundary | — |
//! | `sense.rs` | JR3 → tare, sign, tool gravity → sanity → Butterworth: a force sample | (5.1), (5.2) |
//! | `modes/ptp.rs` | joint / Cartesian point-to-point | (2.33)–(2.62) |
//! | `modes/cartesian_path.rs` | line and circle by velocity control | (2.69) |
//! | `modes/force_1dof.rs` | §5.1, 1-DOF along z (one `mrac::AxisController`) | (3.1), (3.8), (3.10), (3.38), (4.1) |
//! | `modes/force_3axis.rs` | §5.2, 3 axes (`mrac::CartesianForceController`), path, contact loss | (3.1), (3.8), (3.38), Figs. 5.5–5.9 |
//! | `modes/pid_force.rs` | the PID baseline (`mrac::PidForceController`) | Fig. 5.10 |
//! | `output/` | setpoint → `du` → LU velocity resolution → words → LTRJ/STT; §5.1 position output | (2.69)–(2.76), (4.1)–(4.2) |
//! | `readback/` | RDRP → joints → FK; status bytes, loss of track, limits | (2.5)–(2.19), (2.28), (2.30) |
//! | `supervisor/` | the one place a fault becomes its reaction | — |
//! | `publish/` | the [`StateRecord`] from the stages' values | — |
//! | `startup.rs`, `accept.rs`, `io.rs` | start-up and taring; command validation; the boards (stops, gains, servo power) | — |
//!
//! ## Conventions
//! Lengths mm, angles rad (joints) and motor degrees (motors), forces N. Forces are **the force
//! the tool exerts on the environment, in base axes**: pressing down on a table reads `F_z < 0`
//! and a 40 N press is `fR = (0, 0, −40)`. A plant feeding the JR3 A/D channels must produce that
//! sign with the default [`SensorConfig`] (`sign = [1, 1, 1]`, [`SensorFrame::BaseAligned`]).
//! The 1-DOF mode of §5.1 keeps the thesis's own axis: `X` downwards, force positive pressing.
//!
//! ## How a simulator drives it
//! Once per LM628 sample the simulator calls `bus.sample()` and feeds the encoder counts; once
//! per firmware period (`config.cycle_period_s`) it calls [`Firmware::cycle`]. Commands are
//! given between cycles and take effect at the next cycle boundary.
//!
//! ```
//! use firmware::{Command, Firmware, FirmwareConfig, Mode};
//! use hal_isreg::XtBus;
//!
//! let mut bus = XtBus::with_defaults();
//! let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
//! fw.startup(&mut bus).unwrap();                    // reset, PORT12, filters, DFH, taring
//! let q_target = [0.1, 0.0, 0.05, -0.05, 0.0];      // rad
//! fw.command(Command::JointPtp { q_rad: q_target, speed_fraction: 0.5 }).unwrap();
//! let period_ns = (fw.config().cycle_period_s * 1e9) as u64;
//! let sample_ns = 1_562_500;                        // LM628 sample, 1/640 s
//! let (mut t_ns, mut until_ns) = (0, 0);
//! for _ in 0..600 {
//!     let rec = *fw.cycle(&mut bus);                // one control cycle
//!     if rec.mode == Mode::Idle.code() { break; }
//!     until_ns += period_ns;
//!     while t_ns < until_ns {                       // the plant: an ideal motor per channel
//!         bus.sample();
//!         for ch in 0..5 {
//!             let c = bus.chip_mut(ch).unwrap();
//!             let d = c.desired_position() - c.actual_position();
//!             c.add_counts(d);
//!         }
//!         t_ns += sample_ns;
//!     }
//!     bus.advance_to_ns(bus.now_ns().max(t_ns));
//! }
//! assert_eq!(fw.mode(), Mode::Idle);
//! assert!((fw.record().q_rad[0] - 0.1).abs() < 1e-3);
//! ```
//!
//! ## §5.2 force control: press 40 N, then slide along y
//!
//! The plant must write the JR3 channels (volts = N / scale) with the sign convention above;
//! here a 2 N/mm spring table 5 mm below the tool, and ideal motors.
//!
//! ```
//! use firmware::{Command, Firmware, FirmwareConfig, Force3Axis, Mode, Path, flags};
//! use hal_isreg::XtBus;
//! use kinematics::Irb6;
//!
//! let robot = Irb6::DEFAULT;
//! let mut bus = XtBus::with_defaults();
//! let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
//! fw.startup(&mut bus).unwrap();
//! let tool_z = |bus: &XtBus| {
//!     let m: [f64; 5] = core::array::from_fn(|i| {
//!         f64::from(bus.chip(i).unwrap().actual_position()) * 360.0 / 4096.0
//!     });
//!     robot.fk(&robot.motor_deg_to_joint_rad(&m).unwrap()).unwrap().position_mm[2]
//! };
//! let (mut t, mut until, mut table_z) = (0u64, 0u64, f64::NAN);
//! let mut run = |fw: &mut Firmware, bus: &mut XtBus, cycles: usize, table_z: f64| {
//!     for _ in 0..cycles {
//!         fw.cycle(bus);
//!         until += 8_333_333;                            // 1/120 s
//!         while t < until {
//!             bus.sample();
//!             for ch in 0..5 {
//!                 let c = bus.chip_mut(ch).unwrap();
//!                 let d = c.desired_position() - c.actual_position();
//!                 c.add_counts(d);
//!             }
//!             t += 1_562_500;
//!         }
//!         let z = tool_z(bus);
//!         let fz = if z < table_z { 2.0 * (z - table_z) } else { 0.0 }; // on the table: < 0
//!         bus.adc_mut().set_input_v(2, fz / 22.0).unwrap();           // JR3 Fz, 22 N/V
//!         bus.advance_to_ns(bus.now_ns().max(t));
//!     }
//! };
//! // tool pointing down (q2 + q3 + q4 = 90°), as in §5
//! let down = [0.0, 0.1, 0.1, core::f64::consts::FRAC_PI_2 - 0.2, 0.0];
//! fw.command(Command::JointPtp { q_rad: down, speed_fraction: 1.0 }).unwrap();
//! run(&mut fw, &mut bus, 500, table_z);
//! table_z = tool_z(&bus) - 5.0;
//! let mut task = Force3Axis::thesis_5_2([0.0, 0.0, -40.0]);      // press 40 N down
//! task.path = Some(Path::Line { delta_mm: [0.0, 50.0, 0.0], speed_mm_s: 100.0 });
//! task.path_delay_s = 8.0;                                       // slide once settled
//! fw.command(Command::Force3Axis(task)).unwrap();
//! run(&mut fw, &mut bus, 120 * 10, table_z);
//! let rec = fw.record();
//! assert_eq!(rec.mode, Mode::Force3Axis.code());
//! assert!(rec.flags & flags::PATH_RUNNING != 0);
//! assert!((rec.force_filtered_n[2] + 40.0).abs() < 1.0);          // F_z → fR
//! ```

// The public vocabulary: configuration, commands, faults, paths, the record, the clock.
pub mod clock;
pub mod command;
pub mod config;
pub mod error;
pub mod fault;
pub mod path;
pub mod record;

// The program, one file per stage and concern (see `cycle` for the sequence).
mod accept;
mod boundary;
mod cycle;
mod firmware;
mod io;
mod modes;
mod output;
mod publish;
mod readback;
mod sense;
mod startup;
mod supervisor;

pub use clock::{CycleClock, PitClock};
pub use command::{Axis, Command, External, ExternalAxes, Force1Dof, Force3Axis, PidForce};
pub use config::{
    FirmwareConfig, ForceFilterSpec, MOTORS, PERIOD_SEC5_1_S, PERIOD_SEC5_2_S, PathConfig, PortMap,
    SensorConfig, SensorFrame, ServoConfig, SupervisorLimits,
};
pub use error::{CommandError, ConfigError, StartupError};
pub use fault::{FAULT_KINDS, FAULT_LOG_CAPACITY, FaultEntry, FaultKind, FaultLog, Reaction};
pub use firmware::Firmware;
pub use hal_isreg::lm628::StopKind;
pub use modes::external::{ExternalInputs, ExternalLaw};
pub use modes::force_3axis::CONTACT_LOSS_ARM_S;
pub use path::Path;
pub use record::{
    Elem, FieldInfo, FieldValue, FieldVisitor, Mode, RecordField, StateDigest, StateRecord, flags,
};
