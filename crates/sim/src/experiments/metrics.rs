//! Metrics of a run, computed from its trace.

use serde::Serialize;

use super::trace::{Row, Row3};

/// One segment of constant reference force after contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Segment {
    /// Segment start, s (contact time for the first).
    pub start_s: f64,
    /// Reference force, N.
    pub fr_n: f64,
    /// Mean `Fr − F` over the last third of the segment (at least 0.25 s, at most 1 s), N.
    pub steady_state_error_n: f64,
    /// Time from the segment start until `|F − Fr|` stays within the band, s (`None`: never).
    pub settling_time_s: Option<f64>,
}

/// Metrics of one run (the list).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// First cycle in contact, s.
    pub contact_time_s: Option<f64>,
    /// Largest measured force after contact, N.
    pub peak_force_n: f64,
    /// Largest excess of the measured force over the prescribed course `Fr − em` after
    /// contact (the impact impulse), N.
    pub impact_peak_n: f64,
    /// `(peak − Fr)/Fr` of the first segment, %, ≥ 0.
    pub overshoot_pct: f64,
    /// Settling time of the first segment, s.
    pub settling_time_s: Option<f64>,
    /// Settling band used: max(5 % of Fr, 0.25 N), N.
    pub settling_band_n: f64,
    /// Steady-state error `Fr − F` of the last segment, N.
    pub steady_state_error_n: f64,
    /// RMS of `e − em` while in contact, N.
    pub rms_e_minus_em_n: f64,
    /// RMS of `F − Fr` after the first segment settled (oscillation around Fr), N.
    pub rms_force_after_settling_n: f64,
    /// Final `f`, mm.
    pub final_f_mm: f64,
    /// Final `kp`, mm/N.
    pub final_kp_mm_per_n: f64,
    /// Final `kd`, mm·s/N.
    pub final_kd_mm_s_per_n: f64,
    /// RMS of `Xc − Xm` (position-loop tracking), mm.
    pub position_tracking_rms_mm: f64,
    /// Max of `|Xc − Xm|`, mm.
    pub position_tracking_max_mm: f64,
    /// Whether contact was lost after it was made.
    pub contact_lost: bool,
    /// Segments of constant reference after contact.
    pub segments: Vec<Segment>,
    /// The three-axis metrics (`firmware_3axis` scenarios).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub three_axis: Option<Metrics3>,
}

fn rms(it: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in it {
        s += x * x;
        n += 1;
    }
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// Computes the metrics of a trace.
#[must_use]
pub fn compute(rows: &[Row]) -> Metrics {
    let ci = rows.iter().position(|r| r.in_contact);
    let last = rows.last().copied().unwrap_or_default();
    let track = rms(rows.iter().map(|r| r.xc_mm - r.xm_mm));
    let track_max = rows
        .iter()
        .map(|r| (r.xc_mm - r.xm_mm).abs())
        .fold(0.0, f64::max);
    let Some(ci) = ci else {
        return Metrics {
            contact_time_s: None,
            peak_force_n: rows.iter().map(|r| r.force_n).fold(0.0, f64::max),
            impact_peak_n: 0.0,
            overshoot_pct: 0.0,
            settling_time_s: None,
            settling_band_n: 0.0,
            steady_state_error_n: last.fr_n - last.force_n,
            rms_e_minus_em_n: 0.0,
            rms_force_after_settling_n: 0.0,
            final_f_mm: last.f_mm,
            final_kp_mm_per_n: last.kp_mm_per_n,
            final_kd_mm_s_per_n: last.kd_mm_s_per_n,
            position_tracking_rms_mm: track,
            position_tracking_max_mm: track_max,
            contact_lost: false,
            segments: Vec::new(),
            three_axis: None,
        };
    };
    let c = &rows[ci..];
    // segments of constant Fr
    let mut bounds = vec![0usize];
    for i in 1..c.len() {
        if c[i].fr_n.to_bits() != c[i - 1].fr_n.to_bits() {
            bounds.push(i);
        }
    }
    bounds.push(c.len());
    let mut segments = Vec::new();
    for w in bounds.windows(2) {
        let seg = &c[w[0]..w[1]];
        if seg.is_empty() {
            continue;
        }
        let fr = seg[0].fr_n;
        let band = (0.05 * fr.abs()).max(0.25);
        let t0 = seg[0].t_s;
        let t_end = seg[seg.len() - 1].t_s;
        let tail_from = t_end - ((t_end - t0) / 3.0).clamp(0.25, 1.0);
        let tail: Vec<f64> = seg
            .iter()
            .filter(|r| r.t_s >= tail_from)
            .map(|r| fr - r.force_n)
            .collect();
        let sse = if tail.is_empty() {
            0.0
        } else {
            tail.iter().sum::<f64>() / tail.len() as f64
        };
        let last_out = seg.iter().rposition(|r| (r.force_n - fr).abs() > band);
        let settling = match last_out {
            None => Some(0.0),
            Some(i) if i + 1 < seg.len() => Some(seg[i + 1].t_s - t0),
            Some(_) => None,
        };
        segments.push(Segment {
            start_s: t0,
            fr_n: fr,
            steady_state_error_n: sse,
            settling_time_s: settling,
        });
    }
    let first_end = bounds[1];
    let first = &c[..first_end];
    let fr0 = first[0].fr_n;
    let peak = c.iter().map(|r| r.force_n).fold(f64::MIN, f64::max);
    let peak_first = first.iter().map(|r| r.force_n).fold(f64::MIN, f64::max);
    let band = (0.05 * fr0.abs()).max(0.25);
    let settle = segments[0].settling_time_s;
    let after: Vec<f64> = match settle {
        Some(ts) => first
            .iter()
            .filter(|r| r.t_s >= first[0].t_s + ts)
            .map(|r| r.force_n - fr0)
            .collect(),
        None => Vec::new(),
    };
    Metrics {
        contact_time_s: Some(rows[ci].t_s),
        peak_force_n: peak,
        impact_peak_n: c
            .iter()
            .map(|r| r.force_n - r.fr_minus_em_n)
            .fold(f64::MIN, f64::max),
        overshoot_pct: if fr0 != 0.0 {
            ((peak_first - fr0) / fr0.abs() * 100.0).max(0.0)
        } else {
            0.0
        },
        settling_time_s: settle,
        settling_band_n: band,
        steady_state_error_n: segments.last().map_or(0.0, |s| s.steady_state_error_n),
        rms_e_minus_em_n: rms(c.iter().filter(|r| r.in_contact).map(|r| r.e_n - r.em_n)),
        rms_force_after_settling_n: rms(after.into_iter()),
        final_f_mm: last.f_mm,
        final_kp_mm_per_n: last.kp_mm_per_n,
        final_kd_mm_s_per_n: last.kd_mm_s_per_n,
        position_tracking_rms_mm: track,
        position_tracking_max_mm: track_max,
        contact_lost: c.iter().any(|r| !r.in_contact) || c.iter().any(|r| r.force_n <= 0.0),
        segments,
        three_axis: None,
    }
}

/// Metrics of a §5.2 three-axis run (firmware force convention: the force the tool exerts on
/// the table in base axes, pressing down is `F_z < 0`; errors are `Fr − F`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics3 {
    /// First cycle in contact, s.
    pub contact_time_s: Option<f64>,
    /// First cycle with the path running, s.
    pub path_start_s: Option<f64>,
    /// Last cycle in which the commanded path point moved, s.
    pub path_end_s: Option<f64>,
    /// Mean plant force per axis while sliding (path start + 0.25 s … path end), N.
    pub mean_force_sliding_n: [f64; 3],
    /// Mean `Fr − F` per axis while sliding, N.
    pub mean_error_sliding_n: [f64; 3],
    /// Largest `|Fr − F|` per axis while sliding, N.
    pub max_abs_error_sliding_n: [f64; 3],
    /// Mean tool velocity while sliding, mm/s.
    pub mean_velocity_sliding_mm_s: [f64; 3],
    /// Mean plant force per axis over the last 0.5 s, N.
    pub mean_force_final_n: [f64; 3],
    /// Mean `Fr − F` per axis over the last 0.5 s, N.
    pub mean_error_final_n: [f64; 3],
    /// Largest `|F_z|` after contact, N.
    pub peak_force_z_n: f64,
    /// Largest xy distance of the tool from its contact point, mm.
    pub slip_mm: f64,
    /// Mean xy speed of the tool over the last 1 s, mm/s (creep).
    pub final_lateral_speed_mm_s: f64,
    /// RMS of the xy deviation of the tool from the commanded path point while the path runs, mm.
    pub path_deviation_rms_mm: f64,
    /// Largest xy deviation from the commanded path point, mm.
    pub path_deviation_max_mm: f64,
    /// Mean cosine between the xy deviation (tool − commanded) and the lateral force the table
    /// exerts on the tool (the friction), while the path moves (1 = same direction).
    pub path_deviation_cos_friction: f64,
    /// Mean cosine between the firmware's lateral correction `XC − Xd` and the friction force
    /// on the tool while the path runs.
    pub correction_cos_friction: f64,
    /// Circle: mean of (tool radius − commanded radius) about the commanded centre, mm.
    pub circle_radius_error_mean_mm: f64,
    /// Peak-to-peak of `F_z` over the last third of the contact phase, N (oscillation).
    pub fz_peak_to_peak_final_n: f64,
    /// Standard deviation of `F_z` over the last third of the contact phase, N.
    pub fz_std_final_n: f64,
}

impl Metrics3 {
    /// One summary line.
    #[must_use]
    pub fn summary(&self) -> String {
        format!(
            "3-axis: F sliding {:.2?} N (err {:.2?}), F final {:.2?} N (err {:.2?}), |Fz| peak {:.1} N, slip {:.3} mm, path dev rms {:.2} mm (cos to friction {:.2}), Fz p-p final {:.2} N",
            self.mean_force_sliding_n,
            self.mean_error_sliding_n,
            self.mean_force_final_n,
            self.mean_error_final_n,
            self.peak_force_z_n,
            self.slip_mm,
            self.path_deviation_rms_mm,
            self.path_deviation_cos_friction,
            self.fz_peak_to_peak_final_n
        )
    }
}

fn mean3<'a>(it: impl Iterator<Item = &'a Row3>, get: impl Fn(&Row3) -> [f64; 3]) -> [f64; 3] {
    let (mut s, mut n) = ([0.0; 3], 0usize);
    for r in it {
        let v = get(r);
        for k in 0..3 {
            s[k] += v[k];
        }
        n += 1;
    }
    if n == 0 {
        [0.0; 3]
    } else {
        s.map(|x| x / n as f64)
    }
}

fn cos2(a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let (na, nb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
    (na > 1e-9 && nb > 1e-9).then(|| (a[0] * b[0] + a[1] * b[1]) / (na * nb))
}

/// Computes the three-axis metrics of a trace of `sc`.
#[must_use]
pub fn compute3(rows: &[Row3], sc: &crate::scenario::Scenario) -> Metrics3 {
    let t_end = rows.last().map_or(0.0, |r| r.t_s);
    let ci = rows.iter().position(|r| r.in_contact);
    let p0 = rows.iter().position(|r| r.path_running);
    // the firmware keeps the finished path's end point: the path ends where Xd stops moving
    let p1 = p0.and_then(|a| {
        (a + 1..rows.len())
            .rev()
            .find(|&i| {
                rows[i].path_running
                    && (rows[i].x_desired_mm[0] - rows[i - 1].x_desired_mm[0])
                        .hypot(rows[i].x_desired_mm[1] - rows[i - 1].x_desired_mm[1])
                        > 1e-9
            })
            .or(Some(a))
    });
    let err = |r: &Row3| [0, 1, 2].map(|k| r.fr_n[k] - r.force_n[k]);
    let sliding: Vec<&Row3> = match (p0, p1) {
        (Some(a), Some(b)) => rows[a..=b]
            .iter()
            .filter(|r| r.t_s >= rows[a].t_s + 0.25)
            .collect(),
        _ => Vec::new(),
    };
    let mut vel = [0.0; 3];
    if let (Some(f), Some(l)) = (sliding.first(), sliding.last())
        && l.t_s > f.t_s
    {
        vel = [0, 1, 2].map(|k| (l.plant_x_mm[k] - f.plant_x_mm[k]) / (l.t_s - f.t_s));
    }
    let mut max_err = [0.0f64; 3];
    for r in &sliding {
        let e = err(r);
        for k in 0..3 {
            max_err[k] = max_err[k].max(e[k].abs());
        }
    }
    let fin = || rows.iter().filter(|r| r.t_s >= t_end - 0.5);
    let (slip, peak) = ci.map_or((0.0, 0.0), |c| {
        let x0 = rows[c].plant_x_mm;
        let slip = rows[c..]
            .iter()
            .map(|r| (r.plant_x_mm[0] - x0[0]).hypot(r.plant_x_mm[1] - x0[1]))
            .fold(0.0, f64::max);
        let peak = rows[c..]
            .iter()
            .map(|r| r.force_n[2].abs())
            .fold(0.0, f64::max);
        (slip, peak)
    });
    let last_s: Vec<&Row3> = rows.iter().filter(|r| r.t_s >= t_end - 1.0).collect();
    let creep = match (last_s.first(), last_s.last()) {
        (Some(a), Some(b)) if b.t_s > a.t_s => {
            (b.plant_x_mm[0] - a.plant_x_mm[0]).hypot(b.plant_x_mm[1] - a.plant_x_mm[1])
                / (b.t_s - a.t_s)
        }
        _ => 0.0,
    };
    // path deviation and its direction relative to the friction force on the tool
    let running: Vec<&Row3> = match (p0, p1) {
        (Some(a), Some(b)) => rows[a..=b].iter().collect(),
        _ => Vec::new(),
    };
    let (mut s2, mut dmax, mut cs, mut nc, mut cc, mut ncc) = (0.0, 0.0f64, 0.0, 0, 0.0, 0);
    for r in &running {
        let d = [
            r.plant_x_mm[0] - r.x_desired_mm[0],
            r.plant_x_mm[1] - r.x_desired_mm[1],
        ];
        let on_tool = [-r.force_n[0], -r.force_n[1]];
        let h = d[0].hypot(d[1]);
        s2 += h * h;
        dmax = dmax.max(h);
        if let Some(c) = cos2(d, on_tool) {
            cs += c;
            nc += 1;
        }
        let corr = [
            r.xc_mm[0] - r.x_desired_mm[0],
            r.xc_mm[1] - r.x_desired_mm[1],
        ];
        if let Some(c) = cos2(corr, on_tool) {
            cc += c;
            ncc += 1;
        }
    }
    let mut radius_err = 0.0;
    if let (
        Some(firmware::Path::Circle {
            center_offset_mm, ..
        }),
        Some(a),
    ) = (sc.task.and_then(|t| t.path), p0)
    {
        // the path starts one cycle before its first recorded point; its start is the hold
        // point, i.e. the desired point of the cycle before
        let s0 = rows[a.saturating_sub(1)].x_desired_mm;
        let c = [s0[0] + center_offset_mm[0], s0[1] + center_offset_mm[1]];
        let r0 = center_offset_mm[0].hypot(center_offset_mm[1]);
        let n = running.len().max(1) as f64;
        radius_err = running
            .iter()
            .map(|r| (r.plant_x_mm[0] - c[0]).hypot(r.plant_x_mm[1] - c[1]) - r0)
            .sum::<f64>()
            / n;
    }
    let (mut p2p, mut sd) = (0.0, 0.0);
    if let Some(c) = ci {
        let t0 = rows[c].t_s + (t_end - rows[c].t_s) * 2.0 / 3.0;
        let fz: Vec<f64> = rows
            .iter()
            .filter(|r| r.t_s >= t0)
            .map(|r| r.force_n[2])
            .collect();
        if !fz.is_empty() {
            let (lo, hi) = fz
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                    (l.min(x), h.max(x))
                });
            p2p = hi - lo;
            let m = fz.iter().sum::<f64>() / fz.len() as f64;
            sd = (fz.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / fz.len() as f64).sqrt();
        }
    }
    Metrics3 {
        contact_time_s: ci.map(|c| rows[c].t_s),
        path_start_s: p0.map(|i| rows[i].t_s),
        path_end_s: p1.map(|i| rows[i].t_s),
        mean_force_sliding_n: mean3(sliding.iter().copied(), |r| r.force_n),
        mean_error_sliding_n: mean3(sliding.iter().copied(), err),
        max_abs_error_sliding_n: max_err,
        mean_velocity_sliding_mm_s: vel,
        mean_force_final_n: mean3(fin(), |r| r.force_n),
        mean_error_final_n: mean3(fin(), err),
        peak_force_z_n: peak,
        slip_mm: slip,
        final_lateral_speed_mm_s: creep,
        path_deviation_rms_mm: if running.is_empty() {
            0.0
        } else {
            (s2 / running.len() as f64).sqrt()
        },
        path_deviation_max_mm: dmax,
        path_deviation_cos_friction: if nc > 0 { cs / nc as f64 } else { 0.0 },
        correction_cos_friction: if ncc > 0 { cc / ncc as f64 } else { 0.0 },
        circle_radius_error_mean_mm: radius_err,
        fz_peak_to_peak_final_n: p2p,
        fz_std_final_n: sd,
    }
}
