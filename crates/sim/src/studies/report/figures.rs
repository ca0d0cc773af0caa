//! The catalogue of thesis figures ([`FIGURES`]): each with its scenario, plot, statement,
//! and the check function that computes its verdict from the run. A new figure: its check
//! here and its entry in [`FIGURES`].

use crate::experiments::metrics::Metrics3;
use crate::experiments::{RunResult, VariantResult};

/// How far a thesis statement is reproduced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Every part of the statement holds in the twin.
    Reproduced,
    /// The main statement holds, a stated detail does not.
    Partly,
    /// The statement does not hold in the twin.
    NotReproduced,
}

impl Status {
    /// The verdict as written in the report.
    pub(super) fn text(self) -> &'static str {
        match self {
            Self::Reproduced => "reproduced",
            Self::Partly => "**partly**",
            Self::NotReproduced => "**not reproduced**",
        }
    }
}

/// A computed verdict with the numbers it rests on.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The outcome.
    pub status: Status,
    /// Key metrics behind it (computed).
    pub evidence: String,
}

/// One thesis figure.
#[derive(Debug, Clone, Copy)]
pub struct Figure {
    /// The thesis's figure number (`4.4`).
    pub figure: &'static str,
    /// The scenario that reproduces it.
    pub scenario: &'static str,
    /// The plot of the scenario that corresponds to the figure (`force.png`).
    pub plot: &'static str,
    /// The thesis's statement.
    pub statement: &'static str,
    /// Why the twin differs (shown unless the verdict is "reproduced"), with the evidence.
    pub why_not: &'static str,
    /// Conditions of the run the thesis does not print (shown with the figure).
    pub note: &'static str,
    /// The check: the run → verdict.
    pub check: fn(&RunResult) -> Verdict,
}

fn v(ok: bool, evidence: String) -> Verdict {
    Verdict {
        status: if ok {
            Status::Reproduced
        } else {
            Status::NotReproduced
        },
        evidence,
    }
}

fn m3(v: &VariantResult) -> Option<&Metrics3> {
    v.metrics.three_axis.as_ref()
}

/// Mean and peak-to-peak of the contact force over `[t0, t1)`.
fn window(v: &VariantResult, t0: f64, t1: f64) -> (f64, f64) {
    let xs: Vec<f64> = v
        .rows
        .iter()
        .filter(|r| r.t_s >= t0 && r.t_s < t1)
        .map(|r| r.force_n)
        .collect();
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    let (lo, hi) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    (mean, hi - lo)
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "never".to_owned(), |t| format!("{t:.3} s"))
}

fn fig4_4(r: &RunResult) -> Verdict {
    let rows = &r.variants[0].rows;
    let v0 = &r.variants[0].variant;
    let Some(ci) = rows.iter().position(|x| x.in_contact) else {
        return v(false, "no contact".into());
    };
    let (tc, fr, w) = (rows[ci].t_s, rows[ci].fr_n, v0.omega_rad_s);
    let dev = rows[ci..]
        .iter()
        .map(|x| {
            let t = x.t_s - tc;
            (x.em_n - fr * (1.0 + w * t) * (-w * t).exp()).abs()
        })
        .fold(0.0, f64::max);
    let end = rows.last().map_or(f64::NAN, |x| x.em_n);
    v(
        (rows[ci].em_n - fr).abs() < 1e-6 && dev < 0.05 && end.abs() < 1e-3,
        format!(
            "em(contact) = {:.3} N, max |em − Fr(1+ωt)e^(−ωt)| = {dev:.4} N, em(end) = {end:.1e} N",
            rows[ci].em_n
        ),
    )
}

fn fig4_5(r: &RunResult) -> Verdict {
    let (i, s, f) = (
        &r.variants[0].metrics,
        &r.variants[1].metrics,
        &r.variants[2].metrics,
    );
    let ok = i.impact_peak_n < 2.0
        && i.rms_e_minus_em_n < 0.5
        && s.impact_peak_n > 5.0 * i.impact_peak_n
        && f.impact_peak_n > 1.5 * s.impact_peak_n;
    v(
        ok,
        format!(
            "impact over Fr − em: ideal +{:.1} N (rms(e − em) {:.2} N); joint model +{:.1} N at 20 mm/s, +{:.1} N at 40 mm/s",
            i.impact_peak_n, i.rms_e_minus_em_n, s.impact_peak_n, f.impact_peak_n
        ),
    )
}

fn fig4_6(r: &RunResult) -> Verdict {
    let rows = &r.variants[0].rows;
    let Some(tc) = r.variants[0].metrics.contact_time_s else {
        return v(false, "no contact".into());
    };
    let tail: Vec<_> = rows.iter().filter(|x| x.t_s > tc + 0.7).collect();
    let rms = |f: &dyn Fn(&crate::experiments::trace::Row) -> f64| {
        (tail.iter().map(|x| f(x).powi(2)).sum::<f64>() / tail.len().max(1) as f64).sqrt()
    };
    let (e, d) = (
        rms(&|x| x.e_n - x.em_n),
        rms(&|x| x.e_dot_n_s - x.em_dot_n_s),
    );
    v(
        e < 0.5 && d < 5.0,
        format!("0.7 s after contact: rms(e − em) = {e:.3} N, rms(ė − ėm) = {d:.2} N/s"),
    )
}

fn fig4_7(r: &RunResult) -> Verdict {
    let m = &r.variants[0].metrics;
    let want = r.scenario.expected_f_mm();
    v(
        (m.final_f_mm - want).abs() < 0.05,
        format!(
            "f = {:.3} mm vs xE + Fr/kE = {want:.3} mm; kp = {:.1e}, kd = {:.1e}",
            m.final_f_mm, m.final_kp_mm_per_n, m.final_kd_mm_s_per_n
        ),
    )
}

fn fig4_8(r: &RunResult) -> Verdict {
    let rows = &r.variants[0].rows;
    let last = rows.last().map_or(f64::NAN, |x| x.xm_mm);
    let lag: Vec<f64> = rows
        .iter()
        .filter(|x| !x.in_contact && x.t_s > 0.2)
        .map(|x| x.xr_mm - x.xm_mm)
        .collect();
    let (lo, hi) = lag
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let want = r.scenario.expected_f_mm();
    v(
        (last - want).abs() < 0.01 && lo > 0.3 && hi < 0.5,
        format!(
            "free-motion lag Xr − Xm in [{lo:.3}, {hi:.3}] mm (v/Kv = 0.4 mm); final Xm = {last:.3} mm vs {want:.3} mm"
        ),
    )
}

fn fig4_9(r: &RunResult) -> Verdict {
    let want = r.scenario.expected_f_mm();
    let mut ok = true;
    let mut ev = Vec::new();
    for x in &r.variants {
        let tail: Vec<_> = x.rows.iter().filter(|y| y.t_s > 1.5).collect();
        let rms = (tail
            .iter()
            .map(|y| (y.force_n - y.fr_minus_em_n).powi(2))
            .sum::<f64>()
            / tail.len().max(1) as f64)
            .sqrt();
        let m = &x.metrics;
        ok &= m.steady_state_error_n.abs() < 0.5 && (m.final_f_mm - want).abs() < 0.05 && rms < 0.6;
        ev.push(format!(
            "{}: rms(F − (Fr − em)) {rms:.2} N, e_ss {:+.3} N",
            x.variant.label, m.steady_state_error_n
        ));
    }
    v(ok, ev.join("; "))
}

fn fig4_10(r: &RunResult) -> Verdict {
    let (a, b) = (&r.variants[0].metrics, &r.variants[1].metrics);
    // "oscillates more": settles later (or never) and overshoots more
    let later = match (a.settling_time_s, b.settling_time_s) {
        (None, Some(_)) => true,
        (Some(x), Some(y)) => x > y,
        _ => false,
    };
    v(
        later && a.overshoot_pct > b.overshoot_pct,
        format!(
            "stiff: settling {}, overshoot {:.1} %; compliant: settling {}, overshoot {:.1} %",
            opt(a.settling_time_s),
            a.overshoot_pct,
            opt(b.settling_time_s),
            b.overshoot_pct
        ),
    )
}

fn fig5_2(r: &RunResult) -> Verdict {
    let (a, b) = (&r.variants[0], &r.variants[1]);
    let mut ok = true;
    for x in [a, b] {
        let tc = x.metrics.contact_time_s.unwrap_or(f64::NAN);
        let (mean, _) = window(x, 12.0, 14.0);
        ok &= (tc - 187.0 / 20.0).abs() < 0.1 && (mean - 10.0).abs() < 0.4;
    }
    let (ma, pa) = window(a, 12.0, 14.0);
    let (mb, pb) = window(b, 12.0, 14.0);
    v(
        ok && pa > pb,
        format!(
            "contact {}; force over 12–14 s: (1, 6.32, 10) mean {ma:.2} N p-p {pa:.2} N, (1, 5, 3) mean {mb:.2} N p-p {pb:.2} N",
            opt(a.metrics.contact_time_s)
        ),
    )
}

fn fig5_3(r: &RunResult) -> Verdict {
    let (f, s) = (&r.variants[0], &r.variants[1]);
    let (mf_end, _) = window(f, 12.5, 14.0);
    let (ms_end, _) = window(s, 12.5, 14.0);
    let tc = f.metrics.contact_time_s.unwrap_or(f64::NAN);
    let (mf, _) = window(f, tc + 0.6, tc + 1.0);
    let (ms, _) = window(s, tc + 0.6, tc + 1.0);
    v(
        (mf_end - 10.0).abs() < 0.5 && (ms_end - 10.0).abs() < 0.5 && ms < mf - 2.0,
        format!(
            "final mean force fast {mf_end:.2} N, slow {ms_end:.2} N; 0.6–1 s after contact fast {mf:.2} N, slow {ms:.2} N"
        ),
    )
}

fn fig5_4(r: &RunResult) -> Verdict {
    let (s, f) = (&r.variants[0].metrics, &r.variants[1].metrics);
    let mut ok = f.peak_force_n > 1.5 * s.peak_force_n;
    let mut worst: f64 = 0.0;
    for m in [s, f] {
        ok &= m.segments.len() == 3;
        for seg in &m.segments {
            worst = worst.max(seg.steady_state_error_n.abs());
        }
    }
    ok &= worst < 0.5;
    v(
        ok,
        format!(
            "peak force {:.1} N at 40 mm/s vs {:.1} N at 20 mm/s; Fr 10 → 5 → 12 N: worst steady error {worst:.2} N",
            f.peak_force_n, s.peak_force_n
        ),
    )
}

fn fig5_5(r: &RunResult) -> Verdict {
    let Some(m) = m3(&r.variants[0]) else {
        return v(false, "no three-axis metrics".into());
    };
    let mu_fn = r.scenario.friction_coefficient * 40.0;
    let fy = m.mean_force_sliding_n[1];
    let vy = m.mean_velocity_sliding_mm_s[1];
    let ok = m.contact_time_s.is_some()
        && m.mean_error_sliding_n[2].abs() < 0.5
        && m.max_abs_error_sliding_n[2] < 3.0
        && fy * vy > 0.0
        && fy > 0.6 * mu_fn
        && fy < 1.1 * mu_fn + 0.5;
    v(
        ok,
        format!(
            "contact {}; sliding at {vy:.0} mm/s: Fz error mean {:+.2} N (max {:.2} N), Fy {fy:.1} N vs μ·Fn {mu_fn:.1} N",
            opt(m.contact_time_s),
            m.mean_error_sliding_n[2],
            m.max_abs_error_sliding_n[2]
        ),
    )
}

fn fig5_6(r: &RunResult) -> Verdict {
    let Some(m) = m3(&r.variants[0]) else {
        return v(false, "no three-axis metrics".into());
    };
    let want = [10.0, 10.0, -40.0];
    let reached = m
        .mean_force_final_n
        .iter()
        .zip(want)
        .all(|(g, w)| (g - w).abs() < 1.0);
    let elastic = 200f64.sqrt() / r.scenario.stick_stiffness_n_per_mm.max(1e-9);
    let f = m.mean_force_final_n;
    v(
        reached && m.slip_mm < elastic + 0.3 && m.final_lateral_speed_mm_s < 0.1,
        format!(
            "final force ({:.2}, {:.2}, {:.2}) N; tool moved {:.2} mm (stick-spring deflection {elastic:.2} mm), final lateral speed {:.3} mm/s",
            f[0], f[1], f[2], m.slip_mm, m.final_lateral_speed_mm_s
        ),
    )
}

fn fig5_7(r: &RunResult) -> Verdict {
    let x = &r.variants[0];
    let Some(m) = m3(x) else {
        return v(false, "no three-axis metrics".into());
    };
    let (Some(p0), Some(p1)) = (m.path_start_s, m.path_end_s) else {
        return v(false, "the slide did not run".into());
    };
    let at = |t: f64| {
        x.axes
            .iter()
            .find(|a| a.t_s >= t)
            .map_or(f64::NAN, |a| a.plant_x_mm[2])
    };
    let rise = at(p1) - at(p0);
    let slope = 60.0 * 3f64.to_radians().tan();
    let (es, ee) = (m.mean_error_sliding_n[2], m.mean_error_final_n[2]);
    v(
        (rise - slope).abs() < 0.2 * slope && es > 1.0 && ee.abs() < 0.6 && ee.abs() < 0.5 * es,
        format!(
            "z rises {rise:.2} mm over the slide (60·tan 3° = {slope:.2} mm); Fz error {es:+.2} N sliding, {ee:+.2} N after"
        ),
    )
}

fn fig5_8(r: &RunResult) -> Verdict {
    let Some(m) = m3(&r.variants[0]) else {
        return v(false, "no three-axis metrics".into());
    };
    v(
        m.path_deviation_rms_mm > 0.5
            && m.path_deviation_cos_friction > 0.5
            && m.correction_cos_friction > 0.7
            && m.mean_error_sliding_n[2].abs() < 1.5,
        format!(
            "path deviation {:.2} mm rms; cosine to the friction force {:.2} (position correction {:.2}); Fz error {:+.2} N",
            m.path_deviation_rms_mm,
            m.path_deviation_cos_friction,
            m.correction_cos_friction,
            m.mean_error_sliding_n[2]
        ),
    )
}

fn fig5_9(r: &RunResult) -> Verdict {
    let Some(m) = m3(&r.variants[0]) else {
        return v(false, "no three-axis metrics".into());
    };
    v(
        m.path_deviation_rms_mm > 0.5 && m.path_deviation_max_mm < 10.0,
        format!(
            "xy path vs the commanded circle: deviation {:.2} mm rms, {:.2} mm max, mean radius error {:+.2} mm",
            m.path_deviation_rms_mm, m.path_deviation_max_mm, m.circle_radius_error_mean_mm
        ),
    )
}

fn fig5_10(r: &RunResult) -> Verdict {
    let (p, a) = (&r.variants[0], &r.variants[1]);
    let (Some(p3), Some(a3)) = (m3(p), m3(a)) else {
        return v(false, "no three-axis metrics".into());
    };
    let main = p.metrics.overshoot_pct > a.metrics.overshoot_pct + 50.0
        && p3.fz_peak_to_peak_final_n > 20.0
        && p3.fz_peak_to_peak_final_n > 5.0 * a3.fz_peak_to_peak_final_n;
    let status = match (main, p.metrics.contact_lost) {
        (false, _) => Status::NotReproduced,
        (true, true) => Status::Partly,
        (true, false) => Status::Reproduced,
    };
    Verdict {
        status,
        evidence: format!(
            "overshoot PID {:.0} % vs adaptive {:.0} %; Fz peak-to-peak over the last third PID {:.1} N vs {:.1} N; PID loses contact: {}",
            p.metrics.overshoot_pct,
            a.metrics.overshoot_pct,
            p3.fz_peak_to_peak_final_n,
            a3.fz_peak_to_peak_final_n,
            if p.metrics.contact_lost { "yes" } else { "no" }
        ),
    }
}

/// Every thesis figure 4.4–4.10, 5.2–5.10 with its check.
pub const FIGURES: &[Figure] = &[
    Figure {
        figure: "4.4",
        scenario: "fig4_4",
        plot: "error.png",
        statement: "the desired force-error course em starts at Fr at contact and decays to 0 (critically damped model, ω = 20 rad/s)",
        why_not: "",
        note: "",
        check: fig4_4,
    },
    Figure {
        figure: "4.5",
        scenario: "fig4_5",
        plot: "force.png",
        statement: "with an ideal joint the force follows Fr − em; with the joint model an impact impulse appears, larger at the faster approach",
        why_not: "",
        note: "The joint model is the twin's (the thesis's identified model is not printed; docs/errata/sim.md §2).",
        check: fig4_5,
    },
    Figure {
        figure: "4.6",
        scenario: "fig4_6",
        plot: "error.png",
        statement: "the force error e and its derivative track em and ėm",
        why_not: "",
        note: "",
        check: fig4_6,
    },
    Figure {
        figure: "4.7",
        scenario: "fig4_7",
        plot: "adaptive.png",
        statement: "the adaptive parameter f converges to xE + Fr/kE (3.7); kp, kd settle",
        why_not: "",
        note: "",
        check: fig4_7,
    },
    Figure {
        figure: "4.8",
        scenario: "fig4_8",
        plot: "position.png",
        statement: "the actual position Xm follows the reference Xr and stops at the surface",
        why_not: "",
        note: "",
        check: fig4_8,
    },
    Figure {
        figure: "4.9",
        scenario: "fig4_9",
        plot: "force.png",
        statement: "both the fast and the slow reference model are tracked by the force",
        why_not: "",
        note: "",
        check: fig4_9,
    },
    Figure {
        figure: "4.10",
        scenario: "fig4_10",
        plot: "force.png",
        statement: "the stiffer impedance (1, 7, 11) oscillates more around Fr than the compliant (1, 5, 9)",
        why_not: "the statement depends on the thesis's identified joint model, which is not printed; with the twin's guessed joint model (P position loop around the M3 drive, docs/errata/sim.md §2–§3) both settle and the stiffer one settles faster. The full twin with the firmware shows the thesis's tendency for Fig. 5.2's pair (row 5.2).",
        note: "",
        check: fig4_10,
    },
    Figure {
        figure: "5.2",
        scenario: "fig5_2",
        plot: "force.png",
        statement: "firmware 1-DOF on the robot: both impedances reach Fr = 10 N; (1, 6.32, 10) oscillates more than (1, 5, 3)",
        why_not: "",
        note: "The table's stiffness is not printed: the §4 value 64 N/mm in series with the arm's 25 N/mm structural compliance (docs/errata/sim.md §5; docs/errata/mrac.md §8); LM628 force-mode gains kp 16, kd 200 (not printed).",
        check: fig5_2,
    },
    Figure {
        figure: "5.3",
        scenario: "fig5_3",
        plot: "force.png",
        statement: "fast and slow reference models are tracked; the slow one keeps the force lower for longer",
        why_not: "",
        note: "As Fig. 5.2: 64 N/mm table in series with 25 N/mm arm compliance; LM628 kp 16, kd 200.",
        check: fig5_3,
    },
    Figure {
        figure: "5.4",
        scenario: "fig5_4",
        plot: "force.png",
        statement: "approaching at 40 mm/s gives a clearly larger impact impulse; the steps Fr 10 → 5 → 12 N are tracked",
        why_not: "",
        note: "As Fig. 5.2: 64 N/mm table in series with 25 N/mm arm compliance; LM628 kp 16, kd 200.",
        check: fig5_4,
    },
    Figure {
        figure: "5.5",
        scenario: "fig5_5",
        plot: "force_xyz.png",
        statement: "press 40 N and slide along y at 100 mm/s: Fz held while sliding; friction shows as a force along y",
        why_not: "",
        note: "Unprinted §5.2 values (docs/errata/sim.md §7, §9): wooden table μ = 0.5 with a 25 N/mm stick spring, table 5 mm below the tool-down pose.",
        check: fig5_5,
    },
    Figure {
        figure: "5.6",
        scenario: "fig5_6",
        plot: "force_xyz.png",
        statement: "the force vector (10, 10, −40) N is reached without slip",
        why_not: "",
        note: "",
        check: fig5_6,
    },
    Figure {
        figure: "5.7",
        scenario: "fig5_7",
        plot: "force_xyz.png",
        statement: "sliding at 30 mm/s on the 3° tilted table: z is corrected; the force error is non-zero while sliding and decays after the slide stops",
        why_not: "",
        note: "",
        check: fig5_7,
    },
    Figure {
        figure: "5.8",
        scenario: "fig5_8",
        plot: "force_xyz.png",
        statement: "a circle on the tilted table with the §5.2 gains: the path deviates in the direction of the friction forces (x, y comply)",
        why_not: "",
        note: "",
        check: fig5_8,
    },
    Figure {
        figure: "5.9",
        scenario: "fig5_8",
        plot: "path_xy.png",
        statement: "the xy path against the commanded circle: a visible, bounded deviation",
        why_not: "",
        note: "",
        check: fig5_9,
    },
    Figure {
        figure: "5.10",
        scenario: "fig5_10",
        plot: "force_xyz.png",
        statement: "PID force control on the hard table at 40 N overshoots strongly and keeps oscillating around Fr (the adaptive controller does not)",
        why_not: "the PID gains are not printed (docs/errata/sim.md §8); with the chosen gains kp 0.1 mm/N, ki 1 mm/(N·s) the overshoot and the persistent oscillation are reproduced, but the twin's oscillation is a bouncing limit cycle (contact lost every period) where the thesis's stays in contact; with half the gains the PID settles instead.",
        note: "PID gains kp 0.1 mm/N, ki 1 mm/(N·s), kd 0 (not printed; docs/errata/sim.md §8).",
        check: fig5_10,
    },
];

/// The distinct scenarios of [`FIGURES`] in order.
#[must_use]
pub fn scenarios() -> Vec<&'static str> {
    let mut v: Vec<&str> = Vec::new();
    for f in FIGURES {
        if !v.contains(&f.scenario) {
            v.push(f.scenario);
        }
    }
    v
}
