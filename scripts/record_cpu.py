#!/usr/bin/env python3
"""CPU cost of recording `run.mcap` (issue 16, item 5): the CPU time (user + system, every
thread) of `sim run S --out A --quiet` over that of `examples/metrics_only S B` (the same run,
CSV, PNG and `metrics.json`, no recorder), alternating, each run into a new folder.

    cargo build --release -p sim --bin sim --example metrics_only
    python3 scripts/record_cpu.py fig4_5 [fig4_4 ...] [--runs 30] [--core 0] [--vs OTHER_SIM]

`--vs` adds a third command, another `sim` binary (e.g. the previous version's) recording
the same scenario, so two recorders are compared in the same runs. `--core` pins every run to
the given CPUs (`taskset -c`: `0` puts the writer thread on the loop's core, `0,1` gives it
the other one). The CPU time is `perf stat`'s task-clock when `perf` is there (exact), else
the process's rusage (the kernel's tick accounting: coarser).

Prints each run, then per command the median ratio to the metrics-only run and the mean of
the lowest quarter (the steadier figure on a shared machine, whose speed swings within
seconds: a 2 % difference needs about 100 runs).
"""

import argparse
import os
import shutil
import statistics
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RELEASE = ROOT / "target" / "release"


def cpu_ms(cmd, core):
    """CPU time of `cmd` in ms (task-clock, or rusage), and its context switches (or None)."""
    pinned = ["taskset", "-c", core, *cmd] if core else cmd
    if shutil.which("perf"):
        ev = "task-clock,context-switches"
        out = subprocess.run(["perf", "stat", "-x", ",", "-e", ev, *pinned],
                             capture_output=True, text=True, cwd=ROOT, check=False)
        if out.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed:\n{out.stderr}")
        v = {p[2]: float(p[0]) for p in (line.split(",") for line in out.stderr.splitlines())
             if len(p) > 3 and p[0].replace(".", "", 1).isdigit()}
        return v["task-clock"], v.get("context-switches")
    p = subprocess.Popen(pinned, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    _, status, ru = os.wait4(p.pid, 0)
    if status != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {p.stderr.read().decode()}")
    return 1e3 * (ru.ru_utime + ru.ru_stime), None


def one_round(scenario, sims, core):
    """CPU ms of the metrics-only run, then of each recorder, each into a new folder."""
    d = Path(tempfile.mkdtemp(prefix="record-cpu-"))
    try:
        row = [cpu_ms([str(RELEASE / "examples" / "metrics_only"), scenario, str(d / "m")], core)]
        for k, s in enumerate(sims):
            row.append(cpu_ms([s, "run", scenario, "--out", str(d / f"r{k}"), "--quiet"], core))
        return row
    finally:
        shutil.rmtree(d, ignore_errors=True)


def report(scenario, rows, names):
    """The median and lowest-quarter ratios of each recorder to the metrics-only run."""
    base = [r[0][0] for r in rows]
    q = max(1, len(rows) // 4)
    for k, name in enumerate(names, start=1):
        t = [r[k][0] for r in rows]
        ratios = [a / b for a, b in zip(t, base)]
        low = sum(sorted(t)[:q]) / sum(sorted(base)[:q])
        print(f"{scenario} {name}: median {statistics.median(ratios):.3f} "
              f"(min {min(ratios):.3f}, max {max(ratios):.3f}), lowest quarter {low:.3f}, "
              f"median CPU {statistics.median(t):.1f} ms against {statistics.median(base):.1f} ms")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--core", default="0", help="taskset CPU list ('' = not pinned)")
    ap.add_argument("--vs", help="another sim binary, run as a third command")
    a = ap.parse_args()
    sims = [str(RELEASE / "sim")] + ([a.vs] if a.vs else [])
    names = ["recorded"] + (["recorded (--vs)"] if a.vs else [])
    for s in [*sims, str(RELEASE / "examples" / "metrics_only")]:
        if not Path(s).is_file():
            raise SystemExit(f"{s}: not built (cargo build --release -p sim --bin sim "
                             "--example metrics_only)")
    for scenario in a.scenarios:
        rows = []
        for i in range(a.runs):
            rows.append(one_round(scenario, sims, a.core))
            cells = " | ".join(f"{ms:.1f} ms" + (f" cs {cs:.0f}" if cs is not None else "")
                               for ms, cs in rows[-1])
            print(f"{scenario} {i}: metrics-only | {' | '.join(names)}: {cells}", flush=True)
        report(scenario, rows, names)


if __name__ == "__main__":
    main()
