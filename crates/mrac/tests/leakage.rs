//! σ-modification (leakage) of the adaptive integrals (beyond the thesis, off by default):
//! σ = 0 is the thesis's rectangle rule bit for bit; with zero law input the integral decays
//! as exactly `e^{−σt}`; with a constant input it follows `r/σ (1 − e^{−σt})` and converges to
//! `r/σ`; for any bounded input it stays within `max(|I0|, sup|r|/σ)`; the closed loop still
//! converges to (3.7) with a small σ on kp, kd; bad rates are typed errors.

mod common;

use common::{Spring, run_ideal};
use mrac::{
    AdaptiveIntegrals, AdaptiveLaw, AxisConfig, AxisController, Bounds, ConfigError,
    Discretisation, Leakage, MracConfig, Param,
};

/// Deterministic pseudo-random inputs in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn inputs(n: usize) -> Vec<[f64; 5]> {
    let mut r = Lcg(42);
    (0..n)
        .map(|_| {
            [
                40.0 * r.next(),
                400.0 * r.next(),
                40.0 * r.next(),
                400.0 * r.next(),
                0.004 + 0.002 * r.next(),
            ]
        })
        .collect()
}

#[test]
fn sigma_zero_is_the_thesis_rectangle_rule_bit_for_bit() {
    let cfg = MracConfig::THESIS_SEC4
        .to_builder()
        .initial_gains(1e-3, 1e-5)
        .build()
        .unwrap();
    assert_eq!(cfg.leakage(), Leakage::OFF);
    let explicit = cfg.to_builder().leakage(Leakage::OFF).build().unwrap();
    assert_eq!(cfg, explicit);
    let g = cfg.gains();
    let mut law = AdaptiveLaw::new(explicit);
    // independent re-implementation of (3.38)+(3.8) with the rectangle rule
    let (mut i_f, mut i_kp, mut i_kd) = (0.0_f64, 0.0_f64, 0.0_f64);
    for [e, ed, em, emd, dt] in inputs(20_000) {
        let q = g.wp * (e - em) + g.wd * (ed - emd);
        i_f += g.a1 * q * dt;
        i_kp += g.b1 * q * e * dt;
        i_kd += g.c1 * q * ed * dt;
        let f = 100.0 + i_f + g.a2 * q;
        let kp = 1e-3 + i_kp + g.b2 * q * e;
        let kd = 1e-5 + i_kd + g.c2 * q * ed;
        let out = law.step(100.0, e, ed, em, emd, dt);
        assert_eq!(out.f_mm.to_bits(), f.to_bits());
        assert_eq!(out.kp_mm_per_n.to_bits(), kp.to_bits());
        assert_eq!(out.kd_mm_s_per_n.to_bits(), kd.to_bits());
        assert_eq!(out.x_ref_mm.to_bits(), (f + kp * e + kd * ed).to_bits());
    }
}

fn leaky(sigma: Leakage) -> AdaptiveLaw {
    AdaptiveLaw::new(
        MracConfig::THESIS_SEC4
            .to_builder()
            .leakage(sigma)
            .build()
            .unwrap(),
    )
}

#[test]
fn with_zero_law_input_the_integrals_decay_as_exp_minus_sigma_t() {
    let s = Leakage {
        f_per_s: 0.5,
        kp_per_s: 0.01,
        kd_per_s: 2.0,
    };
    let mut law = leaky(s);
    let i0 = AdaptiveIntegrals {
        f_mm: 3.0,
        kp_mm_per_n: -2e-3,
        kd_mm_s_per_n: 5e-5,
    };
    law.set_integrals(i0);
    let dt = 1.0 / 120.0;
    for n in 1..=1200_u32 {
        law.step(0.0, 0.0, 0.0, 0.0, 0.0, dt); // q = 0: every law's rate is 0
        let t = f64::from(n) * dt;
        let i = law.integrals();
        for (got, start, sigma) in [
            (i.f_mm, i0.f_mm, s.f_per_s),
            (i.kp_mm_per_n, i0.kp_mm_per_n, s.kp_per_s),
            (i.kd_mm_s_per_n, i0.kd_mm_s_per_n, s.kd_per_s),
        ] {
            let exact = start * (-sigma * t).exp();
            assert!(
                (got - exact).abs() <= 1e-12 * start.abs(),
                "t {t}: {got} vs {exact}"
            );
        }
    }
    // after 10 s: kd (σ = 2) is down by e^-20, kp (σ = 0.01) by only e^-0.1
    assert!(law.integrals().kd_mm_s_per_n.abs() < 5e-5 * 3e-9);
    assert!((law.integrals().kp_mm_per_n / -2e-3 - (-0.1f64).exp()).abs() < 1e-12);
}

#[test]
fn with_a_constant_biased_input_the_integral_converges_to_rate_over_sigma() {
    let sigma = 0.2;
    let mut law = leaky(Leakage {
        f_per_s: sigma,
        kp_per_s: sigma,
        kd_per_s: sigma,
    });
    // e = 4 N, ė = 3 N/s, em = ėm = 0: q = 5·4 + 2·3 = 26 N
    let (e, ed) = (4.0, 3.0);
    let g = law.config().gains();
    let q = 26.0;
    let r = law.integral_rates(q, e, ed);
    assert_eq!(r.kp_mm_per_n, g.b1 * q * e);
    let dt = 0.005;
    for n in 1..=20_000_u32 {
        law.step(0.0, e, ed, 0.0, 0.0, dt);
        let decay = 1.0 - (-sigma * f64::from(n) * dt).exp();
        let i = law.integrals();
        for (got, rate) in [
            (i.f_mm, r.f_mm),
            (i.kp_mm_per_n, r.kp_mm_per_n),
            (i.kd_mm_s_per_n, r.kd_mm_s_per_n),
        ] {
            let exact = rate / sigma * decay; // dI/dt = r − σI, I(0) = 0
            assert!(
                (got - exact).abs() <= 1e-11 * (rate / sigma).abs(),
                "{got} vs {exact}"
            );
        }
    }
    // 100 s = 20 time constants: at r/σ (the steady bias of the leakage)
    let i = law.integrals();
    assert!((i.kp_mm_per_n / (r.kp_mm_per_n / sigma) - 1.0).abs() < 1e-8);
    // without leakage the same input integrates linearly, without bound
    let mut plain = leaky(Leakage::OFF);
    for _ in 0..20_000 {
        plain.step(0.0, e, ed, 0.0, 0.0, dt);
    }
    let lin = r.kp_mm_per_n * 100.0;
    assert!((plain.integrals().kp_mm_per_n / lin - 1.0).abs() < 1e-9);
    assert!(plain.integrals().kp_mm_per_n > 19.0 * i.kp_mm_per_n);
}

#[test]
fn any_bounded_input_keeps_the_integral_below_sup_rate_over_sigma() {
    let sigma = 0.05;
    let mut law = leaky(Leakage::gains_only(sigma));
    let g = law.config().gains();
    let mut sup_kp = 0.0_f64;
    let mut sup_kd = 0.0_f64;
    for [e, ed, em, emd, dt] in inputs(50_000) {
        // biased input (e ≥ 0 mostly): the thesis law would drift
        let (e, em) = (e.abs() + 5.0, em * 0.1);
        let q = g.wp * (e - em) + g.wd * (ed - emd);
        sup_kp = sup_kp.max((g.b1 * q * e).abs());
        sup_kd = sup_kd.max((g.c1 * q * ed).abs());
        law.step(0.0, e, ed, em, emd, dt);
        let i = law.integrals();
        assert!(i.kp_mm_per_n.abs() <= sup_kp / sigma * (1.0 + 1e-12));
        assert!(i.kd_mm_s_per_n.abs() <= sup_kd / sigma * (1.0 + 1e-12));
    }
    // the bias did accumulate (not trivially zero): a good fraction of the bound
    assert!(law.integrals().kp_mm_per_n > 0.05 * sup_kp / sigma);
}

#[test]
fn leakage_and_bounds_compose_leakage_first_then_the_clamp() {
    let cfg = MracConfig::THESIS_SEC4
        .to_builder()
        .leakage(Leakage::gains_only(1.0))
        .integrator_bounds(
            Bounds::UNBOUNDED,
            Bounds::symmetric(1e-3),
            Bounds::UNBOUNDED,
        )
        .build()
        .unwrap();
    assert_eq!(cfg.kp_bounds_mm_per_n(), Bounds::symmetric(1e-3));
    let mut law = AdaptiveLaw::new(cfg);
    // a large constant input: r/σ = b1·q·e = 3e-5·50·10 = 1.5e-2 > bound → clamped at 1e-3
    for _ in 0..2000 {
        law.step(0.0, 10.0, 0.0, 0.0, 0.0, 0.01);
    }
    assert_eq!(law.integrals().kp_mm_per_n, 1e-3);
    // input removed: pure leakage from the bound, exactly e^{-σt}, never leaves the bounds
    for n in 1..=100_u32 {
        law.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.01);
        let exact = 1e-3 * (-0.01 * f64::from(n)).exp();
        assert!((law.integrals().kp_mm_per_n - exact).abs() < 1e-15);
    }
}

#[test]
fn bad_leakage_rates_are_typed_errors_naming_the_parameter() {
    let b = MracConfig::builder();
    let cases = [
        (
            Leakage {
                f_per_s: -0.1,
                ..Leakage::OFF
            },
            ConfigError::Negative {
                param: Param::FLeakage,
                value: -0.1,
            },
        ),
        (
            Leakage::gains_only(-1e-3),
            ConfigError::Negative {
                param: Param::KpLeakage,
                value: -1e-3,
            },
        ),
        (
            Leakage {
                kd_per_s: f64::INFINITY,
                ..Leakage::OFF
            },
            ConfigError::NonFinite {
                param: Param::KdLeakage,
                value: f64::INFINITY,
            },
        ),
    ];
    for (l, want) in cases {
        assert_eq!(b.leakage(l).build(), Err(want));
    }
    let nan = b.leakage(Leakage {
        kp_per_s: f64::NAN,
        ..Leakage::OFF
    });
    match nan.build() {
        Err(ConfigError::NonFinite {
            param: Param::KpLeakage,
            value,
        }) => assert!(value.is_nan()),
        other => panic!("{other:?}"),
    }
    let msg = b
        .leakage(Leakage::gains_only(-2.0))
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("kp(t) leakage rate σ_kp [1/s]") && msg.contains("-2"),
        "{msg}"
    );
}

/// The closed loop of `tests/convergence.rs` (ideal position loop, unknown spring) with a
/// small leakage on kp and kd: `f` still reaches (3.7) and `e → 0` (σ_f = 0, so no bias).
#[test]
fn the_closed_loop_still_converges_to_3_7_with_small_leakage() {
    for (k_e, x_e) in [(64.0, 30.0), (5.0, 120.0), (200.0, 0.0)] {
        let mut cfg = AxisConfig::thesis_sec4();
        cfg.impedance_method = Discretisation::ExactZoh;
        cfg.reference_method = Discretisation::ExactZoh;
        cfg.mrac = MracConfig::THESIS_SEC4
            .to_builder()
            .leakage(Leakage::gains_only(0.05))
            .build()
            .unwrap();
        let mut axis = AxisController::new(cfg, x_e - 2.0).unwrap();
        let env = Spring {
            k_e_n_per_mm: k_e,
            x_e_mm: x_e,
        };
        let r = run_ideal(&mut axis, env, x_e - 2.0, 20.0, 1e-3, 25.0, |_, _| {});
        let s = r.last;
        assert!(s.in_contact);
        assert!(
            (s.f_mm - (x_e + 10.0 / k_e)).abs() < 0.01,
            "kE {k_e}: f {}",
            s.f_mm
        );
        assert!(s.e_n.abs() < 0.05, "kE {k_e}: e {}", s.e_n);
    }
}
