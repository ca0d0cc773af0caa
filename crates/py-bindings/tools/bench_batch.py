"""Timing of the batched kinematics through Python (numpy in, numpy out), per configuration.

    python3 crates/py-bindings/tools/bench_batch.py [--n 1000000] [--repeat 5]

Prints the best-of-`repeat` wall time per configuration of
- ``Robot.fk_jacobian(q)``: FK (4x4) + geometric Jacobian (6x5) of N configurations
  (issue 10 target <= 150 ns per configuration);
- ``Robot.resolve_velocity(q, du)``: one full velocity step per configuration
  (target <= 300 ns);
and, for reference, ``fk`` (pose with RPY) and ``jacobian`` alone. The times include the
numpy conversion of the input; without ``out=`` they also include the allocation of the
result arrays (368 MB for 10^6 FK + J, dominated by first-touch page faults), with ``out=``
the results are written into preallocated arrays. The best of several runs is reported because the machine may
be shared.
"""

import argparse
import os
import time

import numpy as np

import irb6


def best(f, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    n = args.n
    rng = np.random.default_rng(0)
    lo = np.radians([-160, -30, -15, -80, -170])
    hi = np.radians([160, 35, 35, 80, 170])
    q = lo + (hi - lo) * rng.random((n, 5))
    du = np.array([10.0, -5.0, 20.0, 0.01, 0.02, -0.01])
    robot = irb6.Robot()
    print(f"N = {n}, cores = {os.cpu_count()}, best of {args.repeat}")
    t_out, j_out = np.empty((n, 4, 4)), np.empty((n, 6, 5))
    cases = {
        "fk_jacobian, out= (no allocation)": (lambda: robot.fk_jacobian(q, out=(t_out, j_out)), 150),
        "fk_jacobian (new result arrays)": (lambda: robot.fk_jacobian(q), 150),
        "resolve_velocity": (lambda: robot.resolve_velocity(q, du), 300),
        "fk (pose + RPY)": (lambda: robot.fk(q), None),
        "jacobian": (lambda: robot.jacobian(q), None),
    }
    for name, (f, target) in cases.items():
        f()  # warm-up
        ns = best(f, args.repeat) / n * 1e9
        tgt = f"   (target <= {target} ns)" if target else ""
        print(f"{name:32s} {ns:8.1f} ns per configuration{tgt}")


if __name__ == "__main__":
    main()
