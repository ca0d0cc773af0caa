"""Reproduces the section 4 simulation of Kamnik (1995), Figs. 4.5 (upper diagram), 4.7 and
4.8, with the Rust adaptive impedance controller (``irb6.AxisController``).

The scenario of section 4.2: the tool approaches a surface at X_e = 30 mm with 20 mm/s, the
surface is a spring of K_e = 64 N/mm, reference force F_r = 10 N, impedance m = 1, b = 6.32,
k = 10, adaptive gains a1 = 0.11, a2 = 0.03, b1 = 3e-5, b2 = 5e-5, c1 = c2 = 1e-8, wp = 5,
wd = 2, reference model zeta = 1, omega = 20 (rad/s, see docs/errata/mrac.md).

PLANT MODEL (in this script, not the twin's simulator): an IDEAL JOINT -- the position loop is
perfect, X_m = X_c every sample -- and the spring contact (4.5) F = K_e (X_m - X_e) for
X_m > X_e. This is the upper diagram of Fig. 4.5 ("without the joint dynamics"); the lower one
needs the joint-3 model of Fig. 4.3, which lives in crates/sim. All control math runs in Rust.

    MPLBACKEND=Agg python3 examples/python/fig4_force_response.py --out fig4.png
"""

import argparse
import os

import numpy as np

import irb6

K_E_N_PER_MM = 64.0
X_E_MM = 30.0
X0_MM = 25.0
V_APPROACH_MM_S = 20.0


def simulate(config=None, dt_s=1e-3, t_end_s=20.0, k_e=K_E_N_PER_MM, x_e=X_E_MM):
    """Closed loop of the controller with the ideal joint and the spring surface.

    Returns a dict of (N,) arrays: ``t_s``, ``x_m_mm`` (robot = XC), ``x_desired_mm``, and
    every ``irb6.STATE_FIELDS`` trace of the controller.
    """
    cfg = config if config is not None else irb6.AxisConfig("sec4")
    ctrl = irb6.AxisController(cfg, X0_MM)
    n = int(round(t_end_s / dt_s))
    t = np.arange(n) * dt_s
    xd = X0_MM + V_APPROACH_MM_S * t
    rows = np.empty((n, len(irb6.STATE_FIELDS)))
    contact = np.zeros(n, dtype=bool)
    x = X0_MM
    for i in range(n):
        force = k_e * (x - x_e) if x > x_e else 0.0  # (4.5), ideal joint: X_m = X_c
        s = ctrl.step_tracking(force, xd[i], dt_s)
        x = s.xc_mm
        rows[i] = s.as_array()
        contact[i] = s.in_contact
    out = {name: rows[:, k] for k, name in enumerate(irb6.STATE_FIELDS)}
    out.update(t_s=t, x_m_mm=out["xc_mm"], in_contact=contact)
    return out


def plot(res, path):
    import matplotlib

    if not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res["t_s"]
    fig, ax = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    ax[0].plot(t, res["force_n"], label="contact force F")
    ax[0].axhline(10.0, ls="--", c="k", lw=0.8, label="F_r = 10 N")
    ax[0].set_ylabel("force [N]")
    ax[0].set_title("Fig. 4.5 (upper): impact, ideal joint (Rust controller)")
    ax[0].legend()
    ax[1].plot(t, res["f_mm"] - X_E_MM, label="f(t) - X_e [mm]")
    ax[1].plot(t, 1e3 * res["kp_mm_per_n"], label="Kp(t) [1e-3 mm/N]")
    ax[1].plot(t, 1e3 * res["kd_mm_s_per_n"], label="Kd(t) [1e-3 mm s/N]")
    ax[1].set_title("Fig. 4.7: adaptive parameters")
    ax[1].legend()
    ax[2].plot(t, res["x_ref_mm"], label="X_r (reference)")
    ax[2].plot(t, res["x_m_mm"], "--", label="X_m (robot)")
    ax[2].axhline(X_E_MM, c="k", lw=0.8, label="X_e (surface)")
    ax[2].set_ylim(24, 34)
    ax[2].set_ylabel("position [mm]")
    ax[2].set_xlabel("t [s]")
    ax[2].set_title("Fig. 4.8: reference and robot trajectory")
    ax[2].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="fig4_force_response.png", help="PNG path")
    ap.add_argument("--dt", type=float, default=1e-3, help="controller sample time [s]")
    ap.add_argument("--t-end", type=float, default=3.0, help="simulated time [s]")
    a = ap.parse_args(argv)
    res = simulate(dt_s=a.dt, t_end_s=a.t_end)
    f_final = res["force_n"][-1]
    f_adapt = res["f_mm"][-1]
    print(f"final force {f_final:.4f} N (F_r = 10 N)")
    print(f"f(t) -> {f_adapt:.4f} mm, (3.7) predicts X_e + F_r/K_e = {X_E_MM + 10.0 / K_E_N_PER_MM:.4f} mm")
    print(f"peak force {res['force_n'].max():.3f} N; figure: {plot(res, a.out)}")


if __name__ == "__main__":
    main()
