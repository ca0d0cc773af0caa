//! The resources a run will need, estimated before it starts ([`RunBudget::of`]): the traces
//! every variant keeps in memory (one [`Row`] per controller cycle, plus a [`Row3`] for the
//! three-axis runs) and the text of the largest CSV, and the plant steps (its time). A run
//! whose estimate is above [`MAX_RUN_BYTES`] is refused up front with the estimate
//! ([`RunBudget::check`]), never started to abort on an allocation.

use super::trace::{Row, Row3};
use crate::error::{SimError, num6};
use crate::scenario::{Kind, Scenario};

/// The most memory a run may plan to hold, bytes (2 GiB).
pub const MAX_RUN_BYTES: u64 = 2 << 30;

/// Bytes of CSV text per trace row (an upper estimate: 16 columns of ≤ 16 characters).
const CSV_BYTES_PER_ROW: u64 = 256;

/// What a run will need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunBudget {
    /// Controller cycles per variant.
    pub cycles_per_variant: u64,
    /// Variants.
    pub variants: u64,
    /// Plant integration steps of the whole run (its time, beside the cycles).
    pub plant_steps: f64,
    /// Estimated peak memory of the traces and the largest CSV text, bytes.
    pub bytes: u64,
}

impl RunBudget {
    /// The estimate for `sc`.
    #[must_use]
    pub fn of(sc: &Scenario) -> Self {
        let cycles = (sc.duration_s / sc.controller_dt_s).ceil().max(0.0) as u64 + 1;
        let variants = sc.variants.len() as u64;
        let row = std::mem::size_of::<Row>() as u64
            + if sc.kind == Kind::Firmware3axis {
                std::mem::size_of::<Row3>() as u64
            } else {
                0
            };
        let bytes = cycles
            .saturating_mul(variants)
            .saturating_mul(row)
            .saturating_add(cycles.saturating_mul(CSV_BYTES_PER_ROW));
        Self {
            cycles_per_variant: cycles,
            variants,
            plant_steps: sc.duration_s / sc.plant_dt_s * variants as f64,
            bytes,
        }
    }

    /// `Ok` if the estimate is within [`MAX_RUN_BYTES`].
    ///
    /// # Errors
    /// [`SimError::Config`] (component `run budget`) naming the estimate, the limit and what
    /// makes the run large.
    pub fn check(&self) -> Result<(), SimError> {
        if self.bytes <= MAX_RUN_BYTES {
            return Ok(());
        }
        let gib = |b: u64| b as f64 / f64::from(1_u32 << 30);
        Err(SimError::Config {
            component: "run budget",
            message: format!(
                "the run would hold about {} GiB of traces ({} cycles × {} variants), above the limit of {} GiB; shorten duration_s or raise controller.dt_s",
                num6(gib(self.bytes)),
                self.cycles_per_variant,
                self.variants,
                num6(gib(MAX_RUN_BYTES))
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_600_s_run_at_10_us_is_refused_with_its_estimate() {
        let mut sc = Scenario::load("fig4_4").unwrap();
        assert!(RunBudget::of(&sc).check().is_ok());
        sc.duration_s = 600.0;
        sc.controller_dt_s = 1e-5;
        sc.plant_dt_s = 1e-5;
        let b = RunBudget::of(&sc);
        assert!(b.bytes > 7_000_000_000, "{b:?}");
        let e = b.check().unwrap_err().to_string();
        assert!(e.contains("GiB") && e.contains("60000001 cycles"), "{e}");
    }
}
