"""Gain sweep of the adaptive impedance controller on the section 4 impact (Kamnik 1995):
the f(t) integral gain ``a1`` x the reference-model frequency ``omega`` (cf. Fig. 4.9), with
the Rust controller, serially or on a Dask cluster.

Every run is the section 4 scenario (approach at 20 mm/s, spring surface K_e = 64 N/mm at
X_e = 30 mm, F_r = 10 N) with an IDEAL JOINT (X_m = X_c) and the spring contact (4.5) as the
plant, written in this script (the twin's full simulator is crates/sim). Metrics per run
(computed here from the traces): peak force, overshoot, 2 % settling time after contact,
final force error, integral of |F_r - F| after contact.

    python3 examples/python/gain_sweep.py                        # serial
    python3 examples/python/gain_sweep.py --dask-workers 2       # dask.distributed LocalCluster
    python3 examples/python/gain_sweep.py --scheduler tcp://HOST:8786   # an existing cluster

A real cluster: install the ``irb6`` wheel (and numpy, dask[distributed]) on every machine,
start ``dask scheduler`` on one host and ``dask worker tcp://HOST:8786`` on each worker, then
pass ``--scheduler tcp://HOST:8786``. The runs are plain picklable dicts in and out (this
module's functions are shipped to the workers by value, so the workers need only ``irb6``).
"""

import argparse
import itertools
import os
import sys

import numpy as np

import irb6

K_E_N_PER_MM, X_E_MM, X0_MM, V_MM_S, F_R_N = 64.0, 30.0, 25.0, 20.0, 10.0

A1_VALUES = (0.03, 0.11, 0.3)
OMEGA_RAD_S_VALUES = (5.0, 20.0, 100.0)


def grid(a1_values=A1_VALUES, omega_values=OMEGA_RAD_S_VALUES):
    """The sweep: a list of AxisConfig keyword dicts (section 4 preset + overrides)."""
    return [
        {"a1": a1, "omega_rad_s": w, "zeta": 1.5 if w != 20.0 else 1.0}
        for a1, w in itertools.product(a1_values, omega_values)
    ]


def run_one(params, dt_s=1e-3, t_end_s=3.0):
    """One closed-loop run (ideal joint + spring) -> metrics and a decimated force trace."""
    ctrl = irb6.AxisController(irb6.AxisConfig("sec4", **params), X0_MM)
    n = int(round(t_end_s / dt_s))
    force = np.empty(n)
    contact = np.zeros(n, dtype=bool)
    x = X0_MM
    for i in range(n):
        f = K_E_N_PER_MM * (x - X_E_MM) if x > X_E_MM else 0.0  # (4.5), X_m = X_c
        s = ctrl.step_tracking(f, X0_MM + V_MM_S * dt_s * i, dt_s)
        x = s.xc_mm
        force[i] = s.force_n
        contact[i] = s.in_contact
    i0 = int(np.argmax(contact)) if contact.any() else n
    err = np.abs(F_R_N - force[i0:])
    outside = np.nonzero(err > 0.02 * F_R_N)[0]
    if not outside.size:
        settle = 0.0
    elif outside[-1] == err.size - 1:
        settle = float("inf")  # still outside the 2 % band at the end
    else:
        settle = (outside[-1] + 1) * dt_s
    return {
        "params": dict(params),
        "peak_force_n": float(force.max()),
        "overshoot_pct": float(max(0.0, force.max() - F_R_N) / F_R_N * 100.0),
        "settling_time_s": float(settle),
        "final_error_n": float(F_R_N - force[-1]),
        "iae_n_s": float(err.sum() * dt_s),
        "force_n": force[::10].copy(),
        "dt_trace_s": 10 * dt_s,
    }


def sweep(params_list, client=None, **kw):
    """Runs every parameter set: serially, or as futures on a ``dask.distributed.Client``.
    The results are in the order of ``params_list`` either way."""
    if client is None:
        return [run_one(p, **kw) for p in params_list]
    import cloudpickle

    # ship this module's functions by value: workers need irb6, not this file
    cloudpickle.register_pickle_by_value(sys.modules[run_one.__module__])
    futures = client.map(run_one, params_list, **kw, pure=False)
    return client.gather(futures)


def plot(results, path):
    import matplotlib

    if not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, len(OMEGA_RAD_S_VALUES), figsize=(12, 4), sharey=True)
    for k, w in enumerate(OMEGA_RAD_S_VALUES):
        for r in results:
            if r["params"]["omega_rad_s"] != w:
                continue
            t = np.arange(len(r["force_n"])) * r["dt_trace_s"]
            ax[k].plot(t, r["force_n"], label=f"a1 = {r['params']['a1']}")
        ax[k].axhline(F_R_N, c="k", ls="--", lw=0.8)
        ax[k].set_title(f"omega = {w} rad/s, zeta = {1.5 if w != 20.0 else 1.0}")
        ax[k].set_xlabel("t [s]")
        ax[k].legend()
    ax[0].set_ylabel("contact force [N]")
    fig.suptitle("Gain sweep, section 4 impact, ideal joint (Rust controller)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="gain_sweep.png", help="PNG path")
    ap.add_argument("--dask-workers", type=int, default=0, help="LocalCluster workers (0: serial)")
    ap.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    a = ap.parse_args(argv)
    client = cluster = None
    if a.scheduler or a.dask_workers > 0:
        from dask.distributed import Client, LocalCluster

        if a.scheduler:
            client = Client(a.scheduler)
        else:
            cluster = LocalCluster(n_workers=a.dask_workers, threads_per_worker=1, processes=True)
            client = Client(cluster)
    try:
        results = sweep(grid(), client)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    print(f"{'a1':>6} {'omega':>6} {'peak N':>8} {'overshoot %':>11} {'settle s':>9} {'final err N':>11}")
    for r in results:
        p = r["params"]
        print(
            f"{p['a1']:6.3f} {p['omega_rad_s']:6.1f} {r['peak_force_n']:8.3f} "
            f"{r['overshoot_pct']:11.2f} {r['settling_time_s']:9.3f} {r['final_error_n']:11.2e}"
        )
    print("figure:", plot(results, a.out))


if __name__ == "__main__":
    main()
