//! Error types of the simulator (host side: `thiserror`).

use std::path::PathBuf;

/// Everything that can go wrong in a simulator run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// An input file (scenario, sweep spec, recording, bus trace …) could not be read.
    #[error("cannot read {what} {path}: {source}")]
    Io {
        /// What the file is ("scenario", "recording", …).
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A scenario is not valid TOML or does not match the schema.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// File (or scenario name for built-ins).
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser says (names the field).
        message: String,
    },
    /// A field has an invalid value.
    #[error("{file}:{line}: field `{field}` = {value} {unit}: {reason}")]
    Invalid {
        /// File (or scenario name).
        file: String,
        /// 1-based line of the value.
        line: usize,
        /// Dotted field path.
        field: String,
        /// The value as written.
        value: String,
        /// Its unit.
        unit: &'static str,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// No built-in scenario of that name and no such file.
    #[error("unknown scenario `{name}` (not a file; built-ins: {available})")]
    UnknownScenario {
        /// What was asked for.
        name: String,
        /// Comma-separated built-in names.
        available: String,
    },
    /// The robot file is invalid.
    #[error("robot file {origin}: {reason}")]
    Robot {
        /// File name.
        origin: String,
        /// Why.
        reason: String,
    },
    /// A core crate rejected a configuration (controller gains, kinematics, resolver, bus).
    #[error("configuration rejected by {component}: {message}")]
    Config {
        /// Which crate or component.
        component: &'static str,
        /// Its error message.
        message: String,
    },
    /// The simulation left the valid range (e.g. the tool left the 1-DOF stroke).
    #[error("simulation failed at t = {t_s:.4} s: {message}")]
    Diverged {
        /// Simulated time, s.
        t_s: f64,
        /// What happened.
        message: String,
    },
    /// A dotted-path change of a scenario (`sim sweep`, Python `Scenario.set`) names no field
    /// of the scenario's TOML, or the value cannot be stored there.
    #[error("{file}: cannot change `{path}`: {reason}")]
    Change {
        /// The scenario being changed (file or built-in name).
        file: String,
        /// The dotted path (`controller.zeta`, `variant.1.speed_mm_s`).
        path: String,
        /// What is wrong with the path or value.
        reason: String,
    },
    /// A sweep specification is invalid.
    #[error("{file}: sweep spec `{field}`: {reason}")]
    Sweep {
        /// The spec file (or `command line`).
        file: String,
        /// The field or flag.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A recording (`run.mcap`) or bus trace read for a replay is damaged or incomplete.
    #[error("recording {path}: {message}")]
    Recording {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Writing outputs failed.
    #[error("cannot write {path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The run was interrupted (SIGINT/SIGTERM, `crate::experiments::interrupt`) after a
    /// whole cycle; what it wrote is complete and says so (`sim run`: exit 130).
    #[error("interrupted {what}")]
    Interrupted {
        /// When (`at t = … s simulated`) and what was written or abandoned.
        what: String,
    },
}

/// The twin's errors are the simulator's, variant for variant (same texts).
impl From<twin::TwinError> for SimError {
    fn from(e: twin::TwinError) -> Self {
        match e {
            twin::TwinError::Robot { origin, reason } => Self::Robot { origin, reason },
            twin::TwinError::Config { component, message } => Self::Config { component, message },
            twin::TwinError::Diverged { t_s, message } => Self::Diverged { t_s, message },
        }
    }
}

/// A number as a user reads it in a message: at most 6 significant digits (`%g` style:
/// `0.7`, `1e+300`, `1.23457e-05`), `NaN`/`inf` as Rust spells them. Messages never print
/// the 300 digits of `{}` on `1e300`.
#[must_use]
pub fn num6(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let sci = format!("{x:.5e}");
    let (mant, exp) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |s: &str| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s.to_owned()
        }
    };
    if (-4..6).contains(&exp) {
        let decimals = usize::try_from(5 - exp).unwrap_or(0);
        trim(&format!("{x:.decimals$}"))
    } else {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mant), exp.unsigned_abs())
    }
}

#[cfg(test)]
mod tests {
    use super::num6;

    #[test]
    fn numbers_print_with_at_most_six_significant_digits() {
        assert_eq!(num6(0.7), "0.7");
        assert_eq!(num6(1e300), "1e+300");
        assert_eq!(num6(-1.0e-300), "-1e-300");
        assert_eq!(num6(1.234_567_89e-5), "1.23457e-05");
        assert_eq!(num6(123_456.7), "123457");
        assert_eq!(num6(1_234_567.0), "1.23457e+06");
        assert_eq!(num6(12.0), "12");
        assert_eq!(num6(0.0), "0");
        assert_eq!(num6(f64::NAN), "NaN");
        assert_eq!(num6(f64::INFINITY), "inf");
    }
}
