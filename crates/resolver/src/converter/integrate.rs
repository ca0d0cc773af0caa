//! One converter step: the predictor–corrector integration of the tracking loop over a step
//! (sub-stepped at the VCO's rate limit), for the three input forms (ideal angle, envelope,
//! carrier) behind one error-source trait.

use super::*;

impl Ad2s90 {
    /// Integrates one step. `eval(frac, φ)` is the demodulated error (LSB) with the inputs at
    /// fraction `frac` of the step and the counter angle `φ`.
    #[inline(always)]
    pub(super) fn integrate<F: ErrorSource>(&mut self, mut eval: F, dt: f64) -> StepOutput {
        let x0 = [self.v, self.z, self.phi];
        let (e0, kappa0) = eval.eval_slope(0.0, x0[2]);
        let (mut x1, mut sat) = self.substep(x0, &mut eval, 1.0, e0, &self.disc);
        // Error angle δ from the in-phase (e = M L sin δ) and quadrature ((1 − κ) L = M L cos δ)
        // parts: large when |tan δ| > tan 18° or |δ| > 90°, independent of the amplitude M.
        let large = e0.abs() > TAN_LARGE_ERROR * (1.0 - kappa0) * LSB_PER_RAD;
        if sat || self.saturated || large {
            // Entering, leaving or riding the VCO rate limit, or a large error where the
            // multipliers' slope is far from 1: resolve the switching time and the curvature
            // of sin(θ−φ) to 1/SUBSTEPS of a step.
            let mut x = x0;
            let mut e = e0;
            sat = false;
            for j in 0..SUBSTEPS {
                let f0 = j as f64 / SUBSTEPS as f64;
                let f1 = (j + 1) as f64 / SUBSTEPS as f64;
                if j > 0 {
                    e = eval.eval(f0, x[2]);
                }
                let (xn, s) = self.substep(x, &mut eval, f1, e, &self.disc_sub);
                x = xn;
                sat |= s;
            }
            x1 = x;
        }
        if let Some(c) = eval.cache() {
            self.sincos_cache = c;
        }
        self.commit(x1, sat, e0, dt)
    }

    /// One (sub)step from `x0` (error at the start `e0`) to the inputs at fraction `f1` of the
    /// step, with the (sub)step's discretisation `disc`.
    ///
    /// Predictor: evaluate the multipliers at the extrapolated end angle
    /// `φ̂ = φ0 + φ'0·h` and choose the error ramp so that the slope-1 linear model reproduces
    /// that error at `φ̂`. If the step ends at `φ1 ≠ φ̂` and the multipliers' slope there
    /// differs from 1 (`κ = 1 − M cos δ`), the ramp is off by `κ (φ1 − φ̂)`; beyond
    /// `CORRECTOR_TOL_LSB` the step is redone with the multipliers evaluated at `φ1`.
    #[inline(always)]
    pub(super) fn substep<F: ErrorSource>(
        &self,
        x0: [f64; 3],
        eval: &mut F,
        f1: f64,
        e0: f64,
        disc: &Discretisation,
    ) -> ([f64; 3], bool) {
        let u0 = x0[2] + e0 + self.params.integrator_offset_lsb;
        let vel0 = clamp_sym(x0[0] + self.c * x0[1], self.vmax_lsb_s);
        let phi_hat = x0[2] + vel0 * disc.dt_s;
        let (e1, kappa) = eval.eval_slope(f1, phi_hat);
        let r_p = (e1 - e0 + (phi_hat - x0[2])) * disc.inv_dt;
        let (xp, sp) = self.lin_step(x0, u0, r_p, disc);
        if (kappa * (xp[2] - phi_hat)).abs() <= CORRECTOR_TOL_LSB {
            return (xp, sp);
        }
        // Corrector, iterated (fixed point in the end angle) while it still moves the ramp.
        let mut r = r_p;
        let mut x = (xp, sp);
        for _ in 0..CORRECTOR_ITERATIONS {
            let r_c = (eval.eval(f1, x.0[2]) - e0 + (x.0[2] - x0[2])) * disc.inv_dt;
            let done = ((r_c - r) * disc.dt_s).abs() <= CORRECTOR_TOL_LSB;
            r = r_c;
            x = self.lin_step(x0, u0, r, disc);
            if done {
                break;
            }
        }
        x
    }

    /// Exact step of the linear loop with input `u(τ) = u0 + r τ` (error `u − φ`), or of the
    /// saturated loop if the VCO rate would exceed its limit.
    #[inline(always)]
    pub(super) fn lin_step(
        &self,
        x0: [f64; 3],
        u0: f64,
        r: f64,
        d: &Discretisation,
    ) -> ([f64; 3], bool) {
        let dt = d.dt_s;
        let mut x1 = [0.0; 3];
        for (i, xi) in x1.iter_mut().enumerate() {
            *xi = d.phi[i][0] * x0[0]
                + d.phi[i][1] * x0[1]
                + d.phi[i][2] * x0[2]
                + d.gam[i] * u0
                + d.lam[i] * r;
        }
        let vmax = self.vmax_lsb_s;
        let vel1 = x1[0] + self.c * x1[1];
        let saturated = vel1.abs() > vmax;
        if saturated {
            // VCO at ±limit for the whole (sub)step; integrator and lag exact for an error
            // that changes linearly: e(τ) = e0 + (r ∓ vmax) τ.
            let sigma = if vel1 > 0.0 { 1.0 } else { -1.0 };
            let e0 = u0 - x0[2];
            let s = r - sigma * vmax;
            x1[0] = x0[0] + self.ka * (e0 * dt + 0.5 * s * dt * dt);
            let t2 = self.params.t2_s;
            x1[1] = e0 + s * (dt - t2) + (x0[1] - e0 + s * t2) * d.alpha;
            x1[2] = x0[2] + sigma * vmax * dt;
        }
        // Integrator output rail.
        x1[0] = clamp_sym(x1[0], vmax);
        (x1, saturated)
    }

    #[inline(always)]
    pub(super) fn commit(
        &mut self,
        x1: [f64; 3],
        saturated: bool,
        e0_report: f64,
        dt: f64,
    ) -> StepOutput {
        self.prev_phi = self.phi;
        self.prev_counter = self.counter;
        self.v = x1[0];
        self.z = x1[1];
        self.phi = x1[2];
        self.counter = floor_i64(self.phi);
        self.last_dt_s = dt;
        self.last_error_lsb = e0_report;
        self.saturated = saturated;
        let vel = self.velocity_lsb_s();
        let delta = self.counter - self.prev_counter;
        StepOutput {
            counts_delta: i32::try_from(delta).unwrap_or(if delta > 0 {
                i32::MAX
            } else {
                i32::MIN
            }),
            counter: self.counter,
            angle_12bit: self.angle_12bit(),
            phi_rad: self.phi * RAD_PER_LSB,
            velocity_rps: vel * (1.0 / LSB_PER_REV),
            vel_v: vel * self.inv_k2,
            error_lsb: e0_report,
            vco_saturated: saturated,
        }
    }
}

/// The demodulated error as a function of the position inside the step and the counter angle.
pub(super) trait ErrorSource {
    /// Error (LSB) with the inputs at fraction `frac` of the step and counter angle `phi`.
    fn eval(&mut self, frac: f64, phi: f64) -> f64;
    /// The error and its slope deficit `κ = 1 + ∂e/∂φ` (0 for an ideal small error).
    fn eval_slope(&mut self, frac: f64, phi: f64) -> (f64, f64);
    /// The updated `sin φ`/`cos φ` cache, if this source uses one.
    fn cache(&self) -> Option<SinCosCache>;
}

/// Ideal signals: `L·sin((θ − φ)/L)` with `θ` linear over the step.
pub(super) struct AngleInput {
    pub(super) th0: f64,
    pub(super) dth: f64,
}

impl ErrorSource for AngleInput {
    #[inline(always)]
    fn eval(&mut self, frac: f64, phi: f64) -> f64 {
        let d = self.th0 + frac * self.dth - phi;
        d - residual_lsb(d)
    }
    #[inline(always)]
    fn eval_slope(&mut self, frac: f64, phi: f64) -> (f64, f64) {
        let d = self.th0 + frac * self.dth - phi;
        let (n, kappa) = residual_and_deficit(d);
        (d - n, kappa)
    }
    #[inline(always)]
    fn cache(&self) -> Option<SinCosCache> {
        None
    }
}

/// Envelopes: ratio multipliers `g (S cosφ − C sinφ)` with `S`, `C` linear over the step.
pub(super) struct EnvelopeInput {
    pub(super) s0: f64,
    pub(super) c0: f64,
    pub(super) ds: f64,
    pub(super) dc: f64,
    pub(super) g: f64,
    pub(super) cache: SinCosCache,
}

impl ErrorSource for EnvelopeInput {
    #[inline(always)]
    fn eval(&mut self, frac: f64, phi: f64) -> f64 {
        let (sp, cp) = self.cache.get(phi);
        self.g * ((self.s0 + frac * self.ds) * cp - (self.c0 + frac * self.dc) * sp)
    }
    #[inline(always)]
    fn eval_slope(&mut self, frac: f64, phi: f64) -> (f64, f64) {
        let (sp, cp) = self.cache.get(phi);
        let (s, c) = (self.s0 + frac * self.ds, self.c0 + frac * self.dc);
        // ∂e/∂φ = −g (S sinφ + C cosφ) / L.
        let q = self.g * (s * sp + c * cp) * RAD_PER_LSB;
        (self.g * (s * cp - c * sp), 1.0 - q)
    }
    #[inline(always)]
    fn cache(&self) -> Option<SinCosCache> {
        Some(self.cache)
    }
}

/// Carrier level: multipliers on the carrier, then the demodulator (× reference).
pub(super) struct CarrierInput {
    pub(super) s0: f64,
    pub(super) c0: f64,
    pub(super) r0: f64,
    pub(super) ds: f64,
    pub(super) dc: f64,
    pub(super) dr: f64,
    pub(super) g: f64,
    pub(super) cache: SinCosCache,
}

impl ErrorSource for CarrierInput {
    #[inline(always)]
    fn eval(&mut self, frac: f64, phi: f64) -> f64 {
        let (sp, cp) = self.cache.get(phi);
        // Ratio multipliers and subtractor: the error on the carrier, V …
        let e_carrier = (self.s0 + frac * self.ds) * cp - (self.c0 + frac * self.dc) * sp;
        // … and the phase-sensitive demodulator (× reference).
        self.g * e_carrier * (self.r0 + frac * self.dr)
    }
    #[inline(always)]
    fn eval_slope(&mut self, frac: f64, phi: f64) -> (f64, f64) {
        let (sp, cp) = self.cache.get(phi);
        let (s, c) = (self.s0 + frac * self.ds, self.c0 + frac * self.dc);
        let gr = self.g * (self.r0 + frac * self.dr);
        let q = gr * (s * sp + c * cp) * RAD_PER_LSB;
        (gr * (s * cp - c * sp), 1.0 - q)
    }
    #[inline(always)]
    fn cache(&self) -> Option<SinCosCache> {
        Some(self.cache)
    }
}

/// Sub-steps per step while the VCO is at (or crosses) its rate limit.
pub(super) const SUBSTEPS: usize = 8;
/// Below this error (rad, 0.65 LSB) the `sin` residual (< 1.1e-7 LSB) is neglected in the
/// ideal-signal fast path.
pub(super) const LINEAR_LIMIT_RAD: f64 = 1e-3;
/// `tan 18°`: errors larger than 18° are sub-stepped (curvature of `sin(θ−φ)`).
pub(super) const TAN_LARGE_ERROR: f64 = 0.325;
/// Most corrector iterations per (sub)step (only large errors need more than one).
pub(super) const CORRECTOR_ITERATIONS: usize = 4;
/// Corrector threshold: skip the corrector when it would change the error ramp by less than
/// this over the step (LSB).
pub(super) const CORRECTOR_TOL_LSB: f64 = 1e-6;
