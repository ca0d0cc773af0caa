"""irb6.sim.replay: the bus replay of a recording made with record_bus=True (as `sim replay`):
identical with the digests of the run, the first divergence (variant, cycle, time, port,
expected, actual, fields) when the firmware differs, the open-loop what-if as numpy arrays
(dict or "P=V" changes alike), and bad input as Python exceptions with the message."""

import numpy as np
import pytest

from irb6 import sim


def near_table():
    """fig5_2 with the table at 30 mm and 2.5 s: contact after about 1.5 s."""
    sc = sim.Scenario.load("fig5_2")
    sc.set("surface.position_mm", 30.0)
    sc.set("duration_s", 2.5)
    return sc


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    d = tmp_path_factory.mktemp("replay")
    sc = near_table()
    res = sim.run(sc, out_dir=d, record_bus=True)
    return sc, res, d / "run.mcap"


def test_a_recording_replays_identically_to_the_runs_record_count(recorded):
    sc, res, mcap = recorded
    v = sim.replay(mcap, scenario=sc)
    assert v["identical"] is True and v["divergence"] is None
    assert len(v["digests"]) == 2
    for (hex_digest, n), var in zip(v["digests"], res["variants"]):
        assert len(hex_digest) == 16 and int(hex_digest, 16) >= 0
        assert n == len(var["traces"]["t_s"])
    assert v["records"] == sum(n for _, n in v["digests"])
    assert v["segments"] > v["records"] and v["accesses"] > 100 * v["records"]
    # deterministic: a second replay gives the same verdict
    assert sim.replay(str(mcap), scenario=sc) == v


def test_a_different_firmware_is_reported_at_its_first_divergence(recorded):
    sc, _, mcap = recorded
    other = sc.replace({"approach.speed_mm_s": 10.0})
    v = sim.replay(mcap, scenario=other)
    assert v["identical"] is False
    d = v["divergence"]
    assert d["variant"] == 0 and d["kind"] in ("startup", "setup", "cycle")
    assert d["time_s"] == pytest.approx(d["cycle"] * sc.controller_dt_s) or d["kind"] != "cycle"
    assert isinstance(d["port"], int) and d["expected"] != d["actual"]
    assert f"port {d['port']:#06x}" in d["message"]
    assert isinstance(d["fields"], list)


def test_what_if_gives_the_open_loop_comparison_as_arrays(recorded, tmp_path):
    sc, res, mcap = recorded
    w = sim.replay(mcap, changes={"controller.impedance": [1, 5, 3]}, scenario=sc, out_dir=tmp_path)
    assert w["open_loop"] is True and w["identical"] is False and w["misaligned"] == []
    n = len(w["t_s"])
    assert n == sum(len(v["traces"]["t_s"]) for v in res["variants"])
    assert w["xc_mm_recorded"].shape == (n, 3) and w["xc_mm_what_if"].shape == (n, 3)
    assert w["velocity_word_recorded"].shape == (n, 5)
    assert w["velocity_word_what_if"].dtype == np.uint32
    v0 = w["variant"] == 0
    # the recorded setpoints are the run's own
    np.testing.assert_array_equal(w["xc_mm_recorded"][v0][:, 2], res["variants"][0]["traces"]["xc_mm"])
    differs = (w["xc_mm_recorded"] != w["xc_mm_what_if"]).any(axis=1) | (
        w["velocity_word_recorded"] != w["velocity_word_what_if"]
    ).any(axis=1)
    np.testing.assert_array_equal(differs, w["differs"])
    # variant 1 sets its own impedance: unchanged; variant 0 first differs the cycle after
    # the one that detects contact (the first under force control)
    assert not w["differs"][~v0].any()
    contact = int(np.argmax(w["contact_z"][v0]))
    assert contact > 100
    assert w["first_differences"] == [(0, contact + 1, pytest.approx((contact + 1) * sc.controller_dt_s))]
    assert not w["differs"][v0][: contact + 1].any()
    assert sorted(p.rsplit("/", 1)[-1] for p in w["files"]) == ["what_if.csv", "what_if.md", "what_if.png"]
    # the same change as a "P=V" string (sim replay --set) gives the same comparison
    w2 = sim.replay(mcap, changes=["controller.impedance=[1.0, 5.0, 3.0]"], scenario=sc)
    for k in ("t_s", "xc_mm_what_if", "velocity_word_what_if", "differs"):
        np.testing.assert_array_equal(w[k], w2[k])


def test_bad_input_raises_with_the_message(recorded, tmp_path):
    sc, _, mcap = recorded
    with pytest.raises(sim.SimError, match="nope.mcap"):
        sim.replay(tmp_path / "nope.mcap")
    with pytest.raises(sim.ScenarioError, match="PATH=VALUE"):
        sim.replay(mcap, changes=["controller.impedance"], scenario=sc)
    with pytest.raises(sim.ScenarioError, match="not one string"):
        sim.replay(mcap, changes="controller.impedance=[1,5,3]", scenario=sc)
    with pytest.raises(sim.ScenarioError, match="no_such_field|unknown|not a field"):
        sim.replay(mcap, changes={"controller.no_such_field": 1.0}, scenario=sc)
    with pytest.raises(sim.SimError, match="chapter-4"):
        sim.replay(mcap, scenario="fig4_4")
    with pytest.raises(ValueError, match="out_dir"):
        sim.run(sc, record_bus=True)
    short = sc.replace({"duration_s": 0.1})
    sim.run(short, out_dir=tmp_path / "nobus")
    with pytest.raises(sim.SimError, match="--record-bus"):
        sim.replay(tmp_path / "nobus" / "run.mcap", scenario=short)
