"""Your controller in the loop: a PI force law written in Python, run by the twin's firmware
(external-setpoint mode) on Fig. 5.2's table, plotted against the firmware's built-in §5.1
adaptive law.

    python examples/python/python_pi_law.py --out pi_vs_adaptive.png [--out-dir run_pi]

``irb6.sim.run(scenario, controller=law)`` calls ``law(obs)`` inside each 4.9 ms controller
cycle (after the firmware's sensing and Butterworth filter) and uses the returned float as the
cycle's ``XC`` on the thesis's axis ``X`` (mm, downwards). The firmware keeps the joint-3
output, the limits and the supervisor; the run lands in the same report format (traces,
metrics, with ``--out-dir`` the CSVs, PNG plots and ``run.mcap``) as ``sim run fig5_2``.
"""

import argparse

import numpy as np

from irb6 import sim


class PILaw:
    """``XC``: approach at ``speed_mm_s`` until contact, then ``XC0 + kp e + ki ∫e`` with the
    force error ``e = Fr - F`` (N) on the firmware's filtered force; one instance per run
    (it resets itself when the variant changes)."""

    def __init__(self, kp_mm_per_n=0.005, ki_mm_per_n_s=0.15, speed_mm_s=20.0):
        self.kp, self.ki, self.speed = kp_mm_per_n, ki_mm_per_n_s, speed_mm_s
        self.variant, self.base_mm, self.integral_mm = None, None, 0.0

    def __call__(self, obs):
        if obs["variant"] != self.variant:
            self.variant, self.base_mm, self.integral_mm = obs["variant"], None, 0.0
        if self.base_mm is None and not obs["in_contact"]:
            return obs["xc_mm"] + self.speed * obs["dt_s"]
        if self.base_mm is None:
            self.base_mm = obs["xc_mm"]
        e = obs["reference_force_n"] - obs["force_filtered_n"]
        self.integral_mm += self.ki * e * obs["dt_s"]
        return self.base_mm + self.kp * e + self.integral_mm


def compare(scenario="fig5_2", out_dir=None):
    """The PI law's run and the built-in adaptive law's run of ``scenario``."""
    pi = sim.run(scenario, controller=PILaw(), out_dir=out_dir)
    adaptive = sim.run(scenario)
    return pi, adaptive


def plot(pi, adaptive, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k, (ax, v) in enumerate(zip(axes, adaptive["variants"])):
        a, p = v["traces"], pi["variants"][k]["traces"]
        ax.plot(a["t_s"], a["force_n"], label="built-in adaptive law (firmware)")
        ax.plot(p["t_s"], p["force_n"], label="Python PI law (external mode)")
        ax.axhline(10.0, color="grey", lw=0.8, ls="--")
        ax.set_ylabel("contact force, N")
        ax.set_title(f"{adaptive['name']}: {v['label']}" if k == 0 else v["label"], fontsize=9)
        ax.legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("t, s")
    axes[-1].set_xlim(8.5, pi["variants"][0]["traces"]["t_s"][-1])
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="pi_vs_adaptive.png", help="the PNG to write")
    ap.add_argument("--out-dir", default=None, help="also write the PI run's report folder")
    args = ap.parse_args()
    pi, adaptive = compare(out_dir=args.out_dir)
    plot(pi, adaptive, args.out)
    for k, v in enumerate(pi["variants"]):
        tr = v["traces"]
        t_c = v["metrics"]["contact_time_s"]
        after = tr["t_s"] >= t_c + 3.0
        f = tr["force_n"][after]
        print(f"{v['label']}: contact at {t_c:.3f} s; from 3 s after contact the PI law holds "
              f"{f.min():.2f}..{f.max():.2f} N (adaptive: peak "
              f"{adaptive['variants'][k]['metrics']['peak_force_n']:.2f} N, PI: peak "
              f"{v['metrics']['peak_force_n']:.2f} N); fault: {v['fault']}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
