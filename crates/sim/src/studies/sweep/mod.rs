//! Parameter sweeps (`sim sweep`): a grid (cartesian product of value lists and linspace /
//! logspace ranges) or a seeded random sample (uniform / log-uniform in ranges) over any
//! scenario field by dotted TOML path ([`crate::scenario::edit`]), run in parallel, written as a table
//! (`sweep.csv`, `sweep.json`) with summary plots and the best setting by a chosen metric.
//!
//! Every run uses the same seed rule as `sim run`: the spec's `seed` (else the changed
//! scenario's `seed`), plus the variant index. A run's metrics therefore do not depend on the
//! number of worker threads or on the order the runs finish in (tested: parallel == serial,
//! bit-identical). Runs go through [`crate::experiments::run`]: no recording, no traces written, no
//! plots; only the metrics are kept. A run that fails (invalid value, diverged simulation) is a
//! row with its error, not an abort.
//!
//! A spec file (TOML):
//!
//! ```toml
//! scenario = "fig5_2"          # built-in name or path (relative to the spec file)
//! variant = 0                  # optional: run only this variant (keeps its seed)
//! mode = "grid"                # or "random" with samples = N, sample_seed = S
//! metric = "overshoot_pct"     # a metric name (see `sweep.csv` columns)
//! goal = "min"                 # or "max"
//! seed = 1                     # optional: the noise seed of every run
//!
//! [[param]]
//! path = "controller.impedance.2"
//! values = [3.0, 6.0, 10.0]    # or range = [lo, hi] with steps = n (grid), scale = "log"
//!
//! [[param]]
//! path = "surface.stiffness_n_per_mm"
//! range = [20.0, 80.0]
//! steps = 4
//! ```
//!
//! ```
//! use sim::studies::sweep::{ParamValues, SweepSpec};
//! let mut spec = SweepSpec::new("fig4_4");
//! spec.add("surface.stiffness_n_per_mm", ParamValues::parse("linspace(32, 64, 2)").unwrap());
//! spec.metric = "final_f_mm".into();
//! let res = spec.run(2, &|_, _| {}).unwrap();
//! assert_eq!(res.rows.len(), 2);
//! let f: Vec<f64> = res.rows.iter().map(|r| r.metric("final_f_mm").unwrap()).collect();
//! assert!(f[0] > f[1]); // softer surface: deeper (3.7)
//! ```
//!
//! | file | what |
//! |---|---|
//! | `values.rs` | [`ParamValues`] (lists, ranges, random ranges), [`parse_param_flag`] |
//! | `spec.rs` | [`SweepSpec`] (spec files, [`SweepSpec::points`]), [`Mode`], [`Goal`] |
//! | `run.rs` | [`SweepSpec::run`] on a thread pool, [`flatten_metrics`] |
//! | `table.rs` | [`SweepResult`], [`SweepRow`]: the best row, `sweep.csv`, `sweep.json`, `best.txt` |
//! | `plot.rs` | `sweep_<metric>.png`: the metric over one parameter, or a heat map over two |

use std::path::{Path, PathBuf};

use crate::error::SimError;

mod plot;
mod run;
mod spec;
mod table;
mod values;

pub use run::flatten_metrics;
pub use spec::{DEFAULT_MAX_POINTS, DEFAULT_METRIC, Goal, HARD_MAX_POINTS, Mode, SweepSpec};
pub use table::{SweepResult, SweepRow};
pub use values::{Param, ParamValues, parse_param_flag};

impl SweepResult {
    /// Writes `sweep.csv`, `sweep.json`, `best.txt` and the summary plots into `dir`.
    ///
    /// # Errors
    /// [`SimError::Output`].
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
        let werr = |p: &Path, e: &dyn std::fmt::Display| SimError::Output {
            path: p.to_path_buf(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|e| werr(dir, &e))?;
        let mut files = Vec::new();
        for (name, text) in [
            ("sweep.csv", self.csv()),
            ("sweep.json", self.json()),
            ("best.txt", self.best_text() + "\n"),
        ] {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| werr(&p, &e))?;
            files.push(p);
        }
        files.extend(plot::draw(self, dir)?);
        Ok(files)
    }
}
