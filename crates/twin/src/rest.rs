//! Skipping the steps of an axis at rest, bit for bit.
//!
//! A drive step (`MotorAxis::step_dac`) and a converter step (`Ad2s90::step`) are pure
//! functions of their state and inputs. When a step with inputs `x` leaves the state unchanged
//! bit for bit, the same step with the same `x` would leave it unchanged again, so it can be
//! skipped until an input changes or the state is changed from outside. In §5.1 the axes the
//! firmware only holds reach such fixed points (motor at rest in its stiction band, converter
//! locked with zero counts) for much of a run.
//!
//! Proving a no-op costs two snapshots of the state and a comparison. A component whose
//! inputs repeat but whose state keeps moving (a drive settling slowly, a converter dithering
//! by an ulp) would pay that every step for nothing, so after each failed proof the next one
//! waits for more repeated steps (1, 3, 7 … up to [`MAX_WAIT`]). The wait only delays the
//! skipping; a step is still skipped only after a step with the same inputs was seen to
//! change nothing.

/// The most repeated steps between two no-op checks of a component that keeps moving.
pub(crate) const MAX_WAIT: u8 = 15;

/// The inputs of the last step of one component and whether that step was a no-op.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rest<const N: usize> {
    /// bit patterns of the last step's inputs
    last: [u64; N],
    /// whether a step with `last` leaves the current state unchanged
    at_rest: bool,
    /// whether `last` holds the inputs of a step on the current state's history
    valid: bool,
    /// repeated steps still to take before the next no-op check
    wait: u8,
    /// the wait after the next failed check
    backoff: u8,
}

impl<const N: usize> Rest<N> {
    /// Nothing known yet.
    pub(crate) const fn new() -> Self {
        Self {
            last: [0; N],
            at_rest: false,
            valid: false,
            wait: 0,
            backoff: 0,
        }
    }

    /// Whether a step with `inputs` can be skipped (it would change nothing).
    #[inline]
    pub(crate) fn skips(&self, inputs: &[u64; N]) -> bool {
        self.at_rest && self.last == *inputs
    }

    /// Whether the step about to be taken with `inputs` should be checked for a no-op: the
    /// inputs repeat the last step's (only then is a no-op worth checking for) and the wait
    /// after the last failed check is over (counts the step down otherwise).
    #[inline]
    pub(crate) fn check_due(&mut self, inputs: &[u64; N]) -> bool {
        if !(self.valid && self.last == *inputs) {
            return false;
        }
        if self.wait > 0 {
            self.wait -= 1;
            return false;
        }
        true
    }

    /// Records a step taken with `inputs`; `checked`: `Some(unchanged)` if it was checked
    /// ([`Rest::check_due`]), `unchanged` meaning it left the state bit for bit as it was.
    #[inline]
    pub(crate) fn record(&mut self, inputs: [u64; N], checked: Option<bool>) {
        if !(self.valid && self.last == inputs) {
            // new inputs: the next repeat is checked at once
            self.wait = 0;
            self.backoff = 0;
        }
        if checked == Some(false) {
            self.wait = self.backoff;
            self.backoff = (2 * self.backoff + 1).min(MAX_WAIT);
        }
        self.last = inputs;
        self.at_rest = checked == Some(true);
        self.valid = true;
    }

    /// The state was changed from outside: nothing is known any more.
    #[inline]
    pub(crate) fn forget(&mut self) {
        *self = Self::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skips_only_a_recorded_no_op_with_the_same_inputs() {
        let mut r = Rest::<2>::new();
        assert!(!r.skips(&[1, 2]) && !r.check_due(&[1, 2]));
        r.record([1, 2], None);
        assert!(r.check_due(&[1, 2]) && !r.skips(&[1, 2]));
        r.record([1, 2], Some(true));
        assert!(r.skips(&[1, 2]) && !r.skips(&[1, 3]));
        r.forget();
        assert!(!r.skips(&[1, 2]));
        // an unchecked step never counts as a no-op
        r.record([1, 2], Some(true));
        r.record([1, 2], None);
        assert!(!r.skips(&[1, 2]));
    }

    /// Number of repeated steps with `inputs` until the next check is due.
    fn steps_to_check(r: &mut Rest<1>, inputs: [u64; 1]) -> u32 {
        let mut n = 0;
        while !r.check_due(&inputs) {
            r.record(inputs, None);
            n += 1;
        }
        n
    }

    #[test]
    fn failed_checks_back_off_and_new_inputs_reset_the_wait() {
        let mut r = Rest::<1>::new();
        r.record([7], None);
        let mut waits = Vec::new();
        for _ in 0..6 {
            waits.push(steps_to_check(&mut r, [7]));
            r.record([7], Some(false));
        }
        assert_eq!(waits, [0, 0, 1, 3, 7, 15]);
        assert_eq!(steps_to_check(&mut r, [7]), u32::from(MAX_WAIT));
        // a no-op found after the wait is skipped at once
        r.record([7], Some(true));
        assert!(r.skips(&[7]));
        // new inputs: checked at their first repeat again
        r.record([8], None);
        assert!(!r.skips(&[8]) && r.check_due(&[8]));
    }
}
