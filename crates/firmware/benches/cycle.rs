//! The full 3-axis force-control cycle (§5.2: JR3 read, tare, Butterworth, three MRAC axes +
//! lateral impedance along a circle, LU velocity resolution, 5 velocity words, LTRJ ×5 + STT,
//! RDRP ×5, status, DIO, PIT) — without bus I/O (a scripted bus that answers at once) and with
//! the emulated XT bus (LM628 handshakes, A/D conversions, PIT). The thesis's budget: 8.33 ms.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use firmware::{Command, Firmware, FirmwareConfig, Force3Axis, Mode, Path, flags};
use hal_isreg::{IoBus, XtBus};

/// Answers every port at once: LM628 ready (0x84 after RESET until RSTI, 0x80 until STT, then
/// 0x00), data 0;
/// A/D never busy, Fz channel reads a constant; PIT counts down; DIO 0.
#[derive(Clone, Default)]
struct InstantBus {
    after_reset: [bool; 6],
    motor_on: [bool; 6],
    pit: u16,
    pit_hi: Option<u8>,
    adc_ch: u8,
    adc_hi: bool,
    fz_code: i16,
}

impl IoBus for InstantBus {
    #[inline]
    fn read_u8(&mut self, port: u16) -> u8 {
        match port {
            0x300..=0x30B => {
                let c = usize::from((port - 0x300) / 2);
                if port % 2 == 0 {
                    if self.after_reset[c] {
                        0x84
                    } else if self.motor_on[c] {
                        0x00
                    } else {
                        0x80
                    }
                } else {
                    0
                }
            }
            0x320 => 0,
            // Fz channel: `fz_code` (low byte, then sign-extended high byte)
            0x321 if self.adc_ch == 2 => self.fz_code as u8,
            0x322 if self.adc_ch == 2 => (self.fz_code >> 8) as u8,
            0x40 => match self.pit_hi.take() {
                Some(h) => h,
                None => {
                    self.pit = self.pit.wrapping_sub(3);
                    self.pit_hi = Some((self.pit >> 8) as u8);
                    self.pit as u8
                }
            },
            _ => 0,
        }
    }

    #[inline]
    fn write_u8(&mut self, port: u16, value: u8) {
        match port {
            0x300..=0x30B if port % 2 == 0 => {
                let c = usize::from((port - 0x300) / 2);
                if value == 0x00 {
                    self.after_reset[c] = true;
                    self.motor_on[c] = false;
                } else if value == 0x01 {
                    self.motor_on[c] = true;
                } else if value == 0x1D {
                    self.after_reset[c] = false;
                }
            }
            0x320 => {
                self.adc_ch = value & 7;
                self.adc_hi = false;
            }
            _ => {}
        }
    }
}

const TOOL_DOWN: [f64; 5] = [0.0, 0.1, 0.1, std::f64::consts::FRAC_PI_2 - 0.2, 0.0];

fn force3_command(approach_mm_s: f64) -> Command {
    force3(approach_mm_s, true)
}

/// The §5.2 task: with `circle`, z adaptive + x, y impedance along a circle; without, three
/// adaptive axes holding `Fr = (10, 10, −40)` (Fig. 5.6).
fn force3(approach_mm_s: f64, circle: bool) -> Command {
    let fr = if circle {
        [0.0, 0.0, -40.0]
    } else {
        [10.0, 10.0, -40.0]
    };
    let mut c = Force3Axis::thesis_5_2(fr);
    c.approach_velocity_mm_s = [0.0, 0.0, approach_mm_s];
    if circle {
        c.path = Some(Path::Circle {
            center_offset_mm: [-30.0, 0.0],
            sweep_rad: 1e3,
            speed_mm_s: 50.0,
        });
        c.path_delay_s = 0.05;
    }
    Command::Force3Axis(c)
}

/// The firmware in contact (circle running, or three adaptive axes holding), instant bus.
fn instant_setup(circle: bool) -> (Firmware, InstantBus) {
    let mut bus = InstantBus::default();
    let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
    fw.startup(&mut bus).unwrap();
    fw.command(force3(0.0, circle)).unwrap();
    // after the taring at 0 the sensor reads −40 N (code −372 = −1.816 V at 22 N/V): contact
    // at once, the path starts after 50 ms
    bus.fz_code = -372;
    for _ in 0..30 {
        fw.cycle(&mut bus);
    }
    assert_eq!(fw.mode(), Mode::Force3Axis, "{:?}", fw.fault_log().last());
    assert_eq!(fw.record().flags & flags::PATH_RUNNING != 0, circle);
    (fw, bus)
}

/// The firmware in contact on the emulated XT bus with ideal motors and a spring surface.
fn emulated_setup(busy_ns: Option<u32>) -> (Firmware, XtBus) {
    let robot = kinematics::Irb6::DEFAULT;
    let mut bus = XtBus::with_defaults();
    if let Some(b) = busy_ns {
        for ch in 0..6 {
            bus.chip_mut(ch).unwrap().set_busy_ns(b);
        }
    }
    for ch in 0..6 {
        bus.chip_mut(ch).unwrap().set_log_enabled(false);
    }
    let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
    fw.startup(&mut bus).unwrap();
    let (mut t, mut until) = (0u64, 0u64);
    let mut surface = None;
    let mut run = |fw: &mut Firmware, bus: &mut XtBus, n: usize, surface: Option<f64>| {
        for _ in 0..n {
            fw.cycle(bus);
            until += 8_333_333;
            while t < until {
                bus.sample();
                for ch in 0..5 {
                    let c = bus.chip_mut(ch).unwrap();
                    let d = c.desired_position().wrapping_sub(c.actual_position());
                    c.add_counts(d);
                }
                t += 1_562_500;
            }
            let mut m = [0.0; 5];
            for (i, v) in m.iter_mut().enumerate() {
                *v = f64::from(bus.chip(i).unwrap().actual_position()) * 360.0 / 4096.0;
            }
            let z = robot
                .fk(&robot.motor_deg_to_joint_rad(&m).unwrap())
                .unwrap()
                .position_mm[2];
            let fz = surface.map_or(0.0, |ze: f64| if z < ze { 2.0 * (z - ze) } else { 0.0 });
            bus.adc_mut().set_input_v(2, fz / 22.0).unwrap();
            bus.advance_to_ns(bus.now_ns().max(t));
        }
    };
    fw.command(Command::JointPtp {
        q_rad: TOOL_DOWN,
        speed_fraction: 1.0,
    })
    .unwrap();
    run(&mut fw, &mut bus, 500, surface);
    let z0 = fw.record().x_mm[2];
    surface = Some(z0 - 2.0);
    fw.command(force3_command(-20.0)).unwrap();
    run(&mut fw, &mut bus, 400, surface);
    assert_eq!(fw.mode(), Mode::Force3Axis, "{:?}", fw.fault_log().last());
    assert!(fw.record().flags & flags::PATH_RUNNING != 0);
    (fw, bus)
}

/// Cycles timed per fresh copy of the set-up state (the state evolves: 32 cycles = 0.27 s of
/// the circle, far from any limit; the bus is not sampled, so nothing else changes).
const CHUNK: u64 = 32;

fn time_cycles<B: IoBus + Clone>(fw: &Firmware, bus: &B, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut done = 0;
    while done < iters {
        let (mut f, mut b) = (fw.clone(), bus.clone());
        let n = CHUNK.min(iters - done);
        let t0 = Instant::now();
        for _ in 0..n {
            black_box(f.cycle(&mut b).compute_ticks);
        }
        total += t0.elapsed();
        assert_eq!(f.mode(), Mode::Force3Axis);
        done += n;
    }
    total
}

fn bench(c: &mut Criterion) {
    let (fw, bus) = instant_setup(true);
    c.bench_function("cycle_3axis_no_bus_io", |b| {
        b.iter_custom(|iters| time_cycles(&fw, &bus, iters));
    });
    let (fw, bus) = instant_setup(false);
    c.bench_function("cycle_3axis_hold_3_adaptive_axes_no_bus_io", |b| {
        b.iter_custom(|iters| time_cycles(&fw, &bus, iters));
    });
    for (name, busy) in [
        ("cycle_3axis_emulated_bus", None),
        ("cycle_3axis_emulated_bus_no_busy", Some(0)),
    ] {
        let (fw, bus) = emulated_setup(busy);
        let pit_s = {
            let (mut f, mut b) = (fw.clone(), bus.clone());
            f.cycle(&mut b).compute_time_s
        };
        println!(
            "{name}: the 8253 measures {:.3} ms of emulated bus time per cycle",
            pit_s * 1e3
        );
        c.bench_function(name, |b| {
            b.iter_custom(|iters| time_cycles(&fw, &bus, iters));
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
