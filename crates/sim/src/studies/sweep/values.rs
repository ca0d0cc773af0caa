//! The values of a swept parameter: explicit lists, grid ranges (`linspace`, `logspace`),
//! random ranges (`uniform`, `loguniform`), and the `--param PATH=VALUES` flag.

use twin::prng::Prng;

use crate::error::SimError;
use crate::scenario::edit::parse_value;

/// The most points `--max-points` may allow (the points are built in memory); also the
/// most steps of one swept range.
pub const HARD_MAX_POINTS: usize = 1_000_000;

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

    pub(super) fn check(&self) -> Result<(), String> {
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
                } else if steps > HARD_MAX_POINTS {
                    Err(format!(
                        "{steps} steps is above the most points any sweep may have ({})",
                        HARD_MAX_POINTS
                    ))
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The number of grid points (list length or `steps`).
    #[must_use]
    pub fn count(&self) -> usize {
        match *self {
            Self::List(ref v) => v.len(),
            Self::Range { steps, .. } => steps,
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

/// The number in a TOML value (integer or float), if it is one.
pub(super) fn value_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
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
}
