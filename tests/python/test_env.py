"""irb6.sim.ContactEnv / ContactVectorEnv: Gymnasium's env checker passes for every action
space; the same seed gives the same episode bit for bit and another seed other noise; NaN,
a step above the limit, a setpoint out of joint 3's range and an invalid impedance terminate
with the firmware's fault and finite DACs; truncation at the duration; the reward is
replaceable; N vector environments equal N single ones with the same seeds, autoreset
included."""

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from irb6 import sim  # noqa: E402
from irb6.env import OBS_FIELDS, _reward_1dof, default_reward  # noqa: E402

ACTIONS = ["correction_mm", "force_reference_n", "impedance"]
I = {n: i for i, n in enumerate(OBS_FIELDS)}


def near_table(duration_s=2.0):
    """fig5_2 with the table at 30 mm: contact after about 1.5 s."""
    sc = sim.Scenario.load("fig5_2")
    sc.set("surface.position_mm", 30.0)
    sc.set("duration_s", duration_s)
    return sc


def approach(o, speed_mm_s=20.0, dt_s=0.0049):
    return np.array([speed_mm_s * dt_s])


def episode(env, seed, policy, n=None):
    obs, info = env.reset(seed=seed)
    out = [obs]
    rewards, ended = [], None
    for _ in range(n or 10**9):
        obs, r, term, trunc, info = env.step(policy(obs))
        assert env.observation_space.contains(obs), obs
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            ended = (term, trunc, info)
            break
    return np.array(out), np.array(rewards), ended


def test_the_re_export_and_the_observation_order():
    assert sim.ContactEnv is __import__("irb6.env", fromlist=["x"]).ContactEnv
    assert OBS_FIELDS == ("force_filtered_n", "force_raw_n", "reference_force_n", "xc_mm",
                          "tool_mm", "tool_velocity_mm_s", "in_contact", "t_s")


@pytest.mark.parametrize("action", ACTIONS)
def test_the_gymnasium_env_checker_passes(action):
    env = sim.ContactEnv(near_table(0.5), action=action)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    # the checker's only remark: its advice to normalise the action box (the units are kept)
    other = [str(x.message) for x in w if "symmetric and normalized" not in str(x.message)]
    assert other == []
    assert env.action_space.shape == ((3,) if action == "impedance" else (1,))
    assert env.observation_space.shape == (8,)


@pytest.mark.parametrize("action", ACTIONS)
def test_every_action_space_reaches_the_table_and_presses(action):
    env = sim.ContactEnv(near_table(2.5), action=action)
    policy = {
        "correction_mm": lambda o: (approach(o) if not o[I["in_contact"]]
                                    else np.clip([0.002 * (10.0 - o[I["force_filtered_n"]])], -0.1, 0.1)),
        "force_reference_n": lambda o: np.array([10.0]),
        "impedance": lambda o: np.array([1.0, 6.32, 10.0]),
    }[action]
    obs, _, (term, trunc, info) = episode(env, 3, policy)
    assert not term and trunc, info
    assert obs[:, I["in_contact"]].max() == 1.0
    assert obs[-1, I["force_filtered_n"]] > 2.0
    assert len(obs) == env.episode_cycles  # reset's observation + one per step


def test_the_same_seed_gives_the_same_episode_and_another_seed_other_noise():
    env = sim.ContactEnv(near_table(1.0))
    a, ra, _ = episode(env, 11, approach)
    b, rb, _ = episode(env, 11, approach)
    c, _, _ = episode(env, 12, approach)
    assert np.array_equal(a, b) and np.array_equal(ra, rb)
    assert a.shape == c.shape
    # the noise is the JR3's: the raw force differs, the commanded motion does not
    assert not np.array_equal(a[:, I["force_raw_n"]], c[:, I["force_raw_n"]])
    assert np.array_equal(a[:, I["xc_mm"]], c[:, I["xc_mm"]])
    assert np.max(np.abs(a[:, I["tool_mm"]] - c[:, I["tool_mm"]])) < 0.05


def test_reset_without_a_seed_draws_one_from_the_seeded_generator():
    env = sim.ContactEnv(near_table(0.3))
    env.reset(seed=5)
    _, i1 = env.reset()
    env.reset(seed=5)
    _, i2 = env.reset()
    assert i1["noise_seed"] == i2["noise_seed"] != 5


@pytest.mark.parametrize(
    "action,bad,max_step_mm,kind",
    [
        ("correction_mm", [math.nan], 0.5, "Controller"),
        ("correction_mm", [0.6], 0.5, "SpeedLimit"),
        ("correction_mm", "up", 0.5, "JointLimit"),  # 0.45 mm up per cycle until out of range
        ("force_reference_n", [math.nan], 0.5, "Controller"),
        ("impedance", [0.0, 6.32, 10.0], 0.5, "Controller"),  # the law refuses M = 0
        ("impedance", [1.0, math.inf, 10.0], 0.5, "Controller"),
    ],
)
def test_a_bad_action_terminates_with_the_fault_and_finite_dacs(action, bad, max_step_mm, kind):
    env = sim.ContactEnv(near_table(1.0 if bad != "up" else 14.0), action=action,
                         max_step_mm=max_step_mm)
    good = {"correction_mm": [0.05], "force_reference_n": [10.0],
            "impedance": [1.0, 6.32, 10.0]}[action]
    env.reset(seed=1)
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.array(good))
        assert not term and info["fault"] is None
    if bad == "up":
        for _ in range(env.episode_cycles):
            obs, r, term, trunc, info = env.step(np.array([-0.45]))
            assert np.all(np.isfinite(info["dac_v"]))
            if term or trunc:
                break
    else:
        obs, r, term, trunc, info = env.step(np.array(bad))
    assert term and not trunc
    assert info["fault"][0] == kind, info["fault"]
    assert np.all(np.isfinite(info["dac_v"])) and np.all(np.isfinite(obs))
    if kind == "SpeedLimit":
        assert info["fault"][1] == pytest.approx(0.6 / 0.0049, rel=1e-6)
    with pytest.raises(sim.SimError, match="reset first"):
        env.step(np.array(good))
    env.reset(seed=1)  # a new episode after the fault
    assert not env.step(np.array(good))[2]


def test_the_scalar_reward_is_default_reward_bit_for_bit():
    rng = np.random.default_rng(5)
    for _ in range(2000):
        obs, prev = (rng.standard_normal(len(OBS_FIELDS)) * 10.0 ** rng.integers(-6, 6)
                     for _ in range(2))
        w = float(rng.choice([0.0, 1e-3, 10.0, 37.5]))
        fast = _reward_1dof(obs, prev, w)
        assert type(fast) is float and fast == float(default_reward(obs, prev, w))


def test_the_default_reward_and_a_replaced_one():
    env = sim.ContactEnv(near_table(0.5))
    obs0, _ = env.reset(seed=2)
    obs1, r, *_ = env.step(np.array([0.1]))
    f, fr = obs1[I["force_filtered_n"]], obs1[I["reference_force_n"]]
    dxc = obs1[I["xc_mm"]] - obs0[I["xc_mm"]]
    assert dxc == pytest.approx(0.1)
    assert r == pytest.approx(-abs(f - fr) - 10.0 * abs(dxc))
    # the step's scalar fast path gives default_reward's own bits
    assert r == float(default_reward(obs1, obs0))
    calls = []

    def mine(obs, prev, action, info):
        calls.append((obs.copy(), prev.copy(), action.copy(), info["fault"]))
        return 42.0

    env = sim.ContactEnv(near_table(0.5), reward_fn=mine)
    o0, _ = env.reset(seed=2)
    o1, r, *_ = env.step(np.array([0.1]))
    assert r == 42.0 and np.array_equal(calls[0][1], o0) and np.array_equal(calls[0][0], o1)
    assert calls[0][2].tolist() == [0.1] and calls[0][3] is None


def test_bad_arguments_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="action = 'torque'"):
        sim.ContactEnv("fig5_2", action="torque")
    with pytest.raises(sim.SimError, match="firmware_1dof"):
        sim.ContactEnv("fig4_5")
    with pytest.raises(sim.SimError, match="variant 4 does not exist"):
        sim.ContactEnv("fig5_2", variant=4)
    env = sim.ContactEnv(near_table(0.5), action="impedance")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action has 1 values; this action space takes 3"):
        env.step(np.array([1.0]))


@pytest.mark.parametrize("action", ["correction_mm", "impedance"])
def test_the_vector_env_equals_single_envs_with_the_same_seeds(action):
    sc = near_table(0.4)  # 82 cycles: the run crosses an autoreset
    n = 3
    venv = sim.ContactVectorEnv(sc, n, action=action)
    singles = [sim.ContactEnv(sc, action=action) for _ in range(n)]
    rng = np.random.default_rng(0)
    vobs, _ = venv.reset(seed=100)
    sobs = np.array([e.reset(seed=100 + i)[0] for i, e in enumerate(singles)])
    assert np.array_equal(vobs, sobs)
    for _ in range(singles[0].episode_cycles - 1):
        if action == "correction_mm":
            a = rng.uniform(-0.1, 0.3, size=(n, 1))
        else:  # around the thesis's impedance: no fault, so no single env needs a reset
            a = np.array([1.0, 6.32, 10.0]) * rng.uniform(0.8, 1.2, size=(n, 3))
        vobs, vr, vterm, vtrunc, vinfo = venv.step(a)
        for i, e in enumerate(singles):
            o, r, term, trunc, info = e.step(a[i])
            assert np.array_equal(vobs[i], o)
            assert vr[i] == pytest.approx(r, abs=0.0)
            assert (vterm[i], vtrunc[i]) == (term, trunc)
            assert vinfo["fault"][i] == info["fault"]
    assert vtrunc.all()  # the last step truncates every environment
    # NEXT_STEP autoreset: the step after the end starts new episodes (reward 0)
    vobs, vr, vterm, vtrunc, _ = venv.step(np.zeros((n, venv.single_action_space.shape[0])) + 1.0)
    assert np.all(vobs[:, I["t_s"]] == 0.0) and np.all(vr == 0.0) and not vtrunc.any()


def test_the_vector_env_passes_gymnasiums_vector_checks():
    venv = sim.ContactVectorEnv(near_table(0.3), 2)
    obs, _ = venv.reset(seed=0)
    assert venv.observation_space.contains(obs)
    a = venv.action_space.sample()
    obs, r, term, trunc, info = venv.step(a)
    assert obs.shape == (2, 8) and r.shape == (2,) and term.dtype == bool
    assert venv.action_space.shape == (2, 1)
    with pytest.raises(ValueError, match=r"expected \(2, 1\)"):
        venv._core.step(np.zeros((3, 1)), [None, None, None])
    bad = np.array([[math.nan], [0.01]])
    obs, r, term, trunc, info = venv.step(bad)
    assert term.tolist() == [True, False] and info["fault"][0][0] == "Controller"
    assert info["fault"][1] is None and np.all(np.isfinite(info["dac_v"]))


def test_more_vector_envs_than_cores_equal_single_envs():
    """The persistent pool: more environments than cores (several per thread), the same
    results as single environments, and a second vector env's threads start and stop too."""
    import os

    sc = near_table(0.2)
    n = (os.cpu_count() or 1) + 3
    venv = sim.ContactVectorEnv(sc, n)
    assert 1 <= venv._core.threads <= min(n, os.cpu_count() or 1)
    singles = [sim.ContactEnv(sc) for _ in range(n)]
    vobs, _ = venv.reset(seed=5)
    sobs = np.array([e.reset(seed=5 + i)[0] for i, e in enumerate(singles)])
    assert np.array_equal(vobs, sobs)
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.uniform(-0.1, 0.3, size=(n, 1))
        vobs, *_ = venv.step(a)
        for i, e in enumerate(singles):
            assert np.array_equal(vobs[i], e.step(a[i])[0]), f"env {i}"
    del venv  # drops the pool: its threads are joined
    again = sim.ContactVectorEnv(sc, n)
    assert np.array_equal(again.reset(seed=5)[0], sobs)
