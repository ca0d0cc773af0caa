#!/usr/bin/env python3
"""Generate tests/data/arx_lstsq_reference.txt: numpy.linalg.lstsq ARX reference.

Independent reference for `sim::identify::estimate` (tests/identify.rs). Run from the crate
folder:  python3 tools/arx_lstsq_reference.py > tests/data/arx_lstsq_reference.txt

Format (whitespace separated):
    line 1: na nb nk n
    line 2: theta (a1..a_na, b1..b_nb) from numpy.linalg.lstsq
    then n lines: u y
The data: a held random input through y[t] = 1.1 y[t-1] - 0.3 y[t-2] + 0.4 u[t-1] + 0.25 u[t-2]
+ 0.1 u[t-3] with output noise (0.05 rms), so the least-squares solution is not the true system
and both implementations must agree on the same biased estimate.
"""
import numpy as np

NA, NB, NK, N = 2, 3, 1, 400
rng = np.random.default_rng(8)
u = np.repeat(rng.uniform(-1.0, 1.0, N // 4), 4)
x = np.zeros(N)
for t in range(N):
    v = 0.0
    if t >= 1:
        v += 1.1 * x[t - 1] + 0.4 * u[t - 1]
    if t >= 2:
        v += -0.3 * x[t - 2] + 0.25 * u[t - 2]
    if t >= 3:
        v += 0.1 * u[t - 3]
    x[t] = v
y = x + 0.05 * rng.standard_normal(N)

t0 = max(NA, NK + NB - 1)
rows = []
for t in range(t0, N):
    rows.append([-y[t - 1 - i] for i in range(NA)] + [u[t - NK - j] for j in range(NB)])
phi = np.array(rows)
theta, *_ = np.linalg.lstsq(phi, y[t0:], rcond=None)

print(f"{NA} {NB} {NK} {N}")
print(" ".join(repr(float(v)) for v in theta))
for a, b in zip(u, y):
    print(f"{float(a)!r} {float(b)!r}")
