//! Direct LM628 programming through the `hal-isreg` host driver, for plant-level tests,
//! identification runs and benchmarks without the firmware (no force control here).

use hal_isreg::XtBus;
use hal_isreg::lm628::FilterParams;
use hal_isreg::lm628::driver::{InitParams, Lm628Driver, Trajectory};
use hal_isreg::units::{SamplePeriod, accel_word_from_deg_s2, velocity_word_from_deg_s};

use crate::error::TwinError;

/// A proportional-only LM628 filter: `kp = 8` gives ≈ 49 1/s position-loop gain with the
/// robot file's power stage (DAC 10 V/2048 codes, u/16 → code, 30 rad/s per V, 4096 counts/rev:
/// 8·(10/2048/16)·30·(4096/2π) = 47.7 1/s).
pub const P_ONLY: FilterParams = FilterParams {
    kp: 8,
    ki: 0,
    kd: 0,
    il: 0,
    ds: 0,
};

fn e(ch: usize, err: impl std::fmt::Display) -> TwinError {
    TwinError::Config {
        component: "lm628 driver",
        message: format!("channel {ch}: {err}"),
    }
}

/// Initialises channels `0..n` with `filter` (reset, PORT12, LFIL, UDF, DFH).
///
/// # Errors
/// Driver errors.
pub fn init_channels(bus: &mut XtBus, n: usize, filter: FilterParams) -> Result<(), TwinError> {
    for ch in 0..n {
        let d = Lm628Driver::new(
            bus.channel_ports(ch)
                .ok_or_else(|| e(ch, "no such channel"))?,
        );
        d.init(
            bus,
            &InitParams {
                interrupt_mask: 0,
                filter,
                error_threshold: None,
            },
        )
        .map_err(|x| e(ch, x))?;
        d.dfh(bus).map_err(|x| e(ch, x))?;
    }
    Ok(())
}

/// Starts a position-mode move of channel `ch` to `target_counts` with the given speed
/// (motor deg/s) and acceleration (motor deg/s²).
///
/// # Errors
/// Driver or unit errors.
pub fn move_to(
    bus: &mut XtBus,
    ch: usize,
    target_counts: i32,
    speed_deg_s: f64,
    accel_deg_s2: f64,
) -> Result<(), TwinError> {
    let ts = SamplePeriod::DEFAULT;
    let d = Lm628Driver::new(
        bus.channel_ports(ch)
            .ok_or_else(|| e(ch, "no such channel"))?,
    );
    let v = velocity_word_from_deg_s(speed_deg_s, ts).map_err(|x| e(ch, x))?;
    let a = accel_word_from_deg_s2(accel_deg_s2, ts).map_err(|x| e(ch, x))?;
    d.ltrj(bus, &Trajectory::position_move(a, v, target_counts))
        .map_err(|x| e(ch, x))?;
    d.stt(bus).map_err(|x| e(ch, x))
}

/// Reads the real position of channel `ch`, counts.
///
/// # Errors
/// Driver errors.
pub fn real_position(bus: &mut XtBus, ch: usize) -> Result<i32, TwinError> {
    let d = Lm628Driver::new(
        bus.channel_ports(ch)
            .ok_or_else(|| e(ch, "no such channel"))?,
    );
    d.read_real_position(bus).map_err(|x| e(ch, x))
}
