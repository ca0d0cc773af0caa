//! A finished sweep as a table: rows of parameter values and metrics, the best row, and the
//! `sweep.csv` / `sweep.json` / `best.txt` texts.

use super::spec::{Goal, Mode, SweepSpec};
use super::values::value_f64;

/// One row of the table: one variant of one sample point.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Index of the sample point.
    pub index: usize,
    /// The parameter values (in the spec's order).
    pub values: Vec<toml::Value>,
    /// The variant's label (empty if the run failed before any variant).
    pub variant: String,
    /// Its metrics (`flatten_metrics`; empty if the run failed).
    pub metrics: Vec<(String, f64)>,
    /// Why the run failed.
    pub error: Option<String>,
}

impl SweepRow {
    /// A metric by name.
    #[must_use]
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }
}

/// A finished sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// The spec it ran.
    pub spec: SweepSpec,
    /// The base scenario's name.
    pub scenario_name: String,
    /// The rows, by point index then variant.
    pub rows: Vec<SweepRow>,
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        v => v.to_string(),
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// Prints a metric value with the shortest round-trip representation (empty for NaN).
fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

impl SweepResult {
    /// Metric names in first-seen order.
    #[must_use]
    pub fn metric_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for r in &self.rows {
            for (n, _) in &r.metrics {
                if !names.contains(n) {
                    names.push(n.clone());
                }
            }
        }
        names
    }

    /// The best row by the spec's metric and goal (finite values of successful runs; ties:
    /// the first).
    #[must_use]
    pub fn best(&self) -> Option<&SweepRow> {
        let mut best: Option<(&SweepRow, f64)> = None;
        for r in self.rows.iter().filter(|r| r.error.is_none()) {
            let Some(x) = r.metric(&self.spec.metric).filter(|x| x.is_finite()) else {
                continue;
            };
            let better = match best {
                None => true,
                Some((_, b)) => match self.spec.goal {
                    Goal::Minimize => x < b,
                    Goal::Maximize => x > b,
                },
            };
            if better {
                best = Some((r, x));
            }
        }
        best.map(|(r, _)| r)
    }

    /// The CSV table: `index, <param paths…>, variant, error, <metrics…>`.
    #[must_use]
    pub fn csv(&self) -> String {
        let names = self.metric_names();
        let mut s = String::from("index");
        for p in &self.spec.params {
            s.push(',');
            s.push_str(&csv_field(&p.path));
        }
        s.push_str(",variant,error");
        for n in &names {
            s.push(',');
            s.push_str(&csv_field(n));
        }
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.index.to_string());
            for v in &r.values {
                s.push(',');
                s.push_str(&csv_field(&value_text(v)));
            }
            s.push(',');
            s.push_str(&csv_field(&r.variant));
            s.push(',');
            s.push_str(&csv_field(r.error.as_deref().unwrap_or("")));
            for n in &names {
                s.push(',');
                s.push_str(&r.metric(n).map_or_else(String::new, num));
            }
            s.push('\n');
        }
        s
    }

    /// The JSON document: the spec, every row (`params`, `variant`, `error`, `metrics` with
    /// NaN as `null`) and `best`.
    #[must_use]
    pub fn json(&self) -> String {
        use serde_json::{Map, Value, json};
        let to_json = |v: &toml::Value| -> Value { serde_json::to_value(v).unwrap_or(Value::Null) };
        let row = |r: &SweepRow| {
            let params: Map<String, Value> = self
                .spec
                .params
                .iter()
                .zip(&r.values)
                .map(|(p, v)| (p.path.clone(), to_json(v)))
                .collect();
            let metrics: Map<String, Value> = r
                .metrics
                .iter()
                .map(|(n, x)| {
                    (
                        n.clone(),
                        serde_json::Number::from_f64(*x).map_or(Value::Null, Value::Number),
                    )
                })
                .collect();
            json!({
                "index": r.index,
                "params": params,
                "variant": r.variant,
                "error": r.error,
                "metrics": metrics,
            })
        };
        let doc = json!({
            "scenario": self.scenario_name,
            "mode": match self.spec.mode {
                Mode::Grid => json!({"grid": true}),
                Mode::Random { samples, seed } => json!({"random": {"samples": samples, "sample_seed": seed}}),
            },
            "params": self.spec.params.iter().map(|p| p.path.clone()).collect::<Vec<_>>(),
            "metric": self.spec.metric,
            "goal": match self.spec.goal { Goal::Minimize => "min", Goal::Maximize => "max" },
            "seed": self.spec.seed,
            "runs": self.rows.iter().map(row).collect::<Vec<_>>(),
            "best": self.best().map(row),
        });
        serde_json::to_string_pretty(&doc).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// A one-line description of the best setting.
    #[must_use]
    pub fn best_text(&self) -> String {
        match self.best() {
            None => format!("no successful run has a finite `{}`", self.spec.metric),
            Some(r) => {
                let set: Vec<String> = self
                    .spec
                    .params
                    .iter()
                    .zip(&r.values)
                    .map(|(p, v)| format!("{} = {}", p.path, value_text(v)))
                    .collect();
                format!(
                    "best {} ({}): {} = {} at {}{}",
                    self.spec.metric,
                    match self.spec.goal {
                        Goal::Minimize => "min",
                        Goal::Maximize => "max",
                    },
                    self.spec.metric,
                    num(r.metric(&self.spec.metric).unwrap_or(f64::NAN)),
                    set.join(", "),
                    if r.variant.is_empty() {
                        String::new()
                    } else {
                        format!(" [{}]", r.variant)
                    }
                )
            }
        }
    }

    /// The numeric values of parameter `k` of row `r`.
    pub(crate) fn param_f64(r: &SweepRow, k: usize) -> Option<f64> {
        r.values.get(k).and_then(value_f64)
    }

    /// The distinct variant labels in order.
    pub(crate) fn variants(&self) -> Vec<String> {
        let mut v: Vec<String> = Vec::new();
        for r in &self.rows {
            if !r.variant.is_empty() && !v.contains(&r.variant) {
                v.push(r.variant.clone());
            }
        }
        v
    }
}
