//! The typed errors of an identification (bad orders, data, conditioning, CSV).

use std::path::PathBuf;

/// What can go wrong in an identification.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// Orders out of range.
    #[error("invalid ARX orders na = {na}, nb = {nb}, nk = {nk}: {reason}")]
    Orders {
        /// Output order.
        na: usize,
        /// Input order.
        nb: usize,
        /// Delay, samples.
        nk: usize,
        /// Why.
        reason: &'static str,
    },
    /// Too few samples for the orders.
    #[error("{what}: {got} samples, need at least {needed} for these orders")]
    TooShort {
        /// Which part of the record.
        what: &'static str,
        /// Samples available.
        got: usize,
        /// Samples needed.
        needed: usize,
    },
    /// Input and output lengths differ.
    #[error("input has {input} samples, output {output}")]
    LengthMismatch {
        /// Input length.
        input: usize,
        /// Output length.
        output: usize,
    },
    /// A non-finite sample.
    #[error("{signal}[{index}] = {value} is not finite")]
    NonFinite {
        /// `input`, `output` or `sample_s`.
        signal: &'static str,
        /// Sample index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A regressor column is zero (e.g. no input excitation).
    #[error("regressor column {column} is all zero: the data do not excite this term")]
    ZeroColumn {
        /// Column name (`-y[t-1]`, `u[t-2]` …).
        column: String,
    },
    /// The regressor matrix is (nearly) rank deficient.
    #[error(
        "least squares is ill-conditioned: condition number {condition:.3e} > {limit:.0e} (input not persistently exciting for these orders?)"
    )]
    IllConditioned {
        /// Condition number of the column-normalised regressor matrix.
        condition: f64,
        /// The limit ([`super::MAX_CONDITION`]).
        limit: f64,
    },
    /// The sample period is not finite and positive.
    #[error("sample period {sample_s} s must be finite and > 0")]
    SamplePeriod {
        /// The value, s.
        sample_s: f64,
    },
    /// The validation fraction is not in (0, 1).
    #[error("validation fraction {value} must be in (0, 1)")]
    ValidationFraction {
        /// The value.
        value: f64,
    },
    /// A linear-algebra routine failed.
    #[error("linear algebra failed: {0}")]
    Numerics(String),
    /// A CSV log could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        message: String,
    },
    /// A CSV log is malformed.
    #[error("{path}:{line}: column {column}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (0 = the whole line).
        column: usize,
        /// What is wrong (with the value).
        message: String,
    },
}
