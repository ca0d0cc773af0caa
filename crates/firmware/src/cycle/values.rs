//! The values one cycle's stages return, gathered for the record ([`CycleValues`]).

use crate::config::MOTORS;
use crate::sense::ForceSample;

/// The per-cycle values the stages return, gathered for the record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CycleValues {
    /// Firmware time at the start of the cycle, s.
    pub(crate) time_s: f64,
    /// The cycle number.
    pub(crate) cycle: u64,
    /// Time since the previous cycle's start (8253), s.
    pub(crate) period_measured_s: f64,
    /// The force sample.
    pub(crate) force: ForceSample,
    /// Record flags raised this cycle.
    pub(crate) flags: u32,
    /// Faults detected this cycle.
    pub(crate) new_fault_bits: u32,
    /// Velocity words sent.
    pub(crate) velocity_word: [u32; MOTORS],
    /// Motor rates sent, motor deg/s.
    pub(crate) motor_rate_cmd_deg_s: [f64; MOTORS],
    /// LM628 status bytes read back.
    pub(crate) lm628_status: [u32; MOTORS],
    /// DIO inputs read back (own outputs masked).
    pub(crate) dio_inputs: u32,
    /// Compute time, 8253 ticks.
    pub(crate) compute_ticks: u32,
    /// Compute time, s.
    pub(crate) compute_time_s: f64,
}
