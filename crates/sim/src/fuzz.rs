//! Fuzz targets (test support): the scenario parser and the firmware command API (the
//! validation path the iceoryx2 command service calls) driven by arbitrary bytes, asserting
//! what must hold for **any** input. Called by the cargo-fuzz targets in `fuzz/` (long runs,
//! nightly) and by the bounded runs in `tests/fuzz_bounded.rs` (stable, CI). Each panics
//! (= a finding) if an invariant breaks.

use firmware::{Axis, Command, Firmware, FirmwareConfig, Force3Axis, Mode, Path, StopKind};
use hal_isreg::XtBus;
use kinematics::Pose;
use mrac::{ImpedanceParams, MracConfig};

use crate::error::SimError;
use crate::scenario::Scenario;

/// Scenario text (lossy UTF-8): a typed error or a valid scenario, never a panic.
///
/// Invariants: an error names a line inside the text (`Parse`/`Invalid`) and says something;
/// a scenario has a finite positive duration, a controller period in its range, at least one
/// variant and every fault inside the run.
///
/// # Panics
/// When an invariant breaks.
pub fn scenario_text(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let lines = text.lines().count().max(1) + 1;
    match Scenario::parse(&text, "fuzz.toml", "fuzz") {
        Ok(sc) => {
            assert!(sc.duration_s.is_finite() && sc.duration_s > 0.0);
            assert!((1e-5..=0.05).contains(&sc.controller_dt_s));
            assert!(!sc.variants.is_empty());
            assert!(
                sc.faults
                    .iter()
                    .all(|f| f.time_s >= 0.0 && f.time_s < sc.duration_s)
            );
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            match e {
                SimError::Parse { line, .. } | SimError::Invalid { line, .. } => {
                    assert!((1..=lines).contains(&line), "line {line} of {lines}");
                }
                _ => {}
            }
        }
    }
}

/// Reads fuzz values: bytes → small "reasonable" numbers or raw `f64` bit patterns (NaN,
/// ±∞, subnormals, huge values).
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn byte(&mut self) -> Option<u8> {
        let b = self.data.get(self.pos).copied();
        self.pos += 1;
        b
    }
    fn f64(&mut self) -> f64 {
        let tag = self.byte().unwrap_or(0);
        if tag & 0x80 == 0 {
            // a scaled small value: −16 … +15.9 × 2^(tag bits)
            let v = f64::from(self.byte().unwrap_or(0) as i8) / 8.0;
            v * f64::from(1u32 << (tag & 0x07))
        } else {
            let mut b = [0u8; 8];
            for x in &mut b {
                *x = self.byte().unwrap_or(0);
            }
            f64::from_le_bytes(b)
        }
    }
    fn f3(&mut self) -> [f64; 3] {
        [self.f64(), self.f64(), self.f64()]
    }
}

/// One LM628 sample per 1.5625 ms with ideal motors (each follows its desired position).
fn run_cycle(fw: &mut Firmware, bus: &mut XtBus, t_ns: &mut u64) -> firmware::StateRecord {
    let rec = *fw.cycle(bus);
    let until = *t_ns + (fw.config().cycle_period_s * 1e9) as u64;
    while *t_ns < until {
        bus.sample();
        for ch in 0..5 {
            if let Some(c) = bus.chip_mut(ch) {
                let d = c.desired_position() - c.actual_position();
                c.add_counts(d.clamp(-200, 200));
            }
        }
        *t_ns += 1_562_500;
    }
    bus.advance_to_ns(bus.now_ns().max(*t_ns));
    rec
}

fn finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

/// Random commands with random floats through the firmware's command API, interleaved with
/// cycles against ideal motors.
///
/// Invariants: every call is applied or rejected with a reason (a non-empty message); no
/// record field that reaches an actuator or the state is ever non-finite (`xc_mm`,
/// `x_mm`, `q_rad`, motor rates, reference force), every DAC voltage is finite; an accepted
/// reference-force change shows in the next record while 3-axis force control goes on.
///
/// # Panics
/// When an invariant breaks.
pub fn firmware_commands(data: &[u8]) {
    let mut bus = XtBus::with_defaults();
    let Ok(mut fw) = Firmware::new(FirmwareConfig::thesis_5_2()) else {
        panic!("the preset is valid");
    };
    assert!(fw.startup(&mut bus).is_ok());
    let mut t_ns = bus.now_ns();
    let mut r = Reader { data, pos: 0 };
    let mut steps = 0;
    while let Some(op) = r.byte() {
        steps += 1;
        if steps > 200 {
            break;
        }
        let res = match op % 10 {
            0 => {
                let q = [r.f64(), r.f64(), r.f64(), r.f64(), r.f64()];
                let q = q.map(|x| x / 16.0);
                fw.command(Command::JointPtp {
                    q_rad: q,
                    speed_fraction: r.f64(),
                })
            }
            1 => {
                let pose = Pose {
                    position_mm: r.f3().map(|x| x * 64.0),
                    rpy_rad: r.f3(),
                };
                fw.command(Command::CartesianPtp {
                    pose,
                    speed_fraction: r.f64(),
                })
            }
            2 => fw.command(Command::Path(Path::Line {
                delta_mm: r.f3(),
                speed_mm_s: r.f64(),
            })),
            3 => {
                let mut task = Force3Axis::thesis_5_2(r.f3());
                task.approach_velocity_mm_s = r.f3();
                task.path_delay_s = r.f64();
                fw.command(Command::Force3Axis(task))
            }
            4 => {
                let fr = r.f3();
                let before = fw.mode();
                let res = fw.set_force_reference_n(fr);
                if res.is_ok() && before == Mode::Force3Axis {
                    let rec = run_cycle(&mut fw, &mut bus, &mut t_ns);
                    if rec.mode == Mode::Force3Axis.code() {
                        assert_eq!(rec.force_ref_n, fr, "accepted reference applied");
                    }
                }
                res
            }
            5 => {
                let axis = [Axis::X, Axis::Y, Axis::Z][usize::from(op / 10) % 3];
                match ImpedanceParams::new(r.f64(), r.f64(), r.f64()) {
                    Ok(p) => fw.set_impedance(axis, p),
                    Err(e) => {
                        assert!(!e.to_string().is_empty());
                        Ok(())
                    }
                }
            }
            6 => {
                let axis = [Axis::X, Axis::Y, Axis::Z][usize::from(op / 10) % 3];
                match MracConfig::builder()
                    .reference_model(r.f64(), r.f64())
                    .build()
                {
                    Ok(m) => fw.set_gains(axis, m),
                    Err(e) => {
                        assert!(!e.to_string().is_empty());
                        Ok(())
                    }
                }
            }
            7 => {
                fw.request_stop(
                    [StopKind::Smooth, StopKind::Abrupt, StopKind::MotorOff]
                        [usize::from(op / 10) % 3],
                );
                Ok(())
            }
            8 => fw.clear_faults(),
            _ => {
                for _ in 0..=(op / 10) {
                    run_cycle(&mut fw, &mut bus, &mut t_ns);
                }
                Ok(())
            }
        };
        if let Err(e) = res {
            assert!(!e.to_string().is_empty(), "a rejection says why");
        }
        let rec = run_cycle(&mut fw, &mut bus, &mut t_ns);
        assert!(finite(&rec.xc_mm), "xc {:?}", rec.xc_mm);
        assert!(finite(&rec.x_mm) && finite(&rec.q_rad));
        assert!(finite(&rec.motor_rate_cmd_deg_s));
        assert!(finite(&rec.force_ref_n));
        for ch in 0..5 {
            let v = bus.dac_output_v(ch).unwrap_or(0.0);
            assert!(v.is_finite() && v.abs() <= 10.0 + 1e-9, "DAC {v}");
        }
    }
}
