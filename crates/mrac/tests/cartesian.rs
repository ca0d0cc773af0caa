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
