//! The external-setpoint mode (`Command::External`): `XC` from outside each cycle drives the
//! output stage; a non-finite, too large or out-of-range setpoint is that cycle's fault with
//! its reaction, and nothing non-finite reaches a DAC — on the emulated bus with the ideal
//! plant (`testkit::Plant`).

use firmware::{
    Command, CommandError, External, ExternalAxes, FaultKind, Firmware, FirmwareConfig, Mode,
    StateRecord,
};
use testkit::Plant;

const TOOL_DOWN: [f64; 5] = [0.0, 0.1, 0.1, std::f64::consts::FRAC_PI_2 - 0.2, 0.0];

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

/// A firmware in the Cartesian external mode at the tool-down pose.
fn cartesian(max_step_mm: f64) -> (Firmware, Plant) {
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    goto(&mut fw, &mut plant, TOOL_DOWN);
    fw.command(Command::External(External {
        axes: ExternalAxes::Cartesian,
        max_step_mm,
    }))
    .unwrap();
    let rec = plant.step(&mut fw);
    assert_eq!(
        rec.mode,
        Mode::External.code(),
        "{:?}",
        fw.fault_log().last()
    );
    (fw, plant)
}

/// Every DAC output is finite.
fn dacs_finite(plant: &Plant) {
    for ch in 0..5 {
        let v = plant.bus.dac_output_v(ch).unwrap();
        assert!(v.is_finite(), "DAC {ch}: {v}");
    }
}

/// One cycle with the setpoint `xc`, the DACs checked after it and one more plant sample.
fn step_with(fw: &mut Firmware, plant: &mut Plant, xc: [f64; 3]) -> StateRecord {
    fw.set_external_setpoint(xc).unwrap();
    let rec = plant.step(fw);
    dacs_finite(plant);
    rec
}

#[test]
fn cartesian_setpoints_move_the_tool() {
    let (mut fw, mut plant) = cartesian(1.0);
    let x0 = fw.record().x_mm;
    // 10 mm down in 0.1 mm steps (12 mm/s at 120 Hz), then hold
    let mut xc = x0;
    for _ in 0..100 {
        xc[2] -= 0.1;
        let rec = step_with(&mut fw, &mut plant, xc);
        assert_eq!(
            rec.mode,
            Mode::External.code(),
            "{:?}",
            fw.fault_log().last()
        );
        assert_eq!(rec.xc_mm, xc);
    }
    for _ in 0..120 {
        let rec = plant.step(&mut fw); // no new setpoint: the last one is held
        assert_eq!(rec.xc_mm, xc);
    }
    let x = plant.tool_mm();
    assert!(
        (x[2] - (x0[2] - 10.0)).abs() < 0.2,
        "z {} from {}",
        x[2],
        x0[2]
    );
    assert!((x[0] - x0[0]).abs() < 0.2 && (x[1] - x0[1]).abs() < 0.2);
}

/// The fault of the setpoint `bad` given after a few good cycles: its kind and value, the
/// mode `Fault`, finite DACs.
fn rejected(max_step_mm: f64, bad: impl Fn([f64; 3]) -> [f64; 3]) -> (FaultKind, f64) {
    let (mut fw, mut plant) = cartesian(max_step_mm);
    let x0 = fw.record().x_mm;
    for _ in 0..5 {
        step_with(&mut fw, &mut plant, x0);
    }
    let rec = step_with(&mut fw, &mut plant, bad(x0));
    assert_eq!(rec.mode, Mode::Fault.code());
    for v in rec.velocity_word {
        assert_eq!(v, 0, "no velocity word sent in the fault cycle");
    }
    for _ in 0..50 {
        let _ = plant.step(&mut fw);
        dacs_finite(&plant);
    }
    let e = *fw.fault_log().last().unwrap();
    assert_eq!(e.cycle, rec.cycle, "detected in the cycle of the setpoint");
    (e.kind, e.value)
}

#[test]
fn a_non_finite_setpoint_is_a_controller_fault() {
    let (kind, axis) = rejected(1.0, |x| [x[0], f64::NAN, x[2]]);
    assert_eq!((kind, axis), (FaultKind::Controller, 1.0));
    let (kind, axis) = rejected(1.0, |x| [x[0], x[1], f64::INFINITY]);
    assert_eq!((kind, axis), (FaultKind::Controller, 2.0));
}

#[test]
fn a_step_beyond_the_limit_is_a_speed_limit_fault() {
    let (kind, speed) = rejected(0.5, |x| [x[0] + 0.6, x[1], x[2]]);
    assert_eq!(kind, FaultKind::SpeedLimit);
    assert!((speed - 0.6 * 120.0).abs() < 1e-6, "{speed} mm/s");
}

#[test]
fn a_setpoint_outside_the_workspace_is_a_workspace_fault() {
    let cfg = FirmwareConfig::thesis_5_2();
    let z_max = cfg.limits.workspace_max_mm[2];
    let (kind, z) = rejected(1e6, |x| [x[0], x[1], z_max + 1.0]);
    assert_eq!((kind, z), (FaultKind::Workspace, z_max + 1.0));
}

#[test]
fn setpoints_outside_the_mode_and_bad_limits_are_refused() {
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    assert_eq!(
        fw.set_external_setpoint([0.0; 3]),
        Err(CommandError::WrongMode)
    );
    let _ = plant.step(&mut fw);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let r = fw.command(Command::External(External {
            axes: ExternalAxes::Cartesian,
            max_step_mm: bad,
        }));
        assert!(
            matches!(
                r,
                Err(CommandError::OutOfRange {
                    field: "max_step_mm",
                    ..
                })
            ),
            "{bad}: {r:?}"
        );
    }
}

#[test]
fn one_dof_setpoints_drive_joint_3() {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_1());
    fw.command(Command::External(External {
        axes: ExternalAxes::OneDofZ,
        max_step_mm: 0.5,
    }))
    .unwrap();
    let rec = plant.step(&mut fw);
    assert_eq!(
        rec.mode,
        Mode::External.code(),
        "{:?}",
        fw.fault_log().last()
    );
    let z0 = plant.tool_mm()[2];
    let x0 = rec.xc_mm[2];
    // X is downwards: +5 mm of X lowers the tool by 5 mm
    for n in 1..=50 {
        let rec = step_with(&mut fw, &mut plant, [0.0, 0.0, x0 + 0.1 * f64::from(n)]);
        assert_eq!(
            rec.mode,
            Mode::External.code(),
            "{:?}",
            fw.fault_log().last()
        );
    }
    for _ in 0..200 {
        let _ = plant.step(&mut fw);
    }
    let z = plant.tool_mm()[2];
    assert!((z0 - z - 5.0).abs() < 0.2, "tool went {} mm down", z0 - z);
    // a NaN X is refused like in the Cartesian mode
    let rec = step_with(&mut fw, &mut plant, [0.0, 0.0, f64::NAN]);
    assert_eq!(rec.mode, Mode::Fault.code());
    assert_eq!(fw.fault_log().last().unwrap().kind, FaultKind::Controller);
}

/// The §5.1 run of `Force1Dof::thesis_5_1` against a 50 N/mm table 5 mm below the tool: the
/// plant force of every cycle, with the built-in mode (`law = None`) or in the external mode
/// with `law` returning `XC`.
fn force_trace_5_1(law: Option<&mut firmware::ExternalLaw<'_>>, n: usize) -> Vec<f64> {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_1());
    plant.surface_z_mm = Some(plant.tool_mm()[2] - 5.0);
    plant.k_e_n_per_mm = 50.0;
    let period_ns = (fw.config().cycle_period_s * 1e9).round() as u64;
    let mut out = Vec::with_capacity(n);
    match law {
        None => {
            fw.command(Command::ForceZ1Dof(firmware::Force1Dof::thesis_5_1()))
                .unwrap();
            for _ in 0..n {
                let rec = plant.step(&mut fw);
                assert_eq!(rec.mode, Mode::ForceZ1Dof.code());
                out.push(plant.force_z_n());
            }
        }
        Some(law) => {
            fw.command(Command::External(External {
                axes: ExternalAxes::OneDofZ,
                max_step_mm: 1e3,
            }))
            .unwrap();
            for _ in 0..n {
                plant.step_with(|bus| *fw.cycle_with_law(bus, law), period_ns);
                assert_eq!(fw.record().mode, Mode::External.code());
                out.push(plant.force_z_n());
            }
        }
    }
    out
}

#[test]
fn an_external_law_equal_to_the_built_in_one_gives_the_same_loop() {
    use mrac::{AxisController, ForceLaw, LawInput};
    let n = (4.0 / 4.9e-3) as usize;
    let built_in = force_trace_5_1(None, n);
    // the built-in §5.1 law, outside the firmware: the mode's own axis on the mode's ramp
    let cmd = firmware::Force1Dof::thesis_5_1();
    let mut cfg = cmd.axis;
    cfg.force_filter = mrac::Iir::identity();
    let mut axis: Option<(AxisController, f64)> = None;
    let mut law = |inp: &firmware::ExternalInputs| {
        let (ax, x0) = axis.get_or_insert_with(|| {
            let x0 = inp.xc_mm[2];
            (AxisController::new(cfg, x0).unwrap(), x0)
        });
        let s = ForceLaw::step(
            ax,
            &LawInput {
                force_n: -inp.force_filtered_n[2],
                reference_force_n: ax.config().reference_force_n,
                x_desired_mm: *x0 + cmd.approach_speed_mm_s * (inp.t_s + inp.dt_s),
                dt_s: inp.dt_s,
            },
        );
        [0.0, 0.0, s.xc_mm]
    };
    let external = force_trace_5_1(Some(&mut law), n);
    assert!(*built_in.last().unwrap() < -5.0, "in contact");
    for (k, (a, b)) in built_in.iter().zip(&external).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "cycle {k}: {a} vs {b}");
    }
}
