//! A counting global allocator proves that FK, IK, the Jacobian, the velocity step and the
//! transforms allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use kinematics::one_dof::OneDof;
use kinematics::{Irb6, VelocityConfig};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static ACTIVE: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: forwards to `System`; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ACTIVE.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ACTIVE.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCS.load(Ordering::SeqCst);
    ACTIVE.with(|a| a.set(true));
    let r = f();
    ACTIVE.with(|a| a.set(false));
    (r, ALLOCS.load(Ordering::SeqCst) - before)
}

#[test]
fn hot_paths_allocate_nothing() {
    let robot = Irb6::DEFAULT
        .with_tool_offset_mm([5.0, -3.0, 40.0])
        .unwrap();
    let cfg = VelocityConfig::DEFAULT;
    let q = [0.3, 0.1, 0.2, -0.4, 0.5];
    let du = [1.0, -2.0, 3.0, 0.01, 0.0, -0.02];
    let one = OneDof::default();
    let (ok, n) = count(|| {
        let mut ok = true;
        for k in 0..100 {
            let qk = q.map(|x| x + k as f64 * 1e-3);
            let pose = robot.fk(&qk).unwrap();
            let frame = robot.fk_frame(&qk).unwrap();
            let j = robot.jacobian(&qk).unwrap();
            let sols = robot.ik(&pose).unwrap();
            let near = robot.ik_nearest(&pose, &qk).unwrap();
            let step = robot.resolve_velocity(&qk, &du, &cfg).unwrap();
            // Singular configuration exercises the damped path.
            let sing = robot
                .resolve_joint_velocity(
                    &[0.0, 0.2, -std::f64::consts::FRAC_PI_2, 0.1, 0.0],
                    &du,
                    &cfg,
                )
                .unwrap();
            let m = robot.joint_rad_to_motor_deg(&qk).unwrap();
            let back = robot.motor_deg_to_joint_rad(&m).unwrap();
            let rates = robot.motor_rates_deg_s(&qk, &step.dq_rad_s).unwrap();
            let x = one
                .motor_rad_to_x_mm(one.x_mm_to_motor_rad(30.0).unwrap())
                .unwrap();
            // Error paths allocate nothing either.
            let e1 = robot.fk(&[f64::NAN; 5]).is_err();
            let e2 = robot
                .ik(&kinematics::Pose {
                    position_mm: [5000.0, 0.0, 0.0],
                    rpy_rad: [0.0; 3],
                })
                .is_err();
            ok &= sols.len() == 4
                && j[(5, 0)] == 1.0
                && frame.position_mm.x.is_finite()
                && near.within_limits
                && sing.dq_rad_s.iter().all(|v| v.is_finite())
                && back[0].is_finite()
                && rates[0].is_finite()
                && x.is_finite()
                && e1
                && e2;
        }
        ok
    });
    assert!(ok);
    assert_eq!(n, 0, "hot paths allocated {n} times");
}

#[test]
fn the_counter_counts() {
    let (v, n) = count(|| vec![1u8; 64]);
    assert_eq!(v.len(), 64);
    assert!(n >= 1, "the counting allocator must see a Vec allocation");
}
