//! A counting (per-thread) global allocator proves that start-up, commands and the control cycle allocate
//! nothing, in every mode (PTP, Cartesian path, 1-DOF and 3-axis force control, PID, faults).

use firmware::{Command, Firmware, FirmwareConfig, Force1Dof, Force3Axis, Path, StopKind};
use testkit::Plant;
use testkit::alloc::{allocations_here as allocs_here, count as counted};

#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

fn cycles(fw: &mut Firmware, plant: &mut Plant, n: usize) -> usize {
    let mut allocs = 0;
    for _ in 0..n {
        let before = allocs_here();
        let _ = fw.cycle(&mut plant.bus);
        allocs += allocs_here() - before;
        plant.advance((fw.config().cycle_period_s * 1e9) as u64);
    }
    allocs
}

#[test]
fn the_cycle_allocates_nothing_in_any_mode() {
    let mut plant = Plant::new();
    let (mut fw, a) = counted(|| Firmware::new(FirmwareConfig::thesis_5_2()).unwrap());
    assert_eq!(a, 0, "new");
    let (r, a) = counted(|| fw.startup(&mut plant.bus));
    r.unwrap();
    assert_eq!(a, 0, "startup");
    plant.advance(testkit::plant::SAMPLE_NS);

    let tool_down = [0.0, 0.1, 0.1, std::f64::consts::FRAC_PI_2 - 0.2, 0.0];
    let (r, a) = counted(|| {
        fw.command(Command::JointPtp {
            q_rad: tool_down,
            speed_fraction: 1.0,
        })
    });
    r.unwrap();
    assert_eq!(a, 0, "command");
    assert_eq!(cycles(&mut fw, &mut plant, 600), 0, "PTP");
    assert_eq!(fw.mode(), firmware::Mode::Idle);

    let circle = Path::Circle {
        center_offset_mm: [0.0, 30.0],
        sweep_rad: 3.0,
        speed_mm_s: 50.0,
    };
    fw.command(Command::Path(circle)).unwrap();
    assert_eq!(cycles(&mut fw, &mut plant, 200), 0, "path");
    assert_eq!(
        fw.mode(),
        firmware::Mode::CartesianPath,
        "{:?}",
        fw.fault_log().last()
    );
    fw.request_stop(StopKind::Smooth);
    assert_eq!(cycles(&mut fw, &mut plant, 2), 0, "stop");

    plant.surface_z_mm = Some(plant.tool_mm()[2] - 5.0);
    let mut f3 = Force3Axis::thesis_5_2([0.0, 0.0, -40.0]);
    f3.path = Some(Path::Line {
        delta_mm: [0.0, 20.0, 0.0],
        speed_mm_s: 50.0,
    });
    f3.path_delay_s = 0.5;
    fw.command(Command::Force3Axis(f3)).unwrap();
    assert_eq!(cycles(&mut fw, &mut plant, 700), 0, "3-axis force");
    assert_eq!(
        fw.mode(),
        firmware::Mode::Force3Axis,
        "{:?}",
        fw.fault_log().last()
    );
    assert!(fw.record().flags & firmware::flags::PATH_RUNNING != 0);
    let (r, a) = counted(|| fw.set_force_reference_n([0.0, 0.0, -30.0]));
    r.unwrap();
    assert_eq!(a, 0);
    assert_eq!(cycles(&mut fw, &mut plant, 10), 0, "reference change");

    // a fault and its reaction
    plant.bus.adc_mut().set_input_v(0, 12.0).unwrap();
    assert_eq!(cycles(&mut fw, &mut plant, 3), 0, "fault");
    assert_eq!(fw.mode(), firmware::Mode::Fault);

    // §5.1 at 4.9 ms
    let mut plant = Plant::new();
    let mut fw = Firmware::new(FirmwareConfig::thesis_5_1()).unwrap();
    fw.startup(&mut plant.bus).unwrap();
    plant.surface_z_mm = Some(plant.tool_mm()[2] - 5.0);
    fw.command(Command::ForceZ1Dof(Force1Dof::thesis_5_1()))
        .unwrap();
    assert_eq!(cycles(&mut fw, &mut plant, 1000), 0, "1-DOF force");
    assert_eq!(
        fw.mode(),
        firmware::Mode::ForceZ1Dof,
        "{:?}",
        fw.fault_log().last()
    );
}

#[test]
fn the_external_setpoint_mode_allocates_nothing() {
    use firmware::{External, ExternalAxes};
    let (mut fw, mut plant) = Plant::started_after(FirmwareConfig::thesis_5_2(), 10);
    let tool_down = [0.0, 0.1, 0.1, std::f64::consts::FRAC_PI_2 - 0.2, 0.0];
    fw.command(Command::JointPtp {
        q_rad: tool_down,
        speed_fraction: 1.0,
    })
    .unwrap();
    let _ = cycles(&mut fw, &mut plant, 600);
    let (r, a) = counted(|| {
        fw.command(Command::External(External {
            axes: ExternalAxes::Cartesian,
            max_step_mm: 1.0,
        }))
    });
    r.unwrap();
    assert_eq!(a, 0, "command");
    let mut xc = fw.record().x_mm;
    let mut allocs = 0;
    for _ in 0..100 {
        xc[2] -= 0.05;
        let (r, a) = counted(|| fw.set_external_setpoint(xc));
        r.unwrap();
        allocs += a + cycles(&mut fw, &mut plant, 1);
    }
    assert_eq!(allocs, 0, "external setpoints");
    assert_eq!(fw.mode(), firmware::Mode::External);
    // the fault of a NaN setpoint and its reaction
    fw.set_external_setpoint([f64::NAN; 3]).unwrap();
    assert_eq!(cycles(&mut fw, &mut plant, 3), 0, "fault");
    assert_eq!(fw.mode(), firmware::Mode::Fault);
}
