//! The scripted reference run exercises what it claims: contact in both force laws, the
//! slide, the PID baseline and a protective stop.

use firmware::{FaultKind, Mode, flags};

#[test]
fn the_reference_run_reaches_every_stage_it_names() {
    let (mut modes, mut contact3, mut contact1, mut path, mut overload) = (0u32, 0, 0, 0, false);
    let mut pressed_n: f64 = 0.0;
    testkit::reference::run_observed(&mut |r| {
        modes |= 1 << r.mode;
        if r.mode == Mode::Force3Axis.code() && r.flags & flags::CONTACT_Z != 0 {
            contact3 += 1;
            pressed_n = pressed_n.min(r.force_filtered_n[2]);
        }
        if r.mode == Mode::ForceZ1Dof.code() && r.flags & flags::CONTACT_Z != 0 {
            contact1 += 1;
        }
        if r.flags & flags::PATH_RUNNING != 0 {
            path += 1;
        }
        overload |= r.new_fault_bits & FaultKind::ForceLimit.bit() != 0;
    })
    .unwrap();
    for m in [
        Mode::Idle,
        Mode::JointPtp,
        Mode::Force3Axis,
        Mode::Stopped,
        Mode::PidForce,
        Mode::Fault,
        Mode::ForceZ1Dof,
    ] {
        assert!(modes & (1 << m.code()) != 0, "{m:?} never ran");
    }
    assert!(
        contact3 > 300 && path > 100,
        "3-axis contact {contact3}, path {path}"
    );
    assert!(pressed_n < -35.0, "pressed {pressed_n} N");
    assert!(contact1 > 500, "1-DOF contact {contact1}");
    assert!(overload, "the force limit never tripped");
}
