//! Force control closed loop: §5.1 1-DOF along z, §5.2 3-axis (hold, slide, circle), the PID
//! baseline, online reference changes — firmware on the emulated bus, ideal motors, a linear
//! spring surface `F = kE (z − zE)` (3.2).

use firmware::{
    Axis, Command, Firmware, FirmwareConfig, Force1Dof, Force3Axis, Mode, Path, PidForce,
    StateRecord,
};
use testkit::Plant;

const TOOL_DOWN: [f64; 5] = [0.0, 0.1, 0.1, std::f64::consts::FRAC_PI_2 - 0.2, 0.0];

fn run(fw: &mut Firmware, plant: &mut Plant, cycles: usize) -> Vec<StateRecord> {
    let mut v = Vec::with_capacity(cycles);
    for _ in 0..cycles {
        let r = plant.step(fw);
        assert_ne!(
            r.mode,
            Mode::Fault.code(),
            "fault: {:?}",
            fw.fault_log().last()
        );
        v.push(r);
    }
    v
}

fn goto(fw: &mut Firmware, plant: &mut Plant, q: [f64; 5]) {
    fw.command(Command::JointPtp {
        q_rad: q,
        speed_fraction: 1.0,
    })
    .unwrap();
    for _ in 0..3000 {
        if plant.step(fw).mode == Mode::Idle.code() {
            plant.step(fw);
            return;
        }
    }
    panic!("ptp did not finish");
}

#[test]
fn force_1dof_converges_to_the_reference() {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_1());
    let z0 = plant.tool_mm()[2];
    plant.surface_z_mm = Some(z0 - 30.0);
    plant.k_e_n_per_mm = K_E;
    fw.command(Command::ForceZ1Dof(Force1Dof::thesis_5_1()))
        .unwrap();
    let n = (12.0 / 4.9e-3) as usize;
    let recs = run(&mut fw, &mut plant, n);
    let last = recs.last().unwrap();
    println!(
        "1dof: F {:?} fz {} xc {:?} f {:?} e {:?}",
        last.force_filtered_n,
        plant.force_z_n(),
        last.xc_mm,
        last.f_mm,
        last.e_n
    );
    assert!(last.flags & firmware::flags::CONTACT_Z != 0);
    assert!(
        (plant.force_z_n() + 10.0).abs() < 0.3,
        "plant force {}",
        plant.force_z_n()
    );
}

const K_E: f64 = 2.0;

#[test]
fn force_3axis_converges_to_the_reference() {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
    goto(&mut fw, &mut plant, TOOL_DOWN);
    let z0 = plant.tool_mm()[2];
    plant.surface_z_mm = Some(z0 - 20.0);
    plant.k_e_n_per_mm = K_E;
    fw.command(Command::Force3Axis(Force3Axis::thesis_5_2([
        0.0, 0.0, -40.0,
    ])))
    .unwrap();
    let recs = run(&mut fw, &mut plant, 120 * 12);
    let last = recs.last().unwrap();
    println!(
        "3ax: F {:?} fz {} xc {:?} x {:?}",
        last.force_filtered_n,
        plant.force_z_n(),
        last.xc_mm,
        plant.tool_mm()
    );
    assert!(
        (plant.force_z_n() + 40.0).abs() < 0.5,
        "plant force {}",
        plant.force_z_n()
    );
}

#[test]
fn force_1dof_online_reference_steps_are_tracked_without_jumps() {
    // Fig. 5.4: once in stable contact, fR steps 10 → 5 → 12 N
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_1());
    let z0 = plant.tool_mm()[2];
    plant.surface_z_mm = Some(z0 - 30.0);
    plant.k_e_n_per_mm = K_E;
    fw.command(Command::ForceZ1Dof(Force1Dof::thesis_5_1()))
        .unwrap();
    let per_s = (1.0 / 4.9e-3) as usize;
    run(&mut fw, &mut plant, 10 * per_s);
    for target in [5.0, 12.0] {
        fw.set_force_reference_n([0.0, 0.0, -target]).unwrap();
        let recs = run(&mut fw, &mut plant, 10 * per_s);
        // no jump of the commanded trajectory at the change (one cycle's step < 0.1 mm)
        let step = (recs[1].xc_mm[2] - recs[0].xc_mm[2]).abs();
        assert!(step < 0.1, "XC jumped by {step} mm");
        assert_eq!(
            recs[0].force_ref_n[2], target,
            "applied at the next cycle boundary"
        );
        assert!(
            (plant.force_z_n() + target).abs() < 0.3,
            "F = {} for fR = {target}",
            plant.force_z_n()
        );
    }
    // gain and impedance changes are bumpless too
    fw.set_impedance(Axis::Z, mrac::ImpedanceParams::new(1.0, 5.0, 3.0).unwrap())
        .unwrap();
    fw.set_gains(
        Axis::Z,
        mrac::MracConfig::builder()
            .reference_model(1.5, 5.0)
            .build()
            .unwrap(),
    )
    .unwrap();
    let recs = run(&mut fw, &mut plant, 4 * per_s);
    let step = (recs[1].xc_mm[2] - recs[0].xc_mm[2]).abs();
    assert!(
        step < 0.05,
        "XC jumped by {step} mm after an impedance/gain change"
    );
    assert!((plant.force_z_n() + 12.0).abs() < 0.3);
}

fn contact_3axis(path: Option<Path>) -> (Firmware, Plant, Vec<StateRecord>, [f64; 3]) {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
    goto(&mut fw, &mut plant, TOOL_DOWN);
    let start = plant.tool_mm();
    plant.surface_z_mm = Some(start[2] - 10.0);
    plant.k_e_n_per_mm = K_E;
    let mut cmd = Force3Axis::thesis_5_2([0.0, 0.0, -40.0]);
    cmd.path = path;
    cmd.path_delay_s = 8.0; // let the pressing force settle before the path starts
    fw.command(Command::Force3Axis(cmd)).unwrap();
    let recs = run(&mut fw, &mut plant, 120 * 18);
    (fw, plant, recs, start)
}

#[test]
fn force_3axis_slides_along_y_while_pressing() {
    // Fig. 5.5: press 40 N along z, then slide 100 mm along y at 100 mm/s
    let (_fw, plant, recs, start) = contact_3axis(Some(Path::Line {
        delta_mm: [0.0, 100.0, 0.0],
        speed_mm_s: 100.0,
    }));
    let p = plant.tool_mm();
    assert!(
        (p[1] - (start[1] + 100.0)).abs() < 0.5,
        "slid to y = {}",
        p[1]
    );
    assert!((p[0] - start[0]).abs() < 0.5);
    assert!(
        recs.iter()
            .any(|r| r.flags & firmware::flags::PATH_RUNNING != 0)
    );
    // the force holds during the slide (frictionless ideal surface) and at the end
    let sliding: Vec<_> = recs
        .iter()
        .filter(|r| r.flags & firmware::flags::PATH_RUNNING != 0)
        .collect();
    let worst = sliding
        .iter()
        .map(|r| (r.force_filtered_n[2] + 40.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1.0, "force error while sliding {worst} N");
    assert!((plant.force_z_n() + 40.0).abs() < 0.5);
}

#[test]
fn force_3axis_follows_a_circle_while_pressing() {
    // Fig. 5.8: a circle in the xy plane in contact
    let (_fw, plant, recs, start) = contact_3axis(Some(Path::Circle {
        center_offset_mm: [-30.0, 0.0],
        sweep_rad: 2.0 * std::f64::consts::PI,
        speed_mm_s: 50.0,
    }));
    let c = [start[0] - 30.0, start[1]];
    let running: Vec<_> = recs
        .iter()
        .filter(|r| r.flags & firmware::flags::PATH_RUNNING != 0)
        .collect();
    assert!(running.len() > 400);
    let worst = running
        .iter()
        .map(|r| ((r.x_mm[0] - c[0]).hypot(r.x_mm[1] - c[1]) - 30.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.3, "radius error {worst} mm");
    assert!((plant.force_z_n() + 40.0).abs() < 0.5);
}

#[test]
fn force_3axis_holds_a_force_vector() {
    // Fig. 5.6: Fr = (10, 10, −40) N against a surface that pushes back in x and y too
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
    goto(&mut fw, &mut plant, TOOL_DOWN);
    let start = plant.tool_mm();
    plant.surface_z_mm = Some(start[2] - 10.0);
    plant.k_e_n_per_mm = K_E;
    fw.command(Command::Force3Axis(Force3Axis::thesis_5_2([
        10.0, 10.0, -40.0,
    ])))
    .unwrap();
    // lateral "springs" (sticking friction) once in contact: F = kL (x − x_contact)
    let k_l = 1.0;
    let mut anchor: Option<[f64; 2]> = None;
    for _ in 0..120 * 20 {
        let p = plant.tool_mm();
        if plant.force_z_n() < -1.0 && anchor.is_none() {
            anchor = Some([p[0], p[1]]);
        }
        if let Some(a) = anchor {
            let _ = plant
                .bus
                .adc_mut()
                .set_input_v(0, k_l * (p[0] - a[0]) / 11.0);
            let _ = plant
                .bus
                .adc_mut()
                .set_input_v(1, k_l * (p[1] - a[1]) / 11.0);
        }
        let r = fw.cycle(&mut plant.bus).mode;
        assert_ne!(r, Mode::Fault.code(), "{:?}", fw.fault_log().last());
        plant.advance(8_333_333);
    }
    let f = fw.record().force_filtered_n;
    assert!(
        (f[0] - 10.0).abs() < 0.5 && (f[1] - 10.0).abs() < 0.5,
        "{f:?}"
    );
    assert!((f[2] + 40.0).abs() < 0.5, "{f:?}");
}

#[test]
fn pid_force_baseline_reaches_a_soft_surface_force() {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
    goto(&mut fw, &mut plant, TOOL_DOWN);
    plant.surface_z_mm = Some(plant.tool_mm()[2] - 10.0);
    plant.k_e_n_per_mm = 1.0;
    let gains = mrac::PidGains::new(0.05, 0.5, 0.0, 50.0, 0.0).unwrap();
    fw.command(Command::PidForce(PidForce {
        gains,
        reference_z_n: -10.0,
        approach_velocity_mm_s: -20.0,
        contact_threshold_n: 1.0,
    }))
    .unwrap();
    run(&mut fw, &mut plant, 120 * 15);
    assert!(
        (plant.force_z_n() + 10.0).abs() < 0.3,
        "F = {}",
        plant.force_z_n()
    );
}

fn impact_peak_n(speed_mm_s: f64) -> f64 {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_1());
    let z0 = plant.tool_mm()[2];
    plant.surface_z_mm = Some(z0 - 10.0);
    plant.k_e_n_per_mm = K_E;
    let mut cmd = Force1Dof::thesis_5_1();
    cmd.approach_speed_mm_s = speed_mm_s;
    fw.command(Command::ForceZ1Dof(cmd)).unwrap();
    let mut peak: f64 = 0.0;
    for _ in 0..(8.0 / 4.9e-3) as usize {
        plant.step(&mut fw);
        peak = peak.max(-plant.force_z_n());
    }
    assert!((plant.force_z_n() + 10.0).abs() < 0.5, "settles at 10 N");
    peak
}

#[test]
fn with_an_ideal_joint_contact_has_no_impact_impulse_at_either_speed() {
    // Fig. 4.5: the ideal joint follows the prescribed course to Fr without the impact impulse
    // that the joint model adds (and that grows with the approach speed, Fig. 5.4 — the full
    // plant of crates/sim has the joint dynamics; this ideal plant must not show it)
    let (p20, p40) = (impact_peak_n(20.0), impact_peak_n(40.0));
    println!("impact peaks: 20 mm/s {p20:.2} N, 40 mm/s {p40:.2} N");
    assert!(p20 < 10.3 && p40 < 10.3, "{p20} / {p40} N overshoot");
}

/// Runs §5.1 against a surface of stiffness `k_e`: (final force, fault kind if any).
fn run_1dof_on(k_e: f64, seconds: f64) -> (f64, Option<firmware::FaultKind>) {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_1());
    let z0 = plant.tool_mm()[2];
    plant.surface_z_mm = Some(z0 - 10.0);
    plant.k_e_n_per_mm = k_e;
    fw.command(Command::ForceZ1Dof(Force1Dof::thesis_5_1()))
        .unwrap();
    for _ in 0..(seconds / 4.9e-3) as usize {
        if plant.step(&mut fw).mode == Mode::Fault.code() {
            return (plant.force_z_n(), fw.fault_log().last().map(|e| e.kind));
        }
    }
    (plant.force_z_n(), None)
}

#[test]
fn the_thesis_stiff_table_behind_an_ideal_loop_is_unstable_and_the_force_limit_stops_it() {
    // SPEC "Contact stiffness": 64 N/mm behind an ideally stiff position loop with the 5 Hz
    // filter at 204 Hz is not stable; a softer contact (series compliance) is
    let (f8, fault8) = run_1dof_on(8.0, 20.0);
    assert!(
        fault8.is_none() && (f8 + 10.0).abs() < 0.2,
        "8 N/mm: {f8} N {fault8:?}"
    );
    let (f64_, fault64) = run_1dof_on(64.0, 20.0);
    assert_eq!(
        fault64,
        Some(firmware::FaultKind::ForceLimit),
        "64 N/mm ends at {f64_} N"
    );
    assert!(
        f64_ < -150.0,
        "the growing oscillation was stopped above the 150 N limit"
    );
}
