"""The examples in examples/python run headless (matplotlib Agg) and reproduce what they claim;
the Dask sweep on a 2-worker LocalCluster equals the serial sweep."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "python"
sys.path.insert(0, str(EXAMPLES))

import fig4_force_response  # noqa: E402
import gain_sweep  # noqa: E402


def run_script(name, *args):
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_fig4_script_runs_headless_and_writes_the_figure(tmp_path):
    png = tmp_path / "fig4.png"
    out = run_script("fig4_force_response.py", "--out", str(png), "--t-end", "2.0")
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert "final force" in out and "(3.7) predicts" in out


def test_fig4_simulation_reaches_fr_and_the_3_7_steady_state():
    res = fig4_force_response.simulate(t_end_s=6.0)
    n = len(res["t_s"])
    assert all(res[k].shape == (n,) for k in ("force_n", "f_mm", "kp_mm_per_n", "x_ref_mm"))
    assert abs(res["force_n"][-1] - 10.0) < 0.01
    assert abs(res["f_mm"][-1] - (30.0 + 10.0 / 64.0)) < 0.005
    # free motion: the robot follows the approach trajectory until the 1 N contact threshold
    i0 = int(np.argmax(res["in_contact"]))
    assert 0.24 < res["t_s"][i0] < 0.27  # 5 mm at 20 mm/s, plus 1/64 mm of penetration
    assert np.allclose(res["x_m_mm"][:i0], 25.0 + 20.0 * res["t_s"][:i0])


def test_gain_sweep_script_runs_headless(tmp_path):
    png = tmp_path / "sweep.png"
    out = run_script("gain_sweep.py", "--out", str(png))
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert out.count("\n") >= len(gain_sweep.grid()) + 2


def test_gain_sweep_fast_reference_model_reaches_the_force_sooner():
    # Fig. 4.9: the shape of the force course follows the reference model; a fast model
    # (omega = 100) reaches 9 N far sooner than a slow one (omega = 5).
    res = gain_sweep.sweep([{"omega_rad_s": 5.0, "zeta": 1.5}, {"omega_rad_s": 100.0, "zeta": 1.5}])
    t9 = [np.argmax(r["force_n"] > 9.0) * r["dt_trace_s"] for r in res]
    assert t9[1] < 0.5 < t9[0]
    assert res[1]["overshoot_pct"] > res[0]["overshoot_pct"]


def test_dask_sweep_on_a_two_worker_local_cluster_equals_the_serial_sweep():
    from dask import distributed  # requirements-dev: dask[distributed]
    params = gain_sweep.grid(a1_values=(0.05, 0.2), omega_values=(20.0, 100.0))
    serial = gain_sweep.sweep(params, t_end_s=1.5)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            parallel = gain_sweep.sweep(params, client, t_end_s=1.5)
    assert len(parallel) == len(serial)
    for s, p in zip(serial, parallel):
        assert s["params"] == p["params"]
        for k in ("peak_force_n", "overshoot_pct", "settling_time_s", "final_error_n", "iae_n_s"):
            assert s[k] == p[k]
        assert np.array_equal(s["force_n"], p["force_n"])
