//! What-if replay, **open loop**: a changed firmware (the recorded scenario with `--set`
//! changes or another firmware configuration) runs against the recorded reads
//! ([`hal_isreg::trace::OpenLoopBus`]); the plant does not react to what it commands. Per
//! experiment cycle, its setpoint `xc_mm` and its LM628 velocity words beside the recorded
//! ones, their differences, the first differing cycle; written as `what_if.csv`, `what_if.png`
//! and `what_if.md` ([`write_what_if`]), every one labelled open-loop.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use firmware::{StateRecord, flags};
use hal_isreg::IoBus;
use hal_isreg::trace::{BusAccess, OpenLoopBus};
use plotters::prelude::*;

use super::read::{Recording, Segment, raw_numbers};
use super::run::{SegmentRunner, drive, replay_err};
use crate::error::SimError;
use crate::outputs::plot::{color, register_font};
use crate::scenario::Scenario;

/// One experiment cycle of a what-if replay: recorded (`[0]`) and changed firmware (`[1]`).
#[derive(Debug, Clone, PartialEq)]
pub struct WhatIfCycle {
    /// Variant index.
    pub variant: usize,
    /// Experiment cycle.
    pub cycle: usize,
    /// Experiment time, s.
    pub t_s: f64,
    /// The commanded tool position `xc_mm` (base x, y, z), mm: recorded, what-if.
    pub xc_mm: [[f64; 3]; 2],
    /// The LM628 velocity words (16.16 counts/sample): recorded, what-if.
    pub velocity_word: [[u32; 5]; 2],
    /// The recorded cycle was in contact along z (`CONTACT_Z`).
    pub contact_z: bool,
}

impl WhatIfCycle {
    /// Whether the changed firmware commanded anything else than the recorded one.
    #[must_use]
    pub fn differs(&self) -> bool {
        // bit for bit; a non-finite value is `null` in the recording, so NaN equals NaN
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        self.velocity_word[0] != self.velocity_word[1]
            || (0..3).any(|k| !same(self.xc_mm[0][k], self.xc_mm[1][k]))
    }
}

/// The result of a what-if replay (open loop).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WhatIf {
    /// Every experiment cycle replayed.
    pub cycles: Vec<WhatIfCycle>,
    /// Where the changed firmware stopped reading what the recording has (variant, cycle,
    /// what): the replay of that variant ends there.
    pub misaligned: Vec<(usize, usize, String)>,
}

impl WhatIf {
    /// The first cycle (per variant) whose commands differ: `(variant, cycle, t_s)`.
    #[must_use]
    pub fn first_differences(&self) -> Vec<(usize, usize, f64)> {
        let mut out: Vec<(usize, usize, f64)> = Vec::new();
        for c in self.cycles.iter().filter(|c| c.differs()) {
            if !out.iter().any(|o| o.0 == c.variant) {
                out.push((c.variant, c.cycle, c.t_s));
            }
        }
        out
    }
}

/// The what-if side of one variant.
struct OpenLoop<'a> {
    index: usize,
    sc: &'a Scenario,
    states: &'a [Vec<u8>],
    writes: Vec<BusAccess>,
    out: &'a mut WhatIf,
}

impl SegmentRunner for OpenLoop<'_> {
    fn run(
        &mut self,
        seg: &Segment,
        cycle: Option<usize>,
        f: &mut dyn FnMut(&mut dyn IoBus) -> Option<StateRecord>,
    ) -> Result<bool, SimError> {
        let mut bus = OpenLoopBus::new(&seg.accesses, &mut self.writes);
        let rec = f(&mut bus);
        let at = cycle.unwrap_or(0);
        if let Err(e) = bus.writes() {
            return Err(replay_err(format!(
                "variant {} cycle {at}: {e}",
                self.index
            )));
        }
        if let Some(d) = bus.misaligned() {
            let what = format!("{} {}: {d}", seg.header.kind.name(), seg.header.index);
            self.out.misaligned.push((self.index, at, what));
            return Ok(true);
        }
        let (Some(n), Some(rec)) = (cycle, rec) else {
            return Ok(false);
        };
        let Some(msg) = self.states.get(n) else {
            return Ok(true);
        };
        let vw = raw_numbers::<5>(msg, "velocity_word").map(|x| x as u32);
        let flags_rec = raw_numbers::<1>(msg, "flags")[0] as u32;
        self.out.cycles.push(WhatIfCycle {
            variant: self.index,
            cycle: n,
            t_s: n as f64 * self.sc.controller_dt_s,
            xc_mm: [raw_numbers::<3>(msg, "xc_mm"), rec.xc_mm],
            velocity_word: [vw, rec.velocity_word],
            contact_z: flags_rec & flags::CONTACT_Z != 0,
        });
        Ok(false)
    }
}

/// Runs the firmware of `changed` (the recorded scenario with changes) open loop against the
/// reads of `recording`.
///
/// # Errors
/// As [`super::replay`] (no firmware, variants not matching, no bus trace).
pub fn what_if(recording: &Recording, changed: &Scenario) -> Result<WhatIf, SimError> {
    let run = crate::experiments::of(changed.kind)
        .firmware()
        .ok_or_else(|| replay_err("a chapter-4 scenario has no firmware to change"))?;
    if recording.variants.len() != changed.variants.len() {
        return Err(replay_err(format!(
            "the recording has {} variants, the changed scenario {}",
            recording.variants.len(),
            changed.variants.len()
        )));
    }
    let mut out = WhatIf::default();
    for (i, (v, vr)) in changed.variants.iter().zip(&recording.variants).enumerate() {
        let mut ol = OpenLoop {
            index: i,
            sc: changed,
            states: &vr.states,
            writes: vec![BusAccess::default(); crate::experiments::buslog::SEGMENT_CAPACITY],
            out: &mut out,
        };
        drive(changed, &run, (i, v), vr, &mut ol)?;
    }
    Ok(out)
}

/// Writes `what_if.csv` (one row per cycle: recorded, what-if and difference of `xc_mm` and
/// of every velocity word), `what_if.png` (the x, y and z setpoints of both, per variant, one panel each) and
/// `what_if.md` (the summary) into `dir`; `changes` names what was changed.
///
/// # Errors
/// [`SimError::Output`].
pub fn write_what_if(w: &WhatIf, changes: &str, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let err = |p: &Path, e: &dyn std::fmt::Display| SimError::Output {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| err(dir, &e))?;
    let mut csv = String::from(
        "# OPEN-LOOP what-if replay: the plant did not react to the changed commands\nvariant,cycle,t_s,contact_z",
    );
    for k in ["x", "y", "z"] {
        let _ = write!(csv, ",xc_{k}_mm_recorded,xc_{k}_mm_whatif,xc_{k}_mm_diff");
    }
    for j in 1..=5 {
        let _ = write!(csv, ",vw{j}_recorded,vw{j}_whatif,vw{j}_diff");
    }
    csv.push('\n');
    for c in &w.cycles {
        let _ = write!(
            csv,
            "{},{},{},{}",
            c.variant,
            c.cycle,
            c.t_s,
            u8::from(c.contact_z)
        );
        for k in 0..3 {
            let (a, b) = (c.xc_mm[0][k], c.xc_mm[1][k]);
            let _ = write!(csv, ",{a},{b},{}", b - a);
        }
        for j in 0..5 {
            let (a, b) = (c.velocity_word[0][j], c.velocity_word[1][j]);
            let _ = write!(csv, ",{a},{b},{}", i64::from(b) - i64::from(a));
        }
        csv.push('\n');
    }
    let p_csv = dir.join("what_if.csv");
    std::fs::write(&p_csv, csv).map_err(|e| err(&p_csv, &e))?;
    let p_png = dir.join("what_if.png");
    plot(w, &p_png).map_err(|e| err(&p_png, &e))?;
    let mut md = format!(
        "# What-if replay (OPEN LOOP)\n\nChanges: `{changes}`. The changed firmware ran against \
         the recorded bus reads; the plant did not react to its commands, so after the first \
         difference the recorded inputs no longer answer what it commanded.\n\n"
    );
    let firsts = w.first_differences();
    let variants = w
        .cycles
        .iter()
        .map(|c| c.variant)
        .max()
        .map_or(0, |m| m + 1);
    for v in 0..variants {
        let n = w.cycles.iter().filter(|c| c.variant == v).count();
        match firsts.iter().find(|f| f.0 == v) {
            Some(&(_, c, t)) => {
                let _ = writeln!(
                    md,
                    "- variant {v}: {n} cycles; commands first differ at cycle {c} (t = {t:.4} s)"
                );
            }
            None => {
                let _ = writeln!(md, "- variant {v}: {n} cycles; commands identical");
            }
        }
    }
    for (v, c, what) in &w.misaligned {
        let _ = writeln!(
            md,
            "- variant {v}: from cycle {c} the changed firmware reads other ports than recorded ({what}); replay of the variant ended there"
        );
    }
    let p_md = dir.join("what_if.md");
    std::fs::write(&p_md, md).map_err(|e| err(&p_md, &e))?;
    Ok(vec![p_csv, p_png, p_md])
}

/// Height of one panel of `what_if.png` (x, y and z setpoints, stacked), px.
pub const PLOT_PANEL_HEIGHT_PX: u32 = 400;
/// Width of `what_if.png`, px.
pub const PLOT_WIDTH_PX: u32 = 900;

/// The points `(t_s, xc_mm[axis])` of `variant`, recorded (`side` 0) or what-if (1), finite
/// values only.
fn axis_points(w: &WhatIf, variant: usize, side: usize, axis: usize) -> Vec<(f64, f64)> {
    w.cycles
        .iter()
        .filter(|c| c.variant == variant && c.xc_mm[side][axis].is_finite())
        .map(|c| (c.t_s, c.xc_mm[side][axis]))
        .collect()
}

/// `what_if.png`: the x, y and z setpoints of both firmwares, one panel each.
fn plot(w: &WhatIf, path: &Path) -> Result<(), String> {
    register_font();
    let root =
        BitMapBackend::new(path, (PLOT_WIDTH_PX, 3 * PLOT_PANEL_HEIGHT_PX)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    for (axis, area) in root.split_evenly((3, 1)).iter().enumerate() {
        panel(w, area, axis)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// One panel of [`plot`]: the setpoint along `axis` (0 x, 1 y, 2 z).
fn panel(
    w: &WhatIf,
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    axis: usize,
) -> Result<(), String> {
    let name = ["x", "y", "z"][axis];
    let (lo, hi) = w
        .cycles
        .iter()
        .flat_map(|c| [c.xc_mm[0][axis], c.xc_mm[1][axis]])
        .filter(|z| z.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
            (a.min(z), b.max(z))
        });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (-1.0, 1.0)
    };
    let t1 = w.cycles.iter().map(|c| c.t_s).fold(1e-3, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("OPEN-LOOP what-if: {name} setpoint xc (plant does not react)"),
            ("sans-serif", 20),
        )
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(format!("xc {name} (mm)"))
        .draw()
        .map_err(|e| e.to_string())?;
    let variants = w
        .cycles
        .iter()
        .map(|c| c.variant)
        .max()
        .map_or(0, |m| m + 1);
    for v in 0..variants {
        for side in 0..2 {
            let c = color(2 * v + side);
            let label = format!("v{v} {}", if side == 0 { "recorded" } else { "what-if" });
            chart
                .draw_series(LineSeries::new(
                    axis_points(w, v, side, axis),
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_panel_plots_its_own_axis_of_each_side() {
        let c = |variant, cycle: usize, rec: [f64; 3], wi: [f64; 3]| WhatIfCycle {
            variant,
            cycle,
            t_s: cycle as f64 * 0.01,
            xc_mm: [rec, wi],
            velocity_word: [[0; 5]; 2],
            contact_z: false,
        };
        let w = WhatIf {
            cycles: vec![
                c(0, 0, [1.0, 2.0, 3.0], [1.5, 2.5, 3.5]),
                c(0, 1, [4.0, f64::NAN, 6.0], [4.5, 5.5, 6.5]),
                c(1, 0, [7.0, 8.0, 9.0], [7.0, 8.0, 9.0]),
            ],
            misaligned: Vec::new(),
        };
        assert_eq!(axis_points(&w, 0, 0, 0), vec![(0.0, 1.0), (0.01, 4.0)]);
        assert_eq!(axis_points(&w, 0, 0, 1), vec![(0.0, 2.0)], "NaN left out");
        assert_eq!(axis_points(&w, 0, 1, 2), vec![(0.0, 3.5), (0.01, 6.5)]);
        assert_eq!(axis_points(&w, 1, 1, 1), vec![(0.0, 8.0)]);
    }
}
