//! With the adaptation off (`xR` fixed) and an ideal position loop, the impedance filter (3.1)
//! against the spring (3.2) settles at the steady-state error (3.6)
//! `ess = k/(k + kE) [(fR + kE xE) − kE xR]`.

mod common;

use common::Spring;
use mrac::{
    AdaptationMode, AxisConfig, AxisController, Discretisation, FreeMotion, ImpedanceParams,
};
use proptest::prelude::*;

fn settle(k: f64, k_e: f64, x_e: f64, x_r: f64, f_r: f64, method: Discretisation) -> (f64, bool) {
    let m = 1.0;
    // critically damp the closed loop m ë + b ė + (k + kE) e so it settles in a few seconds
    let b = 2.0 * (m * (k + k_e)).sqrt();
    let mut cfg = AxisConfig::thesis_sec4();
    cfg.impedance = ImpedanceParams::new(m, b, k).unwrap();
    cfg.impedance_method = method;
    cfg.adaptation = AdaptationMode::Off;
    // the literal (3.1)–(3.4): the filter runs before contact too, so E = fR pushes XC into
    // the surface even when xR = xE (with TrackReference XC would rest at xR = xE, F = 0)
    cfg.free_motion = FreeMotion::Filter;
    cfg.reference_force_n = f_r;
    let env = Spring {
        k_e_n_per_mm: k_e,
        x_e_mm: x_e,
    };
    // start touching the surface: x = xE (F = 0), desired xR held
    let mut axis = AxisController::new(cfg, x_e).unwrap();
    axis.set_desired_position_mm(x_r).unwrap();
    let dt = 1e-3;
    let mut x = x_e;
    let mut s = axis.state();
    for _ in 0..15_000 {
        s = axis.step(env.force_n(x), dt);
        x = s.xc_mm;
    }
    (s.e_n, s.in_contact)
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::with_cases(64) })]

    #[test]
    fn steady_state_error_is_3_6(
        k in 1.0f64..50.0,
        k_e in 1.0f64..200.0,
        x_e in 0.0f64..200.0,
        dx_r in 0.0f64..20.0,
        f_r in 1.0f64..50.0,
    ) {
        let x_r = x_e + dx_r; // reference inside the surface so contact is kept (F_ss > 0)
        let ess = k / (k + k_e) * ((f_r + k_e * x_e) - k_e * x_r); // (3.6)
        for method in [Discretisation::ExactZoh, Discretisation::Euler] {
            let (e, contact) = settle(k, k_e, x_e, x_r, f_r, method);
            prop_assert!(contact || f_r * k_e / (k + k_e) < 1.0, "contact (F_ss above the 1 N threshold)");
            prop_assert!(
                (e - ess).abs() < 1e-6 * (1.0 + ess.abs()),
                "{method:?}: e = {e} N, (3.6) = {ess} N"
            );
        }
    }
}

/// (3.7): only `xR = fR/kE + xE` gives zero steady-state error, and that needs kE and xE.
#[test]
fn zero_error_only_at_3_7() {
    let (k, k_e, x_e, f_r) = (10.0, 64.0, 30.0, 10.0);
    let (e, _) = settle(k, k_e, x_e, x_e + f_r / k_e, f_r, Discretisation::ExactZoh);
    assert!(e.abs() < 1e-9);
    let (e, _) = settle(k, k_e, x_e, x_e + 1.0, f_r, Discretisation::ExactZoh);
    assert!((e - k / (k + k_e) * (f_r - k_e)).abs() < 1e-9 && e.abs() > 1.0);
}
