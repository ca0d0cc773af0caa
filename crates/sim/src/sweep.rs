//! Parameter sweeps (`sim sweep`): a grid (cartesian product of value lists and linspace /
//! logspace ranges) or a seeded random sample (uniform / log-uniform in ranges) over any
//! scenario field by dotted TOML path ([`crate::scenario::edit`]), run in parallel, written as a table
//! (`sweep.csv`, `sweep.json`) with summary plots and the best setting by a chosen metric.
//!
//! Every run uses the same seed rule as `sim run`: the spec's `seed` (else the changed
//! scenario's `seed`), plus the variant index. A run's metrics therefore do not depend on the
//! number of worker threads or on the order the runs finish in (tested: parallel == serial,
//! bit-identical). Runs go through [`crate::run::run`]: no recording, no traces written, no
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
//! use sim::sweep::{ParamValues, SweepSpec};
//! let mut spec = SweepSpec::new("fig4_4");
//! spec.add("surface.stiffness_n_per_mm", ParamValues::parse("linspace(32, 64, 2)").unwrap());
//! spec.metric = "final_f_mm".into();
//! let res = spec.run(2, &|_, _| {}).unwrap();
//! assert_eq!(res.rows.len(), 2);
//! let f: Vec<f64> = res.rows.iter().map(|r| r.metric("final_f_mm").unwrap()).collect();
//! assert!(f[0] > f[1]); // softer surface: deeper (3.7)
//! ```

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Deserialize;

use crate::error::SimError;
use crate::scenario::edit::{ScenarioSource, parse_value};
use twin::prng::Prng;

/// The values of one swept parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValues {
    /// Explicit values (grid: each one; random: one drawn uniformly).
    List(Vec<toml::Value>),
    /// A range `[lo, hi]`: grid with `steps` points (linear or logarithmic spacing); random:
    /// uniform (or log-uniform) in the range.
    Range {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Grid points (≥ 1; 1 gives `lo`).
        steps: usize,
        /// Logarithmic spacing / log-uniform sampling (`lo`, `hi` > 0).
        log: bool,
    },
}

impl ParamValues {
    /// Parses a command-line value list: `1,2,3` (TOML values; brackets nest, so
    /// `[1,5,3],[1,6,10]` is two arrays), `linspace(lo,hi,n)`, `logspace(lo,hi,n)` (points
    /// between `lo` and `hi`, not exponents), `uniform(lo,hi)`, `loguniform(lo,hi)` (ranges
    /// for random mode; in grid mode they give 5 points).
    ///
    /// # Errors
    /// A message naming what is wrong.
    pub fn parse(s: &str) -> Result<Self, String> {
        let s = s.trim();
        for (name, log, with_n) in [
            ("linspace", false, true),
            ("logspace", true, true),
            ("uniform", false, false),
            ("loguniform", true, false),
        ] {
            if let Some(rest) = s.strip_prefix(name).and_then(|r| r.strip_prefix('(')) {
                let inner = rest
                    .strip_suffix(')')
                    .ok_or_else(|| format!("`{s}`: missing `)`"))?;
                let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
                let want = if with_n { 3 } else { 2 };
                if parts.len() != want {
                    return Err(format!("`{s}`: {name} takes {want} arguments"));
                }
                let num = |p: &str| {
                    p.parse::<f64>()
                        .map_err(|_| format!("`{s}`: `{p}` is not a number"))
                };
                let (lo, hi) = (num(parts[0])?, num(parts[1])?);
                let steps = if with_n {
                    parts[2]
                        .parse::<usize>()
                        .map_err(|_| format!("`{s}`: `{}` is not a count", parts[2]))?
                } else {
                    5
                };
                let v = Self::Range { lo, hi, steps, log };
                v.check().map_err(|e| format!("`{s}`: {e}"))?;
                return Ok(v);
            }
        }
        let mut items = Vec::new();
        let (mut depth, mut start) = (0_i32, 0);
        for (i, c) in s.char_indices() {
            match c {
                '[' => depth += 1,
                ']' => depth -= 1,
                ',' if depth == 0 => {
                    items.push(&s[start..i]);
                    start = i + 1;
                }
                _ => {}
            }
        }
        items.push(&s[start..]);
        if items.iter().any(|x| x.trim().is_empty()) {
            return Err(format!("`{s}`: empty value in the list"));
        }
        Ok(Self::List(items.into_iter().map(parse_value).collect()))
    }

    fn check(&self) -> Result<(), String> {
        match *self {
            Self::List(ref v) if v.is_empty() => Err("no values".into()),
            Self::List(_) => Ok(()),
            Self::Range { lo, hi, steps, log } => {
                if !(lo.is_finite() && hi.is_finite()) || lo > hi {
                    Err(format!("range [{lo}, {hi}] must be finite with lo ≤ hi"))
                } else if log && lo <= 0.0 {
                    Err(format!("log range [{lo}, {hi}] must be > 0"))
                } else if steps == 0 {
                    Err("steps must be ≥ 1".into())
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The grid points.
    #[must_use]
    pub fn grid(&self) -> Vec<toml::Value> {
        match *self {
            Self::List(ref v) => v.clone(),
            Self::Range { lo, hi, steps, log } => (0..steps)
                .map(|i| {
                    let t = if steps == 1 {
                        0.0
                    } else {
                        i as f64 / (steps - 1) as f64
                    };
                    let x = if log {
                        (lo.ln() + t * (hi.ln() - lo.ln())).exp()
                    } else {
                        lo + t * (hi - lo)
                    };
                    // exact ends
                    let x = if i + 1 == steps && steps > 1 { hi } else { x };
                    toml::Value::Float(if i == 0 { lo } else { x })
                })
                .collect(),
        }
    }

    /// One random value from `rng`: uniform / log-uniform in a range, a uniformly chosen list
    /// element.
    pub fn sample(&self, rng: &mut Prng) -> toml::Value {
        let u = rng.uniform(); // (0, 1]
        match *self {
            Self::List(ref v) => {
                let i = ((u * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
                v[i].clone()
            }
            Self::Range { lo, hi, log, .. } => toml::Value::Float(if log {
                (lo.ln() + u * (hi.ln() - lo.ln())).exp().clamp(lo, hi)
            } else {
                (lo + u * (hi - lo)).clamp(lo, hi)
            }),
        }
    }
}

/// Parses a `--param PATH=VALUES` flag ([`ParamValues::parse`] for `VALUES`).
///
/// # Errors
/// [`SimError::Sweep`] naming the flag.
pub fn parse_param_flag(s: &str) -> Result<Param, SimError> {
    let bad = |reason: String| SimError::Sweep {
        file: "command line".into(),
        field: format!("--param {s}"),
        reason,
    };
    let (path, values) = s
        .split_once('=')
        .ok_or_else(|| bad("expected PATH=VALUES, e.g. controller.zeta=0.7,1,1.5".into()))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(bad("empty path".into()));
    }
    Ok(Param {
        path: path.to_owned(),
        values: ParamValues::parse(values).map_err(bad)?,
    })
}

/// One swept parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Dotted TOML path into the scenario.
    pub path: String,
    /// Its values.
    pub values: ParamValues,
}

/// Grid or random sampling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The cartesian product of every parameter's grid points (first parameter slowest).
    Grid,
    /// `samples` points, each parameter drawn independently from a stream seeded by `seed`.
    Random {
        /// Number of points.
        samples: usize,
        /// Seed of the sampling stream (not of the runs' noise).
        seed: u64,
    },
}

/// Whether a smaller or a larger metric is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Goal {
    /// Smaller is better.
    Minimize,
    /// Larger is better.
    Maximize,
}

/// A sweep: base scenario, parameters, sampling and ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// Built-in scenario name or TOML path.
    pub scenario: String,
    /// Only this variant of the scenario (its seed stays `seed + index`), else all.
    pub variant: Option<usize>,
    /// The parameters.
    pub params: Vec<Param>,
    /// Grid or random.
    pub mode: Mode,
    /// The metric to rank by (a column of the table).
    pub metric: String,
    /// Minimise or maximise it.
    pub goal: Goal,
    /// Noise seed of every run (default: each changed scenario's `seed`).
    pub seed: Option<u64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    scenario: String,
    #[serde(default)]
    variant: Option<usize>,
    #[serde(default)]
    mode: Option<String>,
    #[serde(default)]
    samples: Option<usize>,
    #[serde(default)]
    sample_seed: Option<u64>,
    #[serde(default)]
    metric: Option<String>,
    #[serde(default)]
    goal: Option<String>,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    param: Vec<RawParam>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    path: String,
    #[serde(default)]
    values: Option<Vec<toml::Value>>,
    #[serde(default)]
    range: Option<[f64; 2]>,
    #[serde(default)]
    steps: Option<usize>,
    #[serde(default)]
    scale: Option<String>,
}

/// The metric `sim sweep` ranks by unless told otherwise.
pub const DEFAULT_METRIC: &str = "overshoot_pct";

impl SweepSpec {
    /// A grid sweep of `scenario` without parameters (add them with [`SweepSpec::add`]),
    /// minimising [`DEFAULT_METRIC`].
    #[must_use]
    pub fn new(scenario: &str) -> Self {
        Self {
            scenario: scenario.to_owned(),
            variant: None,
            params: Vec::new(),
            mode: Mode::Grid,
            metric: DEFAULT_METRIC.to_owned(),
            goal: Goal::Minimize,
            seed: None,
        }
    }

    /// Adds a parameter.
    pub fn add(&mut self, path: &str, values: ParamValues) {
        self.params.push(Param {
            path: path.to_owned(),
            values,
        });
    }

    /// Parses a spec file's text; `file` names it in errors, `base_dir` resolves a relative
    /// scenario path (a built-in name wins).
    ///
    /// # Errors
    /// [`SimError::Parse`] (TOML/schema, with line and column) or [`SimError::Sweep`].
    pub fn parse(text: &str, file: &str, base_dir: &Path) -> Result<Self, SimError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| {
                let start = s.start.min(text.len());
                let line = text[..start].matches('\n').count() + 1;
                let col = start - text[..start].rfind('\n').map_or(0, |p| p + 1) + 1;
                (line, col)
            });
            SimError::Parse {
                file: file.to_owned(),
                line,
                column,
                message: e.message().to_owned(),
            }
        })?;
        let bad = |field: &str, reason: String| SimError::Sweep {
            file: file.to_owned(),
            field: field.to_owned(),
            reason,
        };
        let scenario = if crate::scenario::BUILTIN
            .iter()
            .any(|(n, _)| *n == raw.scenario)
        {
            raw.scenario
        } else {
            base_dir.join(&raw.scenario).display().to_string()
        };
        let mode = match raw.mode.as_deref().unwrap_or("grid") {
            "grid" => Mode::Grid,
            "random" => Mode::Random {
                samples: raw
                    .samples
                    .ok_or_else(|| bad("samples", "random mode needs `samples`".into()))?,
                seed: raw.sample_seed.unwrap_or(1),
            },
            m => return Err(bad("mode", format!("`{m}` is neither `grid` nor `random`"))),
        };
        let goal = match raw.goal.as_deref().unwrap_or("min") {
            "min" | "minimize" => Goal::Minimize,
            "max" | "maximize" => Goal::Maximize,
            g => return Err(bad("goal", format!("`{g}` is neither `min` nor `max`"))),
        };
        let mut params = Vec::new();
        for (i, p) in raw.param.into_iter().enumerate() {
            let f = |k: &str| format!("param[{i}].{k}");
            let log = match p.scale.as_deref().unwrap_or("linear") {
                "linear" => false,
                "log" => true,
                s => return Err(bad(&f("scale"), format!("`{s}` is neither linear nor log"))),
            };
            let values = match (p.values, p.range) {
                (Some(v), None) => ParamValues::List(v),
                (None, Some([lo, hi])) => ParamValues::Range {
                    lo,
                    hi,
                    steps: p.steps.unwrap_or(5),
                    log,
                },
                _ => {
                    return Err(bad(
                        &f("values"),
                        format!("`{}`: give exactly one of `values` or `range`", p.path),
                    ));
                }
            };
            values.check().map_err(|e| bad(&f("range"), e))?;
            params.push(Param {
                path: p.path,
                values,
            });
        }
        Ok(Self {
            scenario,
            variant: raw.variant,
            params,
            mode,
            metric: raw.metric.unwrap_or_else(|| DEFAULT_METRIC.to_owned()),
            goal,
            seed: raw.seed,
        })
    }

    /// Loads a spec file.
    ///
    /// # Errors
    /// [`SimError::Io`] or the errors of [`SweepSpec::parse`].
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(
            &text,
            &path.display().to_string(),
            path.parent().unwrap_or_else(|| Path::new(".")),
        )
    }

    /// The sample points: one value per parameter each.
    ///
    /// # Errors
    /// [`SimError::Sweep`] for no parameters, an empty value list or an invalid range.
    pub fn points(&self) -> Result<Vec<Vec<toml::Value>>, SimError> {
        let bad = |field: String, reason: String| SimError::Sweep {
            file: "sweep".into(),
            field,
            reason,
        };
        if self.params.is_empty() {
            return Err(bad("param".into(), "no parameters to sweep".into()));
        }
        for p in &self.params {
            p.values.check().map_err(|e| bad(p.path.clone(), e))?;
        }
        Ok(match self.mode {
            Mode::Grid => {
                let mut pts: Vec<Vec<toml::Value>> = vec![Vec::new()];
                for p in &self.params {
                    let g = p.values.grid();
                    pts = pts
                        .into_iter()
                        .flat_map(|pre| {
                            g.iter().map(move |v| {
                                let mut x = pre.clone();
                                x.push(v.clone());
                                x
                            })
                        })
                        .collect();
                }
                pts
            }
            Mode::Random { samples, seed } => {
                let mut rng = Prng::new(seed);
                (0..samples)
                    .map(|_| {
                        self.params
                            .iter()
                            .map(|p| p.values.sample(&mut rng))
                            .collect()
                    })
                    .collect()
            }
        })
    }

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
        if let Some(v) = self.variant {
            if v >= base.variants.len() {
                return Err(SimError::Sweep {
                    file: src.file.clone(),
                    field: "variant".into(),
                    reason: format!("index {v} out of range ({} variants)", base.variants.len()),
                });
            }
        }
        let points = self.points()?;
        let total = points.len();
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let work = || {
            let mut mine = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= total {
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
        match crate::experiments::run(&sc, seed, &mut |_| {}) {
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

/// One row of the table: one variant of one sample point.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Index of the sample point.
    pub index: usize,
    /// The parameter values (in the spec's order).
    pub values: Vec<toml::Value>,
    /// The variant's label (empty if the run failed before any variant).
    pub variant: String,
    /// Its metrics ([`flatten_metrics`]; empty if the run failed).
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

fn value_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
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
        for r in &self.rows {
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
        files.extend(crate::sweep_plot::draw(self, dir)?);
        Ok(files)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_value_lists() {
        assert_eq!(
            ParamValues::parse("1, 2.5,x").unwrap(),
            ParamValues::List(vec![
                toml::Value::Integer(1),
                toml::Value::Float(2.5),
                toml::Value::String("x".into())
            ])
        );
        assert_eq!(
            ParamValues::parse("[1.0,5.0,3.0],[1.0,6.32,10.0]")
                .unwrap()
                .grid()
                .len(),
            2
        );
        let g = ParamValues::parse("linspace(10, 60, 6)").unwrap().grid();
        let g: Vec<f64> = g.iter().filter_map(value_f64).collect();
        assert_eq!(g, vec![10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
        let l = ParamValues::parse("logspace(1, 100, 3)").unwrap().grid();
        let l: Vec<f64> = l.iter().filter_map(value_f64).collect();
        assert_eq!(l[0], 1.0);
        assert!((l[1] - 10.0).abs() < 1e-12);
        assert_eq!(l[2], 100.0);
        for bad in [
            "linspace(1,2)",
            "linspace(3,1,4)",
            "loguniform(0,1)",
            "1,,2",
            "uniform(a,1)",
        ] {
            assert!(ParamValues::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn grid_is_the_cartesian_product_first_parameter_slowest() {
        let mut s = SweepSpec::new("fig4_4");
        s.add("a", ParamValues::parse("1,2,3").unwrap());
        s.add("b", ParamValues::parse("linspace(0,1,2)").unwrap());
        let p = s.points().unwrap();
        assert_eq!(p.len(), 6);
        let f = |v: &toml::Value| value_f64(v).unwrap();
        let pairs: Vec<(f64, f64)> = p.iter().map(|x| (f(&x[0]), f(&x[1]))).collect();
        assert_eq!(
            pairs,
            vec![
                (1.0, 0.0),
                (1.0, 1.0),
                (2.0, 0.0),
                (2.0, 1.0),
                (3.0, 0.0),
                (3.0, 1.0)
            ]
        );
    }

    #[test]
    fn random_sampling_is_seeded_and_inside_the_ranges() {
        let mut s = SweepSpec::new("fig4_4");
        s.add("a", ParamValues::parse("uniform(10, 60)").unwrap());
        s.add("b", ParamValues::parse("loguniform(0.01, 100)").unwrap());
        s.add("c", ParamValues::parse("5,6").unwrap());
        s.mode = Mode::Random {
            samples: 400,
            seed: 7,
        };
        let p = s.points().unwrap();
        assert_eq!(p, s.points().unwrap(), "same seed, same sample");
        assert_eq!(p.len(), 400);
        let (mut below_1, mut c5) = (0, 0);
        for x in &p {
            let a = value_f64(&x[0]).unwrap();
            let b = value_f64(&x[1]).unwrap();
            assert!((10.0..=60.0).contains(&a) && (0.01..=100.0).contains(&b));
            below_1 += usize::from(b < 1.0);
            c5 += usize::from(value_f64(&x[2]).unwrap() == 5.0);
        }
        // log-uniform: half the mass below the geometric middle 1.0; list: both values drawn
        assert!((150..250).contains(&below_1), "{below_1}");
        assert!((150..250).contains(&c5), "{c5}");
        s.mode = Mode::Random {
            samples: 400,
            seed: 8,
        };
        assert_ne!(p, s.points().unwrap(), "another seed, another sample");
    }

    #[test]
    fn spec_file_errors_are_located() {
        let dir = Path::new(".");
        let e = SweepSpec::parse("scenario = \"fig4_4\"\nmode = \"spiral\"\n", "s.toml", dir)
            .unwrap_err();
        assert!(
            matches!(&e, SimError::Sweep { field, .. } if field == "mode"),
            "{e}"
        );
        let e = SweepSpec::parse(
            "scenario = \"fig4_4\"\n[[param]]\npath = \"x\"\n",
            "s.toml",
            dir,
        )
        .unwrap_err();
        assert!(
            matches!(&e, SimError::Sweep { field, .. } if field == "param[0].values"),
            "{e}"
        );
        let e = SweepSpec::parse("scenario = \"fig4_4\"\ncolour = 1\n", "s.toml", dir).unwrap_err();
        assert!(matches!(&e, SimError::Parse { line: 2, .. }), "{e}");
        let e = SweepSpec::parse(
            "scenario = \"fig4_4\"\n[[param]]\npath = \"x\"\nrange = [5.0, 1.0]\n",
            "s.toml",
            dir,
        )
        .unwrap_err();
        assert!(e.to_string().contains("lo ≤ hi"), "{e}");
        let s = SweepSpec::parse(
            "scenario = \"fig5_2\"\nmode = \"random\"\nsamples = 3\nsample_seed = 9\ngoal = \"max\"\n\
             [[param]]\npath = \"controller.zeta\"\nrange = [0.5, 2.0]\nscale = \"log\"\n",
            "s.toml",
            dir,
        )
        .unwrap();
        assert_eq!(
            s.mode,
            Mode::Random {
                samples: 3,
                seed: 9
            }
        );
        assert_eq!(s.goal, Goal::Maximize);
        assert_eq!(s.points().unwrap().len(), 3);
    }
}
