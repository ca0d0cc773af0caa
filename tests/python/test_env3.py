"""irb6.sim.ContactEnv / ContactVectorEnv on the §5.2 3-axis scenarios (``firmware_3axis``):
``Box(3)`` correction and force-reference actions and a ``Box(9)`` per-axis impedance, the
20-value base-frame observation; Gymnasium's env checker passes for every action space; the
same seed gives the same episode and another seed other noise; the built-in law with the
scenario's reference holds 40 N on fig5_5's table; NaN, a step above the limit and a setpoint
out of the workspace terminate with the firmware's fault and finite DACs; a wrong action
shape is a ValueError naming the shape; the default reward is the per-axis norm; N vector
environments equal N single ones."""

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from irb6 import sim  # noqa: E402
from irb6.env import OBS3_FIELDS, default_reward  # noqa: E402
from test_env import episode  # noqa: E402  (the 1-DOF tests' episode runner)

ACTIONS = ["correction_mm", "force_reference_n", "impedance"]
I = {n: i for i, n in enumerate(OBS3_FIELDS)}
F = slice(I["force_filtered_x_n"], I["force_filtered_x_n"] + 3)
XC = slice(I["xc_x_mm"], I["xc_x_mm"] + 3)
THESIS_IMPEDANCE = [1.0, 6.32, 10.0] * 3


def fig5_5(duration_s=None):
    """fig5_5: the table 5 mm below the start point, fR = (0, 0, -40) N, 120 Hz."""
    sc = sim.Scenario.load("fig5_5")
    if duration_s is not None:
        sc.set("duration_s", duration_s)
    return sc


def down(o):
    return np.array([0.0, 0.0, -0.1])


def test_the_observation_order_and_the_spaces():
    assert OBS3_FIELDS == (
        "force_filtered_x_n", "force_filtered_y_n", "force_filtered_z_n",
        "force_raw_x_n", "force_raw_y_n", "force_raw_z_n",
        "reference_force_x_n", "reference_force_y_n", "reference_force_z_n",
        "xc_x_mm", "xc_y_mm", "xc_z_mm",
        "tool_x_mm", "tool_y_mm", "tool_z_mm",
        "tool_velocity_x_mm_s", "tool_velocity_y_mm_s", "tool_velocity_z_mm_s",
        "in_contact", "t_s",
    )
    env = sim.ContactEnv("fig5_5", action="correction_mm", max_step_mm=0.3)
    assert env.axes == 3 and env.obs_fields == OBS3_FIELDS
    assert env.action_space.shape == (3,)
    assert np.all(env.action_space.high == 0.3) and np.all(env.action_space.low == -0.3)
    assert env.observation_space.shape == (20,)
    assert env.episode_cycles == 540  # 4.5 s at 120 Hz
    obs, _ = env.reset(seed=1)
    # the start pose after the set-up move: XC at the tool point, the scenario's reference
    assert np.max(np.abs(obs[XC] - obs[I["tool_x_mm"]:I["tool_x_mm"] + 3])) < 0.5
    assert obs[I["reference_force_z_n"]] == -40.0 and obs[I["in_contact"]] == 0.0
    assert obs[I["t_s"]] == 0.0
    assert sim.ContactEnv("fig5_5", action="force_reference_n").action_space.shape == (3,)
    assert sim.ContactEnv("fig5_5", action="impedance").action_space.shape == (9,)


@pytest.mark.parametrize("action", ACTIONS)
def test_the_gymnasium_env_checker_passes(action):
    env = sim.ContactEnv(fig5_5(0.3), action=action)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    other = [str(x.message) for x in w if "symmetric and normalized" not in str(x.message)]
    assert other == []


def test_the_same_seed_gives_the_same_episode_and_another_seed_other_noise():
    env = sim.ContactEnv(fig5_5(0.6))
    a, ra, _ = episode(env, 11, down)
    b, rb, _ = episode(env, 11, down)
    c, _, _ = episode(env, 12, down)
    assert np.array_equal(a, b) and np.array_equal(ra, rb)
    assert a.shape == c.shape
    assert not np.array_equal(a[:, I["force_raw_z_n"]], c[:, I["force_raw_z_n"]])
    assert np.array_equal(a[:, XC], c[:, XC])  # open loop: the same commands
    assert np.max(np.abs(a[:, I["tool_z_mm"]] - c[:, I["tool_z_mm"]])) < 0.05


def test_the_built_in_law_holds_40_n_on_the_table():
    """force_reference_n: the variant's adaptive law on all three axes outside the firmware,
    one cycle late (the agent's view), with fig5_5's own reference: it finds the table, and
    its force oscillation (z coupled with the adaptive x axis through the frictional table)
    decays around 40 N."""
    env = sim.ContactEnv(fig5_5(), action="force_reference_n")
    obs, _, (term, trunc, info) = episode(env, 3, lambda o: np.array([0.0, 0.0, -40.0]))
    assert not term and trunc, info
    t = obs[:, I["t_s"]]
    t_contact = t[obs[:, I["in_contact"]] == 1.0][0]
    assert t_contact < 0.6
    fz = -obs[:, I["force_filtered_z_n"]]
    early = fz[(t >= t_contact + 0.5) & (t < t_contact + 1.5)]
    late = fz[t >= t[-1] - 1.0]
    assert len(late) > 100
    assert abs(late.mean() - 40.0) < 1.0, late.mean()
    assert np.max(np.abs(late - 40.0)) < 3.0, (late.min(), late.max())
    assert np.max(np.abs(late - 40.0)) < 0.5 * np.max(np.abs(early - 40.0))  # decaying
    # the lateral axes hold fR = 0 on the frictional table
    fxy = obs[t >= t[-1] - 1.0, I["force_filtered_x_n"]:I["force_filtered_y_n"] + 1]
    assert np.max(np.abs(fxy)) < 3.0


def test_the_impedance_action_presses_the_table():
    env = sim.ContactEnv(fig5_5(1.5), action="impedance")
    obs, _, (term, trunc, info) = episode(env, 3, lambda o: np.array(THESIS_IMPEDANCE))
    assert not term and trunc, info
    assert obs[:, I["in_contact"]].max() == 1.0
    assert -obs[-1, I["force_filtered_z_n"]] > 20.0


@pytest.mark.parametrize(
    "action,bad,max_step_mm,kind,value",
    [
        ("correction_mm", [0.0, math.nan, 0.0], 0.5, "Controller", 1.0),  # value: the axis y
        ("correction_mm", [0.0, 0.0, math.inf], 0.5, "Controller", 2.0),
        ("correction_mm", [0.6, 0.0, 0.0], 0.5, "SpeedLimit", 0.6 * 120.0),
        ("correction_mm", [0.0, 0.0, 2000.0], 1e6, "Workspace", None),
        ("force_reference_n", [0.0, 0.0, math.nan], 0.5, "Controller", None),
        ("impedance", [1.0, 6.32, 10.0, 0.0, 6.32, 10.0, 1.0, 6.32, 10.0], 0.5, "Controller",
         None),  # the law refuses M_y = 0
    ],
)
def test_a_bad_action_terminates_with_the_fault_and_finite_dacs(action, bad, max_step_mm, kind,
                                                                value):
    env = sim.ContactEnv(fig5_5(0.5), action=action, max_step_mm=max_step_mm)
    good = {"correction_mm": [0.0, 0.0, -0.05], "force_reference_n": [0.0, 0.0, -40.0],
            "impedance": THESIS_IMPEDANCE}[action]
    env.reset(seed=1)
    for _ in range(10):
        obs, r, term, trunc, info = env.step(np.array(good))
        assert not term and info["fault"] is None
    obs, r, term, trunc, info = env.step(np.array(bad))
    assert term and not trunc
    assert info["fault"][0] == kind, info["fault"]
    assert np.all(np.isfinite(info["dac_v"])) and np.all(np.isfinite(obs))
    if kind == "Workspace":
        assert info["fault"][1] > 1800.0  # the z setpoint, above the workspace box
    elif value is not None:
        assert info["fault"][1] == pytest.approx(value, rel=1e-6)
    with pytest.raises(sim.SimError, match="reset first"):
        env.step(np.array(good))
    env.reset(seed=1)  # a new episode after the fault
    assert not env.step(np.array(good))[2]


def test_a_wrong_action_shape_is_a_value_error_naming_the_shape():
    env = sim.ContactEnv(fig5_5(0.3))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action has 1 values; this action space takes 3 \(shape \(3,\)\)"):
        env.step(np.array([0.1]))
    env = sim.ContactEnv(fig5_5(0.3), action="impedance")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"takes 9 \(shape \(9,\)\)"):
        env.step(np.array([1.0, 6.32, 10.0]))
    venv = sim.ContactVectorEnv(fig5_5(0.3), 2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected \(2, 3\)"):
        venv._core.step(np.zeros((2, 1)), [None, None])
    with pytest.raises(sim.SimError, match="firmware_1dof.*firmware_3axis"):
        sim.ContactEnv("fig4_5")


def test_the_default_reward_is_the_per_axis_norm():
    env = sim.ContactEnv(fig5_5(0.3))
    obs0, _ = env.reset(seed=2)
    a = np.array([0.1, -0.2, 0.05])
    obs1, r, *_ = env.step(a)
    dxc = obs1[XC] - obs0[XC]
    assert dxc == pytest.approx(a)
    fr = obs1[I["reference_force_x_n"]:I["reference_force_z_n"] + 1]
    expected = -np.linalg.norm(obs1[F] - fr) - 10.0 * np.linalg.norm(dxc)
    assert r == pytest.approx(expected, rel=1e-12)
    assert r == pytest.approx(float(default_reward(obs1, obs0)))
    batch = default_reward(np.array([obs1, obs1]), np.array([obs0, obs1]))
    assert batch.shape == (2,) and batch[0] == pytest.approx(r)


@pytest.mark.parametrize("action", ["correction_mm", "force_reference_n"])
def test_the_vector_env_equals_single_envs_with_the_same_seeds(action):
    sc = fig5_5(0.25)  # 30 cycles: the run crosses an autoreset
    n = 3
    venv = sim.ContactVectorEnv(sc, n, action=action)
    assert venv.axes == 3 and venv.single_observation_space.shape == (20,)
    singles = [sim.ContactEnv(sc, action=action) for _ in range(n)]
    rng = np.random.default_rng(0)
    vobs, _ = venv.reset(seed=100)
    sobs = np.array([e.reset(seed=100 + i)[0] for i, e in enumerate(singles)])
    assert vobs.shape == (n, 20) and np.array_equal(vobs, sobs)
    for _ in range(singles[0].episode_cycles - 1):
        if action == "correction_mm":
            a = rng.uniform(-0.1, 0.1, size=(n, 3)) + [0.0, 0.0, -0.1]
        else:
            a = np.array([0.0, 0.0, -40.0]) + rng.uniform(-5.0, 5.0, size=(n, 3))
        vobs, vr, vterm, vtrunc, vinfo = venv.step(a)
        for i, e in enumerate(singles):
            o, r, term, trunc, info = e.step(a[i])
            assert np.array_equal(vobs[i], o)
            assert vr[i] == pytest.approx(r, abs=0.0)
            assert (vterm[i], vtrunc[i]) == (term, trunc)
            assert vinfo["fault"][i] == info["fault"]
    assert vtrunc.all()
    vobs, vr, vterm, vtrunc, _ = venv.step(np.zeros((n, 3)))
    assert np.all(vobs[:, I["t_s"]] == 0.0) and np.all(vr == 0.0) and not vtrunc.any()
