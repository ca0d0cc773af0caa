"""Gymnasium environments of the twin's contact tasks (``irb6.sim.ContactEnv``,
``irb6.sim.ContactVectorEnv``; needs ``gymnasium>=1.0``): the §5.1 1-DOF task
(``firmware_1dof`` scenarios, e.g. ``fig5_2``) and the §5.2 3-axis tasks (``firmware_3axis``
scenarios, e.g. ``fig5_5``), chosen by the scenario's kind.

One step is one controller cycle (4.9 ms in §5.1, 8.33 ms in §5.2): the real firmware in its
external-setpoint mode against the emulated PC and the five-axis plant, the table, the JR3
and its noise. The action of a step becomes the external setpoint ``XC`` of the next cycle;
the firmware keeps sensing, its output stage (the joint-3 output in §5.1; the LU velocity
resolution in §5.2), the limits and the whole supervisor.

1-DOF scenarios (``firmware_1dof``)
-----------------------------------
The stepper drives the §5.1 axis ``X`` (downwards from the home height); every action space
is for that one axis. Action spaces (``action=``):

``"correction_mm"``
    ``(1,)`` mm: ``XC = last XC + action`` (a per-cycle correction; the box is
    ``±max_step_mm``, the firmware's step limit).
``"force_reference_n"``
    ``(1,)`` N: the reference force of the built-in §5.1 adaptive law (the variant's own
    configuration, ``irb6.sim.law_config``), which then computes ``XC``; box ``[0, 40]`` N.
``"impedance"``
    ``(3,)``: the adaptive law's impedance ``M`` (N·s²/mm), ``B`` (N·s/mm), ``K`` (N/mm),
    set every step (bumpless), the law computing ``XC`` for the scenario's reference; box
    ``[0.1, 0, 0.1]`` to ``[10, 100, 100]``.

Observation: a float64 ``Box`` of 8 values in the order of ``OBS_FIELDS`` (bounds
``OBS_BOUNDS``, time up to the scenario's duration):
``force_filtered_n`` (the firmware's Butterworth-filtered pressing force, N),
``force_raw_n`` (tared, unfiltered), ``reference_force_n`` (the scenario's, its steps
applied), ``xc_mm`` (the last accepted ``XC``), ``tool_mm`` and ``tool_velocity_mm_s`` (the
tool point read back, on ``X``), ``in_contact`` (1.0 when the filtered force is at or above
the variant's ``contact_on_n``, else 0.0), ``t_s`` (experiment time).

3-axis scenarios (``firmware_3axis``)
-------------------------------------
The episode starts as ``sim run`` does: the set-up move from home to the tool-down start
pose (not a step), the table under it; then ``XC`` is a point in the robot's **base frame**
(x, y, z; z up), resolved by the firmware's velocity control with the orientation held.
Every vector below is in base axes; forces are the force the tool exerts on the table (the
firmware's convention: pressing down reads ``F_z < 0``, the thesis's ``(0, 0, -40)`` N
presses 40 N). Action spaces, per axis x, y, z:

``"correction_mm"``
    ``(3,)`` mm: ``XC = last XC + action`` (box ``±max_step_mm`` on every axis, the
    firmware's step limit per axis).
``"force_reference_n"``
    ``(3,)`` N: the reference force ``fR`` of the built-in §5.2 adaptive law (the variant's
    configuration on all three axes, contact decided by z, following the approach ramp; the
    scenario's path is not run: x, y are force-controlled like z, as in Fig. 5.6), which then
    computes ``XC``; box ``[-20, -20, -60]`` to ``[20, 20, 0]`` N.
``"impedance"``
    ``(9,)``: that law's impedance per axis, ``[M_x, B_x, K_x, M_y, B_y, K_y, M_z, B_z,
    K_z]`` (N·s²/mm, N·s/mm, N/mm), set every step (bumpless), the law holding the scenario's
    ``fR``; box ``[0.1, 0, 0.1]`` to ``[10, 100, 100]`` per axis.

Observation: a float64 ``Box`` of 20 values in the order of ``OBS3_FIELDS`` (bounds
``OBS3_BOUNDS``): ``force_filtered_{x,y,z}_n``, ``force_raw_{x,y,z}_n``,
``reference_force_{x,y,z}_n`` (the scenario's ``[task] reference_n``), ``xc_{x,y,z}_mm``,
``tool_{x,y,z}_mm``, ``tool_velocity_{x,y,z}_mm_s``, ``in_contact`` (1.0 when the filtered
pressing force ``-F_z`` is at or above the z axis's contact threshold), ``t_s``.

Reward, termination, seeding (both)
-----------------------------------
Reward: by default ``-‖F - Fr‖ / (1 N) - effort_weight_per_mm * ‖ΔXC‖ / (1 mm)``, the
Euclidean norms over the axes (on one axis the absolute values): ``F`` the filtered force,
``Fr`` the observation's reference force, ``ΔXC`` the change of the accepted ``XC`` over the
step. ``reward_fn(obs, prev_obs, action, info) -> float`` replaces it.

``terminated`` when the supervisor faults: a non-finite or invalid action (a NaN, an
impedance the law refuses) is rejected with the ``Controller`` fault (its value: the first
non-finite axis of the setpoint, 0…2; a law action is sent as NaN on every axis), a step above ``max_step_mm`` with ``SpeedLimit``, a setpoint out of joint 3's range
with ``JointLimit`` (1-DOF), out of the workspace box with ``Workspace`` (3-axis);
``info["fault"]`` is then ``(kind, value)`` (else ``None``) and ``info["dac_v"]`` the five DAC
outputs, V (finite: the firmware sends nothing of a rejected setpoint). ``truncated`` at the
scenario's duration. An action with the wrong number of values is a ``ValueError`` naming
the expected shape. ``reset(seed=s)`` seeds the twin's noise with ``s``: the same seed gives
the same episode bit for bit, another seed other noise.
"""

import numpy as np
import gymnasium
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._irb6 import Scenario, _ContactStepper, _ContactVectorStepper

__all__ = ["ContactEnv", "ContactVectorEnv", "OBS_FIELDS", "OBS_BOUNDS", "ACTIONS",
           "OBS3_FIELDS", "OBS3_BOUNDS", "ACTIONS3", "default_reward"]

#: The observation vector's fields of a 1-DOF scenario, in order (units in the names).
OBS_FIELDS = tuple(_ContactStepper.obs_fields())
_F, _FR, _XC = OBS_FIELDS.index("force_filtered_n"), OBS_FIELDS.index("reference_force_n"), OBS_FIELDS.index("xc_mm")
#: The observation vector's fields of a 3-axis scenario, in order (base axes x, y, z).
OBS3_FIELDS = tuple(_ContactStepper.obs_fields_3axis())
_F3, _FR3, _XC3 = (slice(OBS3_FIELDS.index(f), OBS3_FIELDS.index(f) + 3)
                   for f in ("force_filtered_x_n", "reference_force_x_n", "xc_x_mm"))

#: The action spaces: name -> (low, high) of the box.
ACTIONS = {
    "correction_mm": None,  # ± max_step_mm
    "force_reference_n": ([0.0], [40.0]),
    "impedance": ([0.1, 0.0, 0.1], [10.0, 100.0, 100.0]),
}

#: The action spaces of a 3-axis scenario (per axis x, y, z): name -> (low, high).
ACTIONS3 = {
    "correction_mm": None,  # ± max_step_mm per axis
    "force_reference_n": ([-20.0, -20.0, -60.0], [20.0, 20.0, 0.0]),
    "impedance": ([0.1, 0.0, 0.1] * 3, [10.0, 100.0, 100.0] * 3),
}


def _scenario(scenario):
    return scenario if isinstance(scenario, Scenario) else Scenario.load(str(scenario))


#: Bounds of the observation box, per field (physical limits well outside what the twin
#: reaches: the supervisor's force limit is far below 10 kN, joint 3's range below 2 m).
OBS_BOUNDS = {
    "force_filtered_n": (-1e4, 1e4),
    "force_raw_n": (-1e4, 1e4),
    "reference_force_n": (-1e4, 1e4),
    "xc_mm": (-2e3, 2e3),
    "tool_mm": (-2e3, 2e3),
    "tool_velocity_mm_s": (-1e5, 1e5),
    "in_contact": (0.0, 1.0),
    "t_s": (0.0, np.inf),
}

#: Bounds of the 3-axis observation box, per field: those of the 1-DOF field of the same
#: quantity (base-frame positions are inside ±2 m too: the workspace box is ±1.4 m).
OBS3_BOUNDS = {
    f: OBS_BOUNDS[f.replace("_x_", "_").replace("_y_", "_").replace("_z_", "_")]
    for f in OBS3_FIELDS
}


def _check_action(action):
    if action not in ACTIONS:
        raise ValueError(f"action = {action!r}: expected one of {sorted(ACTIONS)}")


def _spaces(action, max_step_mm, duration_s, axes=1):
    _check_action(action)
    fields, bounds, actions = ((OBS_FIELDS, OBS_BOUNDS, ACTIONS) if axes == 1
                               else (OBS3_FIELDS, OBS3_BOUNDS, ACTIONS3))
    if action == "correction_mm":
        act = spaces.Box(-max_step_mm, max_step_mm, (axes,), np.float64)
    else:
        low, high = actions[action]
        act = spaces.Box(np.array(low), np.array(high), dtype=np.float64)
    low = np.array([bounds[f][0] for f in fields])
    high = np.array([bounds[f][1] if f != "t_s" else duration_s for f in fields])
    obs = spaces.Box(low, high, dtype=np.float64)
    return act, obs


def default_reward(obs, prev_obs, effort_weight_per_mm=10.0):
    """The default reward: ``-‖F - Fr‖ / 1 N - effort_weight_per_mm * ‖ΔXC‖ / 1 mm``, the
    Euclidean norms over the axes (one axis: absolute values). Works on one observation or on
    ``(N, obs_dim)`` batches, of either layout (``OBS_FIELDS``, ``OBS3_FIELDS``)."""
    obs, prev_obs = np.asarray(obs), np.asarray(prev_obs)
    if obs.shape[-1] == len(OBS_FIELDS):
        return -np.abs(obs[..., _F] - obs[..., _FR]) - effort_weight_per_mm * np.abs(
            obs[..., _XC] - prev_obs[..., _XC]
        )
    return -np.linalg.norm(obs[..., _F3] - obs[..., _FR3], axis=-1) - effort_weight_per_mm * (
        np.linalg.norm(obs[..., _XC3] - prev_obs[..., _XC3], axis=-1)
    )


def _reward_1dof(obs, prev_obs, effort_weight_per_mm):
    """``default_reward`` of one 1-DOF observation on Python floats: the same operations in
    the same order, so the same bits, at a fifth of the cost of the array form (a step's
    hot path)."""
    return -abs(obs.item(_F) - obs.item(_FR)) - effort_weight_per_mm * abs(
        obs.item(_XC) - prev_obs.item(_XC)
    )


def _as_action(action):
    """The action as a flat float64 array (a flat float64 array as it is: not copied)."""
    if type(action) is np.ndarray and action.dtype == np.float64 and action.ndim == 1:
        return action
    return np.asarray(action, dtype=np.float64).reshape(-1)


def _fault(f):
    return None if f is None else (f[0], f[1])


class ContactEnv(gymnasium.Env):
    """A contact task as a Gymnasium environment (module docs for the action spaces, the
    observation, the reward, termination and seeding).

    ``ContactEnv(scenario, action="correction_mm", *, variant=0, max_step_mm=0.5,
    reward_fn=None, effort_weight_per_mm=10.0)``; ``scenario`` a ``firmware_1dof`` (§5.1,
    one axis) or ``firmware_3axis`` (§5.2, three axes in the base frame) ``Scenario`` or its
    name (other kinds raise ``SimError``). ``axes`` is 1 or 3, ``obs_fields`` the order of
    the observation vector."""

    metadata = {"render_modes": []}

    def __init__(self, scenario, action="correction_mm", *, variant=0,
                 max_step_mm=0.5, reward_fn=None, effort_weight_per_mm=10.0):
        self.scenario = _scenario(scenario)
        self.action_kind = action
        _check_action(action)
        self._core = _ContactStepper(self.scenario, action, variant, max_step_mm)
        self.axes = self._core.axes
        self.obs_fields = tuple(self._core.fields)
        self.action_space, self.observation_space = _spaces(action, max_step_mm,
                                                          self.scenario.duration_s, self.axes)
        self.reward_fn = reward_fn
        self.effort_weight_per_mm = effort_weight_per_mm
        self._obs = None

    @property
    def episode_cycles(self):
        """Steps of an episode that runs to the scenario's duration."""
        return self._core.episode_cycles

    def reset(self, *, seed=None, options=None):
        """A new episode; ``seed`` seeds the noise (``None``: drawn from the env's generator).
        Returns ``(obs, info)``."""
        super().reset(seed=seed)
        noise = seed if seed is not None else int(self.np_random.integers(0, 2**63 - 1))
        self._obs = self._core.reset(int(noise))
        return self._obs.copy(), {"fault": None, "noise_seed": int(noise)}

    def step(self, action):
        """One controller cycle: ``(obs, reward, terminated, truncated, info)``."""
        a = _as_action(action)
        obs, terminated, truncated, fault, dac = self._core.step(a)
        info = {"fault": _fault(fault), "dac_v": np.asarray(dac)}
        prev, self._obs = self._obs, obs
        if self.reward_fn is None and self.axes == 1:
            reward = _reward_1dof(obs, prev, self.effort_weight_per_mm)
        elif self.reward_fn is None:
            reward = float(default_reward(obs, prev, self.effort_weight_per_mm))
        else:
            reward = float(self.reward_fn(obs, prev, a, info))
        return obs.copy(), reward, bool(terminated), bool(truncated), info


class ContactVectorEnv(VectorEnv):
    """``num_envs`` copies of ``ContactEnv`` (1-DOF or 3-axis) stepped in one Rust call with
    the GIL released, on the calling thread and persistent threads (one per core in all,
    started with the env; each owns a fixed slice of the environments, so results do not
    depend on the thread count; a failure
    in one environment is raised as ``SimError``) (``gymnasium.vector.VectorEnv`` API,
    autoreset mode ``NEXT_STEP``: the step after an episode ended resets that environment and
    returns its first observation, reward 0).

    ``reset(seed=s)`` seeds environment ``i`` with ``s + i`` (or ``seed`` a list of one seed
    per environment), so environment ``i`` equals ``ContactEnv(...).reset(seed=s + i)``.
    ``infos``: ``fault`` (an object array: ``None`` or ``(kind, value)``), ``dac_v``
    ``(N, 5)`` V. Observations ``(N, 8)`` (1-DOF) or ``(N, 20)`` (3-axis)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, scenario, num_envs, action="correction_mm", *, variant=0,
                 max_step_mm=0.5, reward_fn=None, effort_weight_per_mm=10.0):
        self.scenario = _scenario(scenario)
        self.num_envs = int(num_envs)
        _check_action(action)
        self._core = _ContactVectorStepper(self.scenario, self.num_envs, action, variant,
                                           max_step_mm)
        self.axes = self._core.axes
        self.single_action_space, self.single_observation_space = _spaces(
            action, max_step_mm, self.scenario.duration_s, self.axes)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.reward_fn = reward_fn
        self.effort_weight_per_mm = effort_weight_per_mm
        self._obs = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._np_random = None

    def reset(self, *, seed=None, options=None):
        """New episodes for every environment: ``(obs (N, obs_dim), infos)``."""
        if isinstance(seed, (list, tuple)):
            seeds = [int(s) for s in seed]
            self._np_random, _ = gymnasium.utils.seeding.np_random(seeds[0])
        else:
            self._np_random, _ = gymnasium.utils.seeding.np_random(seed)
            if seed is None:
                seeds = [int(self._np_random.integers(0, 2**63 - 1)) for _ in range(self.num_envs)]
            else:
                seeds = [int(seed) + i for i in range(self.num_envs)]
        self._obs = self._core.reset(seeds)
        self._autoreset[:] = False
        return self._obs.copy(), {"noise_seed": np.array(seeds, dtype=np.uint64)}

    def step(self, actions):
        """One controller cycle of every environment: ``(obs, rewards, terminated,
        truncated, infos)``."""
        a = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        reset_seeds = [
            int(self._np_random.integers(0, 2**63 - 1)) if r else None for r in self._autoreset
        ]
        obs, term, trunc, faults, dac = self._core.step(a, reset_seeds)
        term, trunc = np.array(term, dtype=bool), np.array(trunc, dtype=bool)
        fault = np.empty(self.num_envs, dtype=object)
        fault[:] = [_fault(f) for f in faults]
        infos = {"fault": fault, "dac_v": dac}
        if self.reward_fn is None:
            rewards = default_reward(obs, self._obs, self.effort_weight_per_mm)
        else:
            rewards = np.array([
                self.reward_fn(obs[i], self._obs[i], a[i], {"fault": fault[i], "dac_v": dac[i]})
                for i in range(self.num_envs)
            ], dtype=np.float64)
        rewards = np.where(self._autoreset, 0.0, rewards)
        self._obs = obs
        self._autoreset = term | trunc
        return obs.copy(), rewards, term, trunc, infos
