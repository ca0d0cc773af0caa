//! Per-cycle observers of a run: the hook through which the MCAP recorder
//! ([`crate::record`]), the iceoryx2 publisher ([`crate::live`]) and real-time pacing
//! ([`Pacer`]) see every controller cycle without the run loops knowing about them.
//!
//! The run loops call [`CycleObserver::cycle`] once per controller cycle with the cycle's
//! [`StateRecord`] (for `firmware_1dof` scenarios the firmware's own record; for the chapter-4
//! scenarios, which run `mrac::AxisController` without the firmware, a record built by
//! [`chapter4_record`] with the 1-DOF axis in index 2). [`crate::run::run_observed`] brackets
//! each variant with [`CycleObserver::begin_variant`] / [`CycleObserver::end_variant`].
//!
//! ```
//! use sim::observe::CycleObserver;
//! struct Count(usize);
//! impl CycleObserver for Count {
//!     fn cycle(&mut self, _rec: &firmware::StateRecord, _contact_normal_n: f64) {
//!         self.0 += 1;
//!     }
//! }
//! let sc = sim::scenario::Scenario::load("fig4_4").unwrap();
//! let mut c = Count(0);
//! let res = sim::run::run_observed(&sc, 1, &mut |_| {}, &mut c).unwrap();
//! assert_eq!(c.0, res.variants[0].rows.len());
//! ```

use std::time::{Duration, Instant};

use firmware::{Mode, StateRecord, flags};

use crate::error::SimError;
use crate::scenario::Variant;

/// Sees every cycle of a run. Implementations must not allocate or block in
/// [`CycleObserver::cycle`] unless documented (it runs in the simulation loop).
pub trait CycleObserver {
    /// A variant starts (`index` in the scenario's variant list).
    fn begin_variant(&mut self, index: usize, variant: &Variant) {
        let _ = (index, variant);
    }
    /// One controller cycle: its state record and the plant's true contact normal force, N.
    fn cycle(&mut self, rec: &StateRecord, contact_normal_n: f64);
    /// The variant ended: `Ok(cycles)` or the error that stopped it.
    fn end_variant(&mut self, index: usize, outcome: Result<usize, &SimError>) {
        let _ = (index, outcome);
    }
    /// Between two firmware cycles (after [`Self::cycle`] saw `rec`): a command source
    /// ([`crate::remote::CommandServer`]) may change the firmware here and reports what it
    /// handled into `out`. Must not block. Firmware scenarios only.
    fn between_cycles(
        &mut self,
        fw: &mut firmware::Firmware,
        rec: &StateRecord,
        out: &mut crate::remote::CommandEvents,
    ) {
        let _ = (fw, rec, out);
    }
    /// A command was handled between cycles (recording).
    fn command(&mut self, event: &crate::remote::CommandEvent) {
        let _ = event;
    }
}

/// The run loops' cycle-boundary hook: lets `obs` change the firmware between cycles, then
/// shows every handled command to every observer (the recorder records it).
pub fn between_cycles(obs: &mut dyn CycleObserver, fw: &mut firmware::Firmware, rec: &StateRecord) {
    let mut events = crate::remote::CommandEvents::default();
    obs.between_cycles(fw, rec, &mut events);
    for ev in events.iter() {
        obs.command(ev);
    }
}

/// The no-op observer (plain [`crate::run::run`]).
impl CycleObserver for () {
    fn cycle(&mut self, _rec: &StateRecord, _contact_normal_n: f64) {}
}

/// Several observers, called in order.
pub struct Tee<'a>(pub Vec<&'a mut dyn CycleObserver>);

impl CycleObserver for Tee<'_> {
    fn begin_variant(&mut self, index: usize, variant: &Variant) {
        for o in &mut self.0 {
            o.begin_variant(index, variant);
        }
    }
    fn cycle(&mut self, rec: &StateRecord, contact_normal_n: f64) {
        for o in &mut self.0 {
            o.cycle(rec, contact_normal_n);
        }
    }
    fn end_variant(&mut self, index: usize, outcome: Result<usize, &SimError>) {
        for o in &mut self.0 {
            o.end_variant(index, outcome);
        }
    }
    fn between_cycles(
        &mut self,
        fw: &mut firmware::Firmware,
        rec: &StateRecord,
        out: &mut crate::remote::CommandEvents,
    ) {
        for o in &mut self.0 {
            o.between_cycles(fw, rec, out);
        }
    }
    fn command(&mut self, event: &crate::remote::CommandEvent) {
        for o in &mut self.0 {
            o.command(event);
        }
    }
}

/// Paces a run to wall time: simulated time runs at most `factor` × real time
/// (`sim run --realtime [FACTOR]`), restarting its clock at each variant. Sleeps in
/// [`CycleObserver::cycle`] when the simulation is ahead (that is its purpose).
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    factor: f64,
    origin: Option<(Instant, f64)>,
}

impl Pacer {
    /// A pacer at `factor` × real time (1 = real time, 10 = ten times faster).
    ///
    /// # Errors
    /// [`SimError::Config`] if `factor` is not finite and > 0.
    pub fn new(factor: f64) -> Result<Self, SimError> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(SimError::Config {
                component: "realtime",
                message: format!("real-time factor {factor} must be finite and > 0"),
            });
        }
        Ok(Self {
            factor,
            origin: None,
        })
    }
}

impl CycleObserver for Pacer {
    fn begin_variant(&mut self, _index: usize, _variant: &Variant) {
        self.origin = None;
    }
    fn cycle(&mut self, rec: &StateRecord, _contact_normal_n: f64) {
        let (t0_wall, t0_sim) = *self.origin.get_or_insert((Instant::now(), rec.time_s));
        let due_s = (rec.time_s - t0_sim) / self.factor;
        let elapsed_s = t0_wall.elapsed().as_secs_f64();
        if due_s.is_finite() && due_s > elapsed_s {
            std::thread::sleep(Duration::from_secs_f64(due_s - elapsed_s));
        }
    }
}

/// The state record of a chapter-4 cycle (no firmware): the 1-DOF axis (thesis `X`, mm
/// downwards, force positive = pressing) in index 2 of the axis arrays, as the firmware's
/// `ForceZ1Dof` mode does; `mode` = `ForceZ1Dof`, `CONTACT_Z` from the controller's contact
/// detector. Fields the chapter-4 model has no counterpart for (joint angles, JR3 raw
/// channels, LM628 words, timing) stay 0.
#[must_use]
pub fn chapter4_record(
    cycle: u64,
    t_s: f64,
    s: &mrac::AxisState,
    xm_mm: f64,
    motor_cmd_rad: f64,
) -> StateRecord {
    let z = |v: f64| [0.0, 0.0, v];
    let mut r = StateRecord {
        time_s: t_s,
        x_mm: z(xm_mm),
        x_desired_mm: z(s.x_desired_mm),
        xc_mm: z(s.xc_mm),
        x_ref_mm: z(s.x_ref_mm),
        force_filtered_n: z(s.force_n),
        force_ref_n: z(s.reference_force_n),
        e_n: z(s.e_n),
        em_n: z(s.em_n),
        f_mm: z(s.f_mm),
        kp_mm_per_n: z(s.kp_mm_per_n),
        kd_mm_s_per_n: z(s.kd_mm_s_per_n),
        cycle,
        mode: Mode::ForceZ1Dof.code(),
        flags: if s.in_contact { flags::CONTACT_Z } else { 0 },
        ..StateRecord::default()
    };
    r.force_raw_n[2] = s.force_raw_n;
    r.force_n[2] = s.force_raw_n;
    r.motor_target_deg[2] = motor_cmd_rad.to_degrees();
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pacer_rejects_bad_factors_and_paces() {
        assert!(Pacer::new(0.0).is_err());
        assert!(Pacer::new(f64::NAN).is_err());
        assert!(Pacer::new(-1.0).is_err());
        let mut p = Pacer::new(10.0).unwrap();
        let t0 = Instant::now();
        let mut r = StateRecord::default();
        for n in 0..=10 {
            r.time_s = 5.0 + f64::from(n) * 0.05; // 0.5 s simulated at 10× → ≥ 50 ms
            p.cycle(&r, 0.0);
        }
        let wall = t0.elapsed().as_secs_f64();
        assert!(wall >= 0.049, "paced 0.5 s at 10x in {wall} s");
        assert!(wall < 1.0, "{wall}");
    }
}
