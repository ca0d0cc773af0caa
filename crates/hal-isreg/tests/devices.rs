//! A/D card, JR3 scaling, 8253 PIT, sample-period parameter, and one PortDevice conformance
//! suite run against every emulated device.

use hal_isreg::adc::{
    ADC_LSB_V, AdcConfig, AdcDriver, AdcError, BurrBrownAdc, DEFAULT_ADC_BASE, Jr3Scaling, read_jr3,
};
use hal_isreg::isreg::Isreg2Board;
use hal_isreg::lm628::emu::{DEFAULT_SAMPLE_PERIOD_NS, Lm628Config, Lm628Emu};
use hal_isreg::pit::{
    DEFAULT_PIT_BASE, PIT_CLOCK_HZ, Pit8253, PitConfig, PitDriver, PitMode, ticks_between,
    ticks_to_s,
};
use hal_isreg::units::SamplePeriod;
use hal_isreg::{IoBus, PortDevice, XtBus, XtBusConfig};

#[test]
fn adc_conversion_busy_poll_and_codes() {
    let mut bus = XtBus::with_defaults();
    let adc = AdcDriver::new(DEFAULT_ADC_BASE);
    bus.adc_mut().set_input_v(5, 2.5).unwrap();
    let s = adc.read(&mut bus, 5).unwrap();
    assert_eq!(s.code, 512); // 2.5 V / 4.8828 mV
    assert!((s.volts - 2.5).abs() < 1e-12);
    assert!(!s.saturated);
    // the driver really polled: 20 µs conversion at 1 µs per I/O cycle
    let t0 = bus.now_ns();
    let _ = adc.read(&mut bus, 5).unwrap();
    assert!(bus.now_ns() - t0 >= 20_000);
    // status shows busy right after the start, with the channel number
    bus.write_u8(DEFAULT_ADC_BASE, 3);
    assert_eq!(bus.read_u8(DEFAULT_ADC_BASE), 0x80 | 3);
    // negative full scale and clipping
    bus.adc_mut().set_input_v(0, -12.0).unwrap();
    let s = adc.read(&mut bus, 0).unwrap();
    assert_eq!(s.code, -2048);
    assert!(s.saturated);
    assert_eq!(adc.read(&mut bus, 8), Err(AdcError::InvalidChannel(8)));
    assert!(bus.adc_mut().set_input_v(1, f64::NAN).is_err());
    assert!(bus.adc_mut().set_input_v(9, 1.0).is_err());
}

#[test]
fn adc_busy_timeout_is_typed() {
    let mut bus = XtBus::new(XtBusConfig {
        adc: AdcConfig {
            conversion_ns: 1_000_000_000,
        },
        ..XtBusConfig::default()
    })
    .unwrap();
    let mut adc = AdcDriver::new(DEFAULT_ADC_BASE);
    adc.retry_budget = 30;
    assert_eq!(
        adc.read(&mut bus, 0),
        Err(AdcError::BusyTimeout {
            port: DEFAULT_ADC_BASE,
            polls: 30
        })
    );
}

#[test]
fn adc_jr3_scaling_and_saturation() {
    let mut bus = XtBus::with_defaults();
    let adc = AdcDriver::new(DEFAULT_ADC_BASE);
    // Fz 40 N → 40/22 V; Fx 10 N → 10/11 V; Fy −5 N; Mz 0.3 N·m → 0.3 V
    let volts = [10.0 / 11.0, -5.0 / 11.0, 40.0 / 22.0, 0.3];
    for (ch, v) in volts.iter().enumerate() {
        bus.adc_mut().set_input_v(ch, *v).unwrap();
    }
    let r = read_jr3(&mut bus, &adc, &Jr3Scaling::default()).unwrap();
    // one LSB of quantisation: 4.88 mV → 0.054 N (Fx), 0.107 N (Fz), 0.0049 N·m
    assert!(
        (r.fx_n - 10.0).abs() <= 11.0 * ADC_LSB_V / 2.0 + 1e-12,
        "{}",
        r.fx_n
    );
    assert!((r.fy_n + 5.0).abs() <= 11.0 * ADC_LSB_V / 2.0 + 1e-12);
    assert!((r.fz_n - 40.0).abs() <= 22.0 * ADC_LSB_V / 2.0 + 1e-12);
    assert!((r.mz_nm - 0.3).abs() <= ADC_LSB_V / 2.0 + 1e-12);
    assert!(!r.any_saturated());
    // full load: Fz 220 N = 10 V saturates the converter
    bus.adc_mut().set_input_v(2, 10.0).unwrap();
    let r = read_jr3(&mut bus, &adc, &Jr3Scaling::default()).unwrap();
    assert_eq!(r.saturated, [false, false, true, false]);
    assert!((r.fz_n - 2047.0 * ADC_LSB_V * 22.0).abs() < 1e-9);
}

#[test]
fn pit_bios_mode3_counts_down_by_two() {
    let mut bus = XtBus::with_defaults();
    let pit = PitDriver::new(DEFAULT_PIT_BASE);
    let a = pit.read_counter(&mut bus, 0);
    bus.advance_ns(1_000_000); // 1 ms ≈ 1193 ticks
    let b = pit.read_counter(&mut bus, 0);
    assert_eq!(a % 2, 0, "mode 3 with an even reload shows even counts");
    let ticks = ticks_between(a, b, PitMode::SquareWave);
    assert!((1193..=1197).contains(&ticks), "{ticks}");
}

/// Erratum H2: one PIT tick is 1/1.19318 MHz = 0.838 µs, not 8.38 µs.
#[test]
fn pit_resolution_is_0_838_us() {
    assert!((1.0 / PIT_CLOCK_HZ - 0.838e-6).abs() < 0.001e-6);
    assert!(
        (1.0 / PIT_CLOCK_HZ - 8.38e-6).abs() > 7e-6,
        "the thesis's 8.38 µs is 10 ticks"
    );
    let mut bus = XtBus::with_defaults();
    let pit = PitDriver::new(DEFAULT_PIT_BASE);
    pit.program(&mut bus, 0, PitMode::RateGenerator, 0);
    let a = pit.read_counter(&mut bus, 0);
    bus.advance_ns(10_000 - 3_000); // 10 µs between the two latches (3 I/O cycles in between)
    let b = pit.read_counter(&mut bus, 0);
    let t = ticks_between(a, b, PitMode::RateGenerator);
    assert!((11..=12).contains(&t), "10 µs = 11.9 ticks, got {t}");
    // 65536 ticks = 54.9 ms, the BIOS tick of the thesis ("every 55 ms")
    assert!((ticks_to_s(65_536) - 0.054925).abs() < 1e-5);
}

#[test]
fn pit_latch_freezes_value_until_read() {
    let mut pit = Pit8253::new(PitConfig::default());
    pit.write_port(3, 0b0011_0100, 0); // counter 0, LSB+MSB, mode 2, binary
    pit.write_port(0, 0x10, 0);
    pit.write_port(0, 0x27, 0); // reload 0x2710 = 10000
    // at 1 ms: 1193 ticks elapsed → 10000 − 1193 = 8807
    assert_eq!(pit.count_at(0, 1_000_000), 8807);
    pit.write_port(3, 0x00, 1_000_000); // latch
    let lo = pit.read_port(0, 5_000_000);
    let hi = pit.read_port(0, 9_000_000);
    assert_eq!(
        u16::from_le_bytes([lo, hi]),
        8807,
        "latched value, not the live count"
    );
    // after the latch is read, reads are live again: at 9 ms 10737 ticks → wraps past 10000
    let lo = pit.read_port(0, 9_000_000);
    let hi = pit.read_port(0, 9_000_000);
    assert_eq!(u16::from_le_bytes([lo, hi]), 10_000 - (10_738 % 10_000));
    // BCD mode: reload 0 = 10000, read back in BCD
    pit.write_port(3, 0b0011_0101, 0);
    pit.write_port(0, 0x00, 0);
    pit.write_port(0, 0x50, 0); // BCD 5000
    assert_eq!(pit.count_at(0, 0), 0x5000);
    assert_eq!(pit.count_at(0, 1_000_000), 0x3807); // 5000 − 1193 = 3807
}

/// Erratum H1: the sample period is a parameter; 1/640 s needs f_clk = 1.31072 MHz.
#[test]
fn sample_period_640hz_vs_clock() {
    assert_eq!(DEFAULT_SAMPLE_PERIOD_NS, 1_562_500);
    assert_eq!(
        Lm628Config::sample_period_ns_from_clock_hz(1_310_720),
        Some(1_562_500)
    );
    assert_eq!(
        Lm628Config::sample_period_ns_from_clock_hz(8_000_000),
        Some(256_000)
    );
    assert_ne!(
        Lm628Config::sample_period_ns_from_clock_hz(8_000_000),
        Some(DEFAULT_SAMPLE_PERIOD_NS),
        "2048/f_clk at 8 MHz is not 640 Hz"
    );
    assert_eq!(Lm628Config::sample_period_ns_from_clock_hz(0), None);
    assert!((SamplePeriod::DEFAULT.as_s() - 1.0 / 640.0).abs() < 1e-15);
}

/// One conformance suite for every PortDevice: reads/writes on every offset with every value
/// never panic, and the port count matches the documented map.
fn conformance<D: PortDevice>(mut d: D, ports: u16) {
    assert_eq!(d.port_count(), ports);
    let mut t = 0u64;
    for off in 0..ports {
        for v in [0x00u8, 0x01, 0x55, 0x7F, 0x80, 0xAA, 0xFF] {
            t += 1000;
            d.write_port(off, v, t);
            let _ = d.read_port(off, t);
        }
    }
    for off in 0..ports {
        let _ = d.read_port(off, u64::MAX);
        d.write_port(off, 0xFF, u64::MAX);
    }
}

#[test]
fn port_device_conformance_all_devices() {
    conformance(Lm628Emu::new(Lm628Config::default()), 2);
    conformance(Isreg2Board::new(Lm628Config::default(), 10.0), 4);
    conformance(BurrBrownAdc::new(AdcConfig::default()), 4);
    conformance(Pit8253::new(PitConfig::default()), 4);
}

#[test]
fn board_ports_route_to_the_right_chip() {
    let mut bus = XtBus::with_defaults();
    for ch in 0..6 {
        let p = bus.channel_ports(ch).unwrap();
        bus.write_u8(p.command, 0x10); // unknown opcode → command error on that chip only
        bus.advance_ns(30_000);
        for other in 0..6 {
            let flagged = bus.chip(other).unwrap().flags() & 2 != 0;
            assert_eq!(flagged, other <= ch, "ch {ch}, chip {other}");
        }
    }
    let cfg = XtBusConfig {
        board_bases: [Some(0x300), None, Some(0x280)],
        ..XtBusConfig::default()
    };
    let bus = XtBus::new(cfg).unwrap();
    assert!(bus.channel_ports(2).is_none());
    assert_eq!(bus.channel_ports(5).unwrap().command, 0x282);
}

/// Units end to end: 1 rev/s in velocity mode (word from deg/s at 1/640 s) moves the counter
/// 4096 counts per second once at speed; 1 rev/s² reaches it in 1 s.
#[test]
fn units_end_to_end_velocity_mode() {
    use hal_isreg::lm628::FilterParams;
    use hal_isreg::lm628::driver::{Lm628Driver, Load, Trajectory};
    use hal_isreg::units::{accel_word_from_deg_s2, signed_velocity_from_deg_s};
    let ts = SamplePeriod::DEFAULT;
    let (v, fwd) = signed_velocity_from_deg_s(-360.0, ts).unwrap();
    let a = accel_word_from_deg_s2(360.0, ts).unwrap();
    let mut bus = XtBus::with_defaults();
    let drv = Lm628Driver::new(bus.channel_ports(1).unwrap());
    drv.reset(&mut bus).unwrap();
    drv.port12(&mut bus).unwrap();
    drv.lfil(
        &mut bus,
        &FilterParams {
            kp: 10,
            ki: 0,
            kd: 0,
            il: 0,
            ds: 0,
        },
    )
    .unwrap();
    drv.udf(&mut bus).unwrap();
    let t = Trajectory {
        accel: Some(Load::absolute(a)),
        ..Trajectory::velocity(v, fwd)
    };
    drv.ltrj(&mut bus, &t).unwrap();
    drv.stt(&mut bus).unwrap();
    let mut samples_to_speed = None;
    for n in 1..=1280u32 {
        bus.sample();
        let c = bus.chip_mut(1).unwrap();
        let d = c.desired_position().wrapping_sub(c.actual_position());
        c.add_counts(d);
        if samples_to_speed.is_none() && c.desired_velocity_fp() == -(v as i32) {
            samples_to_speed = Some(n);
        }
    }
    // 419430 / 655 = 640.4 → at speed after 641 samples ≈ 1 s
    assert_eq!(samples_to_speed, Some(641));
    let p1 = drv.read_real_position(&mut bus).unwrap();
    for _ in 0..640 {
        bus.sample();
        let c = bus.chip_mut(1).unwrap();
        let d = c.desired_position().wrapping_sub(c.actual_position());
        c.add_counts(d);
    }
    let p2 = drv.read_real_position(&mut bus).unwrap();
    assert!((p2 - p1 + 4096).abs() <= 1, "{} counts in 1 s", p2 - p1);
}
