//! # irb6-e2e — end-to-end tests of the twin across crates
//!
//! A minimal **ideal plant** for the firmware on the emulated XT bus (the full plant lives in
//! `crates/sim`): every motor follows its LM628's desired (profile) position exactly — the
//! difference is fed back as encoder counts through `add_counts` after each LM628 sample — and
//! an optional linear spring surface `F = kE (z − zE)` (3.2) below the tool, written to the JR3
//! Fz A/D channel as the force the tool exerts on the environment (base z, negative when
//! pressing), at the firmware's sign convention. The tests are in `tests/tests/`.
//!
//! ```
//! use irb6_e2e::Plant;
//! use firmware::FirmwareConfig;
//! let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
//! let rec = plant.step(&mut fw);
//! assert_eq!(rec.mode, firmware::Mode::Idle.code());
//! ```

use firmware::{Firmware, FirmwareConfig, StateRecord};
use hal_isreg::XtBus;
use kinematics::Irb6;

/// LM628 sample period of the emulated bus, ns (1/640 s).
pub const SAMPLE_NS: u64 = 1_562_500;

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
            t_ns: 0,
            until_ns: 0,
        }
    }

    /// A started firmware on a fresh plant (one LM628 sample after start-up).
    ///
    /// # Panics
    /// If the configuration or the start-up fails (a test bug).
    #[must_use]
    pub fn started(cfg: FirmwareConfig) -> (Firmware, Self) {
        let mut plant = Self::new();
        let mut fw = Firmware::new(cfg).expect("valid config");
        fw.startup(&mut plant.bus).expect("start-up");
        plant.advance(SAMPLE_NS);
        (fw, plant)
    }

    /// Motor angles from the emulated counters, motor degrees.
    #[must_use]
    pub fn motor_deg(&self) -> [f64; 5] {
        let mut m = [0.0; 5];
        for (i, v) in m.iter_mut().enumerate() {
            let c = self.bus.chip(i).map_or(0, |c| c.actual_position());
            *v = f64::from(c) * 360.0 / 4096.0;
        }
        m
    }

    /// Joint angles of the plant, rad.
    #[must_use]
    pub fn q_rad(&self) -> [f64; 5] {
        self.robot
            .motor_deg_to_joint_rad(&self.motor_deg())
            .unwrap_or([f64::NAN; 5])
    }

    /// Tool point of the plant, mm.
    #[must_use]
    pub fn tool_mm(&self) -> [f64; 3] {
        self.robot
            .fk(&self.q_rad())
            .map_or([f64::NAN; 3], |p| p.position_mm)
    }

    /// Contact force on the environment along base z, N (≤ 0).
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

    fn write_force(&mut self) {
        let fz = self.force_z_n();
        let _ = self.bus.adc_mut().set_input_v(2, fz / 22.0);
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

    /// One firmware cycle, then the plant for one period; returns the cycle's record.
    pub fn step(&mut self, fw: &mut Firmware) -> StateRecord {
        self.write_force();
        let rec = *fw.cycle(&mut self.bus);
        let period_ns = (fw.config().cycle_period_s * 1e9).round() as u64;
        self.advance(period_ns);
        rec
    }
}
