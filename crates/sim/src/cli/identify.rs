//! `sim identify`: the command-line front of [`crate::studies::identify`] (arguments and
//! driver).

use std::path::PathBuf;

use crate::error::SimError;
use crate::studies::identify::{self, ArxOrders, Excitation, LoopMode, Signal};

/// Arguments of `sim identify`.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct IdentifyArgs {
    /// Read the record from this CSV (`time_s,input,output`) instead of running the twin.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// LM628 mode of the twin experiment: `position` or `velocity`.
    #[arg(long, default_value = "position")]
    pub mode: String,
    /// Excitation: `step` (a step sequence) or `chirp`.
    #[arg(long, default_value = "step")]
    pub signal: String,
    /// Motor channel 0..=4 (2 = joint 3).
    #[arg(long, default_value_t = 2)]
    pub channel: usize,
    /// Amplitude, motor deg (position) or motor deg/s (velocity).
    #[arg(long)]
    pub amplitude: Option<f64>,
    /// Step pattern period, s.
    #[arg(long, default_value_t = 0.5)]
    pub period_s: f64,
    /// Chirp start frequency, Hz.
    #[arg(long, default_value_t = 0.2)]
    pub f0_hz: f64,
    /// Chirp end frequency, Hz.
    #[arg(long, default_value_t = 10.0)]
    pub f1_hz: f64,
    /// Record length, s.
    #[arg(long, default_value_t = 2.0)]
    pub duration_s: f64,
    /// Sample period, s (default 4 LM628 samples = 6.25 ms).
    #[arg(long, default_value_t = 0.00625)]
    pub sample_s: f64,
    /// LM628 proportional gain kp of the loop.
    #[arg(long, default_value_t = 8)]
    pub kp: u16,
    /// LM628 derivative gain kd of the loop.
    #[arg(long, default_value_t = 0)]
    pub kd: u16,
    /// ARX output order.
    #[arg(long, default_value_t = 2)]
    pub na: usize,
    /// ARX input order.
    #[arg(long, default_value_t = 2)]
    pub nb: usize,
    /// ARX input delay, samples.
    #[arg(long, default_value_t = 1)]
    pub nk: usize,
    /// Fraction of the record (at its end) held out for validation.
    #[arg(long, default_value_t = 0.35)]
    pub validation_fraction: f64,
    /// Output folder.
    #[arg(long, default_value = "out/identify")]
    pub out: PathBuf,
    /// Twin noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

fn usage(m: String) -> (SimError, u8) {
    (
        SimError::Config {
            component: "identify",
            message: m,
        },
        2,
    )
}

/// Runs `sim identify`: exit code 2 for bad arguments or a bad CSV, 1 for run failures.
///
/// # Errors
/// The error and the exit code.
pub(super) fn run(a: &IdentifyArgs) -> Result<(), (SimError, u8)> {
    let data = if let Some(p) = &a.csv {
        identify::read_csv(p).map_err(|e| usage(e.to_string()))?
    } else {
        let mode = match a.mode.as_str() {
            "position" => LoopMode::Position,
            "velocity" => LoopMode::Velocity,
            m => {
                return Err(usage(format!(
                    "--mode `{m}`: expected position or velocity"
                )));
            }
        };
        let amplitude = a.amplitude.unwrap_or(match mode {
            LoopMode::Position => 90.0,
            LoopMode::Velocity => 1800.0,
        });
        let signal = match a.signal.as_str() {
            "step" => Signal::Steps {
                amplitude,
                period_s: a.period_s,
            },
            "chirp" => Signal::Chirp {
                amplitude,
                f0_hz: a.f0_hz,
                f1_hz: a.f1_hz,
            },
            s => return Err(usage(format!("--signal `{s}`: expected step or chirp"))),
        };
        let mut filter = twin::drive::P_ONLY;
        filter.kp = a.kp;
        filter.kd = a.kd;
        let ex = Excitation {
            channel: a.channel,
            mode,
            signal,
            duration_s: a.duration_s,
            sample_s: a.sample_s,
            filter,
            seed: a.seed,
        };
        identify::excite_twin(&ex).map_err(|e| match e {
            e @ SimError::Config { .. } => (e, 2),
            e => (e, 1),
        })?
    };
    let orders = ArxOrders {
        na: a.na,
        nb: a.nb,
        nk: a.nk,
    };
    let id = identify::identify(&data, orders, a.validation_fraction).map_err(|e| {
        (
            SimError::Config {
                component: "identify",
                message: e.to_string(),
            },
            1,
        )
    })?;
    print!("{}", id.summary(&data));
    let files = identify::write_outputs(&data, &id, &a.out).map_err(|e| (e, 1))?;
    for f in files {
        println!("  wrote {}", f.display());
    }
    Ok(())
}
