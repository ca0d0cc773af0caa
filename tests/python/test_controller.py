"""irb6.sim.run(scenario, controller=callable): a Python law in the firmware's external mode.
The built-in adaptive law computed in Python through the mrac bindings reproduces `sim run
fig5_2`'s force trace to 1e-9 N (the loop is the same loop); the example's PI law holds 10 N
from 3 s after contact; a NaN, a step above the limit and a setpoint out of joint 3's range
each stop the variant with the matching firmware fault; an exception in the law aborts the
run chained to it; the report (metrics with the contact time, CSV, PNG, run.mcap) is written
as for a built-in run."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import irb6
from irb6 import sim

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "python"
sys.path.insert(0, str(EXAMPLES))

import python_pi_law  # noqa: E402


@pytest.fixture(scope="module")
def builtin():
    return sim.run("fig5_2")


@pytest.fixture(scope="module")
def pi_run():
    return sim.run("fig5_2", controller=python_pi_law.PILaw())


def near_table(duration_s=2.5):
    """fig5_2 with the table at 30 mm: contact after about 1.5 s."""
    sc = sim.Scenario.load("fig5_2")
    sc.set("surface.position_mm", 30.0)
    sc.set("duration_s", duration_s)
    return sc


class BuiltInLaw:
    """The firmware's own §5.1 law, computed in Python: `irb6.AxisController` with the
    variant's configuration (`sim.law_config`) on the mode's approach ramp."""

    def __init__(self, scenario):
        self.scenario, self.variant, self.ctrl = scenario, None, None

    def __call__(self, obs):
        if obs["variant"] != self.variant:
            self.variant = obs["variant"]
            cfg, self.speed = sim.law_config(self.scenario, self.variant)
            self.x0 = obs["xc_mm"]
            self.ctrl = irb6.AxisController(cfg, self.x0)
        x_desired = self.x0 + self.speed * (obs["t_s"] + obs["dt_s"])
        return self.ctrl.step_tracking(obs["force_filtered_n"], x_desired, obs["dt_s"]).xc_mm


def test_the_built_in_law_in_python_reproduces_sim_run_fig5_2(builtin):
    res = sim.run("fig5_2", controller=BuiltInLaw(sim.Scenario.load("fig5_2")))
    assert len(res["variants"]) == len(builtin["variants"]) == 2
    for a, b in zip(builtin["variants"], res["variants"]):
        assert b["fault"] is None
        fa, fb = a["traces"]["force_n"], b["traces"]["force_n"]
        assert fa.shape == fb.shape and fa[-1] > 8.0
        assert np.max(np.abs(fa - fb)) <= 1e-9, np.max(np.abs(fa - fb))
        assert np.array_equal(a["traces"]["xc_mm"], b["traces"]["xc_mm"])
        assert abs(a["metrics"]["peak_force_n"] - b["metrics"]["peak_force_n"]) <= 1e-9


def test_a_law_that_is_not_the_built_in_one_gives_another_trace(builtin):
    # the comparison above can fail: a law with another approach speed differs
    law = BuiltInLaw(sim.Scenario.load("fig5_2"))
    sc = sim.Scenario.load("fig5_2")
    sc.set("duration_s", 1.0)
    other = sim.run(sc, controller=lambda o: o["xc_mm"] + 30.0 * o["dt_s"])
    same = sim.run(sc, controller=law)
    n = len(other["variants"][0]["traces"]["xc_mm"])
    assert not np.array_equal(other["variants"][0]["traces"]["xc_mm"],
                              builtin["variants"][0]["traces"]["xc_mm"][:n])
    assert np.array_equal(same["variants"][0]["traces"]["xc_mm"],
                          builtin["variants"][0]["traces"]["xc_mm"][:n])


def test_the_python_pi_law_holds_10_n_from_3_s_after_contact(pi_run):
    for v in pi_run["variants"]:
        assert v["fault"] is None
        tr = v["traces"]
        # the contact flag is in the rows of a law run, so the contact metrics exist
        t_c = v["metrics"]["contact_time_s"]
        assert t_c is not None and 9.0 < t_c < 10.0, t_c
        assert tr["in_contact"][-1] and not tr["in_contact"][0]
        after = tr["t_s"] >= t_c + 3.0
        assert after.sum() > 100
        f = tr["force_n"][after]
        assert np.all(np.abs(f - 10.0) <= 0.5), (f.min(), f.max())


def test_the_observation_has_every_field_and_the_raw_force_is_noisier(pi_run):
    seen = []

    def law(o):
        seen.append(dict(o))
        return o["xc_mm"] + 20.0 * o["dt_s"]

    sim.run(near_table(2.0), controller=law)
    keys = {"variant", "t_s", "dt_s", "force_filtered_n", "force_raw_n", "reference_force_n",
            "xc_mm", "tool_mm", "tool_velocity_mm_s", "in_contact"}
    assert set(seen[0]) == keys
    v0 = [o for o in seen if o["variant"] == 0]
    assert v0[0]["t_s"] == 0.0 and v0[0]["reference_force_n"] == 10.0
    assert any(o["in_contact"] for o in v0) and not v0[0]["in_contact"]
    # free motion at 20 mm/s: the tool follows (velocity read back), the raw force is noise
    free = [o for o in v0 if 0.5 < o["t_s"] < 1.0]
    assert 15.0 < np.mean([o["tool_velocity_mm_s"] for o in free]) < 25.0
    raw = np.array([o["force_raw_n"] for o in free])
    filt = np.array([o["force_filtered_n"] for o in free])
    assert raw.std() > filt.std() > 0.0


@pytest.mark.parametrize(
    "name,law,max_step_mm,kind",
    [
        ("nan", lambda o: math.nan, 0.5, "Controller"),
        ("step", lambda o: o["xc_mm"] + (0.6 if o["t_s"] > 0.2 else 0.0), 0.5, "SpeedLimit"),
        # upwards at 0.45 mm per cycle (within the step limit) until joint 3 leaves its range
        ("range", lambda o: o["xc_mm"] - (0.45 if o["t_s"] > 0.2 else 0.0), 0.5, "JointLimit"),
    ],
)
def test_a_bad_setpoint_stops_the_variant_with_the_matching_fault(name, law, max_step_mm, kind):
    sc = near_table(1.0 if name != "range" else 14.0)
    res = sim.run(sc, controller=law, max_step_mm=max_step_mm)
    n_full = round(sc.duration_s / sc.controller_dt_s)
    for v in res["variants"]:
        f = v["fault"]
        assert f is not None and f["kind"] == kind, f
        assert "firmware fault: " + f["name"] in f["message"], f["message"]
        tr = v["traces"]
        assert len(tr["t_s"]) < n_full and tr["t_s"][-1] == pytest.approx(f["t_s"])
        for col in ("xc_mm", "force_n", "xm_mm"):
            assert np.all(np.isfinite(tr[col])), col
        if name != "nan":
            assert f["t_s"] > 0.2
    if kind == "SpeedLimit":
        assert res["variants"][0]["fault"]["value"] == pytest.approx(0.6 / sc.controller_dt_s, rel=1e-6)


def test_an_exception_in_the_law_aborts_the_run_chained():
    def law(o):
        if o["t_s"] > 0.1:
            raise ZeroDivisionError("my law broke")
        return o["xc_mm"]

    with pytest.raises(sim.SimError, match=r"controller raised in variant 0 at t = 0\.10") as e:
        sim.run(near_table(1.0), controller=law)
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    assert "my law broke" in str(e.value)

    with pytest.raises(sim.SimError) as e:
        sim.run(near_table(1.0), controller=lambda o: None)
    assert isinstance(e.value.__cause__, TypeError)
    assert "returned a NoneType" in str(e.value.__cause__)


def test_bad_arguments_are_refused_with_the_reason():
    with pytest.raises(TypeError, match="controller: expected a callable"):
        sim.run("fig5_2", controller=3.0)
    with pytest.raises(sim.SimError, match="firmware_1dof"):
        sim.run("fig4_5", controller=lambda o: 0.0)
    with pytest.raises(ValueError, match="record_bus"):
        sim.run("fig5_2", controller=lambda o: 0.0, record_bus=True, out_dir="/tmp/x")
    with pytest.raises(sim.SimError, match="variant 5 does not exist"):
        sim.law_config("fig5_2", 5)


def test_a_law_run_writes_the_report_of_a_built_in_run(tmp_path):
    res = sim.run(near_table(2.5), controller=python_pi_law.PILaw(), out_dir=tmp_path)
    names = {Path(p).name for p in res["files"]}
    assert {"metrics.json", "run.mcap"} <= names
    assert any(n.endswith(".csv") for n in names) and any(n.endswith(".png") for n in names)
    for p in res["files"]:
        assert Path(p).stat().st_size > 0
    assert res["metrics"]["variants"][0]["metrics"]["contact_time_s"] is not None


def test_the_example_plots_the_pi_law_against_the_adaptive_law(tmp_path):
    png = tmp_path / "pi.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(EXAMPLES / "python_pi_law.py"), "--out", str(png)],
                       env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000
    assert "holds" in p.stdout and "fault: None" in p.stdout
