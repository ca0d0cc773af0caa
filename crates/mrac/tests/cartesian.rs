//! §5.2: three independent axis controllers with per-axis parameters. Ideal position loop;
//! table below the tool (base z up, contact for z < zE, so pressing gives a negative Fz as in
//! Fig. 5.6's `Fr = (10, 10, −40) N`); while pressing, x and y stick (lateral springs anchored
//! where contact was made — static friction, no slip). No force filter here (see below).

use mrac::{
    Axis, AxisConfig, CartesianContact, CartesianForceController, Discretisation, Iir,
    ImpedanceParams,
};

const K_Z: f64 = 64.0;
const Z_E: f64 = 100.0;
const K_XY: f64 = 20.0;

struct World {
    anchor: Option<[f64; 2]>,
}

impl World {
    fn forces(&mut self, x: [f64; 3]) -> [f64; 3] {
        let fz = if x[2] < Z_E { K_Z * (x[2] - Z_E) } else { 0.0 };
        if fz != 0.0 && self.anchor.is_none() {
            self.anchor = Some([x[0], x[1]]);
        }
        match (fz != 0.0, self.anchor) {
            (true, Some(a)) => [K_XY * (x[0] - a[0]), K_XY * (x[1] - a[1]), fz],
            _ => [0.0, 0.0, fz],
        }
    }
}

fn controller(contact: CartesianContact) -> CartesianForceController {
    let mut cfg = [AxisConfig::thesis_sec5_2(); 3];
    for c in &mut cfg {
        c.impedance_method = Discretisation::Euler;
        // ideal loop against a 64 N/mm table: the 5 Hz filter would destabilise it (see
        // convergence.rs, `stiff_surface_with_the_5_hz_filter_and_an_ideal_loop_is_unstable`)
        c.force_filter = Iir::identity();
    }
    // per-axis parameters: a softer impedance on x
    cfg[0].impedance = ImpedanceParams::new(1.0, 5.0, 9.0).unwrap();
    CartesianForceController::new(cfg, [0.0, 0.0, Z_E + 2.0], contact).unwrap()
}

#[test]
fn holds_a_force_vector_and_follows_an_online_reference_change() {
    let mut c = controller(CartesianContact::CommonZ);
    c.set_reference_forces_n([10.0, 10.0, -40.0]).unwrap();
    assert_eq!(c.axis(Axis::X).config().impedance.stiffness_n_per_mm(), 9.0);
    let mut world = World { anchor: None };
    let dt = 1.0 / 120.0;
    let mut x = [0.0, 0.0, Z_E + 2.0];
    let mut at_30s = None;
    for n in 0..(60.0 / dt) as u32 {
        let t = f64::from(n) * dt;
        if n == (30.0 / dt) as u32 {
            at_30s = Some(c.state());
            c.set_reference_forces_n([10.0, 10.0, -20.0]).unwrap();
        }
        let f = world.forces(x);
        // approach downwards at 20 mm/s
        let s = c.step_tracking(f, [0.0, 0.0, Z_E + 2.0 - 20.0 * t], dt);
        x = s.xc_mm();
    }
    let a = world.anchor.unwrap();
    let s30 = at_30s.unwrap();
    let s = c.state();
    for (st, fz) in [(s30, -40.0), (s, -20.0)] {
        assert!(st.axes.iter().all(|a| a.in_contact));
        for (i, fr) in [(0, 10.0), (1, 10.0), (2, fz)] {
            assert!(
                (st.axes[i].force_n - fr).abs() < 0.05,
                "axis {i}: {} N vs {fr} N",
                st.axes[i].force_n
            );
        }
        // (3.7) per axis: f → xE + fR/kE
        assert!((st.axes[2].f_mm - (Z_E + fz / K_Z)).abs() < 0.01);
    }
    assert!((s.axes[0].f_mm - (a[0] + 10.0 / K_XY)).abs() < 0.01);
    assert!((s.axes[1].f_mm - (a[1] + 10.0 / K_XY)).abs() < 0.01);
}

#[test]
fn per_axis_contact_keeps_unloaded_axes_in_free_motion() {
    let mut c = controller(CartesianContact::PerAxis);
    c.set_reference_forces_n([0.0, 0.0, -40.0]).unwrap();
    let mut world = World { anchor: None };
    let dt = 1.0 / 120.0;
    let mut x = [0.0, 0.0, Z_E + 2.0];
    for n in 0..(20.0 / dt) as u32 {
        let f = world.forces(x);
        // zero lateral forces: x, y never detect contact and follow the desired trajectory
        let f = [0.0, 0.0, f[2]];
        x = c
            .step_tracking(f, [5.0, -3.0, Z_E + 2.0 - 20.0 * f64::from(n) * dt], dt)
            .xc_mm();
    }
    let s = c.state();
    assert!(!s.axes[0].in_contact && !s.axes[1].in_contact && s.axes[2].in_contact);
    assert_eq!((s.axes[0].xc_mm, s.axes[1].xc_mm), (5.0, -3.0));
    assert!((s.axes[2].force_n + 40.0).abs() < 0.05);
}

// --- §5.2 along a path: the lateral impedance around the path point -------------------------

use mrac::{AxisController, Fault, LateralLaw};

const DT: f64 = 1.0 / 120.0;

fn path_controller() -> CartesianForceController {
    let mut cfg = [AxisConfig::thesis_sec5_2(); 3];
    for c in &mut cfg {
        c.force_filter = Iir::identity();
    }
    cfg[0].reference_force_n = 0.0;
    cfg[1].reference_force_n = 0.0;
    cfg[2].reference_force_n = -40.0;
    let law = LateralLaw::PathImpedance {
        impedance: ImpedanceParams::THESIS,
        method: Discretisation::Euler,
    };
    CartesianForceController::with_lateral_law(
        cfg,
        [0.0, 0.0, Z_E + 2.0],
        CartesianContact::PerAxis, // ignored by the path law: z decides
        law,
    )
    .unwrap()
}

/// Table below, lateral friction springs anchored at the contact point.
fn press_and_slide(
    c: &mut CartesianForceController,
    steps: u32,
    mut path_point: impl FnMut(u32, [f64; 2]) -> Option<[f64; 2]>,
    mut check: impl FnMut(u32, &mrac::CartesianState, [f64; 3], [f64; 3]),
) {
    let mut world = World { anchor: None };
    let mut x = [0.0, 0.0, Z_E + 2.0];
    for n in 0..steps {
        let f = world.forces(x);
        // free motion: x, y drift (the approach is not vertical), z comes down at 20 mm/s
        let t = f64::from(n) * DT;
        let xd = [3.0 * t, -2.0 * t, Z_E + 2.0 - 20.0 * t];
        let s = c.step_along_path(f, xd, DT, |hold| path_point(n, hold));
        check(n, &s, f, xd);
        x = s.xc_mm();
    }
}

#[test]
fn path_impedance_tracks_the_desired_position_until_contact_then_holds_it() {
    let mut c = path_controller();
    assert!(matches!(c.lateral_law(), LateralLaw::PathImpedance { .. }));
    let mut first_contact = None;
    let mut asked = 0;
    press_and_slide(
        &mut c,
        (10.0 / DT) as u32,
        |_, _| {
            asked += 1;
            None
        },
        |n, s, _, xd| {
            let contact = s.axes[2].in_contact;
            assert!(
                s.axes
                    .iter()
                    .all(|a| a.in_contact == contact && !a.rejected)
            );
            match (contact, first_contact) {
                (false, _) => {
                    // XP = 0 before contact: XC is the desired position itself
                    assert_eq!([s.axes[0].xc_mm, s.axes[1].xc_mm], [xd[0], xd[1]]);
                }
                (true, None) => first_contact = Some((n, [xd[0], xd[1]])),
                (true, Some((_, hold))) => {
                    // held: the lateral base stays at the first contact's desired x, y
                    assert_eq!(s.axes[0].x_desired_mm, hold[0]);
                    assert_eq!(s.axes[1].x_desired_mm, hold[1]);
                }
            }
        },
    );
    let (n0, hold) = first_contact.expect("contact");
    assert_eq!(c.hold_xy_mm(), Some(hold));
    assert_eq!(
        asked,
        (10.0 / DT) as u32 - n0,
        "asked once per step from the first contact"
    );
    let s = c.state();
    // z adaptive: (3.7) on the 64 N/mm table
    assert!(
        (s.axes[2].force_n + 40.0).abs() < 0.05,
        "{}",
        s.axes[2].force_n
    );
    // x, y: plain impedance (3.1) against the friction springs, at rest K·XP = E = fR − F
    // (the steady-state error (3.6) of impedance control: F ≠ fR)
    let k_imp = ImpedanceParams::THESIS.stiffness_n_per_mm();
    for k in 0..2 {
        let xp = s.axes[k].xc_mm - s.axes[k].x_desired_mm;
        let e = s.axes[k].reference_force_n - s.axes[k].force_n;
        assert!(
            (k_imp * xp - e).abs() < 1e-3,
            "axis {k}: K XP = {} vs E = {e}",
            k_imp * xp
        );
        assert!(
            s.axes[k].force_n.abs() > 0.01,
            "the drift before contact loads the spring"
        );
        assert_eq!(
            s.axes[k].kp_mm_per_n, 0.0,
            "no adaptation on the lateral axes"
        );
    }
}

#[test]
fn the_lateral_output_is_the_path_point_plus_the_impedance_of_the_force_error() {
    use std::cell::Cell;
    let mut c = path_controller();
    // an independent lateral filter, stepped with the same force errors: (3.1) with xR = 0
    let mut xp = [ImpedanceParams::THESIS; 2]
        .map(|p| mrac::ImpedanceFilter::new(p, Discretisation::Euler, 0.0));
    // (hold point, first step of the slide), seen by the path-point callback
    let seen: Cell<Option<([f64; 2], u32)>> = Cell::new(None);
    let line = |hold: [f64; 2], n: u32, n0: u32| {
        let s = 50.0 * f64::from(n - n0) * DT; // 50 mm/s along y
        [hold[0], hold[1] + s]
    };
    let mut slid = 0;
    press_and_slide(
        &mut c,
        (8.0 / DT) as u32,
        |n, hold| {
            // the slide starts 1 s after the contact, from the hold point
            let (h, n0) = seen.get().unwrap_or((hold, n + (1.0 / DT) as u32));
            assert_eq!(h, hold, "the hold point does not move");
            seen.set(Some((h, n0)));
            (n >= n0).then(|| line(hold, n, n0))
        },
        |n, s, f, _| {
            let Some((hold, n0)) = seen.get() else {
                assert!(!s.axes[2].in_contact);
                return;
            };
            let base = if n >= n0 {
                slid += 1;
                line(hold, n, n0)
            } else {
                hold
            };
            for k in 0..2 {
                let e = s.axes[k].reference_force_n - f[k];
                let want = base[k] + xp[k].step(e, 0.0, DT).unwrap();
                assert_eq!(s.axes[k].xc_mm, want, "axis {k} step {n}");
                assert_eq!(s.axes[k].x_desired_mm, base[k]);
                assert_eq!(s.axes[k].e_n, e);
                assert_eq!(s.axes[k].xc_velocity_mm_s, xp[k].velocity_mm_s());
            }
        },
    );
    assert!(slid > 500, "{slid} steps along the line");
    // the friction spring drags y back while sliding: a lateral force, XP ≠ 0
    let s = c.state();
    assert!((s.axes[1].x_desired_mm - s.axes[1].xc_mm).abs() > 0.1);
}

#[test]
fn set_impedance_reaches_the_lateral_filters() {
    let mut a = path_controller();
    let mut b = path_controller();
    let soft = ImpedanceParams::new(1.0, 5.0, 3.0).unwrap();
    b.set_impedance(Axis::Y, soft);
    assert_eq!(b.axis(Axis::Y).config().impedance, soft);
    let mut diverged = [false; 3];
    for n in 0..(3.0 / DT) as u32 {
        let t = f64::from(n) * DT;
        let fz = if t > 0.1 { -30.0 } else { 0.0 };
        let f = [1.0, 1.0, fz];
        let xd = [0.0, 0.0, Z_E + 2.0 - 20.0 * t];
        let (sa, sb) = (a.step_tracking(f, xd, DT), b.step_tracking(f, xd, DT));
        for ((d, a), b) in diverged.iter_mut().zip(&sa.axes).zip(&sb.axes) {
            *d |= a.xc_mm != b.xc_mm;
        }
    }
    assert_eq!(diverged, [false, true, false]);
}

#[test]
fn a_non_finite_input_rejects_every_axis_on_a_path_too() {
    let mut c = path_controller();
    let good = c.step_tracking([0.0, 0.0, 0.0], [1.0, 1.0, 100.0], DT);
    let s = c.step_tracking([0.0, f64::NAN, 0.0], [2.0, 2.0, 99.0], DT);
    assert!(s.rejected() && s.axes.iter().all(|a| a.rejected));
    assert_eq!(s.xc_mm(), good.xc_mm(), "every axis holds");
    assert!(s.faults().contains(Fault::NonFiniteForce));
    let s = c.step_tracking([0.0; 3], [f64::NAN, 2.0, 99.0], DT);
    assert!(
        s.axes
            .iter()
            .all(|a| a.rejected && a.faults.contains(Fault::NonFiniteSetpoint))
    );
    c.clear_faults();
    let s = c.step_tracking([0.0; 3], [2.0, 2.0, 99.0], DT);
    assert!(!s.rejected() && s.faults().0 == 0);
    assert_eq!(s.xc_mm()[..2], [2.0, 2.0]);
}

#[test]
fn common_z_is_the_z_step_and_the_lateral_axes_with_its_contact_decision() {
    // the §5.2 law without a path, written out by hand with single axes: bit for bit
    let mut cfg = [AxisConfig::thesis_sec5_2(); 3];
    cfg[2].reference_force_n = -40.0;
    cfg[0].reference_force_n = 10.0;
    cfg[1].reference_force_n = 10.0;
    let x0 = [1.0, 2.0, Z_E + 2.0];
    let mut c = CartesianForceController::new(cfg, x0, CartesianContact::CommonZ).unwrap();
    let mut axes = [0, 1, 2].map(|k| AxisController::new(cfg[k], x0[k]).unwrap());
    let mut world = World { anchor: None };
    let mut x = x0;
    for n in 0..(20.0 / DT) as u32 {
        let f = world.forces(x);
        let xd = [1.0, 2.0, Z_E + 2.0 - 20.0 * f64::from(n) * DT];
        let s = c.step_tracking(f, xd, DT);
        let z = axes[2].step_tracking(f[2], xd[2], DT);
        let mut want = [z; 3];
        for k in 0..2 {
            axes[k].set_desired_position_mm(xd[k]).unwrap();
            want[k] = axes[k].step_with_contact(f[k], DT, z.in_contact);
        }
        assert_eq!(s.axes, want, "step {n}");
        x = s.xc_mm();
    }
    assert!(c.state().axes.iter().all(|a| a.in_contact));
}

#[test]
fn axis_state_is_the_snapshot_by_reference_for_both_lateral_laws() {
    let mut adaptive = controller(CartesianContact::CommonZ);
    let mut path = path_controller();
    for n in 0..200u32 {
        let fz = if n > 50 { -20.0 } else { 0.0 };
        let xd = [0.5, -0.5, Z_E + 2.0 - 0.1 * f64::from(n)];
        for c in [&mut adaptive, &mut path] {
            let s = c.step_tracking([1.0, -1.0, fz], xd, DT);
            for (k, a) in [Axis::X, Axis::Y, Axis::Z].into_iter().enumerate() {
                assert_eq!(*c.axis_state(a), s.axes[k], "step {n} axis {k}");
            }
            assert_eq!(c.state(), s);
        }
    }
    assert!(path.axis_state(Axis::X).in_contact && adaptive.axis_state(Axis::Y).in_contact);
}
