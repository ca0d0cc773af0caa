//! The LM628 trajectory generator in 16.16 fixed point (docs/reference/hardware.md §1.4, §1.6).
//!
//! Positions are held as 32.16 fixed point (48 bits, wrapping like the 32-bit counter),
//! velocities and accelerations as 16.16 counts/sample and counts/sample².
//!
//! Position mode (the chip's algorithm is not published; this is the emulator's documented
//! choice): each sample the speed toward the target is raised by the acceleration `a` (capped at
//! the programmed velocity) **only if** the profile can still stop at the target by decelerating
//! at `a` afterwards, otherwise it is kept, otherwise it is lowered by `a`. The stopping distance
//! from speed `w` is `D(w) = Σ_{k≥1} max(w − k·a, 0)`, so the profile is a trapezoid whose area is
//! exactly the distance, or a triangle when the move is too short to reach the velocity. The last
//! step lands exactly on the target (a final step smaller than `a`).

/// Sign-extends the low 48 bits (32 integer + 16 fraction bits) of `x`.
#[inline]
pub(crate) const fn wrap48(x: i64) -> i64 {
    (x << 16) >> 16
}

/// What the generator is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ProfileMode {
    /// Holding the desired position (finished, stopped or never started).
    Hold,
    /// Position mode toward `target`.
    Position,
    /// Velocity mode toward signed velocity `±vmax`.
    Velocity {
        /// Direction.
        forward: bool,
    },
    /// Smooth stop: decelerate at `a` to zero.
    Stopping,
}

/// Trajectory generator state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Profile {
    /// Desired position, 32.16 (wrapping at 48 bits).
    pub pos_fp: i64,
    /// Desired velocity, signed 16.16 counts/sample.
    pub vel_fp: i64,
    /// Working acceleration, 16.16 counts/sample² (≥ 0).
    pub accel: i64,
    /// Working velocity (speed limit), 16.16 counts/sample (≥ 0).
    pub vmax: i64,
    /// Target position, 32.16 (integer counts).
    pub target_fp: i64,
    /// Mode.
    pub mode: ProfileMode,
    /// One-entry cache of the stopping distance: (w, a, D(w)).
    dcache: (i64, i64, i64),
}

impl Profile {
    /// A generator at rest at position 0 with zero parameters (the state after RESET).
    pub(crate) const fn new() -> Self {
        Self {
            pos_fp: 0,
            vel_fp: 0,
            accel: 0,
            vmax: 0,
            target_fp: 0,
            mode: ProfileMode::Hold,
            dcache: (0, 0, 0),
        }
    }

    /// Desired position, integer counts (64-bit; the caller wraps it to the counter width).
    #[inline]
    pub(crate) const fn position_counts(&self) -> i64 {
        self.pos_fp >> 16
    }

    /// Stopping distance `D(w)` (16.16) from speed `w ≥ 0` at deceleration `a > 0`.
    #[inline]
    fn stop_distance(w: i64, a: i64) -> i64 {
        if w <= a {
            return 0;
        }
        // n = number of further non-zero steps = ceil(w/a) − 1 = (w − 1)/a
        let n = ((w - 1) / a) as i128;
        let d = n * w as i128 - (a as i128) * n * (n + 1) / 2;
        if d > i64::MAX as i128 {
            i64::MAX
        } else {
            d as i64
        }
    }

    /// `D(w)` through a one-entry cache, using `D(w + a) = D(w) + w` and
    /// `D(w − a) = D(w) − (w − a)` (for `w − a ≥ 0`), so that a ramp or cruise needs no division.
    #[inline]
    fn stop_distance_cached(&mut self, w: i64, a: i64) -> i64 {
        let (cw, ca, cd) = self.dcache;
        let d = if ca != a || cd == i64::MAX {
            Self::stop_distance(w, a)
        } else if w == cw {
            cd
        } else if w == cw + a && cw >= 0 {
            cd.saturating_add(cw)
        } else if w == cw - a && w >= 0 {
            cd - w
        } else {
            Self::stop_distance(w, a)
        };
        self.dcache = (w, a, d);
        d
    }

    /// Advances one sample. Returns `true` when the generator has just finished (position mode
    /// reached the target, or a smooth stop reached zero velocity).
    #[inline]
    pub(crate) fn step(&mut self) -> bool {
        let a = self.accel;
        match self.mode {
            ProfileMode::Hold => {
                // the step that arrived reported its own velocity; at rest it is zero
                self.vel_fp = 0;
                false
            }
            ProfileMode::Velocity { forward } => {
                let vt = if forward { self.vmax } else { -self.vmax };
                let v = self.vel_fp;
                self.vel_fp = if v < vt {
                    (v + a).min(vt)
                } else if v > vt {
                    (v - a).max(vt)
                } else {
                    v
                };
                self.pos_fp = wrap48(self.pos_fp.wrapping_add(self.vel_fp));
                false
            }
            ProfileMode::Stopping => {
                let v = self.vel_fp;
                self.vel_fp = if v > 0 {
                    (v - a).max(0)
                } else if v < 0 {
                    (v + a).min(0)
                } else {
                    0
                };
                self.pos_fp = wrap48(self.pos_fp.wrapping_add(self.vel_fp));
                if self.vel_fp == 0 {
                    self.target_fp = self.pos_fp;
                    self.mode = ProfileMode::Hold;
                    true
                } else {
                    false
                }
            }
            ProfileMode::Position => self.step_position(a),
        }
    }

    fn step_position(&mut self, a: i64) -> bool {
        let rem = wrap48(self.target_fp.wrapping_sub(self.pos_fp));
        if rem == 0 && self.vel_fp == 0 {
            self.mode = ProfileMode::Hold;
            return true;
        }
        let s: i64 = if rem >= 0 { 1 } else { -1 };
        let r = rem.abs();
        let u = self.vel_fp * s; // speed toward the target
        let new_u = if a == 0 {
            // Without acceleration the speed cannot change; a generator at rest stays at rest.
            if u <= 0 {
                return false;
            }
            u.min(r)
        } else if u < 0 {
            // Moving away from the target: brake first.
            u + a
        } else {
            let vmax = self.vmax;
            let cand = if u < vmax {
                (u + a).min(vmax)
            } else if u > vmax {
                (u - a).max(vmax)
            } else {
                u
            };
            if r - cand >= self.stop_distance_cached(cand, a) {
                cand
            } else if cand > u && r - u >= self.stop_distance_cached(u, a) {
                u
            } else if r < u && u <= a {
                r // final partial step lands on the target
            } else {
                u - a
            }
        };
        self.vel_fp = new_u * s;
        if new_u == r && new_u >= 0 {
            // arrived exactly; the velocity of this last step reads until the next sample
            self.pos_fp = self.target_fp;
            self.mode = ProfileMode::Hold;
            return true;
        }
        self.pos_fp = wrap48(self.pos_fp.wrapping_add(self.vel_fp));
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_to_end(p: &mut Profile, max: usize) -> (usize, i64, i64) {
        let mut peak = 0i64;
        let mut max_dv = 0i64;
        let mut prev_v = p.vel_fp;
        for n in 0..max {
            let done = p.step();
            peak = peak.max(p.vel_fp.abs());
            max_dv = max_dv.max((p.vel_fp - prev_v).abs());
            prev_v = p.vel_fp;
            if done {
                p.step();
                max_dv = max_dv.max((p.vel_fp - prev_v).abs());
                return (n + 1, peak, max_dv);
            }
        }
        (max, peak, max_dv)
    }

    #[test]
    fn stop_distance_matches_explicit_sum() {
        for &(w, a) in &[
            (10i64, 3i64),
            (9, 3),
            (1, 5),
            (65536 * 7 + 123, 4000),
            (3, 3),
        ] {
            let mut s = 0;
            let mut k = 1;
            while w - k * a > 0 {
                s += w - k * a;
                k += 1;
            }
            assert_eq!(Profile::stop_distance(w, a), s, "w={w} a={a}");
        }
    }

    #[test]
    fn cached_stop_distance_equals_direct() {
        let mut p = Profile::new();
        let a = 777;
        let mut w = 0i64;
        // ramp up, cruise, ramp down, jumps: the cache must always agree with the formula
        let mut seq = Vec::new();
        for _ in 0..50 {
            w += a;
            seq.push(w);
        }
        seq.extend([w, w, w + 5, w + 5 - a, 3 * a, 2 * a, a, 0, 10 * a]);
        for _ in 0..20 {
            w -= a;
            seq.push(w.max(0));
        }
        for &x in &seq {
            assert_eq!(
                p.stop_distance_cached(x, a),
                Profile::stop_distance(x, a),
                "w={x}"
            );
        }
        assert_eq!(
            p.stop_distance_cached(5000, 3),
            Profile::stop_distance(5000, 3)
        );
    }

    #[test]
    fn trapezoid_lands_exactly_with_bounded_acceleration() {
        let mut p = Profile::new();
        p.accel = 1000;
        p.vmax = 50_000;
        p.target_fp = 10_000 << 16;
        p.mode = ProfileMode::Position;
        let (_n, peak, max_dv) = run_to_end(&mut p, 1_000_000);
        assert_eq!(p.pos_fp, 10_000 << 16);
        assert_eq!(peak, 50_000);
        assert!(max_dv <= 1000);
    }
}
