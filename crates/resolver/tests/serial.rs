//! The 12-bit serial read-out: /CS latches, MSB first on falling SCLK edges, then zeros.

use resolver::{DataLine, ModuleParams, ResolverModule, SerialReadout};

/// An SPI mode-3 master (SCLK idles high, data sampled on the rising edge) reading `n` bits.
fn read_bits(
    dev: &mut SerialReadout,
    angle: u16,
    n: usize,
    mut between: impl FnMut(usize),
) -> Vec<bool> {
    assert_eq!(dev.data(), DataLine::HighZ);
    dev.set_cs(false, angle);
    let mut bits = Vec::new();
    for k in 0..n {
        dev.set_sclk(false);
        between(k);
        let d = dev.set_sclk(true);
        assert_ne!(d, DataLine::HighZ);
        bits.push(d == DataLine::High);
    }
    assert_eq!(dev.set_cs(true, 0), DataLine::HighZ);
    bits
}

#[test]
fn returns_the_latched_angle_msb_first_then_zeros() {
    for &angle in &[0u16, 1, 0x800, 0xABC, 0xFFF, 0x555, 2048 + 7] {
        let mut dev = SerialReadout::new();
        let bits = read_bits(&mut dev, angle, 16, |_| {});
        // Linux ad2s90 driver: two bytes, val = rx[0] << 4 | rx[1] >> 4.
        let byte = |b: &[bool]| b.iter().fold(0u16, |acc, &x| (acc << 1) | u16::from(x));
        let (rx0, rx1) = (byte(&bits[..8]), byte(&bits[8..]));
        assert_eq!((rx0 << 4) | (rx1 >> 4), angle);
        assert_eq!(rx1 & 0x0F, 0, "trailing bits are zeros");
        assert_eq!(bits[0], angle & 0x800 != 0, "MSB first");
    }
}

#[test]
fn more_clocks_give_zeros_and_upper_bits_are_ignored() {
    let mut dev = SerialReadout::new();
    let bits = read_bits(&mut dev, 0xFFFF, 24, |_| {});
    assert!(bits[..12].iter().all(|&b| b));
    assert!(bits[12..].iter().all(|&b| !b));
}

#[test]
fn module_latches_at_cs_while_the_converter_keeps_moving() {
    let mut m = ResolverModule::new(ModuleParams::default(), 1.0).unwrap();
    let latched = m.converter().angle_12bit();
    assert_eq!(m.serial_set_cs(false), DataLine::Low);
    let mut th = 1.0;
    let mut bits = 0u16;
    for _ in 0..12 {
        m.serial_set_sclk(false);
        // The shaft turns meanwhile (10 rev/s, 50 µs per bit).
        th += core::f64::consts::TAU * 10.0 * 50e-6;
        m.step(th, 50e-6).unwrap();
        let d = m.serial_set_sclk(true);
        bits = (bits << 1) | u16::from(d == DataLine::High);
    }
    m.serial_set_cs(true);
    assert_eq!(bits, latched);
    assert_ne!(m.converter().angle_12bit(), latched, "the counter moved on");
}
