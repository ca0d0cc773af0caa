//! Which recorded read the recorded state contradicts. When a cycle's `StateRecord` differs
//! from the recorded one while every write matched, the difference entered through a read of
//! that cycle. For the JR3 channels the recorded state says what was read: `force_raw_n` is
//! `code × LSB × scale` of each channel's A/D code, so the code and its two result bytes follow
//! from it exactly. The first result byte of the cycle that differs from them is the altered
//! (or misrecorded) read: its access index, port, and the byte the state implies.

use firmware::FirmwareConfig;
use hal_isreg::adc::ADC_LSB_V;
use hal_isreg::trace::{BusAccess, Dir};

/// The A/D code the untared JR3 value `raw` (N or N·m) of a channel with `scale` per volt
/// came from (`None` if it is not a finite multiple of the LSB).
fn code_of(raw: f64, scale: f64) -> Option<i16> {
    let code = (raw / scale / ADC_LSB_V).round();
    (code.is_finite() && code.abs() <= 2048.0).then_some(code as i16)
}

/// A recorded read the recorded state contradicts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Contradicted {
    /// Index of the access in its segment.
    pub index: usize,
    /// Its port.
    pub port: u16,
    /// The byte recorded.
    pub recorded: u8,
    /// The byte the recorded state implies.
    pub implied: u8,
    /// The A/D channel.
    pub channel: u8,
    /// The A/D code the recorded state implies.
    pub code: i16,
}

/// The first A/D result byte read in `accesses` (one cycle) that differs from what the
/// recorded `force_raw_n` implies; `None` if every JR3 result byte is consistent with it.
pub(super) fn contradicted_read(
    accesses: &[BusAccess],
    cfg: &FirmwareConfig,
    recorded_raw: [f64; 4],
) -> Option<Contradicted> {
    let s = &cfg.sensor.scaling;
    let scales = [s.fx_n_per_v, s.fy_n_per_v, s.fz_n_per_v, s.mz_nm_per_v];
    let base = cfg.ports.adc_base;
    let mut channel = None;
    for (index, a) in accesses.iter().enumerate() {
        if a.port == base && a.dir == Dir::Write {
            channel = Some(a.value & 0x07);
            continue;
        }
        let byte = match a.port.wrapping_sub(base) {
            1 => 0,
            2 => 1,
            _ => continue,
        };
        // a channel that is not the JR3's, or a recorded value that is no A/D code: unchecked
        let Some(k) = channel.and_then(|c| s.channels.iter().position(|&x| x == c)) else {
            continue;
        };
        let Some(code) = code_of(recorded_raw[k], scales[k]) else {
            continue;
        };
        let implied = code.to_le_bytes()[byte];
        if a.dir == Dir::Read && a.value != implied {
            return Some(Contradicted {
                index,
                port: a.port,
                recorded: a.value,
                implied,
                channel: s.channels[k],
                code,
            });
        }
    }
    None
}
