//! The ideal plant for the firmware on the emulated XT bus (the full plant is `crates/sim`'s
//! twin): after every LM628 sample each motor that is on moves to its chip's desired (profile)
//! position exactly — the difference is fed back as encoder counts through `add_counts` — and
//! an optional linear spring surface `F = kE (z − zE)` (3.2) below the tool is written to the
//! JR3 Fz A/D channel as the force the tool exerts on the environment (base z, negative when
//! pressing), at the firmware's sign convention and the default 22 N/V scale.
//!
//! ```
//! use firmware::{FirmwareConfig, Mode};
//! use testkit::Plant;
//! let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
//! let rec = plant.step(&mut fw);
//! assert_eq!(rec.mode, Mode::Idle.code());
//! ```

use firmware::{Firmware, FirmwareConfig, StateRecord};
use hal_isreg::XtBus;
use kinematics::Irb6;

/// LM628 sample period of the emulated bus, ns (1/640 s).
pub const SAMPLE_NS: u64 = 1_562_500;

/// JR3 Fz scale of the default `firmware::SensorConfig`, N/V.
const FZ_N_PER_V: f64 = 22.0;

/// The ideal plant with an optional spring surface.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The emulated bus (three ISREG-2 boards, A/D card with DIO, 8253).
    pub bus: XtBus,
    /// The robot model used to place the tool (the firmware's default robot).
    pub robot: Irb6,
    /// Surface height `zE`, mm (contact while the tool point is below it).
    pub surface_z_mm: Option<f64>,
    /// Surface stiffness `kE`, N/mm.
    pub k_e_n_per_mm: f64,
    /// An extra force on the environment along base z, N (an external load), added to the
    /// surface's.
    pub extra_fz_n: f64,
    /// Plant time, ns.
    pub t_ns: u64,
    /// Time up to which the plant has been asked to run, ns (`t_ns` is the last sample's).
    pub until_ns: u64,
}

impl Default for Plant {
    fn default() -> Self {
        Self::new()
    }
}

impl Plant {
    /// A plant on a fresh default bus, no surface.
    #[must_use]
    pub fn new() -> Self {
        Self {
            bus: XtBus::with_defaults(),
            robot: Irb6::DEFAULT,
            surface_z_mm: None,
            k_e_n_per_mm: 2.0,
            extra_fz_n: 0.0,
            t_ns: 0,
            until_ns: 0,
        }
    }

    /// A started firmware on a fresh plant, one LM628 sample after start-up.
    ///
    /// # Panics
    /// If the configuration or the start-up fails (a test bug).
    #[must_use]
    pub fn started(cfg: FirmwareConfig) -> (Firmware, Self) {
        Self::started_after(cfg, 1)
    }

    /// A started firmware on a fresh plant, `samples` LM628 samples after start-up.
    ///
    /// # Panics
    /// If the configuration or the start-up fails (a test bug).
    #[must_use]
    pub fn started_after(cfg: FirmwareConfig, samples: u64) -> (Firmware, Self) {
        let mut plant = Self::new();
        let mut fw = match Firmware::new(cfg) {
            Ok(fw) => fw,
            Err(e) => panic!("invalid firmware configuration: {e}"),
        };
        if let Err(e) = fw.startup(&mut plant.bus) {
            panic!("start-up failed: {e}");
        }
        plant.advance(samples * SAMPLE_NS);
        (fw, plant)
    }

    /// Motor angles from the emulated counters, motor degrees.
    #[must_use]
    pub fn motor_deg(&self) -> [f64; 5] {
        core::array::from_fn(|i| {
            let c = self.bus.chip(i).map_or(0, |c| c.actual_position());
            f64::from(c) * 360.0 / 4096.0
        })
    }

    /// Joint angles of the plant, rad (NaN if the motor angles have no joint solution).
    #[must_use]
    pub fn q_rad(&self) -> [f64; 5] {
        self.robot
            .motor_deg_to_joint_rad(&self.motor_deg())
            .unwrap_or([f64::NAN; 5])
    }

    /// Tool point of the plant, mm (NaN if it cannot be computed).
    #[must_use]
    pub fn tool_mm(&self) -> [f64; 3] {
        self.robot
            .fk(&self.q_rad())
            .map_or([f64::NAN; 3], |p| p.position_mm)
    }

    /// Contact force of the surface on the environment along base z, N (≤ 0).
    #[must_use]
    pub fn force_z_n(&self) -> f64 {
        match self.surface_z_mm {
            Some(ze) => {
                let z = self.tool_mm()[2];
                if z < ze {
                    self.k_e_n_per_mm * (z - ze)
                } else {
                    0.0
                }
            }
            None => 0.0,
        }
    }

    pub(crate) fn write_force(&mut self) {
        let fz = self.force_z_n() + self.extra_fz_n;
        let _ = self.bus.adc_mut().set_input_v(2, fz / FZ_N_PER_V);
    }

    /// Advances the plant by `dt_ns` in LM628 samples (ideal motors).
    pub fn advance(&mut self, dt_ns: u64) {
        self.until_ns += dt_ns;
        let end = self.until_ns;
        while self.t_ns < end {
            self.bus.sample();
            for ch in 0..5 {
                if let Some(c) = self.bus.chip_mut(ch) {
                    if !c.motor_off() {
                        let d = c.desired_position().wrapping_sub(c.actual_position());
                        c.add_counts(d);
                    }
                }
            }
            self.t_ns += SAMPLE_NS;
        }
        self.write_force();
        self.bus.advance_to_ns(self.t_ns);
    }

    /// One cycle run by `cycle` on the bus (e.g. `Firmware::cycle_with_law`), then the plant
    /// for `period_ns`; returns the cycle's record.
    pub fn step_with(
        &mut self,
        cycle: impl FnOnce(&mut XtBus) -> StateRecord,
        period_ns: u64,
    ) -> StateRecord {
        self.write_force();
        let rec = cycle(&mut self.bus);
        self.advance(period_ns);
        rec
    }

    /// One firmware cycle, then the plant for one period; returns the cycle's record.
    pub fn step(&mut self, fw: &mut Firmware) -> StateRecord {
        self.write_force();
        let rec = *fw.cycle(&mut self.bus);
        self.advance(period_ns(fw));
        rec
    }
}

/// The firmware's cycle period, ns (rounded).
pub(crate) fn period_ns(fw: &Firmware) -> u64 {
    // the period is validated (positive, at most 1 s): the conversion cannot overflow
    libm::round(fw.config().cycle_period_s * 1e9) as u64
}
