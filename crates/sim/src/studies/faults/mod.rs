//! The fault campaign (`sim faults`): the runner that injects the `[[faults]]` of a scenario
//! ([`crate::scenario::faults`]: kinds, parameters, specified outcome) at cycle boundaries,
//! the campaign over every kind, and its report table.
//!
//! A fault is injected **at a firmware cycle boundary** (after the plant has advanced to the
//! cycle's time, before [`firmware::Firmware::cycle`]) into the place where it happens on the
//! real machine: the A/D inputs or the A/D card (force sensor), the twin's resolver modules
//! and encoder counters, the LM628 emulators, the bus (cycle time), the iceoryx2 command
//! service's validation path ([`crate::command::handle`] with an [`crate::command::Irb6CommandV1`],
//! the same code a remote request meets, recorded in `/irb6/v0/commands` + `foxglove.Log`),
//! the surface, and the MCAP writer. Everything else is the firmware's: detection, reaction,
//! the fault log.
//!
//! Every abrupt stop and motor off also drops the firmware's **servo-power enable** (DIO line
//! 8, `firmware::PortMap::servo_enable_line`, UNVERIFIED wiring) in the detecting cycle; the
//! twin de-energises every power stage at the next plant tick, so the table's "energised
//! after" column is 0 V and the reaction shows `servo power off +1` (cycles after the
//! detection), whatever the LM628s still output.
//!
//! # Specified reactions
//! | kind | injected as | detection (expected) | reaction |
//! |---|---|---|---|
//! | `sensor_nan` | the JR3 output is non-finite: the A/D emulator refuses it (a 12-bit code is always finite); the open input reads the positive rail | `SensorSaturated` | abrupt stop |
//! | `sensor_spike` | `volts` added to one channel for `cycles` cycles (default 8 V = 176 N on Fz) | `ForceLimit` | abrupt (protective) stop |
//! | `sensor_saturation` | one channel held at `volts` (default +10 V, the range end) | `SensorSaturated` | abrupt stop |
//! | `sensor_stuck` | all four A/D inputs frozen | `SensorStuck` after `stuck_cycles` (campaign: 12) | abrupt stop |
//! | `adc_busy_stuck` | the card's busy bit never clears | `SensorTimeout` | abrupt stop |
//! | `sensor_bias_drift` | `volts_per_s` ramp on one channel | none (no redundant force measurement): continue, warning in the MCAP log | continue; bounded by `ForceLimit` |
//! | `resolver_signal_loss` | the sine winding of one module lost (envelope gains 0, 1) | `LossOfTrack` | motor off |
//! | `resolver_excitation_loss` | both stator envelopes 0 (no excitation) | `LossOfTrack` once the motor turns | motor off |
//! | `resolver_amplitude_mismatch` | sine/cosine envelope gains `1 ± mismatch/2` | `LossOfTrack` | motor off |
//! | `encoder_lost_edges` | `edges` counts removed from one LM628 counter | `PositionError` when `edges` > the LM628 error threshold (2000) | motor off |
//! | `encoder_duplicated_edges` | `edges` counts added | none below the threshold: continue with a position offset | continue |
//! | `joint_blocked` | the joint jams (motor and load held) | `PositionError` when the following error reaches 2000 counts | motor off |
//! | `lm628_command_error` | a stray data byte with no command | `CommandError` | abrupt stop |
//! | `lm628_reset` | the chip's RST pulsed mid-run | `UnexpectedMotorOff` | motor off |
//! | `lm628_busy_stuck` | the chip's busy flag stays set (4.3 s per command) | `BusTimeout` | motor off; the hung chip keeps its last trajectory on its DAC, but the servo-power enable (not through the chip) de-energises every stage within one cycle |
//! | `cycle_overrun` | the bus slowed to `io_cycle_ns` per access for `cycles` cycles | `CycleOverrun` | smooth stop |
//! | `setpoint_nan` | command-service request `SET_FORCE_AXES (0, 0, NaN)` through [`crate::command::handle`] | rejected at once (`NonFinite`), request + reason in `/irb6/v0/commands` and the log | continue with the old reference |
//! | `setpoint_out_of_range` | `SET_FORCE_AXES (0, 0, force_n)` through [`crate::command::handle`] | rejected at once (`OutOfRange`, beyond the firmware's force limit, the service's limit too) | continue with the old reference |
//! | `surface_edge` | the table ends under the tool | contact lost (flag); the firmware re-approaches | continue (approach) |
//! | `stiffness_change` | the table's stiffness × `factor` | none needed: the adaptive law re-converges | continue |
//! | `recording_disk_full` / `recording_write_error` | the MCAP sink fails every write from the fault on | the recorder's writer stops ([`crate::outputs::record::Recorder::writer_failed`]) | the robot continues; the run reports the recording error naming the file |
//! | `subscriber_killed` | the iceoryx2 subscriber process is SIGKILLed | none needed | the publisher continues, nothing is recorded differently |
//!
//! A SIGKILLed simulator is covered by `tests/live_mcap.rs`
//! (`a_sigkilled_run_leaves_a_file_readable_up_to_its_last_finished_chunk`): every finished
//! chunk stays readable.
//!
//! | file | what |
//! |---|---|
//! | `base.rs` | [`Base`]: the fig5_8 state every fault starts from (the runs' set-up, [`STUCK_CYCLES`], [`CONTACT_LOSS_CYCLES`]) |
//! | `inject.rs` | each injection where it happens on the machine; the A/D overrides; [`setpoint_request`] |
//! | `runner.rs` | [`run_faults`]: one run with its faults, recorded, observed, read back |
//! | `outcome.rs` | [`FaultOutcome`]: what one fault did, and the verdict |
//! | `campaign.rs` | [`campaign`], [`run_campaign`], [`run_cli`] |
//! | `table.rs` | [`report_markdown`], [`report_csv`] |
//! | `sink.rs` | [`FailingFile`]: the MCAP sink of the recording faults |
//!
//! A new fault kind: its spec in [`crate::scenario::faults`] (name, parameters, expected
//! outcome), its injection in `inject.rs` (or the runner for the recorder / live side), its
//! allowed latency in `outcome.rs`.

mod base;
mod campaign;
mod inject;
mod outcome;
mod runner;
mod sink;
mod table;

pub use base::{Base, CONTACT_LOSS_CYCLES, STUCK_CYCLES};
pub use campaign::{CAMPAIGN_FAULT_S, CAMPAIGN_POST_S, campaign, run_campaign, run_cli};
pub use inject::setpoint_request;
pub use outcome::FaultOutcome;
pub use runner::{RunOptions, run_faults};
pub use sink::FailingFile;
pub use table::{report_csv, report_markdown};
