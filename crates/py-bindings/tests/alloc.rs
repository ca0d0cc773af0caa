//! A counting global allocator proves that the batch engine and the row kernels behind the
//! batched Python calls allocate nothing per row: a single-thread batch allocates nothing at
//! all, and a multi-thread batch allocates the same fixed amount (chunk table, thread spawn)
//! for 10^3 and 10^5 rows. (The Python layer then allocates only the result arrays.)

use irb6_py::kin::{fk_jacobian_row, velocity_row};
use irb6_py::par::{arr, par_rows_with};
use kinematics::{Irb6, VelocityConfig};

// Process-wide (not per thread): the worker threads' allocations must count too. Only one
// test in this file, so no other test thread allocates meanwhile.
#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    testkit::alloc::count_process(f)
}

struct Batch {
    q: Vec<f64>,
    t: Vec<f64>,
    j: Vec<f64>,
    dq: Vec<f64>,
    m: Vec<f64>,
    s: Vec<f64>,
}

fn batch(n: usize) -> Batch {
    Batch {
        q: (0..n * 5)
            .map(|i| 0.3 * ((i % 7) as f64 / 7.0 - 0.4))
            .collect(),
        t: vec![0.0; n * 16],
        j: vec![0.0; n * 30],
        dq: vec![0.0; n * 5],
        m: vec![0.0; n * 5],
        s: vec![0.0; n * 3],
    }
}

fn run(threads: usize, n: usize, b: &mut Batch) -> usize {
    let robot = Irb6::DEFAULT;
    let cfg = VelocityConfig::DEFAULT;
    let du = [1.0, -2.0, 3.0, 0.01, 0.0, -0.02];
    let (ok, allocs) = count(|| {
        let a = par_rows_with(
            threads,
            n,
            [(&b.q, 5, 5)],
            [(&mut b.t, 16), (&mut b.j, 30)],
            |[q], [t, j]| fk_jacobian_row(&robot, q, t, j),
        );
        let (det, rest) = b.s.split_at_mut(n);
        let (mu, damp) = rest.split_at_mut(n);
        let v = par_rows_with(
            threads,
            n,
            [(&b.q, 5, 5), (&du, 6, 0)],
            [(&mut b.dq, 5), (&mut b.m, 5), (det, 1), (mu, 1), (damp, 1)],
            |[q, du], outs| velocity_row(&robot, &cfg, true, q, du, outs),
        );
        a.is_ok() && v.is_ok()
    });
    assert!(ok);
    // the kernels wrote the API's values
    let q: [f64; 5] = arr(&b.q[5 * (n - 1)..5 * n]);
    let (_, jac) = robot.fk_and_jacobian(&q).unwrap();
    assert_eq!(b.j[30 * (n - 1) + 7], jac[(1, 2)]);
    let step = robot.resolve_velocity(&q, &du, &cfg).unwrap();
    assert_eq!(b.m[5 * (n - 1)..5 * n], step.motor_rates_deg_s);
    allocs
}

#[test]
fn batches_allocate_nothing_per_row() {
    let mut small = batch(1_000);
    let mut large = batch(100_000);
    assert_eq!(run(1, 1_000, &mut small), 0, "single-thread batch");
    assert_eq!(run(1, 100_000, &mut large), 0, "single-thread batch");
    let a = run(2, 1_000, &mut small);
    let b = run(2, 100_000, &mut large);
    assert_eq!(
        a, b,
        "multi-thread allocations must not grow with the batch"
    );
    assert!(b < 100, "{b} allocations for two batched calls");
}
