//! JR3 4-axis wrist sensor physics → A/D input volts (Fx, Fy 11 N/V, Fz 22 N/V, Mz 1 N·m/V,
//! ±10 V range), with the tool weight and seeded noise.

use crate::prng::Prng;

/// Sensor parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jr3Params {
    /// N per V of Fx, Fy, Fz and N·m per V of Mz.
    pub scale: [f64; 4],
    /// Output noise, V rms (default 20 mV).
    pub noise_v_rms: f64,
    /// Output range, ±V.
    pub range_v: f64,
    /// Tool mass, kg.
    pub tool_mass_kg: f64,
    /// Tool centre of mass in the sensor frame, mm.
    pub tool_com_mm: [f64; 3],
}

impl Default for Jr3Params {
    fn default() -> Self {
        Self {
            scale: [11.0, 11.0, 22.0, 1.0],
            noise_v_rms: 0.020,
            range_v: 10.0,
            tool_mass_kg: 0.0,
            tool_com_mm: [0.0; 3],
        }
    }
}

/// Standard gravity, m/s².
pub const G_M_S2: f64 = 9.80665;

/// The sensor with its noise stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jr3 {
    p: Jr3Params,
    rng: Prng,
}

impl Jr3 {
    /// A sensor with noise seeded by `seed`.
    #[must_use]
    pub fn new(p: Jr3Params, seed: u64) -> Self {
        Self {
            p,
            rng: Prng::new(seed ^ 0x4A52_3300),
        }
    }

    /// Parameters.
    #[must_use]
    pub const fn params(&self) -> &Jr3Params {
        &self.p
    }

    /// Physical reading `[Fx, Fy, Fz, Mz]` (N, N·m) in the sensor frame: the force the tool
    /// exerts on the environment (`-force_on_tool`, so pressing gives a positive normal
    /// component along the approach axis) plus the tool weight. `r_sensor` is the sensor
    /// frame's rotation in base coordinates (columns = sensor axes).
    #[must_use]
    pub fn physical(&self, force_on_tool_n: &[f64; 3], r_sensor: &[[f64; 3]; 3]) -> [f64; 4] {
        let w = self.p.tool_mass_kg * G_M_S2;
        // base-frame force the tool puts on the sensor's far side: contact reaction + weight
        let fb = [
            -force_on_tool_n[0],
            -force_on_tool_n[1],
            -force_on_tool_n[2],
        ];
        let weight_b = [0.0, 0.0, -w];
        let mut fs = [0.0; 3];
        let mut ws = [0.0; 3];
        for i in 0..3 {
            // sensor axis i = column i of r_sensor
            fs[i] = (0..3).map(|k| r_sensor[k][i] * fb[k]).sum::<f64>();
            ws[i] = (0..3).map(|k| r_sensor[k][i] * weight_b[k]).sum::<f64>();
        }
        let c = self.p.tool_com_mm;
        let mz = (c[0] * ws[1] - c[1] * ws[0]) * 1e-3;
        [fs[0] + ws[0], fs[1] + ws[1], fs[2] + ws[2], mz]
    }

    /// Output volts of the four channels for a physical reading: scale, add noise, saturate.
    pub fn volts(&mut self, physical: &[f64; 4]) -> [f64; 4] {
        let mut v = [0.0; 4];
        for i in 0..4 {
            let x = physical[i] / self.p.scale[i] + self.p.noise_v_rms * self.rng.normal();
            v[i] = if x.is_finite() {
                x.clamp(-self.p.range_v, self.p.range_v)
            } else {
                0.0
            };
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const I3: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn scaling_saturation_and_noise_level() {
        let mut s = Jr3::new(
            Jr3Params {
                noise_v_rms: 0.0,
                ..Jr3Params::default()
            },
            1,
        );
        let v = s.volts(&[11.0, -22.0, 44.0, 0.5]);
        assert_eq!(v, [1.0, -2.0, 2.0, 0.5]);
        let v = s.volts(&[0.0, 0.0, 500.0, 0.0]); // 220 N full scale
        assert_eq!(v[2], 10.0);
        let mut n = Jr3::new(Jr3Params::default(), 3);
        let k = 20_000;
        let rms =
            ((0..k).map(|_| n.volts(&[0.0; 4])[2].powi(2)).sum::<f64>() / f64::from(k)).sqrt();
        assert!((rms - 0.020).abs() < 0.001, "{rms}");
    }

    #[test]
    fn tool_weight_and_contact_reaction() {
        let p = Jr3Params {
            tool_mass_kg: 1.0,
            tool_com_mm: [100.0, 0.0, 0.0],
            noise_v_rms: 0.0,
            ..Jr3Params::default()
        };
        let s = Jr3::new(p, 1);
        // sensor x axis along base -z (tool pointing down) → the weight is +9.8 N along x
        let r = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
        let f = s.physical(&[0.0, 0.0, 0.0], &r);
        assert!((f[0] - G_M_S2).abs() < 1e-12 && f[1].abs() < 1e-12);
        // pressing down on a table: surface pushes the tool up (+z) → reading +x as well
        let f = s.physical(&[0.0, 0.0, 10.0], &I3);
        assert!((f[2] - (-10.0 - G_M_S2)).abs() < 1e-12);
    }
}
