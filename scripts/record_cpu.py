#!/usr/bin/env python3
"""CPU cost of recording `run.mcap` (issue 16, item 5): the CPU time (user + system, every
thread) of `sim run S --out A --quiet` over that of `sim run S --out B --quiet --no-record`
(the same binary and run, CSV, PNG and `metrics.json`, no recorder), alternating, each run
into a new folder.

    cargo build --release -p sim --bin sim
    python3 scripts/record_cpu.py fig4_5 [fig4_4 ...] [--runs 30] [--core 0] [--vs OTHER_SIM]

`--vs` (repeatable) adds a command: another `sim` binary (e.g. the previous version's)
recording the same scenario, so several recorders are compared in the same runs. (Before
`--no-record` existed the comparison run was a separate, smaller example binary, whose faster
start-up counted as recording cost: ≈ 2 % on `fig4_4`.) `--core` pins every run to the given
CPUs (`taskset -c`: `0` puts the recorder's `mcap-io` thread on the loop's core, `0,1` gives
it the other one). The CPU time is `perf stat`'s task-clock when `perf` is there (exact), else the
process's rusage (the kernel's tick accounting: coarser).

The binaries are those of `$CARGO_TARGET_DIR/release` (else `target/release`), named at the
start with their build times: a stale build is measured as readily as a new one.

Prints each run, then per command the median ratio to the `--no-record` run and the mean of
the lowest quarter (the steadier figure on a shared machine, whose speed swings within
seconds: a 2 % difference needs about 100 runs), and the median share of the recorder's second
thread's own CPU time (from the run's summary line: `I/O thread CPU … ms`, the `mcap-io`
thread that writes the file; in a binary before it, `writer thread CPU … ms`, the thread that
encoded and wrote) in the `--no-record` run's CPU time, and the rest of the recorded run's
(the loop thread's, which now encodes every message) over it.
"""

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RELEASE = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target") / "release"
# the recorder's second thread: `mcap-io` (it writes the file; the encoding runs on the loop's
# thread), or, in a `--vs` binary older than that, the writer thread (encoding and writing)
SECOND_CPU = re.compile(r"(?:I/O|writer) thread CPU ([0-9.]+) ms")


def cpu_ms(cmd, core):
    """CPU time of `cmd` in ms (task-clock, or rusage), its context switches (or None) and
    the writer thread's CPU ms its output names (or None)."""
    pinned = ["taskset", "-c", core, *cmd] if core else cmd
    if shutil.which("perf"):
        ev = "task-clock,context-switches"
        out = subprocess.run(["perf", "stat", "-x", ",", "-e", ev, *pinned],
                             capture_output=True, text=True, cwd=ROOT, check=False)
        if out.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed:\n{out.stderr}")
        v = {p[2]: float(p[0]) for p in (line.split(",") for line in out.stderr.splitlines())
             if len(p) > 3 and p[0].replace(".", "", 1).isdigit()}
        return v["task-clock"], v.get("context-switches"), second_ms(out.stdout)
    p = subprocess.Popen(pinned, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT,
                         text=True)
    stdout, stderr = p.communicate()
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {stderr}")
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = 1e3 * (ru.ru_utime + ru.ru_stime)
    ms, cpu_ms.children = total - cpu_ms.children, total
    return ms, None, second_ms(stdout)


cpu_ms.children = 0.0


def second_ms(stdout):
    """The recorder's second thread's CPU ms from a recorded run's summary line (None if not
    named)."""
    m = SECOND_CPU.search(stdout)
    return float(m.group(1)) if m else None


def one_round(scenario, cmds, core):
    """CPU ms of each command of `cmds` (the `--no-record` run first), each into a new
    folder."""
    d = Path(tempfile.mkdtemp(prefix="record-cpu-"))
    try:
        return [cpu_ms(c(scenario, d / f"o{k}"), core) for k, c in enumerate(cmds)]
    finally:
        shutil.rmtree(d, ignore_errors=True)


def commands(sim, vs):
    """The commands (scenario, folder -> argv) and their names: the `--no-record` run, the
    recorded run, then each `--vs` binary recording."""
    def run(binary, *more):
        return lambda s, d: [binary, "run", s, "--out", str(d), "--quiet", *more]
    cmds = [("no-record", run(sim, "--no-record")), ("recorded", run(sim))]
    for k, other in enumerate(vs):
        cmds.append((f"recorded (--vs {k + 1})", run(other)))
    return cmds


def report(scenario, rows, names):
    """The median and lowest-quarter ratios of each command to the `--no-record` run, and
    the median share of the recorder's second thread and of the rest (the loop's)."""
    base = [r[0][0] for r in rows]
    q = max(1, len(rows) // 4)
    for k, name in enumerate(names[1:], start=1):
        t = [r[k][0] for r in rows]
        ratios = [a / b for a, b in zip(t, base)]
        low = sum(sorted(t)[:q]) / sum(sorted(base)[:q])
        shares = [r[k][2] / r[0][0] for r in rows if r[k][2] is not None]
        loop = [(r[k][0] - r[k][2]) / r[0][0] for r in rows if r[k][2] is not None]
        writer = (f", second thread {statistics.median(shares):.4f} of the no-record CPU, "
                  f"the loop's {statistics.median(loop):.3f} of it" if shares else "")
        print(f"{scenario} {name}: median {statistics.median(ratios):.3f} "
              f"(min {min(ratios):.3f}, max {max(ratios):.3f}), lowest quarter {low:.3f}, "
              f"median CPU {statistics.median(t):.1f} ms against {statistics.median(base):.1f} ms"
              f"{writer}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--core", default="0", help="taskset CPU list ('' = not pinned)")
    ap.add_argument("--vs", action="append", default=[],
                    help="another sim binary, recording, as one more command (repeatable)")
    a = ap.parse_args()
    sim = str(RELEASE / "sim")
    needed = [sim, *a.vs]
    for s in needed:
        if not Path(s).is_file():
            raise SystemExit(f"{s}: not built (cargo build --release -p sim --bin sim)")
        built = time.strftime("%Y-%m-%d %H:%M", time.localtime(Path(s).stat().st_mtime))
        print(f"binary {s} (built {built})")
    names, cmds = zip(*commands(sim, a.vs))
    for scenario in a.scenarios:
        rows = []
        for i in range(a.runs):
            rows.append(one_round(scenario, cmds, a.core))
            cells = " | ".join(f"{ms:.1f} ms" + (f" cs {cs:.0f}" if cs is not None else "")
                               + (f" second {w:.1f} ms" if w is not None else "")
                               for ms, cs, w in rows[-1])
            print(f"{scenario} {i}: {' | '.join(names)}: {cells}", flush=True)
        report(scenario, rows, names)


if __name__ == "__main__":
    main()
