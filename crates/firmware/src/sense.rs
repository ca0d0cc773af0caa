//! Cycle stages 1–3, the force sensor: JR3 through the A/D driver → tare, per-axis sign, tool
//! gravity compensation, rotation into base axes → sanity checks → the 3rd-order Butterworth
//! low-pass of §5 per axis ((5.1) at 4.9 ms, (5.2) at 1/120 s: `mrac::Butterworth`).
//!
//! [`Sensor::sense`] returns the cycle's [`ForceSample`] as a value, with the fault of a failed
//! check (A/D timeout, saturation, non-finite, force limit, stuck readings); it never reacts
//! itself. The taring at start-up ([`tare`]) averages `tare_samples` readings into the bias.

use hal_isreg::IoBus;
use hal_isreg::adc::{AdcDriver, AdcError, read_jr3};
use mrac::Iir;

use crate::config::{FirmwareConfig, SensorConfig, SensorFrame};
use crate::error::StartupError;
use crate::fault::FaultKind;
use crate::readback::state::{IDENTITY, Rot};
use crate::supervisor::state::Fault;

/// The force sample of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ForceSample {
    /// JR3 reading after scaling, before taring: Fx, Fy, Fz (N), Mz (N·m); 0 when the A/D read
    /// failed.
    pub(crate) raw_n: [f64; 4],
    /// Tared, sign-corrected, gravity-compensated force in base axes (N) and Mz (N·m); 0 when
    /// not computed (read failed or saturated), possibly non-finite when that check failed.
    pub(crate) force_n: [f64; 4],
    /// The Butterworth-filtered force `F` in base axes, N: this cycle's when every check
    /// passed, else the last one (the filters did not step).
    pub(crate) filtered_n: [f64; 3],
}

/// The force sensor's state: bias, filters, stuck detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sensor {
    /// The designed low-pass (the filters restart from it at start-up).
    filter_design: Iir,
    /// One low-pass per axis x, y, z.
    filters: [Iir; 3],
    /// The bias found by the taring: Fx, Fy, Fz (N), Mz (N·m).
    pub(crate) sensor_bias_n: [f64; 4],
    /// The flange orientation at the taring.
    pub(crate) tare_rotation: Rot,
    /// The previous cycle's raw reading (stuck detection).
    last_raw_n: [f64; 4],
    /// Consecutive cycles with bit-identical readings during force control.
    pub(crate) stuck_cycles: u32,
    /// The filters' last output, N.
    filtered_n: [f64; 3],
}

impl Sensor {
    /// Untared, with the low-pass `filter` on every axis.
    pub(crate) fn new(filter: Iir) -> Self {
        Self {
            filter_design: filter,
            filters: [filter; 3],
            sensor_bias_n: [0.0; 4],
            tare_rotation: IDENTITY,
            last_raw_n: [f64::NAN; 4],
            stuck_cycles: 0,
            filtered_n: [0.0; 3],
        }
    }

    /// Tared with `bias_n` at flange orientation `rotation`; filters and stuck detection restart.
    pub(crate) fn tared(&mut self, bias_n: [f64; 4], rotation: Rot) {
        self.sensor_bias_n = bias_n;
        self.tare_rotation = rotation;
        self.filters = [self.filter_design; 3];
        self.stuck_cycles = 0;
        self.last_raw_n = [f64::NAN; 4];
        self.filtered_n = [0.0; 3];
    }

    /// Stages 1–3: JR3 → tare/sign/gravity → sanity → Butterworth. `rotation` is the measured
    /// flange orientation; the stuck check runs only in a force mode (`force_mode`).
    pub(crate) fn sense<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        adc: &AdcDriver,
        cfg: &FirmwareConfig,
        rotation: &Rot,
        force_mode: bool,
    ) -> (ForceSample, Result<(), Fault>) {
        let mut sample = ForceSample {
            raw_n: [0.0; 4],
            force_n: [0.0; 4],
            filtered_n: self.filtered_n,
        };
        let r = match read_jr3(bus, adc, &cfg.sensor.scaling) {
            Ok(r) => r,
            Err(e) => {
                let ch = match e {
                    AdcError::InvalidChannel(c) => f64::from(c),
                    AdcError::BusyTimeout { .. } => -1.0,
                };
                return (sample, Err(Fault::new(FaultKind::SensorTimeout, ch)));
            }
        };
        let raw = [r.fx_n, r.fy_n, r.fz_n, r.mz_nm];
        sample.raw_n = raw;
        if let Some(a) = r.saturated.iter().position(|&s| s) {
            return (
                sample,
                Err(Fault::new(FaultKind::SensorSaturated, a as f64)),
            );
        }
        let f = self.process_force(&cfg.sensor, rotation, raw);
        sample.force_n = f;
        if let Err(fault) = self.check(cfg, raw, f, force_mode) {
            return (sample, Err(fault));
        }
        for k in 0..3 {
            self.filtered_n[k] = self.filters[k].step(f[k]);
        }
        sample.filtered_n = self.filtered_n;
        (sample, Ok(()))
    }

    /// The sanity checks of a processed force `f` (from the reading `raw`): finite, within the
    /// force limit, not stuck.
    fn check(
        &mut self,
        cfg: &FirmwareConfig,
        raw: [f64; 4],
        f: [f64; 4],
        force_mode: bool,
    ) -> Result<(), Fault> {
        if let Some(a) = f.iter().position(|v| !v.is_finite()) {
            return Err(Fault::new(FaultKind::SensorNonFinite, a as f64));
        }
        if let Some(v) = f[..3].iter().find(|v| v.abs() > cfg.limits.force_limit_n) {
            return Err(Fault::new(FaultKind::ForceLimit, *v));
        }
        let same = raw
            .iter()
            .zip(self.last_raw_n.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits());
        self.last_raw_n = raw;
        self.stuck_cycles = if same && force_mode {
            self.stuck_cycles.saturating_add(1)
        } else {
            0
        };
        let n = cfg.limits.stuck_cycles;
        if n > 0 && self.stuck_cycles >= n {
            return Err(Fault::new(
                FaultKind::SensorStuck,
                f64::from(self.stuck_cycles),
            ));
        }
        Ok(())
    }

    /// Tare, per-axis sign, tool gravity compensation and the rotation into base axes (flange
    /// orientation `rotation`). Non-finite input stays non-finite (the sanity check sees it).
    pub(crate) fn process_force(
        &self,
        s: &SensorConfig,
        rotation: &Rot,
        raw: [f64; 4],
    ) -> [f64; 4] {
        let mut f = [0.0; 4];
        for k in 0..3 {
            f[k] = s.sign[k] * (raw[k] - self.sensor_bias_n[k]);
        }
        f[3] = raw[3] - self.sensor_bias_n[3];
        if s.frame == SensorFrame::Flange {
            let g_now = gravity_reading(s, rotation);
            let g_tare = gravity_reading(s, &self.tare_rotation);
            for k in 0..4 {
                f[k] -= g_now[k] - g_tare[k];
            }
            let r = rotation;
            let b = [
                r[0][0] * f[0] + r[0][1] * f[1] + r[0][2] * f[2],
                r[1][0] * f[0] + r[1][1] * f[1] + r[1][2] * f[2],
                r[2][0] * f[0] + r[2][1] * f[1] + r[2][2] * f[2],
            ];
            f[..3].copy_from_slice(&b);
        }
        f
    }
}

/// What the tool weight alone reads on the sensor at flange orientation `r` (sensor axes,
/// "force on the environment" convention: the weight pushes along base −z):
/// `f = Rᵀ (0, 0, −m g)`, `Mz = (c × f)_z / 1000` (N·m, CoG `c` in mm).
pub(crate) fn gravity_reading(s: &SensorConfig, r: &Rot) -> [f64; 4] {
    let w = -s.tool_mass_kg * s.gravity_m_s2;
    let fs = [r[2][0] * w, r[2][1] * w, r[2][2] * w];
    let c = s.tool_cog_mm;
    [fs[0], fs[1], fs[2], (c[0] * fs[1] - c[1] * fs[0]) * 1e-3]
}

/// The taring: the mean of `tare_samples` JR3 readings (none saturated) is the bias.
pub(crate) fn tare<B: IoBus + ?Sized>(
    bus: &mut B,
    adc: &AdcDriver,
    s: &SensorConfig,
) -> Result<[f64; 4], StartupError> {
    let n = s.tare_samples;
    let mut sum = [0.0; 4];
    for _ in 0..n {
        let r = read_jr3(bus, adc, &s.scaling).map_err(StartupError::Adc)?;
        if let Some(a) = r.saturated.iter().position(|&s| s) {
            return Err(StartupError::TareSaturated { axis: a as u8 });
        }
        for (s, v) in sum.iter_mut().zip([r.fx_n, r.fy_n, r.fz_n, r.mz_nm]) {
            *s += v;
        }
    }
    let mut bias = [0.0; 4];
    for (b, s) in bias.iter_mut().zip(sum) {
        *b = s / f64::from(n);
    }
    Ok(bias)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::record::{Mode, flags};
    use crate::{Firmware, FirmwareConfig, Reaction};
    use hal_isreg::XtBus;

    fn started(cfg: FirmwareConfig) -> (Firmware, XtBus) {
        let mut bus = XtBus::with_defaults();
        let mut fw = Firmware::new(cfg).unwrap();
        fw.startup(&mut bus).unwrap();
        bus.sample();
        (fw, bus)
    }

    #[test]
    fn a_non_finite_force_is_caught_before_anything_is_commanded() {
        // unreachable through a healthy A/D card (codes are finite): forced through the bias
        let (mut fw, mut bus) = started(FirmwareConfig::thesis_5_2());
        fw.cycle(&mut bus);
        bus.sample();
        fw.sensor.sensor_bias_n[1] = f64::NAN;
        let rec = *fw.cycle(&mut bus);
        assert!(rec.new_fault_bits & FaultKind::SensorNonFinite.bit() != 0);
        assert_eq!(rec.mode, Mode::Fault.code());
        assert!(rec.flags & flags::STOP_ISSUED != 0);
        let e = fw.fault_log().last().unwrap();
        assert_eq!(
            (e.kind, e.value, e.reaction),
            (FaultKind::SensorNonFinite, 1.0, Reaction::AbruptStop)
        );
        assert!(
            rec.force_filtered_n.iter().all(|f| f.is_finite()),
            "NaN never enters the filter"
        );
        assert!(rec.velocity_word.iter().all(|&w| w == 0));
    }

    #[test]
    fn taring_removes_the_bias_and_signs_apply() {
        let mut cfg = FirmwareConfig::thesis_5_2();
        cfg.sensor.sign = [1.0, -1.0, 1.0];
        let mut bus = XtBus::with_defaults();
        bus.adc_mut().set_input_v(0, 0.5).unwrap(); // 5.5 N offset on Fx
        bus.adc_mut().set_input_v(1, -0.25).unwrap();
        let mut fw = Firmware::new(cfg).unwrap();
        fw.startup(&mut bus).unwrap();
        let lsb = hal_isreg::adc::ADC_LSB_V;
        assert!((fw.sensor_bias()[0] - 11.0 * (0.5 / lsb).round() * lsb).abs() < 1e-9);
        let b = fw.sensor.sensor_bias_n;
        let f = fw.sensor.process_force(
            &fw.config().sensor,
            &fw.pose.rotation,
            [b[0], b[1] + 11.0, b[2], b[3]],
        );
        assert_eq!(f, [0.0, -11.0, 0.0, 0.0]);
    }

    /// Rotation about the base y axis by `a` (row-major).
    pub(crate) fn rot_y(a: f64) -> Rot {
        let (s, c) = (libm::sin(a), libm::cos(a));
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }

    #[test]
    fn tool_gravity_is_compensated_when_the_wrist_turns() {
        let mut cfg = FirmwareConfig::thesis_5_2();
        cfg.sensor.frame = SensorFrame::Flange;
        cfg.sensor.tool_mass_kg = 2.0;
        cfg.sensor.tool_cog_mm = [0.0, 50.0, 80.0];
        cfg.sensor.gravity_m_s2 = 10.0;
        let mut sensor = Sensor::new(cfg.force_filter().unwrap());
        // tared with the sensor axes = base axes: the weight (0, 0, −20 N) is in the bias
        sensor.tared([0.0, 0.0, -20.0, 0.0], IDENTITY);
        // the wrist turns 90° about y: sensor x = base −z … the weight now reads on sensor x
        let r = rot_y(core::f64::consts::FRAC_PI_2);
        // independent reading of the weight in sensor axes: Rᵀ (0, 0, −20) = (20, 0, ~0)
        let raw = [20.0, 0.0, 0.0, (0.0 * 0.0 - 50.0 * 20.0) * 1e-3];
        let f = sensor.process_force(&cfg.sensor, &r, raw);
        assert!(f.iter().all(|v| v.abs() < 1e-9), "compensated: {f:?}");
        // without compensation the same reading would be a 20 N phantom force
        cfg.sensor.tool_mass_kg = 0.0;
        let g = sensor.process_force(&cfg.sensor, &r, raw);
        // raw − bias = (20, 0, 20) in sensor axes → (20, 0, −20) N in base axes: 28 N phantom
        assert!(
            (g[0] - 20.0).abs() < 1e-9 && (g[2] + 20.0).abs() < 1e-9,
            "phantom force {g:?}"
        );
        // a real contact force on top is kept and rotated into base axes
        cfg.sensor.tool_mass_kg = 2.0;
        let f = sensor.process_force(&cfg.sensor, &r, [raw[0], raw[1], raw[2] + 5.0, raw[3]]);
        // sensor z = base +x after the turn
        assert!(
            (f[0] - 5.0).abs() < 1e-9 && f[1].abs() < 1e-9 && f[2].abs() < 1e-9,
            "{f:?}"
        );
    }
}
