//! The hot paths allocate nothing: plant steps, contact, JR3, the clock, and the whole
//! emulated PC + plant tick loop (counting global allocator, per thread).

use twin::clock::Clock;
use twin::drive::{P_ONLY, init_channels, move_to};
use twin::environment::Surface;
use twin::jr3::{Jr3, Jr3Params};
use twin::plant::MotorAxis;
use twin::robot::RobotFile;
use twin::{Twin, TwinConfig};

#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

fn allocations(f: impl FnOnce()) -> usize {
    testkit::alloc::count(f).1
}

#[test]
fn plant_contact_jr3_and_clock_do_not_allocate() {
    let robot = RobotFile::irb6().unwrap();
    let mut axis = MotorAxis::new(robot.axes[2], 0.0);
    let mut s = Surface::new([0.0; 3], [0.0, 0.0, 1.0], 64.0);
    s.friction_coefficient = 0.3;
    let mut stick = s;
    stick.stick_stiffness_n_per_mm = 25.0;
    let mut jr3 = Jr3::new(Jr3Params::default(), 1);
    let mut clock = Clock::new();
    clock.add(50_000, 50_000).unwrap();
    clock.add(1_562_500, 1_562_500).unwrap();
    let n = allocations(|| {
        for i in 0..10_000 {
            axis.step_dac(1.0, 0.01, 5e-5);
            let c = s.contact(&[0.0, 0.0, -0.1], &[0.0, f64::from(i), 0.0]);
            let _ = stick.contact_with_stick(&[0.0, 1e-3 * f64::from(i), -0.1], &[0.0; 3]);
            let r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            let v = jr3.volts(&jr3.physical(&c.force_on_tool_n, &r));
            assert!(v[2].is_finite());
            clock.next_event();
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn twin_tick_loop_does_not_allocate() {
    let mut cfg = TwinConfig::new().unwrap();
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    let mut t = Twin::new(&cfg).unwrap();
    init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
    move_to(t.bus_mut(), 2, 2000, 3600.0, 36_000.0).unwrap();
    let t0 = t.bus().now_ns();
    let n = allocations(|| t.advance_to_ns(t0 + 200_000_000).unwrap());
    assert_eq!(n, 0);
}
