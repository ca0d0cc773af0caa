//! The injections themselves, at a cycle boundary (after the plant has advanced to the
//! cycle's time, before the firmware's cycle), each where it happens on the real machine: the
//! A/D card and its inputs, the resolver modules and encoder counters, the LM628 emulators,
//! the bus, the surface, and the command service's validation path. (The recording and
//! subscriber faults are the runner's: they act on the recorder and the live side.)

use firmware::{Firmware, StateRecord};

use crate::command::{CommandEvent, CommandLimits, Describe, Irb6CommandV1, handle, kind};
use crate::experiments::rig::Rig;
use crate::scenario::faults::{FaultSpec, Injection};

/// Per-injection state kept by the runner.
#[derive(Debug, Clone, Copy)]
pub(super) struct Active {
    pub(super) spec: FaultSpec,
    pub(super) cycle: usize,
    /// frozen A/D inputs (stuck sensor)
    pub(super) frozen_v: [f64; 4],
}

/// The A/D inputs now (what a stuck sensor freezes).
pub(super) fn adc_inputs(rig: &Rig) -> [f64; 4] {
    let mut frozen_v = [0.0; 4];
    for (ch, v) in frozen_v.iter_mut().enumerate() {
        *v = rig.twin.bus().adc().input_v(ch);
    }
    frozen_v
}

/// Injects a fault of the machine at run cycle `k`: the A/D card, a resolver module, an
/// encoder counter, a joint, an LM628, the bus (restored at `restore_io`), the surface.
/// The sensor kinds act every cycle ([`apply_overrides`]); the command, recording and
/// subscriber kinds are not the machine's (a no-op here).
pub(super) fn machine(
    rig: &mut Rig,
    injection: &Injection,
    k: usize,
    restore_io: &mut Option<usize>,
) {
    match *injection {
        Injection::AdcBusyStuck => rig.twin.bus_mut().adc_mut().set_stuck_busy(true),
        Injection::ResolverSignalLoss { motor } => {
            rig.twin.set_resolver_signal_gain(motor - 1, Some((0.0, 1.0)));
        }
        Injection::ResolverExcitationLoss { motor } => {
            rig.twin.set_resolver_signal_gain(motor - 1, Some((0.0, 0.0)));
        }
        Injection::ResolverAmplitudeMismatch { motor, mismatch } => {
            let g = Some((1.0 + 0.5 * mismatch, 1.0 - 0.5 * mismatch));
            rig.twin.set_resolver_signal_gain(motor - 1, g);
        }
        Injection::EncoderLostEdges { motor, edges } => {
            let ch = usize::from(rig.fw.config().channel_of_motor[motor - 1]);
            if let Some(c) = rig.twin.bus_mut().chip_mut(ch) {
                c.add_counts(-edges);
            }
        }
        Injection::EncoderDuplicatedEdges { motor, edges } => {
            let ch = usize::from(rig.fw.config().channel_of_motor[motor - 1]);
            if let Some(c) = rig.twin.bus_mut().chip_mut(ch) {
                c.add_counts(edges);
            }
        }
        Injection::JointBlocked { motor } => {
            rig.twin.axes_mut()[motor - 1].set_blocked(true);
        }
        Injection::Lm628CommandError { motor } => {
            let ch = usize::from(rig.fw.config().channel_of_motor[motor - 1]);
            if let Some(p) = rig.twin.bus().channel_ports(ch) {
                hal_isreg::IoBus::write_u8(rig.twin.bus_mut(), p.data, 0x00);
            }
        }
        Injection::Lm628Reset { motor } => {
            let ch = usize::from(rig.fw.config().channel_of_motor[motor - 1]);
            let now = rig.twin.bus().now_ns();
            if let Some(c) = rig.twin.bus_mut().chip_mut(ch) {
                c.hardware_reset(now);
            }
        }
        Injection::Lm628BusyStuck { motor } => {
            let ch = usize::from(rig.fw.config().channel_of_motor[motor - 1]);
            if let Some(c) = rig.twin.bus_mut().chip_mut(ch) {
                c.set_busy_ns(u32::MAX);
            }
        }
        Injection::CycleOverrun {
            io_cycle_ns,
            cycles,
        } => {
            rig.twin.bus_mut().set_io_cycle_ns(io_cycle_ns);
            *restore_io = Some(k + cycles as usize);
        }
        Injection::SurfaceEdge => *rig.twin.surface_mut() = None,
        Injection::StiffnessChange { factor } => {
            if let Some(s) = rig.twin.surface_mut().as_mut() {
                s.stiffness_n_per_mm *= factor;
            }
        }
        Injection::SensorNan { .. }
        | Injection::SensorSpike { .. }
        | Injection::SensorSaturation { .. }
        | Injection::SensorStuck
        | Injection::SensorBiasDrift { .. }
        // the runner's: command service, recorder, live side
        | Injection::SetpointNan
        | Injection::SetpointOutOfRange { .. }
        | Injection::RecordingDiskFull
        | Injection::RecordingWriteError
        | Injection::SubscriberKilled => {}
    }
}

/// A setpoint fault at run cycle `k`: exactly what a remote process's request meets, the
/// command service's [`handle`] (validate against the limits, then apply) at the cycle
/// boundary; `last_rec` is the last record before it. The outcome goes into `msg` (the log
/// line) and, if rejected, into the returned rejection; the event is recorded like the
/// server records it.
pub(super) fn setpoint(
    fw: &mut Firmware,
    last_rec: &StateRecord,
    k: usize,
    injection: &Injection,
    msg: &mut String,
) -> (CommandEvent, Option<String>) {
    let fz = match *injection {
        Injection::SetpointOutOfRange { force_n } => force_n,
        _ => f64::NAN,
    };
    let request = setpoint_request(k as u64, fz);
    let limits = CommandLimits::from_firmware(fw.config());
    let outcome = handle(fw, last_rec, &limits, &request);
    let mut rejection = None;
    match &outcome {
        Ok(c) => msg.push_str(&format!(
            ": ACCEPTED by the command service: {}",
            Describe(c)
        )),
        Err(e) => {
            rejection = Some(e.to_string());
            msg.push_str(&format!(": rejected by the command service: {e}"));
        }
    }
    let event = CommandEvent {
        request,
        received_run_seq: (k as u64).saturating_sub(1),
        time_s: last_rec.time_s,
        outcome,
    };
    (event, rejection)
}

/// The persistent A/D overrides of the active sensor faults at run cycle `k` (the JR3
/// refreshes the inputs at 2 kHz, so they are set again every cycle).
pub(super) fn apply_overrides(rig: &mut Rig, active: &[Active], k: usize, dt: f64) {
    for a in active {
        let adc = rig.twin.bus_mut().adc_mut();
        let age = k - a.cycle;
        match a.spec.injection {
            Injection::SensorNan { channel } => {
                // the emulated card refuses a non-finite input (as no code can carry it);
                // a real card with an open input reads the rail
                let _ = adc
                    .set_input_v(channel, f64::NAN)
                    .or_else(|_| adc.set_input_v(channel, 10.0));
            }
            Injection::SensorSpike {
                channel,
                volts,
                cycles,
            } if age < cycles as usize => {
                let v = adc.input_v(channel) + volts;
                let _ = adc.set_input_v(channel, v);
            }
            Injection::SensorSaturation { channel, volts } => {
                let _ = adc.set_input_v(channel, volts);
            }
            Injection::SensorStuck => {
                for (ch, &v) in a.frozen_v.iter().enumerate() {
                    let _ = adc.set_input_v(ch, v);
                }
            }
            Injection::SensorBiasDrift {
                channel,
                volts_per_s,
            } => {
                let v = adc.input_v(channel) + volts_per_s * age as f64 * dt;
                let _ = adc.set_input_v(channel, v);
            }
            _ => {}
        }
    }
}

/// The command-service request of an injected setpoint: `SET_FORCE_AXES` with the reference
/// `(0, 0, fz_n)`, sequence number `seq` (the run cycle of the injection).
#[must_use]
pub fn setpoint_request(seq: u64, fz_n: f64) -> Irb6CommandV1 {
    let mut values = [0.0; 10];
    values[2] = fz_n;
    Irb6CommandV1 {
        seq,
        kind: kind::SET_FORCE_AXES,
        arg: 0,
        values,
    }
}
