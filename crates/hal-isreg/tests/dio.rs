//! The DIO output protocol of the servo-power enable line: one port write per change, to the
//! port that holds the line, the other lines of that port kept from the shadow latch.

use hal_isreg::dio::{DEFAULT_DIO_BASE, DEFAULT_SERVO_ENABLE_LINE, DioDriver, DioError};
use hal_isreg::{IoBus, XtBus};

/// A bus that records every write and answers reads with 0.
#[derive(Default)]
struct Trace(Vec<(u16, u8)>);

impl IoBus for Trace {
    fn read_u8(&mut self, _port: u16) -> u8 {
        0
    }
    fn write_u8(&mut self, port: u16, value: u8) {
        self.0.push((port, value));
    }
}

#[test]
fn setting_one_output_line_writes_exactly_the_port_that_holds_it() {
    let d = DioDriver::new(DEFAULT_DIO_BASE);
    let mut bus = Trace::default();
    let mut latch = 0x0000_0300u32; // lines 8, 9 already high
    d.set_output_line(&mut bus, &mut latch, 10, true).unwrap();
    assert_eq!(bus.0, vec![(DEFAULT_DIO_BASE + 1, 0b0000_0111)]);
    assert_eq!(latch, 0x0000_0700);
    d.set_output_line(&mut bus, &mut latch, 8, false).unwrap();
    assert_eq!(bus.0[1], (DEFAULT_DIO_BASE + 1, 0b0000_0110));
    d.set_output_line(&mut bus, &mut latch, 31, true).unwrap();
    assert_eq!(bus.0[2], (DEFAULT_DIO_BASE + 3, 0x80));
    d.set_output_line(&mut bus, &mut latch, 0, true).unwrap();
    assert_eq!(bus.0[3], (DEFAULT_DIO_BASE, 0x01));
    assert_eq!(latch, 0x8000_0601);
    // a line the card does not have: typed error, nothing written, latch unchanged
    assert_eq!(
        d.set_output_line(&mut bus, &mut latch, 32, true),
        Err(DioError::NoSuchLine { line: 32 })
    );
    assert_eq!(bus.0.len(), 4);
    assert_eq!(latch, 0x8000_0601);
    assert!(
        DioError::NoSuchLine { line: 40 }
            .to_string()
            .contains("line 40")
    );
}

#[test]
fn the_emulated_card_latches_the_enable_line_and_it_reads_back_on_its_line() {
    let d = DioDriver::new(DEFAULT_DIO_BASE);
    let mut bus = XtBus::with_defaults();
    let mut latch = 0;
    assert!(!bus.dio().output_line(DEFAULT_SERVO_ENABLE_LINE));
    let t0 = bus.now_ns();
    d.set_output_line(&mut bus, &mut latch, DEFAULT_SERVO_ENABLE_LINE, true)
        .unwrap();
    // one bus access
    assert_eq!(bus.now_ns() - t0, 1_000);
    assert!(bus.dio().output_line(DEFAULT_SERVO_ENABLE_LINE));
    assert_eq!(bus.dio().outputs(), 1 << DEFAULT_SERVO_ENABLE_LINE);
    // the enable line is outside the loss-of-track inputs 0–4
    let lines = d.read_inputs(&mut bus);
    assert_eq!(lines & 0x1F, 0);
    assert_eq!(lines, 1 << DEFAULT_SERVO_ENABLE_LINE);
    d.set_output_line(&mut bus, &mut latch, DEFAULT_SERVO_ENABLE_LINE, false)
        .unwrap();
    assert!(!bus.dio().output_line(DEFAULT_SERVO_ENABLE_LINE));
    assert!(!bus.dio().output_line(200));
}
