//! A minimal ideal plant for the firmware tests: every motor follows its LM628's desired
//! (profile) position exactly, encoder counts fed back via `add_counts`; an optional linear
//! spring surface `F = kE (z − zE)` below the tool (force on the environment along base z),
//! written to the JR3 Fz A/D channel.
#![allow(dead_code)]

use firmware::{Firmware, FirmwareConfig, StateRecord};
use hal_isreg::XtBus;
use kinematics::Irb6;

/// LM628 sample period of the emulated bus, ns (1/640 s).
pub const SAMPLE_NS: u64 = 1_562_500;

/// The ideal plant with an optional surface.
pub struct Plant {
    pub bus: XtBus,
    pub robot: Irb6,
    /// Surface height, mm (the tool presses when `z < z_e`).
    pub surface_z_mm: Option<f64>,
    /// Surface stiffness, N/mm.
    pub k_e_n_per_mm: f64,
    pub t_ns: u64,
    /// Time up to which the plant has been asked to run, ns (`t_ns` is the last sample's).
    pub until_ns: u64,
    /// An extra force on the environment along z, N (an external load), added to the surface's.
    pub extra_fz_n: f64,
    pub channels: usize,
}

impl Plant {
    pub fn new() -> Self {
        Self {
            bus: XtBus::with_defaults(),
            robot: Irb6::DEFAULT,
            surface_z_mm: None,
            k_e_n_per_mm: 2.0,
            t_ns: 0,
            until_ns: 0,
            extra_fz_n: 0.0,
            channels: 5,
        }
    }

    /// Joint angles from the emulated counters (what the robot really does), rad.
    pub fn q_rad(&self) -> [f64; 5] {
        let mut m = [0.0; 5];
        for (i, v) in m.iter_mut().enumerate() {
            *v = f64::from(self.bus.chip(i).unwrap().actual_position()) * 360.0 / 4096.0;
        }
        self.robot.motor_deg_to_joint_rad(&m).unwrap()
    }

    /// Tool position, mm.
    pub fn tool_mm(&self) -> [f64; 3] {
        self.robot.fk(&self.q_rad()).unwrap().position_mm
    }

    /// The contact force on the environment along base z, N (negative = pressing down).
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
        let fz = self.force_z_n() + self.extra_fz_n;
        self.bus.adc_mut().set_input_v(2, fz / 22.0).unwrap();
    }

    /// Advances the plant by `dt_ns` in LM628 samples.
    pub fn advance(&mut self, dt_ns: u64) {
        self.until_ns += dt_ns;
        let end = self.until_ns;
        while self.t_ns < end {
            self.bus.sample();
            for ch in 0..self.channels {
                let c = self.bus.chip_mut(ch).unwrap();
                if !c.motor_off() {
                    let d = c.desired_position().wrapping_sub(c.actual_position());
                    c.add_counts(d);
                }
            }
            self.t_ns += SAMPLE_NS;
        }
        self.write_force();
        self.bus.advance_to_ns(self.t_ns);
    }

    /// One firmware cycle, then the plant for one period.
    pub fn step(&mut self, fw: &mut Firmware) -> StateRecord {
        self.write_force();
        let rec = *fw.cycle(&mut self.bus);
        let period_ns = (fw.config().cycle_period_s * 1e9).round() as u64;
        self.advance(period_ns);
        rec
    }
}

/// A started firmware on a fresh plant.
pub fn started(cfg: FirmwareConfig) -> (Firmware, Plant) {
    let mut plant = Plant::new();
    let mut fw = Firmware::new(cfg).unwrap();
    fw.startup(&mut plant.bus).unwrap();
    plant.advance(10 * SAMPLE_NS);
    (fw, plant)
}
