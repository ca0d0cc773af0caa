//! Running a sweep: every sample point through [`crate::experiments::run`] (metrics only) on
//! a pool of threads, failed runs as rows.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::spec::SweepSpec;
use super::table::{SweepResult, SweepRow};
use crate::error::SimError;
use crate::scenario::edit::ScenarioSource;

impl SweepSpec {
    /// Runs the sweep on `jobs` threads (1: in the calling thread); `progress(done, total)`
    /// after every finished point.
    ///
    /// # Errors
    /// Only errors before any run: the base scenario cannot be loaded or parsed, the spec is
    /// invalid ([`SweepSpec::points`]), the variant index is out of range, or the metric is
    /// not a metric of the scenario's kind. Failed runs are rows.
    pub fn run(
        &self,
        jobs: usize,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<SweepResult, SimError> {
        let src = ScenarioSource::load(&self.scenario)?;
        let base = src.parse()?;
        if let Some(v) = self.variant
            && v >= base.variants.len()
        {
            return Err(SimError::Sweep {
                file: src.file.clone(),
                field: "variant".into(),
                reason: format!("index {v} out of range ({} variants)", base.variants.len()),
            });
        }
        let points = self.points()?;
        let total = points.len();
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let work = || {
            let mut mine = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= total || crate::experiments::interrupt::requested() {
                    // interrupted: the points not started are left out
                    break;
                }
                mine.push((i, self.run_point(&src, i, &points[i])));
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            }
            mine
        };
        let mut all: Vec<(usize, Vec<SweepRow>)> = if jobs <= 1 {
            work()
        } else {
            let out = Mutex::new(Vec::new());
            std::thread::scope(|s| {
                for _ in 0..jobs.min(total.max(1)) {
                    s.spawn(|| {
                        let mine = work();
                        out.lock().unwrap_or_else(|e| e.into_inner()).extend(mine);
                    });
                }
            });
            out.into_inner().unwrap_or_else(|e| e.into_inner())
        };
        all.sort_by_key(|(i, _)| *i);
        let rows: Vec<SweepRow> = all.into_iter().flat_map(|(_, r)| r).collect();
        let res = SweepResult {
            spec: self.clone(),
            scenario_name: base.name.clone(),
            rows,
        };
        let known = res.metric_names();
        if !known.contains(&self.metric) && res.rows.iter().any(|r| r.error.is_none()) {
            return Err(SimError::Sweep {
                file: src.file,
                field: "metric".into(),
                reason: format!(
                    "`{}` is not a metric; known: {}",
                    self.metric,
                    known.join(", ")
                ),
            });
        }
        Ok(res)
    }

    fn run_point(
        &self,
        src: &ScenarioSource,
        index: usize,
        values: &[toml::Value],
    ) -> Vec<SweepRow> {
        let changes: Vec<(String, toml::Value)> = self
            .params
            .iter()
            .zip(values)
            .map(|(p, v)| (p.path.clone(), v.clone()))
            .collect();
        let row = |variant: String, metrics: Vec<(String, f64)>, error: Option<String>| SweepRow {
            index,
            values: values.to_vec(),
            variant,
            metrics,
            error,
        };
        let sc = match src.with_changes(&changes) {
            Ok((sc, _)) => sc,
            Err(e) => return vec![row(String::new(), Vec::new(), Some(e.to_string()))],
        };
        let seed = self.seed.unwrap_or(sc.seed);
        let (sc, seed) = match self.variant {
            Some(v) => {
                let mut one = sc.clone();
                one.variants = vec![sc.variants[v].clone()];
                (one, seed.wrapping_add(v as u64))
            }
            None => (sc, seed),
        };
        let res = crate::experiments::run(&sc, seed, &mut |_| {});
        if crate::experiments::interrupt::requested() {
            // the run in flight was cut short: its metrics are not the point's, so the row is
            // abandoned (an error row, never `best`)
            let e = "interrupted (SIGINT/SIGTERM) before this run finished: abandoned";
            return vec![row(String::new(), Vec::new(), Some(e.to_owned()))];
        }
        match res {
            Ok(r) => r
                .variants
                .iter()
                .map(|v| row(v.variant.label.clone(), flatten_metrics(&v.metrics), None))
                .collect(),
            Err(e) => vec![row(String::new(), Vec::new(), Some(e.to_string()))],
        }
    }
}

/// The metrics of a run as `(name, value)`: every number of [`crate::experiments::metrics::Metrics`]
/// (and of `three_axis.*`, arrays as `name[i]`), `None` as NaN, booleans as 0/1; the
/// per-segment list is left out.
#[must_use]
pub fn flatten_metrics(m: &crate::experiments::metrics::Metrics) -> Vec<(String, f64)> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, f64)>) {
        match v {
            serde_json::Value::Number(n) => {
                out.push((prefix.to_owned(), n.as_f64().unwrap_or(f64::NAN)))
            }
            serde_json::Value::Null => out.push((prefix.to_owned(), f64::NAN)),
            serde_json::Value::Bool(b) => out.push((prefix.to_owned(), f64::from(u8::from(*b)))),
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(&format!("{prefix}[{i}]"), x, out);
                }
            }
            serde_json::Value::Object(o) => {
                for (k, x) in o {
                    if k == "segments" {
                        continue;
                    }
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&p, x, out);
                }
            }
            serde_json::Value::String(_) => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(v) = serde_json::to_value(m) {
        walk("", &v, &mut out);
    }
    out
}
