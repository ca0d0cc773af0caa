#!/usr/bin/env python3
"""Reference least-squares solution for tests/velocity.rs::
nalgebra_svd_misses_the_unweighted_least_squares_answer_numpy_agrees_with_lu.

The 6x5 matrix is the *unweighted* geometric Jacobian of the default IRb 6 at
q = [-2.2338652849461123, -0.30239150753648764, 0.06460756691535664, 0.25648959604039084, 0]
(rad), as printed by the crate; du = [0, 0, -57.120837128591795, 0, 0, 0] (mm/s, rad/s).
Run: python3 crates/kinematics/tools/svd_fixture.py
"""
import numpy as np

J = np.array([
    [482.41545959616235, -360.473693396388, -96.04937284424787, 1.0937709115576366, -4.551914400963142e-14],
    [-376.7829628294319, -461.5338261747986, -122.97716965922628, 1.4004136307799475, 3.552713678800501e-14],
    [0, -612.1193321043713, -746.1311563197585, -94.98338016124592, 0],
    [0, 0.788106884220913, 0.788106884220913, 0.788106884220913, -0.61543072816545],
    [0, -0.6155384139463632, -0.6155384139463632, -0.6155384139463632, -0.7879690083331575],
    [1, 0, 0, 0, -0.018704564582056767],
])
du = np.array([0, 0, -57.120837128591795, 0, 0, 0])
for name, x in [("pinv", np.linalg.pinv(J) @ du), ("lstsq", np.linalg.lstsq(J, du, rcond=None)[0])]:
    print(name, [float(v) for v in x])
