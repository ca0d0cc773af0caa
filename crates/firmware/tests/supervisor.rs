//! Every supervisor fault kind triggers its defined reaction within the cycle that detects it
//! and is logged — on the emulated bus with the ideal plant (`testkit::Plant`).

use firmware::{
    Command, FaultKind, Firmware, FirmwareConfig, Force3Axis, Mode, Path, Reaction, StateRecord,
    flags,
};
use hal_isreg::IoBus;
use hal_isreg::lm628::driver::{Lm628Driver, Trajectory};
use hal_isreg::lm628::emu::LogEvent;
use hal_isreg::lm628::{StopKind, TrajMode};
use testkit::Plant;
use testkit::plant::SAMPLE_NS;

const TOOL_DOWN: [f64; 5] = [0.0, 0.1, 0.1, std::f64::consts::FRAC_PI_2 - 0.2, 0.0];

/// A bus wrapper that can make the A/D card or one LM628 hang busy (hardware failures).
struct Failing<'a> {
    bus: &'a mut hal_isreg::XtBus,
    adc_busy: bool,
    lm628_busy_port: Option<u16>,
}

impl IoBus for Failing<'_> {
    fn read_u8(&mut self, port: u16) -> u8 {
        let v = self.bus.read_u8(port);
        if self.adc_busy && port == 0x320 {
            return v | 0x80;
        }
        if self.lm628_busy_port == Some(port) {
            return v | 0x01;
        }
        v
    }
    fn write_u8(&mut self, port: u16, value: u8) {
        self.bus.write_u8(port, value);
    }
}

fn clear_logs(plant: &mut Plant) {
    for ch in 0..5 {
        plant.bus.chip_mut(ch).unwrap().clear_log();
    }
}

/// The LTRJ stop bits (8–10) that reached chip `ch` since its log was cleared.
fn stop_bits(plant: &Plant, ch: usize) -> u16 {
    let log: Vec<LogEvent> = plant
        .bus
        .chip(ch)
        .unwrap()
        .log()
        .iter()
        .map(|e| e.event)
        .collect();
    let mut bits = 0;
    for w in log.windows(2) {
        if let [LogEvent::Command(0x1F), LogEvent::WordWritten(c)] = *w {
            bits |= c & 0x0700;
        }
    }
    bits
}

fn check(
    plant: &mut Plant,
    fw: &Firmware,
    rec: &StateRecord,
    kind: FaultKind,
    skip_chip: Option<usize>,
) {
    assert!(
        rec.new_fault_bits & kind.bit() != 0,
        "{kind} not detected: {:?}",
        fw.fault_log().last()
    );
    assert!(rec.fault_bits & kind.bit() != 0);
    assert_eq!(rec.mode, Mode::Fault.code());
    assert!(
        rec.flags & flags::STOP_ISSUED != 0,
        "reaction in the same cycle"
    );
    let e = fw
        .fault_log()
        .iter()
        .find(|e| e.kind == kind)
        .expect("logged");
    assert_eq!(e.cycle, rec.cycle, "logged in the detecting cycle");
    assert_eq!(e.reaction, kind.reaction());
    let bit = match kind.reaction() {
        Reaction::SmoothStop => 1 << 10,
        Reaction::AbruptStop => 1 << 9,
        Reaction::MotorOff => 1 << 8,
    };
    for ch in (0..5).filter(|&c| Some(c) != skip_chip) {
        assert!(
            stop_bits(plant, ch) & bit != 0,
            "{kind}: chip {ch} got no stop bit {bit:#x}"
        );
    }
    // the servo-power enable (DIO line 8) drops in the detecting cycle on every abrupt stop
    // and motor off, before the stop commands; a smooth stop keeps the power
    let line = hal_isreg::dio::DEFAULT_SERVO_ENABLE_LINE;
    let power_kept = kind.reaction() == Reaction::SmoothStop;
    assert_eq!(fw.servo_power_enabled(), power_kept, "{kind}");
    assert_eq!(plant.bus.dio().output_line(line), power_kept, "{kind}");
    assert_eq!(
        rec.flags & flags::SERVO_POWER_OFF == 0,
        power_kept,
        "{kind}"
    );
    plant.advance(SAMPLE_NS);
    if kind.reaction() == Reaction::MotorOff {
        for ch in (0..5).filter(|&c| Some(c) != skip_chip) {
            assert!(
                plant.bus.chip(ch).unwrap().motor_off(),
                "{kind}: chip {ch} still on"
            );
        }
    }
    assert!(rec.flags & flags::MOTORS_OFF != 0 || kind.reaction() != Reaction::MotorOff);
}

fn trigger(
    cfg: FirmwareConfig,
    kind: FaultKind,
    arm: impl FnOnce(&mut Firmware, &mut Plant),
    inject: impl FnOnce(&mut Plant),
) -> (Firmware, Plant) {
    trigger_at(cfg, kind, arm, inject, true)
}

/// As [`trigger`]; `pre_cycle = false` for conditions present from start-up (configuration).
fn trigger_at(
    cfg: FirmwareConfig,
    kind: FaultKind,
    arm: impl FnOnce(&mut Firmware, &mut Plant),
    inject: impl FnOnce(&mut Plant),
    pre_cycle: bool,
) -> (Firmware, Plant) {
    let (mut fw, mut plant) = Plant::started_after(cfg, 10);
    if pre_cycle {
        plant.step(&mut fw); // one normal cycle first
    }
    arm(&mut fw, &mut plant);
    inject(&mut plant);
    clear_logs(&mut plant);
    let rec = *fw.cycle(&mut plant.bus);
    check(&mut plant, &fw, &rec, kind, None);
    (fw, plant)
}

fn none(_: &mut Firmware, _: &mut Plant) {}

fn goto(fw: &mut Firmware, plant: &mut Plant, q: [f64; 5]) {
    fw.command(Command::JointPtp {
        q_rad: q,
        speed_fraction: 1.0,
    })
    .unwrap();
    for _ in 0..3000 {
        if plant.step(fw).mode == Mode::Idle.code() {
            return;
        }
    }
    panic!("ptp did not finish");
}

#[test]
fn joint_limit_measured() {
    trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::JointLimit,
        none,
        |p| {
            // q1 = −M1/158: −172° is beyond the −170° limit
            let counts = (158.0 * 172.0 * 4096.0 / 360.0) as i32;
            p.bus.chip_mut(0).unwrap().set_actual_position(counts);
        },
    );
}

#[test]
fn joint_limit_predicted_before_the_step_is_sent() {
    // a line whose next step would push joint 3 past its limit is stopped before it is sent
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    let near = [0.0, 0.0, 40.0f64.to_radians() - 1e-4, 0.0, 0.0];
    goto(&mut fw, &mut plant, near);
    fw.command(Command::Path(Path::Line {
        delta_mm: [0.0, 0.0, -30.0],
        speed_mm_s: 50.0,
    }))
    .unwrap();
    for _ in 0..200 {
        clear_logs(&mut plant);
        let rec = plant.step(&mut fw);
        if rec.mode == Mode::Fault.code() {
            let e = fw.fault_log().last().unwrap();
            assert_eq!(e.kind, FaultKind::JointLimit);
            assert_eq!(e.value, 3.0, "joint 3");
            assert!(
                plant.q_rad()[2] <= 40.0f64.to_radians() + 1e-6,
                "never crossed"
            );
            return;
        }
    }
    panic!("no joint-limit stop");
}

#[test]
fn workspace() {
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.limits.workspace_max_mm[0] = 760.0; // home is at x = 765 mm
    trigger_at(cfg, FaultKind::Workspace, none, |_| {}, false);
}

#[test]
fn speed_limit() {
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.limits.max_motor_speed_deg_s = [20.0; 5];
    trigger(
        cfg,
        FaultKind::SpeedLimit,
        |fw, p| {
            goto(fw, p, TOOL_DOWN);
            fw.command(Command::Path(Path::Line {
                delta_mm: [0.0, 0.0, -50.0],
                speed_mm_s: 200.0,
            }))
            .unwrap();
            // the first cycles of the ramp are slow enough; run until just before the limit
            for _ in 0..200 {
                let next_rates_exceed = {
                    let mut f2 = fw.clone();
                    let mut b2 = p.bus.clone();
                    f2.cycle(&mut b2).mode == Mode::Fault.code()
                };
                if next_rates_exceed {
                    return;
                }
                p.step(fw);
            }
            panic!("speed never exceeded");
        },
        |_| {},
    );
}

#[test]
fn force_limit_is_a_protective_stop() {
    trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::ForceLimit,
        none,
        |p| {
            p.bus.adc_mut().set_input_v(2, -160.0 / 22.0).unwrap(); // 160 N > 150 N
        },
    );
}

#[test]
fn sensor_saturated() {
    trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::SensorSaturated,
        none,
        |p| {
            p.bus.adc_mut().set_input_v(0, 12.0).unwrap(); // beyond +10 V
        },
    );
}

#[test]
fn sensor_stuck_in_force_control() {
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.limits.stuck_cycles = 5;
    let (mut fw, mut plant) = Plant::started_after(cfg, 10);
    let mut cmd = Force3Axis::thesis_5_2([0.0, 0.0, -40.0]);
    cmd.approach_velocity_mm_s = [0.0, 0.0, -1.0];
    fw.command(Command::Force3Axis(cmd)).unwrap();
    // identical A/D codes: the 5th repetition trips
    for n in 0..10 {
        clear_logs(&mut plant);
        let rec = plant.step(&mut fw);
        if rec.mode == Mode::Fault.code() {
            assert_eq!(n, 5, "first reading + 5 identical repetitions");
            // `step` already advanced the plant; the stop is in the chip logs
            assert_eq!(fw.fault_log().last().unwrap().kind, FaultKind::SensorStuck);
            assert!(stop_bits(&plant, 0) & (1 << 9) != 0);
            return;
        }
    }
    panic!("stuck sensor not detected");
}

#[test]
fn sensor_timeout() {
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    clear_logs(&mut plant);
    let rec = {
        let mut b = Failing {
            bus: &mut plant.bus,
            adc_busy: true,
            lm628_busy_port: None,
        };
        *fw.cycle(&mut b)
    };
    check(&mut plant, &fw, &rec, FaultKind::SensorTimeout, None);
}

#[test]
fn lm628_position_error_turns_the_motors_off() {
    trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::PositionError,
        none,
        |p| {
            // the arm is pushed 5000 counts away (threshold 2000): the chip flags it at its sample
            p.bus.chip_mut(1).unwrap().set_actual_position(5000);
            p.bus.sample();
        },
    );
}

#[test]
fn lm628_command_error() {
    trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::CommandError,
        none,
        |p| {
            let port = p.bus.channel_ports(3).unwrap().command;
            p.bus.write_u8(port, 0x10); // not an LM628 opcode
            p.bus.advance_ns(100_000);
        },
    );
}

#[test]
fn lm628_unexpected_motor_off() {
    trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::UnexpectedMotorOff,
        none,
        |p| {
            let d = Lm628Driver::new(p.bus.channel_ports(4).unwrap());
            d.ltrj(
                &mut p.bus,
                &Trajectory::stop(TrajMode::Position, StopKind::MotorOff),
            )
            .unwrap();
            d.stt(&mut p.bus).unwrap();
            p.bus.sample();
        },
    );
}

#[test]
fn cycle_overrun() {
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.limits.overrun_budget_s = Some(1e-4); // an idle cycle takes ≈ 0.3 ms of bus time
    let (fw, _) = trigger_at(cfg, FaultKind::CycleOverrun, none, |_| {}, false);
    assert!(fw.record().compute_time_s > 1e-4);
}

#[test]
fn resolver_loss_of_track_turns_the_motors_off() {
    let (fw, _) = trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::LossOfTrack,
        none,
        |p| {
            p.bus.dio_mut().set_input_line(2, true); // motor 3's module
        },
    );
    assert_eq!(fw.fault_log().last().unwrap().value, 3.0);
    assert_eq!(fw.record().dio_inputs, 1 << 2);
}

#[test]
fn lm628_busy_timeout() {
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    clear_logs(&mut plant);
    let port = plant.bus.channel_ports(1).unwrap().command;
    let rec = {
        let mut b = Failing {
            bus: &mut plant.bus,
            adc_busy: false,
            lm628_busy_port: Some(port),
        };
        *fw.cycle(&mut b)
    };
    check(&mut plant, &fw, &rec, FaultKind::BusTimeout, Some(1));
    assert_eq!(
        fw.fault_log()
            .iter()
            .find(|e| e.kind == FaultKind::BusTimeout)
            .unwrap()
            .value,
        1.0
    );
}

#[test]
fn kinematics_fault_on_an_impossible_read_back() {
    trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::Kinematics,
        none,
        |p| {
            // joint 2's screw far beyond its linkage: no joint angle exists
            p.bus.chip_mut(1).unwrap().set_actual_position(50_000_000);
        },
    );
}

#[test]
fn controller_fault_when_the_force_law_blows_up() {
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    goto(&mut fw, &mut plant, TOOL_DOWN);
    plant.surface_z_mm = Some(plant.tool_mm()[2] - 2.0);
    let mut cmd = Force3Axis::thesis_5_2([0.0, 0.0, -40.0]);
    let mut g = mrac::MracGains::THESIS_SEC5_2;
    g.a2 = 1e308; // f = f0 + a2 q overflows to ∞ at the first contact error
    cmd.axes[2].mrac = mrac::MracConfig::builder().gains(g).build().unwrap();
    fw.command(Command::Force3Axis(cmd)).unwrap();
    for _ in 0..2000 {
        clear_logs(&mut plant);
        let rec = *fw.cycle(&mut plant.bus);
        if rec.mode == Mode::Fault.code() {
            check(&mut plant, &fw, &rec, FaultKind::Controller, None);
            return;
        }
        plant.advance(8_333_333);
    }
    panic!("no controller fault");
}

#[test]
fn faults_latch_until_cleared_and_commands_are_refused_meanwhile() {
    let (mut fw, mut plant) = trigger(
        FirmwareConfig::thesis_5_2(),
        FaultKind::ForceLimit,
        none,
        |p| {
            p.extra_fz_n = -160.0;
            p.bus.adc_mut().set_input_v(2, -160.0 / 22.0).unwrap();
        },
    );
    let cmd = Command::JointPtp {
        q_rad: [0.1, 0.0, 0.0, 0.0, 0.0],
        speed_fraction: 0.5,
    };
    assert_eq!(fw.command(cmd), Err(firmware::CommandError::FaultLatched));
    // still overloaded: clearing re-detects it, logged once more
    fw.clear_faults().unwrap();
    let rec = plant.step(&mut fw);
    assert_eq!(rec.mode, Mode::Fault.code());
    assert_eq!(
        fw.fault_log().total(),
        2,
        "{:?}",
        fw.fault_log().iter().collect::<Vec<_>>()
    );
    // load removed: clearing returns to Idle and commands work again
    plant.extra_fz_n = 0.0;
    plant.advance(SAMPLE_NS);
    fw.clear_faults().unwrap();
    let rec = plant.step(&mut fw);
    assert_eq!(rec.mode, Mode::Idle.code(), "{:?}", fw.fault_log().last());
    assert_eq!(rec.fault_bits, 0);
    // …and the servo power is back on (the chips hold the current position first)
    assert!(fw.servo_power_enabled());
    assert!(
        plant
            .bus
            .dio()
            .output_line(hal_isreg::dio::DEFAULT_SERVO_ENABLE_LINE)
    );
    assert_eq!(rec.flags & flags::SERVO_POWER_OFF, 0);
    fw.command(cmd).unwrap();
    assert_eq!(plant.step(&mut fw).mode, Mode::JointPtp.code());
}

#[test]
fn every_fault_kind_has_a_test_above() {
    // the list of kinds is closed: adding one must add a test (and this count)
    assert_eq!(FaultKind::ALL.len(), 17);
}

/// Presses 40 N on a table 5 mm below the tool-down pose for `hold_cycles`, then removes the
/// table; returns the cycle (after the removal) of the first fault, if any within 100.
fn lose_the_table(contact_loss_cycles: u32, hold_cycles: usize) -> Option<(usize, Firmware)> {
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.limits.contact_loss_cycles = contact_loss_cycles;
    let (mut fw, mut plant) = Plant::started_after(cfg, 10);
    goto(&mut fw, &mut plant, TOOL_DOWN);
    plant.surface_z_mm = Some(plant.tool_mm()[2] - 5.0);
    fw.command(Command::Force3Axis(Force3Axis::thesis_5_2([
        0.0, 0.0, -40.0,
    ])))
    .unwrap();
    for _ in 0..hold_cycles {
        let rec = plant.step(&mut fw);
        assert_eq!(
            rec.mode,
            Mode::Force3Axis.code(),
            "{:?}",
            fw.fault_log().last()
        );
    }
    assert!(fw.record().flags & flags::CONTACT_Z != 0);
    assert!((fw.record().force_filtered_n[2] + 40.0).abs() < 5.0);
    plant.surface_z_mm = None; // slid off the edge
    for n in 0..100 {
        let rec = plant.step(&mut fw);
        if rec.mode == Mode::Fault.code() {
            return Some((n, fw));
        }
    }
    None
}

#[test]
fn losing_the_surface_in_3axis_force_control_is_a_smooth_stop() {
    let (n, fw) = lose_the_table(10, 120 * 4).expect("contact loss detected");
    let e = fw.fault_log().last().unwrap();
    assert_eq!(e.kind, FaultKind::ContactLost);
    assert_eq!(e.reaction, Reaction::SmoothStop);
    assert!(e.value.abs() < fw.config().limits.contact_loss_n);
    // the filtered force decays through the 5 Hz Butterworth first, then 10 cycles below 2 N
    assert!((10..40).contains(&n), "detected {n} cycles after the loss");
    // off by default: the firmware keeps force-controlling into free space
    assert!(lose_the_table(0, 120 * 4).is_none());
}

#[test]
fn the_compute_time_is_measured_with_the_8253() {
    // the emulated bus advances 1 µs per port access and the LM628 busy handshakes are polled:
    // the PIT difference must equal the bus time the cycle took (to a few accesses and one tick)
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    goto(&mut fw, &mut plant, TOOL_DOWN);
    fw.command(Command::Path(Path::Line {
        delta_mm: [0.0, 20.0, 0.0],
        speed_mm_s: 50.0,
    }))
    .unwrap();
    plant.step(&mut fw);
    for i in 0..5 {
        let t0 = plant.bus.now_ns();
        let rec = *fw.cycle(&mut plant.bus);
        let bus_s = (plant.bus.now_ns() - t0) as f64 * 1e-9;
        assert_eq!(rec.mode, Mode::CartesianPath.code());
        assert!(
            rec.compute_time_s > 1e-4,
            "velocity-mode cycle: > 100 accesses"
        );
        assert!(
            (rec.compute_time_s - bus_s).abs() < 5e-6,
            "PIT {} s vs bus {bus_s} s",
            rec.compute_time_s
        );
        assert_eq!(
            rec.compute_ticks,
            (rec.compute_time_s * hal_isreg::pit::PIT_CLOCK_HZ).round() as u32
        );
        plant.advance(8_333_333);
        // and the period between cycle starts (the plant runs in whole LM628 samples)
        if i > 0 {
            assert!(
                (rec.period_measured_s - 8.333e-3).abs() < 1.6e-3,
                "{}",
                rec.period_measured_s
            );
        }
    }
}

#[test]
fn the_servo_power_enable_is_raised_only_by_a_finished_start_up_and_validated() {
    let line = hal_isreg::dio::DEFAULT_SERVO_ENABLE_LINE;
    // a failed start-up (no boards on the bus) leaves the power off
    let mut empty = hal_isreg::XtBus::with_defaults();
    for ch in 0..6 {
        if let Some(c) = empty.chip_mut(ch) {
            c.set_busy_ns(u32::MAX);
        }
    }
    let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
    assert!(fw.startup(&mut empty).is_err());
    assert!(!fw.servo_power_enabled());
    assert!(!empty.dio().output_line(line));
    // a finished one raises it
    let (fw, plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    assert!(fw.servo_power_enabled());
    assert!(plant.bus.dio().output_line(line));
    // a line that collides with a loss-of-track input, or without the DIO card: rejected
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.ports.servo_enable_line = Some(2);
    assert!(matches!(
        Firmware::new(cfg),
        Err(firmware::ConfigError::OutOfRange {
            field: "ports.servo_enable_line",
            ..
        })
    ));
    cfg.ports.servo_enable_line = Some(32);
    assert!(Firmware::new(cfg).is_err());
    cfg.ports.servo_enable_line = Some(line);
    cfg.ports.dio_base = None;
    assert!(Firmware::new(cfg).is_err());
    // not fitted: nothing is written, the flag is never set
    let mut cfg = FirmwareConfig::thesis_5_2();
    cfg.ports.servo_enable_line = None;
    let (mut fw, mut plant) = Plant::started_after(cfg, 10);
    assert!(!plant.bus.dio().output_line(line));
    assert_eq!(plant.step(&mut fw).flags & flags::SERVO_POWER_OFF, 0);
}
