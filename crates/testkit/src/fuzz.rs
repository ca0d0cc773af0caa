//! Fuzz invariants (byte-driven): the LM628 port protocol and the A/D driver against the
//! emulated XT bus, and the firmware's command API (the validation path the live command
//! service calls) interleaved with cycles. Each function asserts what must hold for **any**
//! input and panics (= a finding) when an invariant breaks. Called by the cargo-fuzz targets
//! in `fuzz/` (long runs, nightly) and by the bounded runs on stable in
//! `crates/hal-isreg/tests/fuzz_bounded.rs` and `crates/sim/tests/fuzz_bounded.rs` (CI).

use firmware::{Axis, Command, Firmware, FirmwareConfig, Force3Axis, Mode, Path, StopKind};
use hal_isreg::IoBus;
use hal_isreg::XtBus;
use hal_isreg::adc::{ADC_CHANNELS, AdcDriver, AdcError, Jr3Scaling, read_jr3};
use kinematics::Pose;
use mrac::{ImpedanceParams, MracConfig};

/// Random command/data-port reads and writes, samples, encoder counts, time steps and
/// resets against the emulated LM628s of the first ISREG-2 board (through the XT bus).
///
/// Invariants after every step: the status byte read from the command port is the chip's
/// status (bit 7 = motor off, bit 0 = busy, 0x00 only during a reset); a chip with its motor
/// off outputs the zero code; every DAC voltage is finite and within ±10 V.
///
/// # Panics
/// When an invariant breaks (that is the finding).
pub fn lm628_ports(data: &[u8]) {
    let mut bus = XtBus::with_defaults();
    let mut it = data.iter().copied();
    while let Some(op) = it.next() {
        let ch = usize::from(op >> 7); // chips 0 and 1 of board 0
        let Some(p) = bus.channel_ports(ch) else {
            return;
        };
        match op & 0x07 {
            0 => {
                let v = it.next().unwrap_or(0);
                bus.write_u8(p.command, v);
            }
            1 => {
                let v = it.next().unwrap_or(0);
                bus.write_u8(p.data, v);
            }
            2 => {
                let now = bus.now_ns();
                let expected = bus.chip(ch).map(|c| c.status_at(now));
                let s = bus.read_u8(p.command);
                assert_eq!(Some(s), expected, "status read = chip status");
                if let Some(c) = bus.chip(ch) {
                    if s != 0 {
                        assert_eq!(s & 0x80 != 0, c.motor_off(), "bit 7 = motor off");
                    }
                }
            }
            3 => {
                let _ = bus.read_u8(p.data);
            }
            4 => bus.sample(),
            5 => bus.advance_ns(u64::from(it.next().unwrap_or(0)) * 1_000),
            6 => {
                let d = i32::from(it.next().unwrap_or(0) as i8) * 16;
                if let Some(c) = bus.chip_mut(ch) {
                    c.add_counts(d);
                }
            }
            _ => {
                if it.next() == Some(0xA5) {
                    let now = bus.now_ns();
                    if let Some(c) = bus.chip_mut(ch) {
                        c.hardware_reset(now);
                    }
                }
            }
        }
        for c in 0..2 {
            let Some(chip) = bus.chip(c) else { continue };
            if chip.motor_off() {
                let zero = if chip.output_is_8bit() { 0x80 } else { 0x800 };
                assert_eq!(chip.output_code(), zero, "motor off outputs the zero code");
            }
            let v = bus.dac_output_v(c).unwrap_or(0.0);
            assert!(v.is_finite() && v.abs() <= 10.0 + 1e-9, "DAC {v} V");
        }
    }
}

/// A bus whose reads return the fuzz bytes in turn (garbage A/D responses and busy
/// patterns); writes are ignored. After the data it reads `0x80` (busy for ever).
struct GarbageBus<'a> {
    data: &'a [u8],
    pos: usize,
}

impl IoBus for GarbageBus<'_> {
    fn read_u8(&mut self, _port: u16) -> u8 {
        let v = self.data.get(self.pos).copied().unwrap_or(0x80);
        self.pos += 1;
        v
    }
    fn write_u8(&mut self, _port: u16, _value: u8) {}
}

/// The A/D driver and the JR3 read-out against a card answering with `data`.
///
/// Invariants: a code is a sign-extended 12-bit value (−2048…2047); a busy timeout reports
/// exactly the retry budget of polls; an invalid channel is refused without a bus access; a
/// JR3 reading is finite and within ±10 V × scale.
///
/// # Panics
/// When an invariant breaks.
pub fn adc_driver(data: &[u8]) {
    let (first, rest) = data.split_first().map_or((0, data), |(f, r)| (*f, r));
    let mut drv = AdcDriver::new(0x320);
    drv.retry_budget = u32::from(first >> 4) + 1;
    let mut bus = GarbageBus { data: rest, pos: 0 };
    let ch = first & 0x0F;
    match drv.read_code(&mut bus, ch) {
        Ok(code) => assert!((-2048..=2047).contains(&code), "code {code}"),
        Err(AdcError::BusyTimeout { polls, .. }) => assert_eq!(polls, drv.retry_budget),
        Err(AdcError::InvalidChannel(c)) => {
            assert!(usize::from(c) >= ADC_CHANNELS);
            assert_eq!(bus.pos, 0, "no bus access for an invalid channel");
        }
    }
    let s = Jr3Scaling::default();
    if let Ok(r) = read_jr3(&mut bus, &drv, &s) {
        for (v, k) in [
            (r.fx_n, s.fx_n_per_v),
            (r.fy_n, s.fy_n_per_v),
            (r.fz_n, s.fz_n_per_v),
            (r.mz_nm, s.mz_nm_per_v),
        ] {
            assert!(v.is_finite() && v.abs() <= 10.0 * k + 1e-9, "{v}");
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
