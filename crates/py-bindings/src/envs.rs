//! The environments behind `irb6.sim.ContactEnv` / `ContactVectorEnv` ([`Env`]), in plain Rust
//! (the Python skin is [`crate::stepperpy`]): a `firmware_1dof` scenario on the §5.1 axis
//! (`sim::experiments::stepping::Stepper`) or a `firmware_3axis` scenario on the three
//! Cartesian axes in base axes (`sim::experiments::stepping3::Stepper3`), one firmware cycle
//! per step: one generic environment ([`EnvOf`]) over the axes ([`EnvAxes`]). The action of a step becomes the external `XC` of the next cycle,
//! directly (`correction_mm`) or through the variant's built-in adaptive law run outside the
//! firmware (`force_reference_n`: the action is its reference force; `impedance`: its M, B, K,
//! per axis for 3-axis scenarios). A non-finite correction stays non-finite on its axes, a
//! non-finite or invalid law action is sent as a NaN setpoint; the firmware rejects either with
//! its `Controller` fault (value: the first non-finite axis; the episode terminates; nothing
//! reaches a DAC).

use firmware::FaultKind;
use mrac::{Axis, CartesianForceController, ImpedanceParams};
use sim::SimError;
use sim::experiments::stepping::{Observation, OneDof, StepAxes, Stepping, variant_of};
use sim::experiments::stepping3::{Observation3, ThreeAxis};
use sim::scenario::{Kind, Scenario as SimScenario};

/// The fields of a 1-DOF observation vector, in order (units in the names; `in_contact` 0 or
/// 1).
pub const OBS_FIELDS: [&str; 8] = [
    "force_filtered_n",
    "force_raw_n",
    "reference_force_n",
    "xc_mm",
    "tool_mm",
    "tool_velocity_mm_s",
    "in_contact",
    "t_s",
];

/// The fields of a 3-axis observation vector, in order (base axes x, y, z; forces: the tool's
/// force on the table; `in_contact` 0 or 1).
pub const OBS3_FIELDS: [&str; 20] = [
    "force_filtered_x_n",
    "force_filtered_y_n",
    "force_filtered_z_n",
    "force_raw_x_n",
    "force_raw_y_n",
    "force_raw_z_n",
    "reference_force_x_n",
    "reference_force_y_n",
    "reference_force_z_n",
    "xc_x_mm",
    "xc_y_mm",
    "xc_z_mm",
    "tool_x_mm",
    "tool_y_mm",
    "tool_z_mm",
    "tool_velocity_x_mm_s",
    "tool_velocity_y_mm_s",
    "tool_velocity_z_mm_s",
    "in_contact",
    "t_s",
];

/// Largest observation vector.
pub const OBS_MAX: usize = OBS3_FIELDS.len();

/// What an action sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// `XC` = last `XC` + action, mm (per axis).
    Correction,
    /// The adaptive law's reference force, N (per axis).
    ForceReference,
    /// The adaptive law's impedance M (N·s²/mm), B (N·s/mm), K (N/mm) (per axis).
    Impedance,
}

impl Action {
    /// The action kind named `s`.
    ///
    /// # Errors
    /// An unknown name, with the names known.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "correction_mm" => Ok(Self::Correction),
            "force_reference_n" => Ok(Self::ForceReference),
            "impedance" => Ok(Self::Impedance),
            _ => Err(format!(
                "action = {s:?}: expected \"correction_mm\", \"force_reference_n\" or \"impedance\""
            )),
        }
    }

    /// Number of values of an action on `axes` axes (1 or 3).
    #[must_use]
    pub const fn dim(self, axes: usize) -> usize {
        match self {
            Self::Correction | Self::ForceReference => axes,
            Self::Impedance => 3 * axes,
        }
    }
}

/// An error unless an action has `dim` values (the message names the expected shape).
///
/// # Errors
/// The wrong number of values.
pub fn check_action(a: &[f64], dim: usize) -> Result<(), String> {
    if a.len() == dim {
        Ok(())
    } else {
        Err(format!(
            "action has {} values; this action space takes {dim} (shape ({dim},))",
            a.len()
        ))
    }
}

/// The outcome of a reset or a step, in vector form (no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    obs: [f64; OBS_MAX],
    len: usize,
    /// The supervisor faulted.
    pub terminated: bool,
    /// The scenario's duration is reached.
    pub truncated: bool,
    /// The fault of the cycle (kind, value).
    pub fault: Option<(FaultKind, f64)>,
    /// The five DAC outputs after the cycle, V.
    pub dac_v: [f64; 5],
}

impl Outcome {
    /// The observation vector (order [`OBS_FIELDS`] or [`OBS3_FIELDS`]).
    #[must_use]
    pub fn obs(&self) -> &[f64] {
        &self.obs[..self.len]
    }

    fn new(values: &[f64], fault: Option<(FaultKind, f64)>, dac_v: [f64; 5]) -> Self {
        let mut obs = [0.0; OBS_MAX];
        obs[..values.len()].copy_from_slice(values);
        Self {
            obs,
            len: values.len(),
            terminated: false,
            truncated: false,
            fault,
            dac_v,
        }
    }

    const fn ended(mut self, terminated: bool, truncated: bool) -> Self {
        self.terminated = terminated;
        self.truncated = truncated;
        self
    }
}

const fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// The outcome of an observation with `N` values per quantity: the six quantities (filtered,
/// raw and reference force, `XC`, tool point, its rate) axis by axis, then the contact flag and
/// the time (the orders [`OBS_FIELDS`], [`OBS3_FIELDS`]).
fn outcome<const N: usize>(
    quantities: [[f64; N]; 6],
    in_contact: bool,
    t_s: f64,
    fault: Option<(FaultKind, f64)>,
    dac_v: [f64; 5],
) -> Outcome {
    let mut v = [0.0; OBS_MAX];
    for (k, x) in quantities.iter().enumerate() {
        v[N * k..N * (k + 1)].copy_from_slice(x);
    }
    v[6 * N] = flag(in_contact);
    v[6 * N + 1] = t_s;
    Outcome::new(&v[..6 * N + 2], fault, dac_v)
}

/// The 1-DOF outcome of `o` (order [`OBS_FIELDS`]).
fn outcome1(o: &Observation) -> Outcome {
    let q = [o.force_filtered_n, o.force_raw_n, o.reference_force_n];
    let x = [o.xc_mm, o.tool_mm, o.tool_velocity_mm_s];
    let q = [q[0], q[1], q[2], x[0], x[1], x[2]].map(|v| [v]);
    outcome(q, o.in_contact, o.t_s, o.fault, o.dac_v)
}

/// The 3-axis outcome of `o` (order [`OBS3_FIELDS`]).
fn outcome3(o: &Observation3) -> Outcome {
    let q = [o.force_filtered_n, o.force_raw_n, o.reference_force_n];
    let x = [o.xc_mm, o.tool_mm, o.tool_velocity_mm_s];
    let q = [q[0], q[1], q[2], x[0], x[1], x[2]];
    outcome(q, o.in_contact, o.t_s, o.fault, o.dac_v)
}

fn law_err(e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        component: "controller",
        message: e.to_string(),
    }
}

/// The built-in §5.1 law of variant `variant` outside the firmware: its axis configuration
/// (the force filter the identity: the firmware filters) and approach speed, mm/s.
///
/// # Errors
/// A missing variant, a configuration the law refuses.
pub fn law_of(sc: &SimScenario, variant: usize) -> Result<(mrac::AxisConfig, f64), SimError> {
    let v = variant_of(sc, variant)?;
    match sim::experiments::firmware_1dof::command(sc, v)? {
        firmware::Command::ForceZ1Dof(c) => {
            let mut cfg = c.axis;
            cfg.force_filter = mrac::Iir::identity();
            Ok((cfg, c.approach_speed_mm_s))
        }
        _ => Err(law_err("not a §5.1 command")),
    }
}

/// The built-in §5.2 law of variant `variant` outside the firmware: the variant's adaptive
/// configuration on all three axes (no path: x, y adaptive like z, the contact z's), as the
/// firmware builds it, and the approach velocity, mm/s.
///
/// # Errors
/// A missing variant, a configuration the law refuses.
pub fn law3_of(
    sc: &SimScenario,
    variant: usize,
) -> Result<(firmware::Force3Axis, [f64; 3]), SimError> {
    let v = variant_of(sc, variant)?;
    match sim::experiments::firmware_3axis::adaptive_command(sc, v)? {
        firmware::Command::Force3Axis(mut f) => {
            f.path = None;
            Ok((f, f.approach_velocity_mm_s))
        }
        _ => Err(law_err("not a §5.2 command")),
    }
}

/// What an environment adds to the axes of a stepper: the built-in law run outside the firmware
/// for the `force_reference_n` / `impedance` actions, and the setpoint of an action.
pub trait EnvAxes: StepAxes<Setpoint: core::fmt::Debug> {
    /// The law's configuration (built once per environment).
    type LawConfig: Copy + core::fmt::Debug + Send;
    /// The law's state (one per episode).
    type Law: Clone + core::fmt::Debug + Send;

    /// The built-in law's configuration of variant `variant`.
    ///
    /// # Errors
    /// A missing variant, a configuration the law refuses.
    fn law_config(sc: &SimScenario, variant: usize) -> Result<Self::LawConfig, SimError>;
    /// The law at rest at the first observation's `XC`.
    ///
    /// # Errors
    /// A configuration the law refuses.
    fn law(cfg: &Self::LawConfig, first: &Self::Obs) -> Result<Self::Law, SimError>;
    /// The last accepted `XC` of `o`.
    fn xc_of(o: &Self::Obs) -> Self::Setpoint;
    /// A setpoint of NaN (rejected by the firmware with its `Controller` fault).
    fn nan() -> Self::Setpoint;
    /// `XC` = last `XC` + the correction `a`.
    fn corrected(last: &Self::Obs, a: &[f64]) -> Self::Setpoint;
    /// The law's `XC` for the (finite) action `a` of kind `action` (NaN if the law refuses it).
    fn law_setpoint(law: &mut Self::Law, c: &LawStep<'_, Self>, a: &[f64]) -> Self::Setpoint;
    /// The observation vector and the fault of `o`.
    fn outcome(o: &Self::Obs) -> Outcome;
}

/// What the law of one step sees.
pub struct LawStep<'a, A: EnvAxes> {
    /// The action kind (`force_reference_n` or `impedance`).
    pub action: Action,
    /// The law's configuration.
    pub cfg: &'a A::LawConfig,
    /// The episode's first `XC` (the approach ramp starts there).
    pub x0: A::Setpoint,
    /// The last observation.
    pub last: &'a A::Obs,
    /// The cycle period, s.
    pub dt_s: f64,
}

impl EnvAxes for OneDof {
    type LawConfig = (mrac::AxisConfig, f64);
    type Law = mrac::AxisController;

    fn law_config(sc: &SimScenario, variant: usize) -> Result<Self::LawConfig, SimError> {
        law_of(sc, variant)
    }

    fn law(cfg: &Self::LawConfig, first: &Observation) -> Result<Self::Law, SimError> {
        mrac::AxisController::new(cfg.0, first.xc_mm).map_err(law_err)
    }

    fn xc_of(o: &Observation) -> f64 {
        o.xc_mm
    }

    fn nan() -> f64 {
        f64::NAN
    }

    fn corrected(last: &Observation, a: &[f64]) -> f64 {
        last.xc_mm + a[0]
    }

    fn law_setpoint(law: &mut Self::Law, c: &LawStep<'_, Self>, a: &[f64]) -> f64 {
        let o = c.last;
        let reference = match c.action {
            Action::ForceReference => a[0],
            _ => match ImpedanceParams::new(a[0], a[1], a[2]) {
                Ok(p) => {
                    law.set_impedance(p);
                    o.reference_force_n
                }
                Err(_) => return f64::NAN,
            },
        };
        let dt = c.dt_s;
        let t_next = o.t_s + dt;
        let s = mrac::ForceLaw::step(
            law,
            &mrac::LawInput {
                force_n: o.force_filtered_n,
                reference_force_n: reference,
                x_desired_mm: c.x0 + c.cfg.1 * (t_next + dt),
                dt_s: dt,
            },
        );
        if s.rejected { f64::NAN } else { s.xc_mm }
    }

    fn outcome(o: &Observation) -> Outcome {
        outcome1(o)
    }
}

impl EnvAxes for ThreeAxis {
    type LawConfig = (firmware::Force3Axis, [f64; 3]);
    type Law = CartesianForceController;

    fn law_config(sc: &SimScenario, variant: usize) -> Result<Self::LawConfig, SimError> {
        law3_of(sc, variant)
    }

    fn law(cfg: &Self::LawConfig, first: &Observation3) -> Result<Self::Law, SimError> {
        cfg.0
            .controller(first.xc_mm)
            .ok_or_else(|| law_err("the §5.2 law refuses the variant's configuration"))
    }

    fn xc_of(o: &Observation3) -> [f64; 3] {
        o.xc_mm
    }

    fn nan() -> [f64; 3] {
        [f64::NAN; 3]
    }

    fn corrected(last: &Observation3, a: &[f64]) -> [f64; 3] {
        core::array::from_fn(|k| last.xc_mm[k] + a[k])
    }

    fn law_setpoint(law: &mut Self::Law, c: &LawStep<'_, Self>, a: &[f64]) -> [f64; 3] {
        let o = c.last;
        match c.action {
            Action::ForceReference => {
                if law.set_reference_forces_n([a[0], a[1], a[2]]).is_err() {
                    return Self::nan();
                }
            }
            _ => {
                for (k, axis) in [Axis::X, Axis::Y, Axis::Z].into_iter().enumerate() {
                    match ImpedanceParams::new(a[3 * k], a[3 * k + 1], a[3 * k + 2]) {
                        Ok(p) => law.set_impedance(axis, p),
                        Err(_) => return Self::nan(),
                    }
                }
            }
        }
        let dt = c.dt_s;
        let t_next = o.t_s + dt;
        let v = c.cfg.1;
        let xd = core::array::from_fn(|k| c.x0[k] + v[k] * (t_next + dt));
        let s = law.step_tracking(o.force_filtered_n, xd, dt);
        if s.rejected() { Self::nan() } else { s.xc_mm() }
    }

    fn outcome(o: &Observation3) -> Outcome {
        outcome3(o)
    }
}

/// One episode in progress.
#[derive(Debug, Clone)]
struct Episode<A: EnvAxes> {
    stepper: Stepping<A>,
    law: Option<A::Law>,
    x0: A::Setpoint,
    last: A::Obs,
}

/// One environment on the axes `A`: the scenario, the action kind, the episode.
#[derive(Debug, Clone)]
pub struct EnvOf<A: EnvAxes> {
    sc: SimScenario,
    variant: usize,
    max_step_mm: f64,
    action: Action,
    law: Option<A::LawConfig>,
    ep: Option<Episode<A>>,
}

impl<A: EnvAxes> EnvOf<A> {
    fn new(
        sc: &SimScenario,
        action: Action,
        variant: usize,
        max_step_mm: f64,
    ) -> Result<Self, SimError> {
        let law = match action {
            Action::Correction => None,
            _ => Some(A::law_config(sc, variant)?),
        };
        // refuses other kinds and missing variants now, not at the first reset
        Stepping::<A>::reset(sc, variant, sc.seed, max_step_mm)?;
        Ok(Self {
            sc: sc.clone(),
            variant,
            max_step_mm,
            action,
            law,
            ep: None,
        })
    }

    fn reset(&mut self, seed: u64) -> Result<Outcome, SimError> {
        let (stepper, o) = Stepping::<A>::reset(&self.sc, self.variant, seed, self.max_step_mm)?;
        let law = match &self.law {
            Some(cfg) => Some(A::law(cfg, &o)?),
            None => None,
        };
        self.ep = Some(Episode {
            stepper,
            law,
            x0: A::xc_of(&o),
            last: o,
        });
        Ok(A::outcome(&o))
    }

    /// The `XC` an action asks for (a correction's non-finite values stay non-finite on their
    /// axes; NaN for a law action that is non-finite or invalid), for the episode `ep` of an
    /// environment with the law `cfg`, the action kind `action` and the cycle `dt_s`.
    fn setpoint(
        cfg: Option<&A::LawConfig>,
        action: Action,
        dt_s: f64,
        ep: &mut Episode<A>,
        a: &[f64],
    ) -> A::Setpoint {
        match (ep.law.as_mut(), cfg) {
            (Some(_), Some(_)) if a.iter().any(|x| !x.is_finite()) => A::nan(),
            (Some(law), Some(cfg)) => {
                let c = LawStep {
                    action,
                    cfg,
                    x0: ep.x0,
                    last: &ep.last,
                    dt_s,
                };
                A::law_setpoint(law, &c, a)
            }
            _ => A::corrected(&ep.last, a),
        }
    }

    /// One cycle, the episode stepped where it is (it holds the twin: tens of kB, not to be
    /// moved out and back every step).
    fn step(&mut self, a: &[f64]) -> Result<Outcome, SimError> {
        let ep = self
            .ep
            .as_mut()
            .ok_or_else(|| law_err("step before reset: call reset(seed) first"))?;
        let xc = Self::setpoint(
            self.law.as_ref(),
            self.action,
            self.sc.controller_dt_s,
            ep,
            a,
        );
        let r = ep.stepper.step(xc);
        if let Ok(out) = &r {
            ep.last = out.observation;
        }
        r.map(|out| A::outcome(&out.observation).ended(out.terminated, out.truncated))
    }
}

/// One environment: a 1-DOF or a 3-axis scenario, by the scenario's kind.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // both ≈ 35–40 kB (the twin): boxing one would save nothing
pub enum Env {
    /// A `firmware_1dof` scenario (§5.1 axis).
    One(EnvOf<OneDof>),
    /// A `firmware_3axis` scenario (three Cartesian axes, base frame).
    Three(EnvOf<ThreeAxis>),
}

impl Env {
    /// The environment of variant `variant` of `sc` with actions `action` (the firmware
    /// accepting `max_step_mm` per cycle and axis); started once to refuse a bad scenario now.
    ///
    /// # Errors
    /// A scenario of another kind, a missing variant, configuration or start-up errors.
    pub fn new(
        sc: &SimScenario,
        action: Action,
        variant: usize,
        max_step_mm: f64,
    ) -> Result<Self, SimError> {
        match sc.kind {
            Kind::Firmware1dof => EnvOf::new(sc, action, variant, max_step_mm).map(Self::One),
            Kind::Firmware3axis => EnvOf::new(sc, action, variant, max_step_mm).map(Self::Three),
            Kind::Chapter4 => Err(law_err(format!(
                "scenario `{}` is of kind {:?}: the contact environments step `firmware_1dof` \
                 and `firmware_3axis` scenarios",
                sc.name, sc.kind
            ))),
        }
    }

    /// Number of axes stepped (1 or 3).
    #[must_use]
    pub const fn axes(&self) -> usize {
        match self {
            Self::One(_) => 1,
            Self::Three(_) => 3,
        }
    }

    /// Number of values of an action.
    #[must_use]
    pub const fn action_dim(&self) -> usize {
        let action = match self {
            Self::One(e) => e.action,
            Self::Three(e) => e.action,
        };
        action.dim(self.axes())
    }

    /// The fields of an observation vector, in order.
    #[must_use]
    pub const fn obs_fields(&self) -> &'static [&'static str] {
        match self {
            Self::One(_) => &OBS_FIELDS,
            Self::Three(_) => &OBS3_FIELDS,
        }
    }

    /// Cycles of an episode (the scenario's duration).
    #[must_use]
    pub fn episode_cycles(&self) -> usize {
        let sc = match self {
            Self::One(e) => &e.sc,
            Self::Three(e) => &e.sc,
        };
        (sc.duration_s / sc.controller_dt_s).round() as usize
    }

    /// A new episode with noise seed `seed`: the first observation.
    ///
    /// # Errors
    /// Start-up errors.
    pub fn reset(&mut self, seed: u64) -> Result<Outcome, SimError> {
        match self {
            Self::One(e) => e.reset(seed),
            Self::Three(e) => e.reset(seed),
        }
    }

    /// One cycle with the action `a` (of [`Self::action_dim`] values: [`check_action`]).
    ///
    /// # Errors
    /// A step before reset or after the episode ended, plant errors.
    pub fn step(&mut self, a: &[f64]) -> Result<Outcome, SimError> {
        check_action(a, self.action_dim()).map_err(law_err)?;
        match self {
            Self::One(e) => e.step(a),
            Self::Three(e) => e.step(a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig5_5() -> SimScenario {
        let mut sc = SimScenario::load("fig5_5").unwrap();
        sc.duration_s = 0.2;
        sc
    }

    #[test]
    fn action_sizes_and_the_shape_message() {
        assert_eq!(Action::Correction.dim(3), 3);
        assert_eq!(Action::ForceReference.dim(1), 1);
        assert_eq!(Action::Impedance.dim(3), 9);
        assert_eq!(
            check_action(&[1.0, 2.0], 3).unwrap_err(),
            "action has 2 values; this action space takes 3 (shape (3,))"
        );
        assert!(
            Action::parse("torque")
                .unwrap_err()
                .contains("\"correction_mm\"")
        );
    }

    #[test]
    fn a_3_axis_env_lays_out_its_observation_and_refuses_a_wrong_action() {
        let mut env = Env::new(&fig5_5(), Action::Impedance, 0, 0.5).unwrap();
        assert_eq!((env.axes(), env.action_dim()), (3, 9));
        assert_eq!(env.obs_fields(), &OBS3_FIELDS[..]);
        let o = env.reset(4).unwrap();
        assert_eq!(o.obs().len(), 20);
        assert_eq!(o.obs()[6..9], [0.0, 0.0, -40.0]); // the reference force
        assert_eq!(o.obs()[19], 0.0); // t_s
        let e = env.step(&[1.0; 3]).unwrap_err().to_string();
        assert!(e.contains("takes 9"), "{e}");
        let out = env.step(&[1.0, 6.32, 10.0].repeat(3)).unwrap();
        assert!(!out.terminated && out.fault.is_none());
        // an impedance the law refuses: the Controller fault, nothing on the DACs
        let out = env.step(&[1.0, 6.32, -10.0].repeat(3)).unwrap();
        assert!(out.terminated);
        assert_eq!(out.fault.map(|f| f.0), Some(FaultKind::Controller));
        assert!(out.dac_v.iter().all(|v| v.is_finite()));
    }
}
