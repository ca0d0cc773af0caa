//! The Lyapunov function (3.24) along accurately integrated (RK4, 10 µs) trajectories of the
//! continuous closed loop — impedance filter (3.1), ideal position loop, linear spring (3.2),
//! reference model (3.10) and the crate's adaptive laws — is non-increasing, and its change
//! matches the negative semi-definite derivative the derivation leaves after (3.28)–(3.31):
//!
//! `V̇ = −2ω² wp ε² − 2γ0' q² − 2γ1' (q ė)² − 2γ2' (q e)² + (2 wp − 4ζω wd) ε̇²`
//!
//! with `γ0 = a1 k kE/m`, `γ0' = a2 k kE/m`, `γ2 = b1 k kE/m`, `γ2' = b2 k kE/m`,
//! `γ1 = c1 k kE/m`, `γ1' = c2 k kE/m` (from (3.35)–(3.38)). With the printed sign of the
//! `f` law, V increases.
//!
//! Tolerance: RK4's local error at h = 10 µs is ~1e-14 relative per step; an increase of V by
//! more than `1e-11·V(0)` in any step counts as a violation, and the integrated V̇ must match
//! the change of V to `1e-6·V(0)` over the run.

use mrac::{AdaptiveIntegrals, AdaptiveLaw, FLawSign, MracConfig, MracGains};

#[derive(Clone, Copy)]
struct Plant {
    m: f64,
    b: f64,
    k: f64,
    k_e: f64,
    x_e: f64,
    f_r: f64,
    zeta: f64,
    w: f64,
}

/// state: [xc, vc, em, ėm, If, Ip, Id]
type S = [f64; 7];

fn eval(law: &mut AdaptiveLaw, p: &Plant, s: &S) -> (f64, f64, f64, f64, mrac::AdaptiveOutput) {
    law.set_integrals(AdaptiveIntegrals {
        f_mm: s[4],
        kp_mm_per_n: s[5],
        kd_mm_s_per_n: s[6],
    });
    let e = p.f_r - p.k_e * (s[0] - p.x_e);
    let e_dot = -p.k_e * s[1];
    let out = law.evaluate(p.x_e, e, e_dot, s[2], s[3]);
    (e, e_dot, s[2], s[3], out)
}

fn deriv(law: &mut AdaptiveLaw, p: &Plant, s: &S) -> S {
    let (e, e_dot, _, _, out) = eval(law, p, s);
    let r = law.integral_rates(out.q_n, e, e_dot);
    let acc = (e - p.b * s[1] - p.k * (s[0] - out.x_ref_mm)) / p.m;
    [
        s[1],
        acc,
        s[3],
        -2.0 * p.zeta * p.w * s[3] - p.w * p.w * s[2],
        r.f_mm,
        r.kp_mm_per_n,
        r.kd_mm_s_per_n,
    ]
}

fn rk4(law: &mut AdaptiveLaw, p: &Plant, s: &S, h: f64) -> S {
    let add = |a: &S, k: &S, f: f64| {
        let mut o = *a;
        for i in 0..7 {
            o[i] += f * k[i];
        }
        o
    };
    let k1 = deriv(law, p, s);
    let k2 = deriv(law, p, &add(s, &k1, h / 2.0));
    let k3 = deriv(law, p, &add(s, &k2, h / 2.0));
    let k4 = deriv(law, p, &add(s, &k3, h));
    let mut o = *s;
    for i in 0..7 {
        o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    o
}

/// (3.24) evaluated from the true plant parameters; returns (V, V̇ of the derivation).
fn lyapunov(law: &mut AdaptiveLaw, p: &Plant, g: &MracGains, s: &S) -> (f64, f64) {
    let (e, e_dot, em, em_dot, out) = eval(law, p, s);
    let (eps, eps_dot) = (e - em, e_dot - em_dot);
    let q = g.wp * eps + g.wd * eps_dot;
    let kk = p.k * p.k_e / p.m;
    let (g0, g0p) = (g.a1 * kk, g.a2 * kk);
    let (g1, g1p) = (g.c1 * kk, g.c2 * kk);
    let (g2, g2p) = (g.b1 * kk, g.b2 * kk);
    let (z, w) = (p.zeta, p.w);
    // coefficients of (3.9)/(3.12) and their deviations (3.13)
    let beta0 = p.k * (p.f_r + p.k_e * p.x_e - p.k_e * out.f_mm) / p.m;
    let alpha1 = (p.b + p.k * p.k_e * out.kd_mm_s_per_n) / p.m;
    let alpha2 = (p.k + p.k_e + p.k * p.k_e * out.kp_mm_per_n) / p.m;
    let (d_b0, d_a1, d_a2) = (beta0, alpha1 - 2.0 * z * w, alpha2 - w * w);
    let v = (2.0 * z * w * g.wp + w * w * g.wd) * eps * eps
        + 2.0 * g.wp * eps * eps_dot
        + g.wd * eps_dot * eps_dot
        + (d_b0 + g0p * q).powi(2) / g0
        + (-d_a1 + g1p * q * e_dot).powi(2) / g1
        + (-d_a2 + g2p * q * e).powi(2) / g2;
    let v_dot = -2.0 * w * w * g.wp * eps * eps
        - 2.0 * g0p * q * q
        - 2.0 * g1p * (q * e_dot).powi(2)
        - 2.0 * g2p * (q * e).powi(2)
        + (2.0 * g.wp - 4.0 * z * w * g.wd) * eps_dot * eps_dot;
    (v, v_dot)
}

struct Outcome {
    v0: f64,
    max_rise: f64,
    mismatch: f64,
    v_end: f64,
}

fn simulate(p: Plant, gains: MracGains, sign: FLawSign, t_end: f64) -> Outcome {
    let cfg = MracConfig::builder()
        .gains(gains)
        .reference_model(p.zeta, p.w)
        .f_sign(sign)
        .build()
        .unwrap();
    let mut law = AdaptiveLaw::new(cfg);
    // contact instant: x = xE, ẋ = 0, em = fR, ėm = 0, integrals 0, f(0) = xE
    let mut s: S = [p.x_e, 0.0, p.f_r, 0.0, 0.0, 0.0, 0.0];
    let h = 1e-5;
    let (v0, mut vd_prev) = lyapunov(&mut law, &p, &gains, &s);
    let mut v_prev = v0;
    let mut max_rise: f64 = f64::NEG_INFINITY;
    let mut integrated = 0.0;
    let n = (t_end / h) as u32;
    for _ in 0..n {
        s = rk4(&mut law, &p, &s, h);
        let (v, vd) = lyapunov(&mut law, &p, &gains, &s);
        assert!(
            vd <= 1e-12 * v0 || sign == FLawSign::AsPrinted,
            "V̇ = {vd} > 0"
        );
        max_rise = max_rise.max(v - v_prev);
        integrated += 0.5 * h * (vd + vd_prev);
        v_prev = v;
        vd_prev = vd;
    }
    Outcome {
        v0,
        max_rise,
        mismatch: (v_prev - v0 - integrated).abs(),
        v_end: v_prev,
    }
}

fn plants() -> Vec<Plant> {
    let base = Plant {
        m: 1.0,
        b: 6.32,
        k: 10.0,
        k_e: 64.0,
        x_e: 30.0,
        f_r: 10.0,
        zeta: 1.0,
        w: 20.0,
    };
    vec![
        base,
        Plant { k_e: 1.0, ..base },
        Plant {
            k_e: 200.0,
            x_e: 187.0,
            ..base
        },
        Plant {
            zeta: 1.5,
            w: 5.0,
            ..base
        },
        Plant {
            b: 5.0,
            k: 3.0,
            ..base
        },
    ]
}

/// Gains with all adaptive terms visible in V (the thesis's c1 = 1e-8 makes the kd term of V
/// ~1e8 and nearly constant), plus the thesis's own §4 gains.
fn gain_sets() -> [MracGains; 2] {
    [
        MracGains {
            a1: 0.11,
            a2: 0.03,
            b1: 1e-3,
            b2: 1e-3,
            c1: 1e-4,
            c2: 1e-4,
            wp: 5.0,
            wd: 2.0,
        },
        MracGains::THESIS_SEC4,
    ]
}

#[test]
fn lyapunov_function_is_non_increasing_with_the_derived_law() {
    for p in plants() {
        for g in gain_sets() {
            let o = simulate(p, g, FLawSign::Derived, 2.0);
            println!(
                "kE={} ζ={} ω={}: V0={:.4e} V(2s)={:.4e} max step rise {:.2e} mismatch {:.2e}",
                p.k_e, p.zeta, p.w, o.v0, o.v_end, o.max_rise, o.mismatch
            );
            assert!(
                o.max_rise <= 1e-11 * o.v0,
                "V rose by {} (V0 {})",
                o.max_rise,
                o.v0
            );
            assert!(o.mismatch <= 1e-6 * o.v0, "∫V̇ vs ΔV: {}", o.mismatch);
            assert!(o.v_end < o.v0, "V decreased overall");
        }
    }
}

#[test]
fn lyapunov_function_rises_with_the_printed_sign() {
    for p in plants() {
        let g = gain_sets()[0];
        let o = simulate(p, g, FLawSign::AsPrinted, 0.5);
        println!(
            "printed sign, kE={}: V0={:.4e} V(0.5s)={:.4e} max step rise {:.2e}",
            p.k_e, o.v0, o.v_end, o.max_rise
        );
        // 1000× the tolerance that the derived law satisfies
        assert!(
            o.max_rise > 1e-8 * o.v0,
            "kE={}: printed sign should make V rise (max rise {})",
            p.k_e,
            o.max_rise
        );
    }
}
