#!/usr/bin/env python3
"""Reference numbers for crates/resolver tests, from the closed-loop transfer function (2.4):

    phi/theta = (1 + s t1) / (1 + s t1 + s^2/Ka + s^3 t2/Ka),  t1 = 1 ms, t2 = 90 us

Prints the -3 dB bandwidth, peaking and step overshoot for the datasheet Rev D gain
(K1 = 4.875, K2 = 614400) and the gain printed in the thesis (K1 = 364, K2 = 200000).
The values are copied into tests/linear.rs (BW_*_SCIPY_HZ) and docs/errata/resolver.md.
Run: python3 crates/resolver/tools/reference.py   (needs numpy, scipy)
"""
import numpy as np
from scipy import signal

T1, T2 = 1e-3, 90e-6
for name, k1, k2 in [("Rev D", 4.875, 614400.0), ("thesis printed", 364.0, 200000.0)]:
    ka = k1 * k2
    sys = signal.lti([ka * T1, ka], [T2, 1.0, ka * T1, ka])
    f = np.logspace(1, 5, 200001)
    _, h = signal.freqresp(sys, 2 * np.pi * f)
    mag = 20 * np.log10(np.abs(h))
    bw = f[np.argmax(mag < -3.0)]
    t = np.linspace(0, 0.02, 200001)
    _, y = signal.step(sys, T=t)
    print(f"{name}: Ka = {ka:.6g} 1/s^2, -3 dB at {bw:.1f} Hz, peaking {mag.max():.2f} dB, "
          f"overshoot {100 * (y.max() - 1):.1f} %")
    for fr in (10, 100, 500, 1000, 2000):
        _, hh = signal.freqresp(sys, [2 * np.pi * fr])
        print(f"   {fr:5d} Hz: {20*np.log10(abs(hh[0])):7.3f} dB {np.degrees(np.angle(hh[0])):8.2f} deg")

# Exact discretisation (first-order hold) of the small-signal loop for the unit test
# converter::tests::discretisation_matches_scipy_expm: augmented state [v, z, phi, u, r].
from scipy.linalg import expm
ka, dt = 4.875 * 614400.0, 50e-6
c = ka * (T1 - T2)
m = np.zeros((5, 5))
m[0, 2], m[0, 3] = -ka, ka
m[1, 1], m[1, 2], m[1, 3] = -1 / T2, -1 / T2, 1 / T2
m[2, 0], m[2, 1] = 1.0, c
m[3, 4] = 1.0
e = expm(m * dt)
np.set_printoptions(precision=17)
print("expm rows 0..3, dt = 50 us:")
for i in range(3):
    print("  [" + ", ".join(f"{x:.17e}" for x in e[i]) + "],")
