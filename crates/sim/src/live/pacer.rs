//! Real-time pacing of a run (`sim run --realtime [FACTOR]`): a [`CycleObserver`] that sleeps
//! when the simulation is ahead of the wall clock.

use std::time::{Duration, Instant};

use firmware::StateRecord;

use crate::error::SimError;
use crate::experiments::CycleObserver;
use crate::scenario::Variant;

/// Paces a run to wall time: simulated time runs at most `factor` × real time
/// (`sim run --realtime [FACTOR]`), restarting its clock at each variant. Sleeps in
/// [`CycleObserver::cycle`] when the simulation is ahead (that is its purpose).
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    factor: f64,
    origin: Option<(Instant, f64)>,
}

impl Pacer {
    /// The slowest accepted factor (a million times slower than real time).
    pub const MIN_FACTOR: f64 = 1e-6;
    /// The fastest accepted factor.
    pub const MAX_FACTOR: f64 = 1e6;

    /// A pacer at `factor` × real time (1 = real time, 10 = ten times faster).
    ///
    /// # Errors
    /// [`SimError::Config`] if `factor` is not finite and in
    /// [[`Self::MIN_FACTOR`], [`Self::MAX_FACTOR`]].
    pub fn new(factor: f64) -> Result<Self, SimError> {
        if !(factor.is_finite() && (Self::MIN_FACTOR..=Self::MAX_FACTOR).contains(&factor)) {
            return Err(SimError::Config {
                component: "realtime",
                message: format!(
                    "real-time factor {} must be finite and in [1e-06, 1e+06]",
                    crate::error::num6(factor)
                ),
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
        if due_s.is_finite()
            && due_s > elapsed_s
            && let Ok(d) = Duration::try_from_secs_f64(due_s - elapsed_s)
        {
            std::thread::sleep(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pacer_rejects_bad_factors_and_paces() {
        assert!(Pacer::new(0.0).is_err());
        assert!(Pacer::new(f64::NAN).is_err());
        assert!(Pacer::new(-1.0).is_err());
        assert!(
            Pacer::new(1e-300).is_err(),
            "a factor that overflows a Duration"
        );
        assert!(Pacer::new(1e300).is_err());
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
