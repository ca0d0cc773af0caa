//! Metrics of a run, computed from its trace.

use serde::Serialize;

use crate::trace::Row;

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
    }
}
