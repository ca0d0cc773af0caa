//! The reference model (3.10)–(3.11) against its closed-form solution, and the decision that
//! the thesis's "ω = 20 Hz" (100 Hz, 5 Hz, 10 Hz) are rad/s.

use mrac::{Butterworth, ConfigError, Discretisation, MracConfig, ReferenceModel};
use std::f64::consts::PI;

/// Closed form of (3.10) from em(0) = fR, ėm(0) = 0: returns (em, ėm).
fn closed_form(zeta: f64, w: f64, f_r: f64, t: f64) -> (f64, f64) {
    if (zeta - 1.0).abs() < 1e-12 {
        let g = (-w * t).exp();
        (f_r * (1.0 + w * t) * g, -f_r * w * w * t * g)
    } else {
        let s = (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-w * (zeta - s), -w * (zeta + s));
        let (e1, e2) = ((r1 * t).exp(), (r2 * t).exp());
        (
            f_r * (r2 * e1 - r1 * e2) / (r2 - r1),
            f_r * r1 * r2 * (e1 - e2) / (r2 - r1),
        )
    }
}

#[test]
fn exact_model_equals_closed_form_zeta_1_and_1_5() {
    for &(zeta, w) in &[(1.0, 20.0), (1.0, 10.0), (1.5, 100.0), (1.5, 5.0)] {
        let mut r = ReferenceModel::new(zeta, w, Discretisation::ExactZoh).unwrap();
        r.start_contact(10.0);
        let dt = 1.0 / 204.0;
        for n in 1..=600 {
            let (em, emd) = r.step(dt).unwrap();
            let (ce, ced) = closed_form(zeta, w, 10.0, f64::from(n) * dt);
            assert!(
                (em - ce).abs() < 1e-10,
                "ζ={zeta} ω={w} n={n}: {em} vs {ce}"
            );
            assert!(
                (emd - ced).abs() < 1e-8 * (1.0 + w * w),
                "ζ={zeta} ω={w} n={n}"
            );
        }
    }
}

#[test]
fn euler_model_converges_to_closed_form_at_first_order() {
    for &zeta in &[1.0, 1.5] {
        let w = 20.0;
        let err = |dt: f64| {
            let mut r = ReferenceModel::new(zeta, w, Discretisation::Euler).unwrap();
            r.start_contact(10.0);
            let n = (0.5 / dt).round() as u32;
            let mut max: f64 = 0.0;
            for k in 1..=n {
                let (em, _) = r.step(dt).unwrap();
                max = max.max((em - closed_form(zeta, w, 10.0, f64::from(k) * dt).0).abs());
            }
            max
        };
        let (e1, e2) = (err(1e-3), err(5e-4));
        let ratio = e1 / e2;
        assert!((1.8..2.2).contains(&ratio), "ζ={zeta}: error ratio {ratio}");
        assert!(e1 < 0.05, "{e1}");
    }
}

/// 1 % settling time of the model from fR, s (exact propagation, 0.1 ms grid).
fn settling_1pct_s(zeta: f64, w: f64) -> f64 {
    let dt = 1e-4;
    let mut r = ReferenceModel::new(zeta, w, Discretisation::ExactZoh).unwrap();
    r.start_contact(1.0);
    let mut t_last_out = 0.0;
    for n in 1..200_000 {
        let (em, _) = r.step(dt).unwrap();
        if em.abs() > 0.01 {
            t_last_out = f64::from(n) * dt;
        }
    }
    t_last_out
}

/// Time for a filter's step response to first reach 90 %, s.
fn rise_90_s(fs: f64) -> f64 {
    let mut f = Butterworth::lowpass(3, 5.0, fs).unwrap();
    for n in 0..10_000 {
        if f.step(1.0) >= 0.9 {
            return f64::from(n) / fs;
        }
    }
    f64::INFINITY
}

/// Evidence for rad/s (see docs/errata/mrac.md, "Hz vs rad/s").
///
/// 1. Under the Hz reading the §4/§5.1 model (ζ = 1, "20 Hz" = 125.7 rad/s) falls to 1 % of fR
///    in ≈ 53 ms — faster than the 5 Hz force filter's own step response reaches 90 %
///    (≈ 0.1 s), so the filtered contact force could never "follow the prescribed course" the
///    thesis reports (Figs. 4.5, 5.3). Read as 20 rad/s it takes ≈ 0.33 s, which the filtered
///    force can follow.
/// 2. The "fast" model of Fig. 4.9 (ζ = 1.5, "100 Hz") integrated by the thesis's explicit Euler
///    at its own 4.9 ms cycle is unstable under the Hz reading and stable read as rad/s.
/// 3. (3.31) `wp/wd < 2ζω` with wp = 5, wd = 2, ζ = 1 only needs ω > 1.25 rad/s (0.2 Hz): it
///    holds under both readings and does not decide.
#[test]
fn omega_numbers_of_the_thesis_are_rad_per_s() {
    let rise = rise_90_s(204.0);
    let hz = settling_1pct_s(1.0, 2.0 * PI * 20.0);
    let rad = settling_1pct_s(1.0, 20.0);
    println!("5 Hz filter 90% rise {rise:.3} s; model 1% settling: Hz {hz:.3} s, rad/s {rad:.3} s");
    assert!(hz < rise, "Hz reading: model faster than the force filter");
    assert!(
        rad > 2.0 * rise,
        "rad/s reading: model slow enough for the filtered force"
    );
    assert!((rad - 6.64 / 20.0).abs() < 0.01); // (1 + ωt) e^{−ωt} = 0.01 at ωt ≈ 6.64

    // 2. explicit Euler at 4.9 ms, fast model of Fig. 4.9
    let grows = |w: f64| {
        let mut r = ReferenceModel::new(1.5, w, Discretisation::Euler).unwrap();
        r.start_contact(10.0);
        let mut em = 10.0;
        for _ in 0..200 {
            em = r.step(4.9e-3).unwrap().0;
        }
        em.abs() > 10.0
    };
    assert!(
        grows(2.0 * PI * 100.0),
        "Hz reading diverges under the thesis's Euler"
    );
    assert!(!grows(100.0), "rad/s reading decays");

    // 3. (3.31) does not discriminate: it binds at ω = 1.25 rad/s for wp/wd = 2.5, ζ = 1
    for w in [20.0, 2.0 * PI * 20.0, 1.3] {
        assert!(
            MracConfig::builder()
                .reference_model(1.0, w)
                .build()
                .is_ok()
        );
    }
    assert!(matches!(
        MracConfig::builder().reference_model(1.0, 1.2).build(),
        Err(ConfigError::LyapunovCondition { .. })
    ));

    // the presets use the printed numbers as rad/s
    assert_eq!(MracConfig::THESIS_SEC4.omega_rad_s(), 20.0);
    assert_eq!(MracConfig::THESIS_SEC5_2.omega_rad_s(), 10.0);
}

/// The exact discretisation caches its transition matrix per `dt`; with a jittering time step
/// (as a PC cycle has) it must still equal the closed form at the accumulated time.
#[test]
fn exact_model_with_jittering_dt_equals_closed_form() {
    let mut r = ReferenceModel::new(1.5, 20.0, Discretisation::ExactZoh).unwrap();
    r.start_contact(10.0);
    let mut t = 0.0;
    for n in 0..2000u32 {
        let dt = 4.9e-3 * (1.0 + 0.2 * f64::from(n % 7) / 7.0) * if n % 3 == 0 { 1.0 } else { 0.9 };
        let (em, emd) = r.step(dt).unwrap();
        t += dt;
        let (ce, ced) = closed_form(1.5, 20.0, 10.0, t);
        assert!((em - ce).abs() < 1e-10 && (emd - ced).abs() < 1e-8, "n={n}");
    }
}
