//! A sweep's specification: base scenario, parameters, grid or random sampling, the ranking
//! metric; from a spec file or built in code, and its sample points.

use std::path::Path;

use serde::Deserialize;
use twin::prng::Prng;

use super::values::{Param, ParamValues};
use crate::error::SimError;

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
    /// The most points the sweep may have ([`DEFAULT_MAX_POINTS`]; `sim sweep --max-points`):
    /// a larger grid or sample is refused before any work, naming its size.
    pub max_points: usize,
}

/// The point limit of a sweep unless raised explicitly (`--max-points`).
pub const DEFAULT_MAX_POINTS: usize = 10_000;

pub use super::values::HARD_MAX_POINTS;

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
    range: Option<crate::scenario::Exact<2>>,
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
            max_points: DEFAULT_MAX_POINTS,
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
                (None, Some(crate::scenario::Exact([lo, hi]))) => ParamValues::Range {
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
            max_points: DEFAULT_MAX_POINTS,
        })
    }

    /// Loads a spec file.
    ///
    /// # Errors
    /// [`SimError::Io`] or the errors of [`SweepSpec::parse`].
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = crate::scenario::read_scenario_file(path)?;
        Self::parse(
            &text,
            &path.display().to_string(),
            path.parent().unwrap_or_else(|| Path::new(".")),
        )
    }

    /// The number of points (grid: the product of the parameters' point counts, saturating;
    /// random: the samples), computed without building them.
    #[must_use]
    pub fn point_count(&self) -> u128 {
        match self.mode {
            Mode::Grid => self
                .params
                .iter()
                .map(|p| p.values.count() as u128)
                .fold(1_u128, u128::saturating_mul),
            Mode::Random { samples, .. } => samples as u128,
        }
    }

    /// The sample points: one value per parameter each.
    ///
    /// # Errors
    /// [`SimError::Sweep`] for no parameters, an empty value list or an invalid range, zero
    /// points, or more points than [`SweepSpec::max_points`] (checked before building them).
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
        let n = self.point_count();
        if n == 0 {
            return Err(bad(
                "samples".into(),
                "the sweep has zero points (random mode needs samples ≥ 1)".into(),
            ));
        }
        if self.max_points > HARD_MAX_POINTS {
            return Err(bad(
                "max-points".into(),
                format!(
                    "--max-points {} is above the most points any sweep may have ({HARD_MAX_POINTS})",
                    self.max_points
                ),
            ));
        }
        if n > self.max_points as u128 {
            return Err(bad(
                "max-points".into(),
                format!(
                    "the sweep has {n} points, above the limit of {}; pass --max-points {n} (or more) to run them",
                    self.max_points
                ),
            ));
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
}

#[cfg(test)]
mod tests {
    use super::super::values::value_f64;
    use super::*;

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
