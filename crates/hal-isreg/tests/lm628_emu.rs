//! LM628 emulator + driver: every command's effect, the status/signals values of the public
//! driver sequences (docs/reference/hardware.md C1–C3), PID formula, trajectory generator, stops, flags.

mod common;

use common::{bus_and_driver, init, run, run_following};
use hal_isreg::lm628::driver::{
    DriverError, Lm628Driver, Load, Trajectory, load_and_start, start_all_shared_cs,
};
use hal_isreg::lm628::emu::{
    AccelChangeRule, Arithmetic, CounterWrap, Lm628Config, LogEvent, Violation,
};
use hal_isreg::lm628::{FilterParams, StopKind, TrajMode, irq, opcode, signals, status};
use hal_isreg::{IoBus, XtBus, XtBusConfig};

const NO_FILTER: FilterParams = FilterParams {
    kp: 0,
    ki: 0,
    kd: 0,
    il: 0,
    ds: 0,
};

fn bus_with(cfg: Lm628Config) -> (XtBus, Lm628Driver) {
    let bus = XtBus::new(XtBusConfig {
        lm628: cfg,
        ..XtBusConfig::default()
    })
    .unwrap();
    let drv = Lm628Driver::new(bus.channel_ports(0).unwrap());
    (bus, drv)
}

fn wait_idle(bus: &mut XtBus, drv: &Lm628Driver) -> u8 {
    drv.wait_ready(bus).unwrap()
}

/// Status with the busy bit cleared by waiting.
fn settled_status(bus: &mut XtBus, drv: &Lm628Driver) -> u8 {
    wait_idle(bus, drv)
}

fn violations(bus: &XtBus, ch: usize) -> Vec<Violation> {
    bus.chip(ch)
        .unwrap()
        .violations()
        .iter()
        .filter_map(|e| match e.event {
            LogEvent::Violation(v) => Some(v),
            _ => None,
        })
        .collect()
}

#[test]
fn reset_state_and_status_sequence() {
    let (mut bus, drv) = bus_and_driver(0);
    let p = drv.ports;
    assert_eq!(bus.read_u8(p.command), status::AFTER_RESET);
    // dirty the chip, then RESET
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ki: 1,
            kd: 2,
            il: 3,
            ds: 1,
        },
    );
    run(&mut bus, 1);
    assert_eq!(bus.chip(0).unwrap().filter().kp, 10);
    bus.write_u8(p.command, opcode::RESET);
    let t_reset = bus.now_ns() - 1000;
    assert_eq!(bus.read_u8(p.command), 0x00, "status reads 0 during reset");
    bus.write_u8(p.command, opcode::PORT12); // ignored during reset
    assert!(violations(&bus, 0).contains(&Violation::AccessDuringReset));
    while bus.now_ns() < t_reset + 1_500_000 - 2000 {
        assert_eq!(bus.read_u8(p.command), 0x00);
    }
    bus.advance_ns(2000);
    assert_eq!(bus.read_u8(p.command), 0x84);
    let c = bus.chip(0).unwrap();
    assert!(c.output_is_8bit(), "PORT12 during reset must be ignored");
    assert_eq!(c.filter(), NO_FILTER);
    assert_eq!(c.filter_buffer(), NO_FILTER);
    assert_eq!(c.output_code(), 0x80);
    assert_eq!(c.interrupt_mask(), 0);
    assert_eq!(c.actual_position(), 0);
    // RSTI 0 → 0x80
    drv.rsti(&mut bus, 0).unwrap();
    assert_eq!(settled_status(&mut bus, &drv), 0x80);
    // masks are 0 after reset: a flag does not raise HI until MSKI enables it (erratum H3)
    let _ = bus.read_u8(p.data); // data read with no command: command error
    assert_eq!(settled_status(&mut bus, &drv) & status::COMMAND_ERROR, 2);
    assert!(!bus.chip(0).unwrap().hi());
    drv.mski(&mut bus, irq::COMMAND_ERROR).unwrap();
    wait_idle(&mut bus, &drv);
    assert!(bus.chip(0).unwrap().hi());
    assert_ne!(
        drv.read_signals(&mut bus).unwrap() & signals::HOST_INTERRUPT,
        0
    );
    drv.rsti(&mut bus, !irq::COMMAND_ERROR).unwrap();
    wait_idle(&mut bus, &drv);
    assert!(!bus.chip(0).unwrap().hi());
    assert_eq!(settled_status(&mut bus, &drv), 0x80);
}

#[test]
fn driver_reset_timeout_is_typed() {
    let (mut bus, mut drv) = bus_with(Lm628Config {
        reset_ns: 100_000_000,
        ..Lm628Config::default()
    });
    drv.retry_budget = 100;
    let e = drv.reset(&mut bus).unwrap_err();
    assert_eq!(
        e,
        DriverError::ResetTimeout {
            port: 0x300,
            last_status: 0
        }
    );
    assert!(e.to_string().contains("0x0300"));
    let (mut bus, mut drv) = bus_with(Lm628Config {
        busy_ns: 1_000_000_000,
        ..Lm628Config::default()
    });
    drv.retry_budget = 50;
    drv.command(&mut bus, opcode::LPEI).unwrap();
    assert_eq!(
        drv.write_word(&mut bus, 5),
        Err(DriverError::BusyTimeout {
            port: 0x300,
            polls: 50
        })
    );
}

#[test]
fn busy_writes_ignored_and_flagged() {
    let (mut bus, drv) = bus_and_driver(0);
    let p = drv.ports;
    drv.reset(&mut bus).unwrap();
    wait_idle(&mut bus, &drv);
    bus.write_u8(p.command, opcode::LPEI);
    let t_cmd = bus.now_ns() - 1000;
    // two data bytes while busy: ignored, no command error, violations recorded
    bus.write_u8(p.data, 0x00);
    bus.write_u8(p.data, 0x10);
    assert_eq!(
        violations(&bus, 0),
        vec![
            Violation::WriteWhileBusy { data_port: true },
            Violation::WriteWhileBusy { data_port: true }
        ]
    );
    // busy lasts exactly 20 µs of bus time
    let c = bus.chip(0).unwrap();
    assert_eq!(c.status_at(t_cmd + 19_999) & status::BUSY, 1);
    assert_eq!(c.status_at(t_cmd + 20_000) & status::BUSY, 0);
    assert_eq!(c.status_at(t_cmd + 20_000) & status::COMMAND_ERROR, 0);
    // the real word after the handshake is accepted
    drv.write_word(&mut bus, 0x0123).unwrap();
    assert_eq!(bus.chip(0).unwrap().error_threshold(), 0x0123);
    // read while busy returns the stale latch and does not advance the transfer
    drv.command(&mut bus, opcode::RDRP).unwrap();
    let stale = bus.read_u8(p.data);
    assert_eq!(stale, 0x23, "stale port latch = last byte on the bus");
    assert!(violations(&bus, 0).contains(&Violation::ReadWhileBusy));
    assert_eq!(drv.read_word(&mut bus).unwrap(), 0);
    assert_eq!(drv.read_word(&mut bus).unwrap(), 0);
}

#[test]
fn command_error_on_wrong_direction() {
    let (mut bus, drv) = bus_and_driver(0);
    let p = drv.ports;
    drv.reset(&mut bus).unwrap();
    drv.command(&mut bus, opcode::LFIL).unwrap();
    wait_idle(&mut bus, &drv);
    let _ = bus.read_u8(p.data); // read where a write is expected
    assert_ne!(settled_status(&mut bus, &drv) & status::COMMAND_ERROR, 0);
    assert!(violations(&bus, 0).contains(&Violation::ReadDuringWrite {
        opcode: opcode::LFIL
    }));
    drv.rsti(&mut bus, 0).unwrap(); // aborts the LFIL (violation) and clears the flag
    assert!(violations(&bus, 0).contains(&Violation::CommandAborted {
        opcode: opcode::LFIL
    }));
    assert_eq!(settled_status(&mut bus, &drv) & status::COMMAND_ERROR, 0);
    drv.command(&mut bus, opcode::RDRP).unwrap();
    wait_idle(&mut bus, &drv);
    bus.write_u8(p.data, 0x55); // write where a read is expected
    assert_ne!(settled_status(&mut bus, &drv) & status::COMMAND_ERROR, 0);
    assert!(violations(&bus, 0).contains(&Violation::WriteDuringRead {
        opcode: opcode::RDRP
    }));
    drv.rsti(&mut bus, 0).unwrap();
    drv.command(&mut bus, 0x10).unwrap(); // no such opcode
    assert_ne!(settled_status(&mut bus, &drv) & status::COMMAND_ERROR, 0);
    assert!(violations(&bus, 0).contains(&Violation::UnknownOpcode(0x10)));
    // without strict mode the chip behaves the same but records nothing
    let (mut bus, drv) = bus_with(Lm628Config {
        strict: false,
        ..Lm628Config::default()
    });
    drv.reset(&mut bus).unwrap();
    drv.command(&mut bus, 0x10).unwrap();
    assert_ne!(settled_status(&mut bus, &drv) & status::COMMAND_ERROR, 0);
    assert!(bus.chip(0).unwrap().violations().is_empty());
    assert_eq!(bus.chip(0).unwrap().violation_count(), 1);
}

/// Each command takes exactly its documented number of data words: after them, one more data
/// access is "data without command".
#[test]
fn command_byte_counts_and_log() {
    // (opcode, words written (None = read), count)
    let table: &[(u8, bool, usize, &[u16])] = &[
        (opcode::RESET, true, 0, &[]),
        (opcode::PORT8, true, 0, &[]),
        (opcode::PORT12, true, 0, &[]),
        (opcode::DFH, true, 0, &[]),
        (opcode::SIP, true, 0, &[]),
        (opcode::UDF, true, 0, &[]),
        (opcode::STT, true, 0, &[]),
        (opcode::LPEI, true, 1, &[0x0100]),
        (opcode::LPES, true, 1, &[0x0100]),
        (opcode::MSKI, true, 1, &[0x0000]),
        (opcode::RSTI, true, 1, &[0x0000]),
        (opcode::SBPA, true, 2, &[0x0000, 0x0100]),
        (opcode::SBPR, true, 2, &[0x0000, 0x0010]),
        (opcode::LFIL, true, 1, &[0x0000]),
        (opcode::LFIL, true, 2, &[0x0008, 40]),
        (opcode::LFIL, true, 5, &[0x000F, 1, 2, 3, 4]),
        (opcode::LTRJ, true, 1, &[0x0000]),
        (opcode::LTRJ, true, 5, &[0x000A, 0, 1000, 0, 100]),
        (opcode::LTRJ, true, 7, &[0x002A, 0, 10, 0, 1000, 0, 100]),
        (opcode::RDSIGS, false, 1, &[]),
        (opcode::RDIP, false, 2, &[]),
        (opcode::RDDP, false, 2, &[]),
        (opcode::RDRP, false, 2, &[]),
        (opcode::RDDV, false, 2, &[]),
        (opcode::RDRV, false, 1, &[]),
        (opcode::RDSUM, false, 1, &[]),
    ];
    for &(op, write, n, words) in table {
        let (mut bus, drv) = bus_and_driver(0);
        bus.chip_mut(0).unwrap().clear_log();
        drv.command(&mut bus, op).unwrap();
        if write {
            for &w in words {
                drv.write_word(&mut bus, w).unwrap();
            }
        } else {
            for _ in 0..n {
                drv.read_word(&mut bus).unwrap();
            }
        }
        if op == opcode::RESET {
            bus.advance_ns(1_500_000);
        }
        let c = bus.chip(0).unwrap();
        assert_eq!(c.violation_count(), 0, "op {op:#04x}");
        let log: Vec<LogEvent> = c.log().iter().map(|e| e.event).collect();
        assert_eq!(log.len(), 1 + n, "op {op:#04x}: {log:?}");
        assert_eq!(log[0], LogEvent::Command(op));
        for (i, ev) in log[1..].iter().enumerate() {
            match (write, ev) {
                (true, LogEvent::WordWritten(w)) => assert_eq!(*w, words[i]),
                (false, LogEvent::WordRead(_)) => {}
                other => panic!("op {op:#04x}: unexpected {other:?}"),
            }
        }
        // the command is over: one more data access is a violation
        wait_idle(&mut bus, &drv);
        if write {
            bus.write_word_msb_first(drv.ports.data, 0);
        } else {
            let _ = bus.read_word_msb_first(drv.ports.data);
        }
        let v = violations(&bus, 0);
        assert!(
            matches!(v.first(), Some(Violation::DataWithoutCommand { .. })),
            "op {op:#04x}: {v:?}"
        );
    }
}

/// Independent reference of the PID law of docs/reference/hardware.md §1.5 (saturating variant).
struct RefPid {
    f: FilterParams,
    integ: i64,
    dprev: i64,
    dterm: i64,
    dcount: u32,
}

impl RefPid {
    fn sat16(x: i64) -> i64 {
        x.clamp(-32768, 32767)
    }
    fn step(&mut self, raw: i64) -> (i64, u16) {
        let e = Self::sat16(raw);
        self.integ = (self.integ + e).clamp(-(1 << 23), (1 << 23) - 1);
        let il = i64::from(self.f.il);
        let iterm = Self::sat16(i64::from(self.f.ki) * (self.integ >> 8)).clamp(-il, il);
        if self.dcount == 0 {
            self.dterm = Self::sat16(i64::from(self.f.kd) * (e - self.dprev));
            self.dprev = e;
            self.dcount = u32::from(self.f.ds);
        } else {
            self.dcount -= 1;
        }
        let u = Self::sat16(Self::sat16(i64::from(self.f.kp) * e) + iterm + self.dterm);
        (u, (0x800 + (u >> 4)) as u16)
    }
}

/// Starts a zero-length position move so the motor is on and desired = 0.
fn motor_on_at_zero(bus: &mut XtBus, drv: &Lm628Driver) {
    drv.ltrj(bus, &Trajectory::position_move(100, 1000, 0))
        .unwrap();
    drv.stt(bus).unwrap();
}

#[test]
fn pid_matches_formula_scripted() {
    let f = FilterParams {
        kp: 50,
        ki: 20,
        kd: 300,
        il: 2000,
        ds: 2,
    };
    let (mut bus, drv) = bus_and_driver(0);
    init(&mut bus, &drv, f);
    motor_on_at_zero(&mut bus, &drv);
    let mut r = RefPid {
        f,
        integ: 0,
        dprev: 0,
        dterm: 0,
        dcount: 0,
    };
    // scripted actual positions: steps, ramps, a huge error (16-bit saturation), sign changes
    let mut script: Vec<i32> = vec![10, 10, 10, 25, -40, -40, 0, 7, 7, 7, 100_000];
    script.extend(std::iter::repeat_n(100_000, 300)); // drives the integrator into its clamp
    script.extend([-3, -3, 5, 9, 12, 0]);
    let mut d_held = Vec::new();
    for (n, &a) in script.iter().enumerate() {
        bus.chip_mut(0).unwrap().set_actual_position(a);
        run(&mut bus, 1);
        let c = bus.chip(0).unwrap();
        let (u, dac) = r.step(-i64::from(a));
        assert_eq!(i64::from(c.filter_output()), u, "sample {n}");
        assert_eq!(c.output_code(), dac, "sample {n}");
        assert_eq!(bus.dac_code(0), Some(dac));
        assert!(c.integral_term().abs() <= 2000);
        d_held.push(c.derivative_term());
        if n == 310 {
            // 300 samples of e = sat16(−100000) = −32768 exceed the 24-bit range
            assert_eq!(c.integrator(), -(1 << 23));
            assert_eq!(c.integral_term(), -2000);
        }
        if n == 0 {
            // hand-computed: e = −10; P = −500; I = 20·(−10 >> 8) = 20·(−1) = −20;
            // D = 300·(−10 − 0) = −3000; u = −3520; DAC = 0x800 − 220 = 1828
            assert_eq!(c.filter_output(), -3520);
            assert_eq!(c.output_code(), 1828);
        }
    }
    // derivative interval ds = 2: updated at samples 0, 3, 6, …, held in between
    assert_eq!(d_held[1], d_held[0]);
    assert_eq!(d_held[2], d_held[0]);
    assert_ne!(d_held[3], d_held[2]);
    assert_eq!(d_held[4], d_held[3]);
    assert_eq!(d_held[5], d_held[3]);
    // RDSUM returns the clamped I term
    assert_eq!(
        drv.read_integration_sum(&mut bus).unwrap(),
        bus.chip(0).unwrap().integral_term() as i16
    );
}

#[test]
fn integral_clamp_applies_to_product_not_accumulator() {
    let f = FilterParams {
        kp: 0,
        ki: 100,
        kd: 0,
        il: 500,
        ds: 0,
    };
    let (mut bus, drv) = bus_and_driver(0);
    init(&mut bus, &drv, f);
    motor_on_at_zero(&mut bus, &drv);
    bus.chip_mut(0).unwrap().set_actual_position(-1000); // e = +1000
    run(&mut bus, 50);
    let c = bus.chip(0).unwrap();
    assert_eq!(c.integrator(), 50_000, "accumulator is not clamped");
    assert_eq!(c.integral_term(), 500, "ki·(I>>8) = 100·195 clamped to il");
    assert_eq!(drv.read_integration_sum(&mut bus).unwrap(), 500);
}

#[test]
fn pid_saturation_and_wrapping() {
    let f = FilterParams {
        kp: 1000,
        ..NO_FILTER
    };
    for (arith, expect_u, expect_dac) in [
        (Arithmetic::Saturating, 32767, 0xFFF),
        // 1000·100 = 100000 → low 16 bits = 100000 − 131072 = −31072 → DAC 2048 − 1942
        (Arithmetic::Wrapping, -31072, 106),
    ] {
        let (mut bus, drv) = bus_with(Lm628Config {
            arithmetic: arith,
            ..Lm628Config::default()
        });
        init(&mut bus, &drv, f);
        motor_on_at_zero(&mut bus, &drv);
        bus.chip_mut(0).unwrap().set_actual_position(-100);
        run(&mut bus, 1);
        let c = bus.chip(0).unwrap();
        assert_eq!(c.filter_output(), expect_u, "{arith:?}");
        assert_eq!(c.output_code(), expect_dac, "{arith:?}");
    }
    // 8-bit port (no PORT12): DAC8 = 0x80 + (u >> 8)
    let (mut bus, drv) = bus_and_driver(0);
    drv.reset(&mut bus).unwrap();
    drv.lfil(
        &mut bus,
        &FilterParams {
            kp: 100,
            ..NO_FILTER
        },
    )
    .unwrap();
    drv.udf(&mut bus).unwrap();
    motor_on_at_zero(&mut bus, &drv);
    bus.chip_mut(0).unwrap().set_actual_position(-50); // u = 5000 → 0x80 + 19
    run(&mut bus, 1);
    assert_eq!(bus.chip(0).unwrap().output_code(), 0x80 + 19);
    assert_eq!(bus.dac_code(0), Some((0x80 + 19) << 4));
    drv.port12(&mut bus).unwrap();
    wait_idle(&mut bus, &drv);
    assert_eq!(bus.chip(0).unwrap().output_code(), 0x800 + (5000 >> 4));
    assert_eq!(
        drv.read_signals(&mut bus).unwrap() & signals::OUTPUT_8BIT,
        0
    );
}

#[test]
fn udf_double_buffering() {
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    run(&mut bus, 2);
    drv.lfil_selective(
        &mut bus,
        0x0008,
        &FilterParams {
            kp: 77,
            ..NO_FILTER
        },
    )
    .unwrap();
    run(&mut bus, 3);
    assert_eq!(bus.chip(0).unwrap().filter().kp, 10, "no UDF yet");
    assert_eq!(bus.chip(0).unwrap().filter_buffer().kp, 77);
    drv.udf(&mut bus).unwrap();
    wait_idle(&mut bus, &drv);
    assert_eq!(
        bus.chip(0).unwrap().filter().kp,
        10,
        "UDF waits for the sample"
    );
    run(&mut bus, 1);
    assert_eq!(bus.chip(0).unwrap().filter().kp, 77);
    assert_ne!(bus.chip(0).unwrap().signals() & signals::UDF_EXECUTED, 0);
    run(&mut bus, 1);
    assert_eq!(
        bus.chip(0).unwrap().signals() & signals::UDF_EXECUTED,
        0,
        "UDF-executed lasts one sample"
    );
}

#[test]
fn motor_off_forces_zero_code() {
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 100,
            ..NO_FILTER
        },
    );
    drv.ltrj(&mut bus, &Trajectory::position_move(2000, 100_000, 5000))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    run(&mut bus, 100); // motor does not follow: a big error, output far from 0x800
    assert_ne!(bus.dac_code(0), Some(0x800));
    drv.ltrj(
        &mut bus,
        &Trajectory::stop(TrajMode::Position, StopKind::MotorOff),
    )
    .unwrap();
    drv.stt(&mut bus).unwrap();
    run(&mut bus, 1);
    assert_eq!(bus.dac_code(0), Some(0x800));
    assert_eq!(bus.dac_output_v(0), Some(0.0));
    let s = settled_status(&mut bus, &drv);
    assert_ne!(s & status::MOTOR_OFF, 0);
    assert_ne!(s & status::TRAJECTORY_COMPLETE, 0);
    // while off, the desired position follows the actual one
    bus.chip_mut(0).unwrap().add_counts(321);
    run(&mut bus, 3);
    assert_eq!(drv.read_desired_position(&mut bus).unwrap(), 321);
    assert_eq!(bus.dac_code(0), Some(0x800));
    // an STT turns the motor back on
    drv.ltrj(&mut bus, &Trajectory::position_move(2000, 100_000, 321))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    run(&mut bus, 1);
    assert_eq!(settled_status(&mut bus, &drv) & status::MOTOR_OFF, 0);
}

#[test]
fn lpes_turns_motor_off_lpei_does_not() {
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    motor_on_at_zero(&mut bus, &drv);
    drv.lpei(&mut bus, 100).unwrap();
    bus.chip_mut(0).unwrap().set_actual_position(100);
    run(&mut bus, 1);
    assert_eq!(
        settled_status(&mut bus, &drv) & status::POSITION_ERROR,
        0,
        "|e| = 100 is not > 100"
    );
    bus.chip_mut(0).unwrap().set_actual_position(101);
    run(&mut bus, 1);
    let s = settled_status(&mut bus, &drv);
    assert_ne!(s & status::POSITION_ERROR, 0);
    assert_eq!(s & status::MOTOR_OFF, 0, "LPEI only flags");
    assert_eq!(
        drv.read_signals(&mut bus).unwrap() & signals::TURN_OFF_ON_ERROR,
        0
    );
    drv.rsti(&mut bus, 0).unwrap();
    drv.lpes(&mut bus, 100).unwrap();
    assert_ne!(
        drv.read_signals(&mut bus).unwrap() & signals::TURN_OFF_ON_ERROR,
        0
    );
    run(&mut bus, 1);
    let s = settled_status(&mut bus, &drv);
    assert_ne!(s & status::POSITION_ERROR, 0);
    assert_ne!(s & status::MOTOR_OFF, 0, "LPES turns the motor off");
    assert_eq!(bus.dac_code(0), Some(0x800));
    drv.lpei(&mut bus, 100).unwrap();
    assert_eq!(
        drv.read_signals(&mut bus).unwrap() & signals::TURN_OFF_ON_ERROR,
        0
    );
    assert!(matches!(
        drv.lpei(&mut bus, 0x8000),
        Err(DriverError::Value(_))
    ));
}

#[test]
fn wraparound_flag_both_widths() {
    let (mut bus, _) = bus_and_driver(0);
    let c = bus.chip_mut(0).unwrap();
    c.set_actual_position(i32::MAX - 1);
    c.add_counts(1);
    assert_eq!(c.flags() & status::WRAPAROUND, 0);
    c.add_counts(4);
    assert_eq!(c.actual_position(), i32::MIN + 3);
    assert_ne!(c.flags() & status::WRAPAROUND, 0);
    let (mut bus, _) = bus_with(Lm628Config {
        counter_wrap: CounterWrap::Bits31,
        ..Lm628Config::default()
    });
    let c = bus.chip_mut(0).unwrap();
    c.set_actual_position((1 << 30) - 1);
    c.add_counts(1);
    assert_eq!(c.actual_position(), -(1 << 30));
    assert_ne!(c.flags() & status::WRAPAROUND, 0);
    c.add_counts(-1);
    assert_eq!(c.actual_position(), (1 << 30) - 1);
}

/// The twin leaves out `add_counts(0)` (a converter step without counts): it must change
/// nothing, whatever the counter width and position.
#[test]
fn adding_zero_counts_changes_nothing() {
    for wrap in [CounterWrap::Bits32, CounterWrap::Bits31] {
        let (mut bus, _) = bus_with(Lm628Config {
            counter_wrap: wrap,
            ..Lm628Config::default()
        });
        let c = bus.chip_mut(0).unwrap();
        for start in [0, -5, (1 << 30) - 1, -(1 << 30), i32::MAX, i32::MIN] {
            c.set_actual_position(start);
            c.add_counts(3);
            let (pos, flags) = (c.actual_position(), c.flags());
            c.add_counts(0);
            assert_eq!(
                (c.actual_position(), c.flags()),
                (pos, flags),
                "{wrap:?} {start}"
            );
        }
    }
}

#[test]
fn index_capture_sip_rdip() {
    let (mut bus, drv) = bus_and_driver(0);
    drv.reset(&mut bus).unwrap();
    let seq = [(false, false), (true, false), (true, true), (false, true)];
    let mut t = 0u64;
    let feed = |bus: &mut XtBus, steps: i32, index_at: Option<i32>, t: &mut u64| {
        let c = bus.chip_mut(0).unwrap();
        let mut ph: i32 = c.actual_position().rem_euclid(4);
        for k in 0..steps.abs() {
            ph = (ph + steps.signum()).rem_euclid(4);
            let (a, b) = seq[ph as usize];
            *t += 1000;
            c.encoder_input(a, b, false, *t);
            if Some(k) == index_at {
                c.encoder_input(a, b, true, *t);
                c.encoder_input(a, b, false, *t);
            }
        }
    };
    // 4× decoding: 1000 A/B edges forward = 1000 counts, 400 back = −400
    feed(&mut bus, 1000, None, &mut t);
    assert_eq!(bus.chip(0).unwrap().actual_position(), 1000);
    feed(&mut bus, -400, None, &mut t);
    assert_eq!(bus.chip(0).unwrap().actual_position(), 600);
    // index without SIP: no capture
    feed(&mut bus, 8, Some(3), &mut t); // k=3 → position 604, phase 0 = A,B low
    assert_eq!(settled_status(&mut bus, &drv) & status::INDEX, 0);
    drv.sip(&mut bus).unwrap();
    assert_ne!(
        drv.read_signals(&mut bus).unwrap() & signals::ACQUIRE_INDEX,
        0
    );
    // index while A or B high is not recognised
    {
        let c = bus.chip_mut(0).unwrap();
        c.encoder_input(true, false, false, t); // 609, phase 1
        c.encoder_input(true, false, true, t);
        c.encoder_input(true, false, false, t);
    }
    assert_eq!(settled_status(&mut bus, &drv) & status::INDEX, 0);
    feed(&mut bus, 11, Some(6), &mut t); // from 609: k=6 → 616, phase 0
    let s = settled_status(&mut bus, &drv);
    assert_ne!(s & status::INDEX, 0);
    assert_eq!(drv.read_index_position(&mut bus).unwrap(), 616);
    assert_eq!(
        drv.read_signals(&mut bus).unwrap() & signals::ACQUIRE_INDEX,
        0
    );
    // an illegal transition (both lines change) gives no count and is counted
    let c = bus.chip_mut(0).unwrap();
    let p0 = c.actual_position();
    let (a, b) = seq[(p0.rem_euclid(4) as usize + 2) % 4];
    c.encoder_input(a, b, false, t);
    assert_eq!(c.actual_position(), p0);
    assert_eq!(c.encoder_errors(), 1);
}

/// Position-mode trapezoid with an ideal motor: area = distance, peak = loaded velocity,
/// velocity steps = loaded acceleration.
#[test]
fn trapezoid_area_peak_accel() {
    let (a, v, d) = (2000u32, 200_000u32, 20_000i32);
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    drv.ltrj(&mut bus, &Trajectory::position_move(a, v, d))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    let mut vel = Vec::new();
    let mut n = 0;
    loop {
        run_following(&mut bus, 0, 1);
        let c = bus.chip(0).unwrap();
        vel.push(i64::from(c.desired_velocity_fp()));
        n += 1;
        if c.flags() & status::TRAJECTORY_COMPLETE != 0 || n > 20_000 {
            break;
        }
    }
    let area: i64 = vel.iter().sum();
    assert_eq!(
        area,
        i64::from(d) << 16,
        "area under v(t) = distance (16.16)"
    );
    assert_eq!(*vel.iter().max().unwrap(), i64::from(v));
    let dv: Vec<i64> = vel.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(dv.iter().all(|x| x.abs() <= i64::from(a)));
    assert!(
        dv[..90].iter().all(|&x| x == i64::from(a)),
        "ramp at exactly a"
    );
    // analytic duration d/v + v/a = 6553.6 + 100 samples
    let t_expect = f64::from(d) * 65536.0 / f64::from(v) + f64::from(v) / f64::from(a);
    assert!(
        (vel.len() as f64 - t_expect).abs() <= 2.0,
        "{} vs {t_expect}",
        vel.len()
    );
    assert_eq!(drv.read_desired_position(&mut bus).unwrap(), d);
    assert_ne!(drv.read_signals(&mut bus).unwrap() & signals::ON_TARGET, 0);
    run_following(&mut bus, 0, 1);
    assert_eq!(drv.read_desired_velocity(&mut bus).unwrap(), 0);
}

#[test]
fn triangle_for_short_moves() {
    let (a, v, d) = (2000u32, 200_000u32, 200i32);
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    drv.ltrj(&mut bus, &Trajectory::position_move(a, v, -d))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    let mut vel = Vec::new();
    for _ in 0..400 {
        run_following(&mut bus, 0, 1);
        vel.push(i64::from(bus.chip(0).unwrap().desired_velocity_fp()));
    }
    let area: i64 = vel.iter().sum();
    assert_eq!(area, -(i64::from(d) << 16));
    let peak = -*vel.iter().min().unwrap();
    let ideal = (f64::from(a) * f64::from(d) * 65536.0).sqrt(); // 161 905
    assert!(peak < i64::from(v), "never reaches the velocity");
    assert!(
        (peak as f64 - ideal).abs() <= 2.0 * f64::from(a),
        "{peak} vs {ideal}"
    );
    let at_peak = vel.iter().filter(|&&x| -x >= peak - i64::from(a)).count();
    assert!(at_peak <= 4, "no flat top: {at_peak}");
    assert_eq!(bus.chip(0).unwrap().desired_position(), -d);
}

#[test]
fn velocity_mode_reaches_speed_at_accel() {
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    let t = Trajectory {
        accel: Some(Load::absolute(1000)),
        ..Trajectory::velocity(100_000, true)
    };
    drv.ltrj(&mut bus, &t).unwrap();
    drv.stt(&mut bus).unwrap();
    let mut pos_fp: i64 = 0;
    for n in 1..=150 {
        run_following(&mut bus, 0, 1);
        let v = i64::from(bus.chip(0).unwrap().desired_velocity_fp());
        assert_eq!(v, (1000 * n).min(100_000), "sample {n}");
        pos_fp += v;
    }
    assert_eq!(
        i64::from(bus.chip(0).unwrap().desired_position()),
        pos_fp >> 16
    );
    let sig = drv.read_signals(&mut bus).unwrap();
    assert_ne!(sig & signals::VELOCITY_MODE, 0);
    assert_ne!(sig & signals::FORWARD, 0);
    assert_eq!(
        sig & signals::ON_TARGET,
        0,
        "velocity mode is never 'on target' while running"
    );
    // reverse: decelerates through zero to −v at the same acceleration (no new accel load)
    drv.ltrj(&mut bus, &Trajectory::velocity(100_000, false))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 100);
    assert_eq!(bus.chip(0).unwrap().desired_velocity_fp(), 0);
    run_following(&mut bus, 0, 100);
    assert_eq!(bus.chip(0).unwrap().desired_velocity_fp(), -100_000);
    assert!(
        drv.read_desired_velocity(&mut bus).unwrap() < 0,
        "RDDV is signed"
    );
    assert_eq!(drv.read_signals(&mut bus).unwrap() & signals::FORWARD, 0);
    // RDRV: integer part of the actual velocity, ≈ −100000/65536 = −1.5 counts/sample
    let rv = drv.read_real_velocity(&mut bus).unwrap();
    assert!((-2..=-1).contains(&rv), "{rv}");
    // smooth stop: −a per sample to zero, then on target + trajectory complete
    drv.rsti(&mut bus, 0).unwrap();
    drv.ltrj(
        &mut bus,
        &Trajectory::stop(TrajMode::Velocity { forward: false }, StopKind::Smooth),
    )
    .unwrap();
    drv.stt(&mut bus).unwrap();
    for n in 1..=100 {
        run_following(&mut bus, 0, 1);
        assert_eq!(
            bus.chip(0).unwrap().desired_velocity_fp(),
            -100_000 + 1000 * n
        );
    }
    assert_ne!(
        settled_status(&mut bus, &drv) & status::TRAJECTORY_COMPLETE,
        0
    );
    assert_ne!(drv.read_signals(&mut bus).unwrap() & signals::ON_TARGET, 0);
}

#[test]
fn stops_smooth_and_abrupt() {
    for kind in [StopKind::Abrupt, StopKind::Smooth] {
        let (mut bus, drv) = bus_and_driver(0);
        init(
            &mut bus,
            &drv,
            FilterParams {
                kp: 10,
                ..NO_FILTER
            },
        );
        drv.ltrj(&mut bus, &Trajectory::position_move(1000, 100_000, 100_000))
            .unwrap();
        drv.stt(&mut bus).unwrap();
        run_following(&mut bus, 0, 200); // cruising at 100000
        drv.rsti(&mut bus, 0).unwrap();
        let p_before = bus.chip(0).unwrap().desired_position();
        drv.ltrj(&mut bus, &Trajectory::stop(TrajMode::Position, kind))
            .unwrap();
        drv.stt(&mut bus).unwrap();
        run_following(&mut bus, 0, 1);
        let c = bus.chip(0).unwrap();
        match kind {
            StopKind::Abrupt => {
                assert_eq!(c.desired_velocity_fp(), 0);
                assert_eq!(c.desired_position(), p_before, "frozen at once");
                assert_ne!(c.flags() & status::TRAJECTORY_COMPLETE, 0);
            }
            _ => {
                assert_eq!(c.desired_velocity_fp(), 99_000);
                run_following(&mut bus, 0, 98);
                assert_eq!(bus.chip(0).unwrap().desired_velocity_fp(), 1000);
                assert_eq!(
                    bus.chip(0).unwrap().flags() & status::TRAJECTORY_COMPLETE,
                    0
                );
                run_following(&mut bus, 0, 1);
                let c = bus.chip(0).unwrap();
                assert_eq!(c.desired_velocity_fp(), 0);
                assert_ne!(c.flags() & status::TRAJECTORY_COMPLETE, 0);
                // distance of the ramp-down: Σ (100000 − 1000 k), k = 1..100 → 4 950 000/65536
                let travelled = i64::from(c.desired_position() - p_before);
                assert!((travelled - 4_950_000 / 65_536).abs() <= 1, "{travelled}");
            }
        }
        assert!(!bus.chip(0).unwrap().is_moving());
    }
}

#[test]
fn stt_rejected_after_accel_change_in_motion() {
    for rule in [AccelChangeRule::AnyLoad, AccelChangeRule::ValueDiffers] {
        let (mut bus, drv) = bus_with(Lm628Config {
            accel_change: rule,
            ..Lm628Config::default()
        });
        init(
            &mut bus,
            &drv,
            FilterParams {
                kp: 10,
                ..NO_FILTER
            },
        );
        drv.ltrj(&mut bus, &Trajectory::position_move(1000, 100_000, 50_000))
            .unwrap();
        drv.stt(&mut bus).unwrap();
        run_following(&mut bus, 0, 50);
        // same acceleration reloaded during motion
        drv.ltrj(&mut bus, &Trajectory::position_move(1000, 100_000, 60_000))
            .unwrap();
        assert_ne!(
            drv.read_signals(&mut bus).unwrap() & signals::ACCEL_LOADED,
            0
        );
        drv.stt(&mut bus).unwrap();
        run_following(&mut bus, 0, 1);
        let err = settled_status(&mut bus, &drv) & status::COMMAND_ERROR != 0;
        let target = bus.chip(0).unwrap().target_position();
        match rule {
            AccelChangeRule::AnyLoad => {
                assert!(err, "any accel load while moving rejects the STT");
                assert_eq!(target, 50_000, "the rejected STT changes nothing");
                assert!(violations(&bus, 0).contains(&Violation::SttAccelChanged));
            }
            AccelChangeRule::ValueDiffers => {
                assert!(!err);
                assert_eq!(target, 60_000);
            }
        }
        // a different acceleration is rejected under both rules
        drv.rsti(&mut bus, 0).unwrap();
        drv.ltrj(&mut bus, &Trajectory::position_move(3000, 100_000, 70_000))
            .unwrap();
        drv.stt(&mut bus).unwrap();
        assert_ne!(settled_status(&mut bus, &drv) & status::COMMAND_ERROR, 0);
        // a velocity-only reload during motion is fine
        drv.rsti(&mut bus, 0).unwrap();
        let t = Trajectory {
            accel: None,
            ..Trajectory::position_move(0, 50_000, 70_000)
        };
        drv.ltrj(&mut bus, &t).unwrap();
        // (the pending accel load of the rejected STT is still buffered under AnyLoad)
        drv.stt(&mut bus).unwrap();
        let s = settled_status(&mut bus, &drv);
        // after the motion completes the STT is accepted (≤ 70000 counts at ≥ 0.76 c/sample)
        run_following(&mut bus, 0, 100_000);
        assert!(!bus.chip(0).unwrap().is_moving());
        drv.rsti(&mut bus, 0).unwrap();
        drv.stt(&mut bus).unwrap();
        run_following(&mut bus, 0, 1);
        assert_eq!(
            settled_status(&mut bus, &drv) & status::COMMAND_ERROR,
            0,
            "{rule:?} {s:#x}"
        );
    }
}

#[test]
fn relative_position_load() {
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    drv.ltrj(&mut bus, &Trajectory::position_move(5000, 300_000, 1000))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 2000);
    assert_eq!(bus.chip(0).unwrap().desired_position(), 1000);
    let t = Trajectory {
        mode: TrajMode::Position,
        stop: None,
        accel: None,
        velocity: Some(Load::relative((-100_000i32) as u32)),
        position: Some(Load::relative(500)),
    };
    drv.ltrj(&mut bus, &t).unwrap();
    drv.stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 1);
    let c = bus.chip(0).unwrap();
    assert_eq!(c.target_position(), 1500);
    assert_eq!(c.working_velocity(), 200_000);
    run_following(&mut bus, 0, 2000);
    assert_eq!(bus.chip(0).unwrap().desired_position(), 1500);
}

#[test]
fn dfh_keeps_error() {
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    drv.ltrj(&mut bus, &Trajectory::position_move(5000, 300_000, 1000))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    run(&mut bus, 2000);
    bus.chip_mut(0).unwrap().set_actual_position(300);
    drv.dfh(&mut bus).unwrap();
    assert_eq!(drv.read_real_position(&mut bus).unwrap(), 0);
    assert_eq!(drv.read_desired_position(&mut bus).unwrap(), 700);
}

#[test]
fn breakpoints_absolute_and_relative() {
    let (mut bus, drv) = bus_and_driver(0);
    init(
        &mut bus,
        &drv,
        FilterParams {
            kp: 10,
            ..NO_FILTER
        },
    );
    drv.sbpa(&mut bus, 500).unwrap();
    drv.ltrj(&mut bus, &Trajectory::position_move(2000, 100_000, 1000))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    let mut hit_at = None;
    for _ in 0..2000 {
        run_following(&mut bus, 0, 1);
        let c = bus.chip(0).unwrap();
        let hit = c.flags() & status::BREAKPOINT != 0;
        if hit && hit_at.is_none() {
            hit_at = Some(c.desired_position());
        }
        if !hit {
            assert!(c.desired_position() < 500, "flag late");
        }
    }
    let p = hit_at.expect("breakpoint reached");
    assert!((500..500 + 2).contains(&p), "{p}");
    // SBPR: relative to the target of the next move (target 3000 − 200 = 2800)
    drv.rsti(&mut bus, 0).unwrap();
    drv.ltrj(&mut bus, &Trajectory::position_move(2000, 100_000, 3000))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 1);
    drv.sbpr(&mut bus, -200).unwrap();
    assert_eq!(bus.chip(0).unwrap().breakpoint(), Some(2800));
    let mut hit_at = None;
    for _ in 0..3000 {
        run_following(&mut bus, 0, 1);
        let c = bus.chip(0).unwrap();
        if c.flags() & status::BREAKPOINT != 0 && hit_at.is_none() {
            hit_at = Some(c.desired_position());
        }
    }
    assert!((2800..2802).contains(&hit_at.unwrap()));
    assert!(matches!(
        drv.sbpa(&mut bus, 1 << 30),
        Err(DriverError::Value(_))
    ));
}

#[test]
fn stt_synchronises_channels() {
    let mut bus = XtBus::with_defaults();
    let chans = [0usize, 2, 4];
    let drvs: Vec<Lm628Driver> = chans
        .iter()
        .map(|&c| Lm628Driver::new(bus.channel_ports(c).unwrap()))
        .collect();
    for d in &drvs {
        init(
            &mut bus,
            d,
            FilterParams {
                kp: 10,
                ..NO_FILTER
            },
        );
    }
    run(&mut bus, 1);
    let loads = [
        (drvs[0], Trajectory::position_move(1000, 50_000, 3000)),
        (drvs[1], Trajectory::position_move(3000, 90_000, -8000)),
        (drvs[2], Trajectory::velocity(20_000, true)),
    ];
    let loads = [
        loads[0],
        loads[1],
        (
            loads[2].0,
            Trajectory {
                accel: Some(Load::absolute(500)),
                ..loads[2].1
            },
        ),
    ];
    load_and_start(&mut bus, &loads).unwrap();
    // the STTs took several hundred µs of bus time but no sample boundary: nothing moves yet
    for &c in &chans {
        assert_eq!(bus.chip(c).unwrap().desired_velocity_fp(), 0);
    }
    run(&mut bus, 1);
    let v: Vec<i32> = chans
        .iter()
        .map(|&c| bus.chip(c).unwrap().desired_velocity_fp())
        .collect();
    assert_eq!(v, vec![1000, -3000, 500], "all started in the same sample");
}

/// The sequences of the public LM629 drivers (docs/reference/hardware.md C1–C3) and their status values.
#[test]
fn public_driver_sequences() {
    let (mut bus, drv) = bus_and_driver(0);
    bus.chip_mut(0).unwrap().clear_log();
    // C3: RESET, poll for 0x84/0xC4, RSTI 0x0000, expect 0x80/0xC0
    drv.reset(&mut bus).unwrap();
    let log: Vec<LogEvent> = bus.chip(0).unwrap().log().iter().map(|e| e.event).collect();
    assert_eq!(
        log,
        vec![
            LogEvent::Command(opcode::RESET),
            LogEvent::Command(opcode::RSTI),
            LogEvent::WordWritten(0x0000)
        ]
    );
    assert_eq!(settled_status(&mut bus, &drv), 0x80);
    // init: PORT12, LFIL (control 0x000F: kp ki kd il), UDF
    drv.port12(&mut bus).unwrap();
    drv.lfil(
        &mut bus,
        &FilterParams {
            kp: 30,
            ki: 0,
            kd: 250,
            il: 0,
            ds: 0,
        },
    )
    .unwrap();
    drv.udf(&mut bus).unwrap();
    assert_eq!(settled_status(&mut bus, &drv), 0x80, "motor still off");
    // S2 example: LTRJ control 0x000A = velocity + position, absolute, then STT
    drv.command(&mut bus, opcode::LTRJ).unwrap();
    for w in [0x000A, 0x0002, 0x0000, 0x0000, 0x1000] {
        drv.write_word(&mut bus, w).unwrap();
    }
    drv.stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 1);
    assert_eq!(
        settled_status(&mut bus, &drv),
        0x00,
        "moving: no flags, motor on"
    );
    // accel was 0 from reset: the generator cannot move (documented); load one via 0x0020 only
    drv.command(&mut bus, opcode::LTRJ).unwrap();
    for w in [0x0020, 0x0000, 0x4000] {
        drv.write_word(&mut bus, w).unwrap();
    }
    // acceleration loaded while the generator is active → this STT is rejected
    drv.stt(&mut bus).unwrap();
    assert_eq!(settled_status(&mut bus, &drv), status::COMMAND_ERROR);
    // C1 Stop_Motion: LTRJ with bit 9 (abrupt) then STT; then the new accel is accepted
    drv.rsti(&mut bus, 0).unwrap();
    drv.command(&mut bus, opcode::LTRJ).unwrap();
    drv.write_word(&mut bus, 0x0200).unwrap();
    drv.stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 1);
    assert_eq!(settled_status(&mut bus, &drv), status::TRAJECTORY_COMPLETE);
    drv.rsti(&mut bus, 0).unwrap();
    // new target only (control 0x0002); the rejected acceleration is still buffered and used now
    drv.command(&mut bus, opcode::LTRJ).unwrap();
    for w in [0x0002, 0x0000, 0x1000] {
        drv.write_word(&mut bus, w).unwrap();
    }
    drv.stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 1);
    assert_eq!(bus.chip(0).unwrap().working_acceleration(), 0x4000);
    run_following(&mut bus, 0, 3000);
    assert_eq!(drv.read_real_position(&mut bus).unwrap(), 0x1000);
    assert_eq!(
        settled_status(&mut bus, &drv),
        status::TRAJECTORY_COMPLETE,
        "0x04 at the end"
    );
}

#[test]
fn hardware_reset_pin() {
    let (mut bus, drv) = bus_and_driver(0);
    init(&mut bus, &drv, FilterParams { kp: 5, ..NO_FILTER });
    bus.chip_mut(0).unwrap().add_counts(77);
    let t = bus.now_ns();
    bus.chip_mut(0).unwrap().hardware_reset(t);
    assert_eq!(bus.read_u8(drv.ports.command), 0x00);
    assert!(bus.chip(0).unwrap().in_reset(t + 1_499_999));
    assert!(!bus.chip(0).unwrap().in_reset(t + 1_500_000));
    bus.advance_ns(1_500_000);
    assert_eq!(bus.read_u8(drv.ports.command), 0x84);
    let c = bus.chip(0).unwrap();
    assert_eq!(c.actual_position(), 0, "position becomes home");
    assert_eq!(c.filter(), NO_FILTER);
    assert!(c.output_is_8bit());
    assert_eq!(
        c.log().last().map(|e| e.event),
        Some(LogEvent::HardwareReset)
    );
}

/// A 1024-line encoder (4096 counts/rev) with one index per revolution: successive captures
/// differ by an integer multiple of 4 × lines (docs/reference/hardware.md §1.4).
#[test]
fn index_captures_are_one_revolution_apart() {
    let (mut bus, drv) = bus_and_driver(0);
    drv.reset(&mut bus).unwrap();
    let seq = [(false, false), (true, false), (true, true), (false, true)];
    let mut captures = Vec::new();
    let mut phase = 0usize;
    let mut pos: i64 = 0;
    for _rev in 0..3 {
        drv.sip(&mut bus).unwrap();
        for _ in 0..4096 {
            phase = (phase + 1) % 4;
            pos += 1;
            let (a, b) = seq[phase];
            let t = bus.now_ns();
            // the marker sits at angle 0 of each revolution (pos ≡ 100 mod 4096, A = B = 0)
            let idx = pos.rem_euclid(4096) == 100;
            bus.chip_mut(0).unwrap().encoder_input(a, b, idx, t);
        }
        captures.push(drv.read_index_position(&mut bus).unwrap());
    }
    assert_eq!(captures, vec![100, 100 + 4096, 100 + 2 * 4096]);
    assert_eq!(bus.chip(0).unwrap().encoder_errors(), 0);
}

/// One STT byte on a (configured) shared-CS port reaches every chip in the same bus cycle.
#[test]
fn one_stt_on_shared_cs_starts_all_chips() {
    let mut bus = XtBus::new(XtBusConfig {
        broadcast_command_port: Some(0x30F),
        ..XtBusConfig::default()
    })
    .unwrap();
    let drvs: Vec<Lm628Driver> = (0..5)
        .map(|c| Lm628Driver::new(bus.channel_ports(c).unwrap()))
        .collect();
    for (i, d) in drvs.iter().enumerate() {
        init(
            &mut bus,
            d,
            FilterParams {
                kp: 10,
                ..NO_FILTER
            },
        );
        d.ltrj(
            &mut bus,
            &Trajectory::position_move(1000 * (i as u32 + 1), 90_000, 5000),
        )
        .unwrap();
    }
    for c in 0..6 {
        bus.chip_mut(c).unwrap().clear_log();
    }
    start_all_shared_cs(&mut bus, &drvs, 0x30F).unwrap();
    let t: Vec<u64> = (0..6)
        .map(|c| {
            let e = bus.chip(c).unwrap().log().last().unwrap();
            assert_eq!(e.event, LogEvent::Command(opcode::STT));
            e.t_ns
        })
        .collect();
    assert!(t.iter().all(|&x| x == t[0]), "same bus cycle: {t:?}");
    run(&mut bus, 1);
    for (i, _) in drvs.iter().enumerate() {
        assert_eq!(
            bus.chip(i).unwrap().desired_velocity_fp(),
            1000 * (i as i32 + 1)
        );
    }
    assert_eq!(bus.violation_count(), 0);
    // the broadcast port must not overlap a device
    let e = XtBus::new(XtBusConfig {
        broadcast_command_port: Some(0x302),
        ..XtBusConfig::default()
    });
    assert!(matches!(e, Err(hal_isreg::BusConfigError::Overlap { .. })));
}

/// The C1 driver's (FilippoPardini/Robot_PID_controller `lm629.lib`) Wakeup_Robot,
/// Drive_Forward, Change_Current_Move_Velocity and Sleep_Robot sequences, replayed byte for
/// byte through the driver on two chips, with the status values that library tests for.
#[test]
fn c1_wakeup_drive_and_stop_sequence() {
    let mut bus = XtBus::with_defaults();
    let d = [
        Lm628Driver::new(bus.channel_ports(0).unwrap()),
        Lm628Driver::new(bus.channel_ports(1).unwrap()),
    ];
    // Hardware_Reset: RST pulse, 2 ms, status must be 0x84/0xC4; MSKI 0, RSTI 0 → 0x80/0xC0
    for (ch, drv) in d.iter().enumerate() {
        let t = bus.now_ns();
        bus.chip_mut(ch).unwrap().hardware_reset(t);
        bus.advance_ns(2_000_000);
        assert_eq!(drv.read_status(&mut bus), 0x84);
        drv.mski(&mut bus, 0x00).unwrap();
        drv.rsti(&mut bus, 0x00).unwrap();
        assert_eq!(drv.wait_ready(&mut bus).unwrap(), 0x80);
    }
    // Software_Reset: RESET, 2 ms, MSKI 0, RSTI 0
    for drv in &d {
        bus.write_u8(drv.ports.command, opcode::RESET);
    }
    bus.advance_ns(2_000_000);
    for drv in &d {
        drv.mski(&mut bus, 0).unwrap();
        drv.rsti(&mut bus, 0).unwrap();
        assert_eq!(drv.wait_ready(&mut bus).unwrap(), 0x80);
    }
    // Update_Filter(0x0F) with C1's tuning Ds=2, Kp=10, Ki=0, Kd=1000, Ii=1000, then UDF
    let f = FilterParams {
        kp: 10,
        ki: 0,
        kd: 1000,
        il: 1000,
        ds: 2,
    };
    for drv in &d {
        drv.port12(&mut bus).unwrap(); // ISREG-2 addition (12-bit DAC)
        drv.lfil_selective(&mut bus, 0x020F, &f).unwrap();
        drv.udf(&mut bus).unwrap();
    }
    // Relative_Position_Move(LMB, …): control word 0x002B (accel, vel, pos; pos relative)
    for (i, drv) in d.iter().enumerate() {
        let t = Trajectory {
            position: Some(Load::relative(if i == 0 { 3000 } else { -3000 })),
            ..Trajectory::position_move(400, 80_000, 0)
        };
        assert_eq!(t.control_word(), 0x002B);
        drv.ltrj(&mut bus, &t).unwrap();
    }
    hal_isreg::lm628::driver::start_all(&mut bus, &d).unwrap();
    run_following(&mut bus, 0, 1);
    for drv in &d {
        assert_eq!(drv.wait_ready(&mut bus).unwrap(), 0x00, "moving, motor on");
    }
    // Wait_Robot_OnTarget: status bit 2 on both
    for _ in 0..4000 {
        run_following(&mut bus, 0, 1);
        let c1 = bus.chip_mut(1).unwrap();
        let e = c1.desired_position().wrapping_sub(c1.actual_position());
        c1.add_counts(e);
    }
    for drv in &d {
        assert_eq!(
            drv.wait_ready(&mut bus).unwrap(),
            status::TRAJECTORY_COMPLETE
        );
    }
    assert_eq!(d[0].read_real_position(&mut bus).unwrap(), 3000);
    assert_eq!(d[1].read_real_position(&mut bus).unwrap(), -3000);
    // Drive_Forward: RSTI 0, LTRJ velocity mode with accel + vel (0x1828 / 0x0828), STT
    for (i, drv) in d.iter().enumerate() {
        drv.rsti(&mut bus, 0).unwrap();
        let t = Trajectory {
            accel: Some(Load::absolute(400)),
            ..Trajectory::velocity(60_000, i == 0)
        };
        assert_eq!(t.control_word(), if i == 0 { 0x1828 } else { 0x0828 });
        drv.ltrj(&mut bus, &t).unwrap();
    }
    hal_isreg::lm628::driver::start_all(&mut bus, &d).unwrap();
    run_following(&mut bus, 0, 300);
    for (i, drv) in d.iter().enumerate() {
        assert_eq!(drv.wait_ready(&mut bus).unwrap(), 0x00);
        let sig = drv.read_signals(&mut bus).unwrap();
        // Is_Velocity_Mode: high byte bit 3
        assert_ne!((sig >> 8) & (1 << 3), 0);
        assert_eq!((sig >> 8) & (1 << 4) != 0, i == 0, "forward bit");
    }
    // Change_Current_Move_Velocity: velocity only (0x1808), no accel → accepted while moving
    let t = Trajectory::velocity(30_000, true);
    assert_eq!(t.control_word(), 0x1808);
    d[0].ltrj(&mut bus, &t).unwrap();
    d[0].stt(&mut bus).unwrap();
    run_following(&mut bus, 0, 200);
    assert_eq!(
        d[0].wait_ready(&mut bus).unwrap() & status::COMMAND_ERROR,
        0
    );
    assert_eq!(bus.chip(0).unwrap().desired_velocity_fp(), 30_000);
    // Sleep_Robot: Stop_Motion(LMB, 9) = LTRJ 0x0200 + STT
    for drv in &d {
        drv.command(&mut bus, opcode::LTRJ).unwrap();
        drv.write_word(&mut bus, 1 << 9).unwrap();
    }
    hal_isreg::lm628::driver::start_all(&mut bus, &d).unwrap();
    run_following(&mut bus, 0, 1);
    for ch in 0..2 {
        assert_eq!(bus.chip(ch).unwrap().desired_velocity_fp(), 0);
        assert_ne!(
            bus.chip(ch).unwrap().flags() & status::TRAJECTORY_COMPLETE,
            0
        );
    }
    assert_eq!(bus.violation_count(), 0);
}
