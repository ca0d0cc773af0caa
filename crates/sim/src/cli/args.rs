//! Range checks of the command-line numbers that become a [`Duration`], a count or a size:
//! every such flag is checked here before use, with a message naming the flag, the value (at
//! most 6 significant digits), its unit and the accepted range (exit code 2).

use std::time::Duration;

use crate::error::{SimError, num6};

/// The longest wait any flag may ask for (`--timeout`, `--idle-exit`), s: one day.
pub(super) const MAX_WAIT_S: f64 = 86_400.0;

/// A usage error of `flag` (exit code 2).
pub(super) fn usage(component: &'static str, message: String) -> (SimError, u8) {
    (SimError::Config { component, message }, 2)
}

/// `s` seconds as a [`Duration`] if finite and in `[lo, hi]`, else a usage error naming `flag`.
pub(super) fn seconds(
    flag: &'static str,
    s: f64,
    lo: f64,
    hi: f64,
) -> Result<Duration, (SimError, u8)> {
    if s.is_finite()
        && (lo..=hi).contains(&s)
        && let Ok(d) = Duration::try_from_secs_f64(s)
    {
        return Ok(d);
    }
    Err(usage(
        flag,
        format!(
            "{flag} {} s must be finite and in [{}, {}] s",
            num6(s),
            num6(lo),
            num6(hi)
        ),
    ))
}

/// A real-time factor (`--realtime`): finite and in `[1e-6, 1e6]`.
pub(super) fn realtime_factor(f: f64) -> Result<f64, (SimError, u8)> {
    let (lo, hi) = (
        crate::live::Pacer::MIN_FACTOR,
        crate::live::Pacer::MAX_FACTOR,
    );
    if f.is_finite() && (lo..=hi).contains(&f) {
        Ok(f)
    } else {
        Err(usage(
            "--realtime",
            format!(
                "--realtime {} must be finite and in [{}, {}] (× real time)",
                num6(f),
                num6(lo),
                num6(hi)
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_and_factors_are_range_checked() {
        assert!(seconds("--timeout", 1e30, 1e-3, MAX_WAIT_S).is_err());
        assert!(seconds("--timeout", f64::NAN, 1e-3, MAX_WAIT_S).is_err());
        assert!(seconds("--timeout", 0.0, 1e-3, MAX_WAIT_S).is_err());
        assert_eq!(
            seconds("--timeout", 2.5, 1e-3, MAX_WAIT_S).unwrap(),
            Duration::from_millis(2500)
        );
        let (e, code) = realtime_factor(1e-300).unwrap_err();
        assert_eq!(code, 2);
        assert!(e.to_string().contains("1e-300"), "{e}");
        assert!(realtime_factor(1.0).is_ok());
    }
}
