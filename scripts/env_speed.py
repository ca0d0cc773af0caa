#!/usr/bin/env python3
"""Speed of the Python Gymnasium environments of issue 18 (the Rust side's bench is
`cargo bench -p sim --bench stepping`).

    python3 scripts/env_speed.py [--steps 4000] [--scenario fig5_2]

Prints, for the §5.1 1-DOF scenario or, with `--scenario fig5_5`, a §5.2 three-axis one (one
step = one firmware cycle: 4.9 ms in §5.1, 8.3 ms in fig5_5; the action is a 0.02 mm correction
on every axis):
- the Rust stepper through the thin binding (`_ContactStepper.step`, no Gymnasium): steps/s;
- `irb6.sim.ContactEnv.step` (Gymnasium API, default reward): steps/s, the real-time ratio
  (steps/s x the cycle) and the Python overhead ratio `(t_env - t_core) / t_core`;
- `ContactVectorEnv` with 1 and 2 environments: environment-steps/s, the cost of one
  environment-step (us, wall clock / (N x steps)) and the scaling 2 vs 1 (the calling thread
  steps the first slice, a persistent thread per other core the rest: 2 vs 1 reaches 2x only
  if the second core is free).
Targets (issue 18): >= 20 000 steps/s, >= 100x real time, Python overhead <= 30 %.
Wall-clock figures on a shared machine: run it on a quiet one, several times.
"""

import argparse
import time

import numpy as np

from irb6 import sim
from irb6._irb6 import _ContactStepper


def timed(f, n):
    t0 = time.perf_counter()
    f(n)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--scenario", default="fig5_2")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args()
    sc = sim.Scenario.load(args.scenario)
    n = min(args.steps, round(sc.duration_s / sc.controller_dt_s) - 2)
    env = sim.ContactEnv(sc)
    # 0.02 mm on every axis of the scenario (one for §5.1, three for §5.2)
    a = np.full(env.action_space.shape, 0.02)

    core = _ContactStepper(sc, "correction_mm")

    def run_core(k):
        core.reset(7)
        for _ in range(k):
            core.step(a)

    def run_env(k):
        env.reset(seed=7)
        for _ in range(k):
            env.step(a)

    def vec(m):
        v = sim.ContactVectorEnv(sc, m)
        acts = np.full((m, *a.shape), 0.02)

        def run(k):
            v.reset(seed=7)
            for _ in range(k):
                v.step(acts)

        return run

    def best(f):
        return min(timed(f, n) - timed(f, 0) for _ in range(args.repeat))

    t_core, t_env = best(run_core), best(run_env)
    t_v1, t_v2 = best(vec(1)), best(vec(2))
    dt = sc.controller_dt_s
    print(f"scenario {sc.name}, {n} steps (one step = one {dt * 1e3:.1f} ms cycle), best of {args.repeat}")
    print(f"Rust stepper via binding: {n / t_core:10.0f} steps/s  ({n / t_core * dt:6.1f}x real time)")
    print(f"ContactEnv.step:          {n / t_env:10.0f} steps/s  ({n / t_env * dt:6.1f}x real time)")
    print(f"Python overhead:          {(t_env - t_core) / t_core * 100:10.1f} %  (env vs binding)")
    print(f"ContactVectorEnv, 1 env:  {n / t_v1:10.0f} env-steps/s  ({t_v1 / n * 1e6:6.1f} us per env-step)")
    print(f"ContactVectorEnv, 2 envs: {2 * n / t_v2:10.0f} env-steps/s  ({t_v2 / (2 * n) * 1e6:6.1f} us per env-step;"
          f" scaling 2 vs 1: {2 * n / t_v2 / (n / t_v1):.2f}x)")


if __name__ == "__main__":
    main()
