//! The drivers on a non-emulated bus: a recording bus checks the exact byte stream (the bytes the
//! 1995 firmware put on the XT bus), and an empty bus (open bus, 0xFF = busy forever) shows
//! that every wait ends in a typed timeout instead of hanging.

use hal_isreg::IoBus;
use hal_isreg::adc::{AdcDriver, AdcError};
use hal_isreg::lm628::driver::{DriverError, Lm628Driver, Load, Trajectory};
use hal_isreg::lm628::{ChipPorts, FilterParams, StopKind, TrajMode};
use hal_isreg::pit::{PitDriver, PitMode};

const PORTS: ChipPorts = ChipPorts {
    command: 0x300,
    data: 0x301,
};

/// Records writes; status reads return `status`, data reads return `data`.
struct Recorder {
    writes: Vec<(u16, u8)>,
    status_reads: usize,
    status: u8,
    data: u8,
}

impl Recorder {
    fn new() -> Self {
        Self {
            writes: Vec::new(),
            status_reads: 0,
            status: 0x00,
            data: 0x00,
        }
    }
}

impl IoBus for Recorder {
    fn read_u8(&mut self, port: u16) -> u8 {
        if port == PORTS.command {
            self.status_reads += 1;
            self.status
        } else {
            self.data
        }
    }
    fn write_u8(&mut self, port: u16, value: u8) {
        self.writes.push((port, value));
    }
}

/// An empty XT bus: every read floats to 0xFF.
struct OpenBus;

impl IoBus for OpenBus {
    fn read_u8(&mut self, _port: u16) -> u8 {
        0xFF
    }
    fn write_u8(&mut self, _port: u16, _value: u8) {}
}

fn c(v: u8) -> (u16, u8) {
    (PORTS.command, v)
}
fn d(v: u8) -> (u16, u8) {
    (PORTS.data, v)
}

#[test]
fn ltrj_bytes_high_byte_first_with_handshake_per_word() {
    let mut bus = Recorder::new();
    let drv = Lm628Driver::new(PORTS);
    drv.ltrj(
        &mut bus,
        &Trajectory::position_move(0x0001_2345, 0x0006_789A, -2),
    )
    .unwrap();
    assert_eq!(
        bus.writes,
        vec![
            c(0x1F),
            d(0x00),
            d(0x2A),
            d(0x00),
            d(0x01),
            d(0x23),
            d(0x45),
            d(0x00),
            d(0x06),
            d(0x78),
            d(0x9A),
            d(0xFF),
            d(0xFF),
            d(0xFF),
            d(0xFE),
        ]
    );
    // one status poll before the command and before each of the 7 words
    assert_eq!(bus.status_reads, 8);
}

#[test]
fn lfil_mski_sbpa_stop_bytes() {
    let mut bus = Recorder::new();
    let drv = Lm628Driver::new(PORTS);
    let f = FilterParams {
        kp: 0x0102,
        ki: 0x0304,
        kd: 0x0506,
        il: 0x0708,
        ds: 3,
    };
    drv.lfil(&mut bus, &f).unwrap();
    drv.udf(&mut bus).unwrap();
    drv.mski(&mut bus, 0x0024).unwrap();
    drv.sbpa(&mut bus, 0x0001_0000).unwrap();
    drv.ltrj(
        &mut bus,
        &Trajectory::stop(TrajMode::Velocity { forward: true }, StopKind::Smooth),
    )
    .unwrap();
    let t = Trajectory {
        mode: TrajMode::Position,
        stop: None,
        accel: None,
        velocity: Some(Load::relative(5)),
        position: None,
    };
    drv.ltrj(&mut bus, &t).unwrap();
    assert_eq!(
        bus.writes,
        vec![
            c(0x1E),
            d(0x03),
            d(0x0F),
            d(0x01),
            d(0x02),
            d(0x03),
            d(0x04),
            d(0x05),
            d(0x06),
            d(0x07),
            d(0x08),
            c(0x04),
            c(0x1C),
            d(0x00),
            d(0x24),
            c(0x20),
            d(0x00),
            d(0x01),
            d(0x00),
            d(0x00),
            c(0x1F),
            d(0x1C), // velocity mode + forward + stop smoothly = 0x1C00
            d(0x00),
            c(0x1F),
            d(0x00),
            d(0x0C), // load velocity, relative
            d(0x00),
            d(0x00),
            d(0x00),
            d(0x05),
        ]
    );
}

#[test]
fn reads_assemble_msb_first() {
    let mut bus = Recorder::new();
    bus.data = 0x81;
    let drv = Lm628Driver::new(PORTS);
    assert_eq!(
        drv.read_real_position(&mut bus).unwrap(),
        0x8181_8181u32 as i32
    );
    assert_eq!(drv.read_real_velocity(&mut bus).unwrap(), 0x8181u16 as i16);
    assert_eq!(bus.writes, vec![c(0x0A), c(0x0B)]);
}

#[test]
fn empty_bus_times_out_with_typed_errors() {
    let mut bus = OpenBus;
    let mut drv = Lm628Driver::new(PORTS);
    drv.retry_budget = 1000;
    assert_eq!(
        drv.reset(&mut bus),
        Err(DriverError::BusyTimeout {
            port: 0x300,
            polls: 1000
        })
    );
    assert!(matches!(
        drv.read_signals(&mut bus),
        Err(DriverError::BusyTimeout { .. })
    ));
    // a bus that is never busy but never reports a finished reset
    let mut rec = Recorder::new();
    rec.status = 0x00;
    assert_eq!(
        drv.reset(&mut rec),
        Err(DriverError::ResetTimeout {
            port: 0x300,
            last_status: 0x00
        })
    );
    let mut adc = AdcDriver::new(0x320);
    adc.retry_budget = 10;
    assert_eq!(
        adc.read(&mut bus, 0),
        Err(AdcError::BusyTimeout {
            port: 0x320,
            polls: 10
        })
    );
    // range checks fire before anything is written
    let mut rec = Recorder::new();
    let bad = Trajectory::position_move(0x4000_0000, 1, 0);
    assert!(matches!(
        drv.ltrj(&mut rec, &bad),
        Err(DriverError::Value(_))
    ));
    assert!(rec.writes.is_empty());
    let e = drv.ltrj(&mut rec, &bad).unwrap_err();
    assert!(e.to_string().contains("outside the LM628 range"), "{e}");
}

#[test]
fn pit_driver_bytes() {
    let mut bus = Recorder::new();
    let pit = PitDriver::new(0x40);
    pit.program(&mut bus, 0, PitMode::RateGenerator, 0x1234);
    let _ = pit.read_counter(&mut bus, 0);
    assert_eq!(
        bus.writes,
        vec![(0x43, 0x34), (0x40, 0x34), (0x40, 0x12), (0x43, 0x00)]
    );
}
