//! One control cycle, as a pipeline of stages (docs/architecture.md "One control cycle"):
//!
//! | # | stage | file |
//! |---|---|---|
//! | 0 | latch the 8253; pending commands and changes at the cycle boundary | here, [`crate::boundary`] |
//! | 1–3 | JR3 → tare/gravity → Butterworth (5.1)/(5.2) → [`ForceSample`] | [`crate::sense`] |
//! | 4 | the mode: force sample, pose → `Setpoint` | [`crate::modes`] |
//! | 4–5 | setpoint → `du` → LU step (2.69) → motor words → LTRJ/STT | [`crate::output`] |
//! | 6 | RDRP → joints → FK; status bytes, DIO, limits | [`crate::readback`] |
//! | 7 | latch the 8253 again: compute time, overrun | here |
//! | — | every stage's fault → its reaction, at once | [`crate::supervisor`] |
//! | — | the record from the stages' values | [`crate::publish`] |

use hal_isreg::IoBus;

use crate::clock::CycleClock;
use crate::config::MOTORS;
use crate::fault::FaultKind;
use crate::firmware::Firmware;
use crate::modes::external::ExternalLaw;
use crate::modes::{ModeInputs, Motion, Setpoint};
use crate::record::{Mode, StateRecord, flags};
use crate::sense::ForceSample;
use crate::supervisor::state::Fault;

pub(crate) mod values;

use self::values::CycleValues;

impl<K: CycleClock> Firmware<K> {
    /// One control cycle, exactly docs/architecture.md's data flow:
    /// 1. latch the 8253; apply pending commands at the cycle boundary;
    /// 2. read the JR3 through the A/D driver → tare, sign, tool gravity compensation
    ///    (sensor sanity: saturation, non-finite, stuck; force limit);
    /// 3. 3rd-order Butterworth per axis;
    /// 4. the mode: per-axis MRAC + impedance → `XC`; `ΔXC/Δt` (+ position feedback,
    ///    orientation hold) → `dq = (JᵀJ)⁻¹Jᵀdu` by LU → motor rates → 16.16 velocity words
    ///    (or position targets) → LTRJ on every channel, then STT (all channels in one sample);
    /// 5. read back RDRP → motor angles → joint angles → FK for the next cycle; status bytes
    ///    (position error, command error, motor off), the resolver loss-of-track lines, joint
    ///    limits and workspace;
    /// 6. latch the 8253 again: the compute time goes into the record (overrun check).
    ///
    /// Any fault applies its reaction within this cycle (see [`crate::FaultKind`]). Before a
    /// successful [`Self::startup`] it does nothing and returns the empty record.
    pub fn cycle<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> &StateRecord {
        self.cycle_inner(bus, None)
    }

    /// [`Self::cycle`] with an external law: in [`Mode::External`] the mode calls `law` with
    /// this cycle's inputs (after sensing, before the output) and takes its return value as
    /// this cycle's `XC`, checked as a setpoint given with [`Self::set_external_setpoint`].
    /// The loop is then exactly a built-in force mode's loop with another law. In any other
    /// mode `law` is not called. Allocates nothing.
    pub fn cycle_with_law<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        law: &mut ExternalLaw<'_>,
    ) -> &StateRecord {
        self.cycle_inner(bus, Some(law))
    }

    fn cycle_inner<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        law: Option<&mut ExternalLaw<'_>>,
    ) -> &StateRecord {
        if !self.program.started {
            return &self.rec;
        }
        // 0. the 8253; what was given since the last cycle
        let (mut cv, t0) = self.begin_cycle(bus);
        self.apply_pending(bus, &mut cv);
        // an external setpoint is for this cycle only (not kept over a skipped mode step)
        let external_mm = self.pending.external_mm.take();
        // 1–3. the force sample (each stage's fault goes to the supervisor at once)
        let force_mode = self.program.mode.is_force();
        let (sample, sensed) = self.sensor.sense(
            bus,
            &self.io.adc,
            &self.cfg,
            &self.pose.rotation,
            force_mode,
        );
        cv.force = sample;
        // 4–5. the mode and its output, unless a reaction is in effect
        if self.check(bus, &mut cv, sensed) && self.supervisor.reaction.is_none() {
            self.run_mode(bus, &mut cv, sample.filtered_n, external_mm, law);
        }
        // 6. read back and supervise; 7. the compute time
        self.read_back(bus, &mut cv);
        self.end_cycle(bus, &mut cv, t0);
        // the record, from the values above
        self.publish(&cv);
        &self.rec
    }

    /// Latches the 8253 (period since the last cycle); the cycle's time.
    fn begin_cycle<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> (CycleValues, u16) {
        let t0 = self.clock.read(bus);
        let period_ticks = self
            .program
            .last_tick
            .map_or(0, |p| self.clock.elapsed_ticks(p, t0));
        self.program.last_tick = Some(t0);
        let cv = CycleValues {
            time_s: self.program.cycle as f64 * self.cfg.cycle_period_s,
            cycle: self.program.cycle,
            period_measured_s: f64::from(period_ticks) / self.clock.tick_hz(),
            force: ForceSample {
                raw_n: [0.0; 4],
                force_n: [0.0; 4],
                filtered_n: [0.0; 3],
            },
            flags: 0,
            new_fault_bits: 0,
            velocity_word: [0; MOTORS],
            motor_rate_cmd_deg_s: [0.0; MOTORS],
            lm628_status: [0; MOTORS],
            dio_inputs: 0,
            compute_ticks: 0,
            compute_time_s: 0.0,
        };
        (cv, t0)
    }

    /// Stages 4–5: the mode's step on the filtered force `force_n` (and the external setpoint
    /// `external_mm` given for this cycle), then the output of its setpoint.
    fn run_mode<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        cv: &mut CycleValues,
        force_n: [f64; 3],
        external_mm: Option<[f64; 3]>,
        law: Option<&mut ExternalLaw<'_>>,
    ) {
        let mut inputs = ModeInputs {
            t_s: self.program.motion_t_s,
            dt_s: self.cfg.cycle_period_s,
            force_n,
            measured: &self.pose,
            cfg: &self.cfg,
            external_mm,
        };
        if let (Some(law), Motion::External(m)) = (law, &self.program.motion) {
            let f = cv.force.force_n;
            inputs.external_mm = Some(law(&m.inputs(&inputs, [f[0], f[1], f[2]])));
        }
        let step = self.program.motion.step(&inputs);
        self.shown.mode(&step.trace);
        cv.flags |= step.flags;
        let result = step.result;
        let sp = match result {
            Ok(sp) => sp,
            Err(f) => return self.supervise(bus, cv, f),
        };
        let (report, r) = self.output(bus, sp);
        self.shown.output(&report);
        cv.output(&report);
        if self.check(bus, cv, r) && matches!(sp, Setpoint::PtpArrived | Setpoint::PathFinished) {
            cv.flags |= flags::MOTION_DONE;
            self.program.motion = Motion::None;
            self.program.mode = Mode::Idle;
        }
    }

    /// Latches the 8253: compute time (overrun check); the next cycle's counters.
    fn end_cycle<B: IoBus + ?Sized>(&mut self, bus: &mut B, cv: &mut CycleValues, t0: u16) {
        let dt = self.cfg.cycle_period_s;
        let t1 = self.clock.read(bus);
        let ticks = self.clock.elapsed_ticks(t0, t1);
        let compute_s = f64::from(ticks) / self.clock.tick_hz();
        cv.compute_ticks = ticks;
        cv.compute_time_s = compute_s;
        let budget = self.cfg.limits.overrun_budget_s.unwrap_or(dt);
        if compute_s > budget {
            self.supervise(bus, cv, Fault::new(FaultKind::CycleOverrun, compute_s));
        }
        self.program.motion_t_s += dt;
        self.program.cycle = self.program.cycle.wrapping_add(1);
    }
}
