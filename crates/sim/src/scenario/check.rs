//! Located checks of scenario values: the text a value came from, its line, and the
//! [`SimError::Invalid`] naming file, line, field, value, unit and reason.

use std::ops::Range;

use toml::Spanned;

use crate::error::{SimError, num6};

/// Where the text came from (error locations).
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) text: &'a str,
}

impl Ctx<'_> {
    pub(super) fn line(&self, span: &Range<usize>) -> usize {
        let end = span.start.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// 1-based column (in bytes) of a span's start on its line.
    pub(super) fn column(&self, span: &Range<usize>) -> usize {
        let end = span.start.min(self.text.len());
        let line_start = self.text.as_bytes()[..end]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |k| k + 1);
        end - line_start + 1
    }

    pub(super) fn check(
        &self,
        v: &Spanned<f64>,
        field: &str,
        unit: &'static str,
        ok: impl Fn(f64) -> bool,
        reason: &'static str,
    ) -> Result<f64, SimError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            Err(SimError::Invalid {
                file: self.file.to_owned(),
                line: self.line(&v.span()),
                field: field.to_owned(),
                value: num6(x),
                unit,
                reason,
            })
        }
    }

    pub(super) fn check3(
        &self,
        v: &Spanned<super::exact::Exact<3>>,
        field: &str,
    ) -> Result<[f64; 3], SimError> {
        let x = v.get_ref().0;
        if x.iter().all(|a| a.is_finite() && *a > 0.0) {
            Ok(x)
        } else {
            Err(SimError::Invalid {
                file: self.file.to_owned(),
                line: self.line(&v.span()),
                field: field.to_owned(),
                value: list6(&x),
                unit: "[N·s²/mm, N·s/mm, N/mm]",
                reason: "impedance m, b, k must all be finite and > 0",
            })
        }
    }
}

/// `x > 0` (the common range check).
pub(super) fn pos(x: f64) -> bool {
    x > 0.0
}

/// A list of numbers as `[a, b, c]`, each with at most 6 significant digits.
pub(super) fn list6(x: &[f64]) -> String {
    let items: Vec<String> = x.iter().map(|v| num6(*v)).collect();
    format!("[{}]", items.join(", "))
}
