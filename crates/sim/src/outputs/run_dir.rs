//! A run's folder: `metrics.json`, one CSV per variant (and the per-axis CSV of the 3-axis
//! runs), the plots, and `run.mcap` recorded while the run goes ([`run_to_dir`], as `sim run`
//! does); the run's text summary.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::SimError;
use crate::experiments::metrics::Metrics;
use crate::experiments::trace;
use crate::experiments::{self, CycleObserver, RunResult, Tee};
use crate::scenario::{Scenario, Variant};

#[derive(Serialize)]
struct JsonVariant<'a> {
    label: &'a str,
    joint: String,
    speed_mm_s: f64,
    impedance: [f64; 3],
    zeta: f64,
    omega_rad_s: f64,
    law: String,
    csv: String,
    metrics: &'a Metrics,
    /// firmware time of the cycle that showed a `stop` command's `Stopped` mode, s (the
    /// variant ended there); absent when the variant ran its whole duration
    #[serde(skip_serializing_if = "Option::is_none")]
    stopped_at_s: Option<f64>,
}

#[derive(Serialize)]
struct JsonRun<'a> {
    scenario: &'a str,
    title: &'a str,
    seed: u64,
    duration_s: f64,
    controller_dt_s: f64,
    plant_dt_s: f64,
    expected_f_mm: f64,
    variants: Vec<JsonVariant<'a>>,
    /// `true` if SIGINT/SIGTERM ended the run early (absent otherwise)
    #[serde(skip_serializing_if = "Option::is_none")]
    interrupted: Option<bool>,
    /// the simulated time the interrupted run reached (its last variant's last cycle), s
    #[serde(skip_serializing_if = "Option::is_none")]
    time_reached_s: Option<f64>,
}

/// How the variants of a run ended, beyond their traces: a `stop` command, an interrupt
/// (`experiments::interrupt`). Written into `metrics.json` only when something happened, so
/// the outputs of a run that ran its course do not change.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunEnds {
    /// Per variant index: the firmware time of the first cycle in mode `Stopped`, s.
    pub stopped_at_s: Vec<Option<f64>>,
    /// The simulated time an interrupted run reached, s (`None`: not interrupted).
    pub interrupted_at_s: Option<f64>,
}

impl CycleObserver for RunEnds {
    fn begin_variant(&mut self, index: usize, _variant: &Variant) {
        if self.stopped_at_s.len() <= index {
            self.stopped_at_s.resize(index + 1, None);
        }
    }
    fn cycle(&mut self, rec: &firmware::StateRecord, _contact_normal_n: f64) {
        if rec.mode == firmware::Mode::Stopped.code()
            && let Some(s @ None) = self.stopped_at_s.last_mut()
        {
            *s = Some(rec.time_s);
        }
    }
}

/// What [`run_to_dir`] produced: the run, every file it wrote, and the recording's statistics.
#[derive(Debug)]
pub struct RecordedRun {
    /// The simulated run (traces, metrics).
    pub result: RunResult,
    /// Every file written into the output folder, `run.mcap` last (when recorded).
    pub files: Vec<PathBuf>,
    /// The MCAP recording's message counts and writer back-pressure (`None`: a run of
    /// [`run_to_dir_unrecorded`], no `run.mcap`).
    pub recording: Option<super::record::RecordStats>,
    /// How the variants ended (a `stop` command, an interrupt).
    pub ends: RunEnds,
}

/// Runs `sc` and writes everything a run produces into `dir`, as `sim run` does: `run.mcap`
/// (recorded off the hot path while the run goes), `metrics.json`, CSV traces and PNG plots.
/// `extra` (live publishing, pacing: a [`Tee`] of several, or `&mut ()`) sees
/// every cycle after the recorder.
///
/// The recording is closed (its summary written) whether the run succeeded or not, so a failed
/// run still leaves a readable `run.mcap` up to its last cycle.
///
/// The folder is replaced atomically (module `staging`): everything is written into
/// `.<name>.partial-<pid>` beside `dir`, which is renamed onto `dir` once complete. A run the
/// simulation stopped (a fault, exit 1) leaves a folder holding only its `run.mcap`; an
/// output error (a full disk, a file name too long) leaves `dir` as it was. `dir` must be
/// absent, empty or a folder of run outputs ([`super::is_run_output`]).
///
/// # Errors
/// Configuration or simulation errors of the variants, or an I/O error writing the outputs.
pub fn run_to_dir(
    sc: &Scenario,
    seed: u64,
    dir: &Path,
    progress: &mut dyn FnMut(f64),
    extra: &mut dyn CycleObserver,
) -> Result<RecordedRun, SimError> {
    run_to_dir_bus(sc, seed, dir, progress, extra, false)
}

/// [`run_to_dir`], recording the firmware's bus traffic in `run.mcap` if `record_bus`
/// (`sim run --record-bus`; replayed by `sim replay`).
///
/// # Errors
/// As [`run_to_dir`].
pub fn run_to_dir_bus(
    sc: &Scenario,
    seed: u64,
    dir: &Path,
    progress: &mut dyn FnMut(f64),
    extra: &mut dyn CycleObserver,
    record_bus: bool,
) -> Result<RecordedRun, SimError> {
    let cfg = super::record::RecordConfig::default();
    run_to_dir_with(sc, seed, dir, progress, extra, record_bus, cfg)
}

/// [`run_to_dir_bus`] with the recorder settings `cfg` (its profile: `sim run --profile`).
///
/// # Errors
/// As [`run_to_dir`].
pub fn run_to_dir_with(
    sc: &Scenario,
    seed: u64,
    dir: &Path,
    progress: &mut dyn FnMut(f64),
    extra: &mut dyn CycleObserver,
    record_bus: bool,
    cfg: super::record::RecordConfig,
) -> Result<RecordedRun, SimError> {
    // everything goes into a partial folder beside `dir`, renamed onto it at the end
    let staging = super::staging::Staging::begin(dir)?;
    let mut recorder =
        super::record::Recorder::start(&staging.path().join("run.mcap"), sc, seed, cfg)?;
    recorder.set_record_bus(record_bus);
    run_staged(sc, seed, (staging, dir), progress, extra, Some(recorder))
}

/// [`run_to_dir`] without the recorder (`sim run --no-record`): the same run, `metrics.json`,
/// CSV traces and plots, and no `run.mcap` ([`RecordedRun::recording`] is `None`). A run the
/// simulation stopped leaves `dir` as it was (there is no recording to keep).
///
/// # Errors
/// As [`run_to_dir`].
pub fn run_to_dir_unrecorded(
    sc: &Scenario,
    seed: u64,
    dir: &Path,
    progress: &mut dyn FnMut(f64),
    extra: &mut dyn CycleObserver,
) -> Result<RecordedRun, SimError> {
    let staging = super::staging::Staging::begin(dir)?;
    run_staged(sc, seed, (staging, dir), progress, extra, None)
}

/// Runs `sc` with `recorder` (if any) and `extra` observing, writes the outputs into the
/// partial folder of `staging` and commits it onto `dir` (the rules of [`run_to_dir`]).
fn run_staged(
    sc: &Scenario,
    seed: u64,
    (staging, dir): (super::staging::Staging, &Path),
    progress: &mut dyn FnMut(f64),
    extra: &mut dyn CycleObserver,
    mut recorder: Option<super::record::Recorder>,
) -> Result<RecordedRun, SimError> {
    let tmp = staging.path().to_path_buf();
    let mut ends = RunEnds::default();
    let res = {
        let mut obs = Tee(vec![&mut ends, extra]);
        if let Some(r) = recorder.as_mut() {
            obs.0.insert(0, r);
        }
        experiments::run_observed(sc, seed, progress, &mut obs)
    };
    if experiments::interrupt::requested()
        && let Ok(r) = &res
    {
        let t = r.time_reached_s();
        ends.interrupted_at_s = Some(t);
        let m = format!(
            "run interrupted (SIGINT/SIGTERM) at t = {} s after {} of {} variants",
            crate::error::num6(t),
            r.variants.len(),
            sc.variants.len()
        );
        if let Some(rec) = recorder.as_mut() {
            rec.log_event(t, true, &m);
        }
    }
    let recording = recorder.map(super::record::Recorder::finish).transpose();
    let result = match res {
        Ok(r) => r,
        Err(e) => {
            // the simulation failed: its closed recording (the error in its log) is the
            // run's only output and replaces the folder; an unreadable one is dropped
            if matches!(recording, Ok(Some(_))) {
                staging.commit()?;
            }
            return Err(e);
        }
    };
    let mut recording = recording?;
    let mut files = result.write_ends(&tmp, &ends)?;
    if let Some(r) = &recording {
        files.push(r.path.clone());
    }
    staging.commit()?;
    // the files under their final names
    for f in &mut files {
        if let Some(n) = f.file_name() {
            *f = dir.join(n);
        }
    }
    if let Some(r) = &mut recording {
        r.path = dir.join("run.mcap");
    }
    Ok(RecordedRun {
        result,
        files,
        recording,
        ends,
    })
}

/// Test hook of the full-disk test: with this variable set to a file name prefix, writing a
/// file whose name starts with it writes half its bytes and fails with `ENOSPC`, as a full
/// disk does (`tests/output_folder.rs`).
#[doc(hidden)]
pub const FULL_DISK_HOOK: &str = "IRB6_SIM_TEST_ENOSPC";

/// Writes one output file (`std::fs::write`, or the full-disk hook's half file and error).
fn put(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(prefix) = std::env::var_os(FULL_DISK_HOOK)
        && let (Some(name), Some(prefix)) = (path.file_name(), prefix.to_str())
        && !prefix.is_empty()
        && name.to_string_lossy().starts_with(prefix)
    {
        std::fs::write(path, &bytes[..bytes.len() / 2])?;
        return Err(std::io::Error::from_raw_os_error(libc::ENOSPC));
    }
    std::fs::write(path, bytes)
}

fn slug(s: &str) -> String {
    let mut o: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    while o.contains("__") {
        o = o.replace("__", "_");
    }
    o.trim_matches('_').to_owned()
}

impl RunResult {
    /// The simulated time of the last variant's last cycle, s (0 without a cycle).
    #[must_use]
    pub fn time_reached_s(&self) -> f64 {
        self.variants
            .last()
            .and_then(|v| v.rows.last())
            .map_or(0.0, |r| r.t_s)
    }

    /// The metrics JSON text.
    #[must_use]
    pub fn metrics_json(&self) -> String {
        self.metrics_json_ends(&RunEnds::default())
    }

    /// [`Self::metrics_json`] with how the variants ended (`stopped_at_s` per variant,
    /// `interrupted` and `time_reached_s`; each only when it happened).
    #[must_use]
    pub fn metrics_json_ends(&self, ends: &RunEnds) -> String {
        let sc = &self.scenario;
        let j = JsonRun {
            scenario: &sc.name,
            title: &sc.title,
            seed: self.seed,
            duration_s: sc.duration_s,
            controller_dt_s: sc.controller_dt_s,
            plant_dt_s: sc.plant_dt_s,
            expected_f_mm: sc.expected_f_mm(),
            variants: self
                .variants
                .iter()
                .enumerate()
                .map(|(i, v)| JsonVariant {
                    label: &v.variant.label,
                    joint: format!("{:?}", v.variant.joint).to_lowercase(),
                    speed_mm_s: v.variant.speed_mm_s,
                    impedance: v.variant.impedance,
                    zeta: v.variant.zeta,
                    omega_rad_s: v.variant.omega_rad_s,
                    law: format!("{:?}", v.variant.law).to_lowercase(),
                    csv: Self::csv_name(i, &v.variant),
                    metrics: &v.metrics,
                    stopped_at_s: ends.stopped_at_s.get(i).copied().flatten(),
                })
                .collect(),
            interrupted: ends.interrupted_at_s.map(|_| true),
            time_reached_s: ends.interrupted_at_s,
        };
        serde_json::to_string_pretty(&j).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    fn csv_name(i: usize, v: &Variant) -> String {
        format!("trace_{i}_{}.csv", slug(&v.label))
    }

    fn csv3_name(i: usize, v: &Variant) -> String {
        format!("axes_{i}_{}.csv", slug(&v.label))
    }

    /// Writes one CSV per variant, the plots and `metrics.json` as the folder `dir`
    /// (created; atomically replaced, as by [`run_to_dir`]: module `staging`).
    ///
    /// # Errors
    /// [`SimError::Output`] on I/O or plotting failures.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
        let staging = super::staging::Staging::begin(dir)?;
        let files = self.write_ends(staging.path(), &RunEnds::default())?;
        staging.commit()?;
        Ok(files
            .iter()
            .filter_map(|f| f.file_name().map(|n| dir.join(n)))
            .collect())
    }

    /// The files of [`Self::write`] with how the variants ended
    /// ([`Self::metrics_json_ends`]), written straight into `dir` (not atomic: `dir` is
    /// the partial folder of [`run_to_dir`] or [`Self::write`]); `metrics.json` last.
    ///
    /// # Errors
    /// As [`Self::write`].
    pub fn write_ends(&self, dir: &Path, ends: &RunEnds) -> Result<Vec<PathBuf>, SimError> {
        let werr = |p: &Path, e: &dyn std::fmt::Display| SimError::Output {
            path: p.to_path_buf(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|e| werr(dir, &e))?;
        let mut files = Vec::new();
        for (i, v) in self.variants.iter().enumerate() {
            let p = dir.join(Self::csv_name(i, &v.variant));
            put(&p, trace::to_csv(&v.rows).as_bytes()).map_err(|e| werr(&p, &e))?;
            files.push(p);
            if !v.axes.is_empty() {
                let p = dir.join(Self::csv3_name(i, &v.variant));
                put(&p, trace::to_csv3(&v.axes).as_bytes()).map_err(|e| werr(&p, &e))?;
                files.push(p);
            }
        }
        files.extend(super::plot::draw_all(self, dir)?);
        // last: it names only files written above
        let p = dir.join("metrics.json");
        put(&p, self.metrics_json_ends(ends).as_bytes()).map_err(|e| werr(&p, &e))?;
        files.push(p);
        Ok(files)
    }

    /// A short human-readable summary.
    #[must_use]
    pub fn summary(&self) -> String {
        use std::fmt::Write as _;
        let sc = &self.scenario;
        let mut s = format!("{} — {}\n", sc.name, sc.title);
        let _ = writeln!(
            s,
            "  surface {} mm, kE {} N/mm; xE + Fr/kE = {:.3} mm{}; seed {}",
            sc.surface_mm,
            sc.surface_stiffness_n_per_mm,
            sc.expected_f_mm(),
            experiments::of(sc.kind).expected_f_note(),
            self.seed
        );
        for v in &self.variants {
            let m = &v.metrics;
            let opt = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |t| format!("{t:.3} s"));
            let _ = writeln!(
                s,
                "  [{}] contact {}, peak {:.2} N (impact +{:.2} N over Fr−em), overshoot {:.1} %, settling {}, e_ss {:+.3} N, rms(e−em) {:.3} N, f {:.3} mm, kp {:.2e}, kd {:.2e}{}",
                v.variant.label,
                opt(m.contact_time_s),
                m.peak_force_n,
                m.impact_peak_n.max(0.0),
                m.overshoot_pct,
                opt(m.settling_time_s),
                m.steady_state_error_n,
                m.rms_e_minus_em_n,
                m.final_f_mm,
                m.final_kp_mm_per_n,
                m.final_kd_mm_s_per_n,
                if m.contact_lost { ", CONTACT LOST" } else { "" }
            );
            if let Some(a) = &m.three_axis {
                let _ = writeln!(s, "      {}", a.summary());
            }
        }
        s
    }
}
