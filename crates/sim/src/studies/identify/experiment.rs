//! The twin experiment of `sim identify`: a step sequence or a chirp into one LM628 of the
//! emulated PC (position or velocity mode), the encoder counts sampled every `sample_s`.

use hal_isreg::lm628::driver::{Lm628Driver, Load, Trajectory};
use hal_isreg::lm628::{FilterParams, TrajMode};
use hal_isreg::units::{SamplePeriod, accel_word_from_deg_s2, signed_velocity_from_deg_s};
use serde::Serialize;
use twin::drive::{init_channels, move_to, real_position};
use twin::{Twin, TwinConfig};

use super::data::IoData;
use crate::error::SimError;

/// Motor degrees per encoder count (4096 counts per motor revolution).
const DEG_PER_COUNT: f64 = 360.0 / 4096.0;

/// LM628 mode of a twin excitation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum LoopMode {
    /// Position mode: input = commanded position (motor deg), output = measured position.
    Position,
    /// Velocity mode: input = commanded velocity (motor deg/s), output = measured velocity
    /// (difference of the LM628's real position over one sample).
    Velocity,
}

/// Excitation signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Signal {
    /// Steps between 0 and `amplitude` every `period_s / 2` (first step at `period_s / 4`).
    Steps {
        /// Step height (motor deg or deg/s).
        amplitude: f64,
        /// Period of the step pattern, s.
        period_s: f64,
    },
    /// Linear chirp `amplitude · sin(2π (f0 t + (f1 − f0) t² / (2 T)))`.
    Chirp {
        /// Amplitude (motor deg or deg/s).
        amplitude: f64,
        /// Start frequency, Hz.
        f0_hz: f64,
        /// End frequency, Hz.
        f1_hz: f64,
    },
}

impl Signal {
    /// Value at `t_s` of a record of `duration_s`.
    #[must_use]
    pub fn value(&self, t_s: f64, duration_s: f64) -> f64 {
        match *self {
            Self::Steps {
                amplitude,
                period_s,
            } => {
                let ph = ((t_s - period_s / 4.0) / period_s).rem_euclid(1.0);
                if t_s >= period_s / 4.0 && ph < 0.5 {
                    amplitude
                } else {
                    0.0
                }
            }
            Self::Chirp {
                amplitude,
                f0_hz,
                f1_hz,
            } => {
                let ph = f0_hz * t_s + (f1_hz - f0_hz) * t_s * t_s / (2.0 * duration_s);
                amplitude * (core::f64::consts::TAU * ph).sin()
            }
        }
    }
}

/// A twin identification experiment on one LM628 channel (the other axes held at rest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// Motor channel 0..=4 (2 = joint 3, the §5.1 axis).
    pub channel: usize,
    /// Position or velocity mode.
    pub mode: LoopMode,
    /// The input signal.
    pub signal: Signal,
    /// Record length, s.
    pub duration_s: f64,
    /// Sample (and command update) period, s.
    pub sample_s: f64,
    /// LM628 filter of the loop.
    pub filter: FilterParams,
    /// Noise seed of the twin.
    pub seed: u64,
}

impl Excitation {
    /// Defaults: joint 3 (channel 2) in position mode, steps of 90 motor degrees every 0.25 s,
    /// 2 s at 6.25 ms (4 LM628 samples), the `P_ONLY` filter (kp = 8).
    #[must_use]
    pub const fn default_position() -> Self {
        Self {
            channel: 2,
            mode: LoopMode::Position,
            signal: Signal::Steps {
                amplitude: 90.0,
                period_s: 0.5,
            },
            duration_s: 2.0,
            sample_s: 0.00625,
            filter: twin::drive::P_ONLY,
            seed: 1,
        }
    }
}

fn cfg_err(m: String) -> SimError {
    SimError::Config {
        component: "identify",
        message: m,
    }
}

/// Runs `ex` on the twin and returns the sampled record (input sampled and held at each
/// sample, output read from the LM628 at the same instants: `y[n]` is read before `u[n]` is
/// commanded, so the loop has at least one sample of delay).
///
/// # Errors
/// Invalid parameters ([`SimError::Config`]), driver or plant errors.
pub fn excite_twin(ex: &Excitation) -> Result<IoData, SimError> {
    if ex.channel > 4 {
        return Err(cfg_err(format!("channel {} must be 0..=4", ex.channel)));
    }
    if !(ex.sample_s.is_finite() && ex.sample_s >= 1e-4 && ex.sample_s <= 1.0) {
        return Err(cfg_err(format!(
            "sample_s {} s must be in [1e-4, 1] s",
            ex.sample_s
        )));
    }
    if !(ex.duration_s.is_finite() && ex.duration_s > ex.sample_s && ex.duration_s <= 600.0) {
        return Err(cfg_err(format!(
            "duration_s {} s must be in (sample_s, 600] s",
            ex.duration_s
        )));
    }
    let amp = match ex.signal {
        Signal::Steps {
            amplitude,
            period_s,
        } => {
            if !(period_s.is_finite() && period_s > 2.0 * ex.sample_s) {
                return Err(cfg_err(format!(
                    "step period {period_s} s must exceed two samples"
                )));
            }
            amplitude
        }
        Signal::Chirp {
            amplitude,
            f0_hz,
            f1_hz,
        } => {
            let nyq = 0.5 / ex.sample_s;
            if !(f0_hz.is_finite() && f1_hz.is_finite() && f0_hz >= 0.0 && f1_hz > 0.0)
                || f0_hz.max(f1_hz) >= nyq
            {
                return Err(cfg_err(format!(
                    "chirp {f0_hz}..{f1_hz} Hz must be ≥ 0 and below the Nyquist frequency {nyq} Hz"
                )));
            }
            amplitude
        }
    };
    let limit = match ex.mode {
        LoopMode::Position => 3600.0,
        LoopMode::Velocity => 7200.0,
    };
    if !(amp.is_finite() && amp.abs() > 0.0 && amp.abs() <= limit) {
        return Err(cfg_err(format!(
            "amplitude {amp} must be non-zero and |·| ≤ {limit} (motor deg or deg/s)"
        )));
    }
    let mut cfg = TwinConfig::new()?;
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    cfg.seed = ex.seed;
    let mut twin = Twin::new(&cfg)?;
    init_channels(twin.bus_mut(), 5, ex.filter)?;
    let ch = ex.channel;
    let ts = SamplePeriod::DEFAULT;
    let drv_err = |e: &dyn std::fmt::Display| cfg_err(format!("channel {ch}: {e}"));
    let driver = Lm628Driver::new(
        twin.bus_mut()
            .channel_ports(ch)
            .ok_or_else(|| cfg_err(format!("no channel {ch}")))?,
    );
    const ACCEL_DEG_S2: f64 = 2.0e6;
    if ex.mode == LoopMode::Velocity {
        let a = accel_word_from_deg_s2(ACCEL_DEG_S2, ts).map_err(|e| drv_err(&e))?;
        let t = Trajectory {
            mode: TrajMode::Velocity { forward: true },
            stop: None,
            accel: Some(Load::absolute(a)),
            velocity: Some(Load::absolute(0)),
            position: None,
        };
        driver.ltrj(twin.bus_mut(), &t).map_err(|e| drv_err(&e))?;
        driver.stt(twin.bus_mut()).map_err(|e| drv_err(&e))?;
    }
    let n = (ex.duration_s / ex.sample_s).round() as usize;
    let period_ns = (ex.sample_s * 1e9).round() as u64;
    let t0 = twin.bus().now_ns();
    let (mut u, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut prev_counts = real_position(twin.bus_mut(), ch)?;
    let mut last_cmd = f64::NAN;
    for k in 0..n {
        let t_ns = t0 + k as u64 * period_ns;
        twin.advance_to_ns(t_ns)?;
        twin.bus_mut().advance_to_ns(t_ns);
        let counts = real_position(twin.bus_mut(), ch)?;
        let out = match ex.mode {
            LoopMode::Position => f64::from(counts) * DEG_PER_COUNT,
            LoopMode::Velocity => f64::from(counts - prev_counts) * DEG_PER_COUNT / ex.sample_s,
        };
        prev_counts = counts;
        let cmd = ex.signal.value(k as f64 * ex.sample_s, ex.duration_s);
        if cmd.to_bits() != last_cmd.to_bits() {
            match ex.mode {
                LoopMode::Position => {
                    let target = (cmd / DEG_PER_COUNT).round() as i32;
                    move_to(twin.bus_mut(), ch, target, 36_000.0, ACCEL_DEG_S2)?;
                }
                LoopMode::Velocity => {
                    let (w, fwd) = signed_velocity_from_deg_s(cmd, ts).map_err(|e| drv_err(&e))?;
                    driver
                        .ltrj(twin.bus_mut(), &Trajectory::velocity(w, fwd))
                        .map_err(|e| drv_err(&e))?;
                    driver.stt(twin.bus_mut()).map_err(|e| drv_err(&e))?;
                }
            }
            last_cmd = cmd;
        }
        // the input actually commanded (position: rounded to counts)
        let u_applied = match ex.mode {
            LoopMode::Position => (cmd / DEG_PER_COUNT).round() * DEG_PER_COUNT,
            LoopMode::Velocity => cmd,
        };
        u.push(u_applied);
        y.push(out);
    }
    let (il, ol) = match ex.mode {
        LoopMode::Position => (
            format!("commanded position ch{ch} (motor deg)"),
            format!("measured position ch{ch} (motor deg)"),
        ),
        LoopMode::Velocity => (
            format!("commanded velocity ch{ch} (motor deg/s)"),
            format!("measured velocity ch{ch} (motor deg/s)"),
        ),
    };
    Ok(IoData {
        sample_s: ex.sample_s,
        u,
        y,
        input_label: il,
        output_label: ol,
    })
}
