"""irb6 kinematics from Python: values against an independent numpy model (DH product of
Table 2.1, finite differences, least squares) and against the numbers pinned by the Rust
tests of crates/kinematics; batched calls against scalar loops; shapes, dtypes and the typed
exceptions."""

import pickle

import numpy as np
import pytest

import irb6

HALF_PI = np.pi / 2


# --- independent reference model -------------------------------------------------------------
def dh(theta, d, a, alpha):
    """DH transform (2.21): Rot(z, theta) Trans(0, 0, d) Trans(a, 0, 0) Rot(x, alpha)."""
    st, ct = np.sin(theta), np.cos(theta)
    sa, ca = np.sin(alpha), np.cos(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def t5_numpy(q, d1=700.0, a2=450.0, a3=670.0, d5=95.0, tool=(0.0, 0.0, 0.0)):
    """T5 = A1...A5 of Table 2.1 with the zero corrections (2.20), then the tool offset in the
    flange frame (the same construction as crates/kinematics/tests/common::t5_by_dh_product)."""
    t = (
        dh(q[0], d1, 0.0, -HALF_PI)
        @ dh(q[1] - HALF_PI, 0.0, a2, 0.0)
        @ dh(q[2] + HALF_PI, 0.0, a3, 0.0)
        @ dh(q[3] - HALF_PI, 0.0, 0.0, -HALF_PI)
        @ dh(q[4], d5, 0.0, 0.0)
    )
    t = t.copy()
    t[:3, 3] += t[:3, :3] @ np.asarray(tool, dtype=float)
    return t


def rot_rpy(rpy):
    """(2.29): R = Rot(z, psi_z) Rot(y, psi_y) Rot(x, psi_x), rpy = [psi_z, psi_y, psi_x]."""
    z, y, x = rpy
    rz = np.array([[np.cos(z), -np.sin(z), 0], [np.sin(z), np.cos(z), 0], [0, 0, 1]])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rx = np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])
    return rz @ ry @ rx


def fd_jacobian(q, h=1e-6, **kw):
    """Geometric Jacobian by central differences of the numpy FK: linear rows d p / d q,
    angular rows from the skew matrix dR/dq R^T."""
    j = np.zeros((6, 5))
    r0 = t5_numpy(q, **kw)[:3, :3]
    for i in range(5):
        e = np.zeros(5)
        e[i] = h
        tp, tm = t5_numpy(q + e, **kw), t5_numpy(q - e, **kw)
        j[:3, i] = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
        s = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ r0.T
        j[3:, i] = [s[2, 1], s[0, 2], s[1, 0]]
    return j


def random_q(rng, n):
    """Joint angles inside the placeholder joint ranges, away from the limits."""
    # q2 + q3 > -50.5 deg keeps the joint-3 linkage off its dead point (psi3 = q2 + q3 + 50.54)
    lo = np.radians([-160, -30, -15, -80, -170])
    hi = np.radians([160, 35, 35, 80, 170])
    return lo + (hi - lo) * rng.random((n, 5))


@pytest.fixture(scope="module")
def robot():
    return irb6.Robot()


@pytest.fixture(scope="module")
def qs():
    return random_q(np.random.default_rng(6), 64)


# --- values ------------------------------------------------------------------------------------
def test_home_pose_is_fig_2_9_exactly(robot):
    # Pinned by crates/kinematics/tests/fk_ik.rs::home_pose_is_fig_2_9.
    p = robot.fk([0, 0, 0, 0, 0])
    assert p.shape == (6,) and p.dtype == np.float64
    assert list(p[:3]) == [765.0, 0.0, 1150.0]
    assert p[3] == 0.0
    assert abs(p[4] + HALF_PI) < 1e-15
    assert abs(p[5] - np.pi) < 1e-15


def test_tool_offset_moves_the_tool_point_in_the_flange_frame():
    # The numbers of fk_ik.rs::tool_offset_moves_the_tool_point_in_the_flange_frame.
    assert abs(irb6.Robot(tool_offset_mm=[0, 0, 100]).fk(np.zeros(5))[0] - 865.0) < 1e-12
    assert abs(irb6.Robot(tool_offset_mm=[10, 0, 0]).fk(np.zeros(5))[2] - 1160.0) < 1e-12


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"tool": (12.0, -7.0, 80.0)},
        {"d1": 650.0, "a2": 500.0, "a3": 600.0, "d5": 120.0},
    ],
)
def test_fk_equals_the_numpy_dh_product(qs, kw):
    args = dict(kw)
    r = irb6.Robot(
        d1_mm=args.get("d1"),
        a2_mm=args.get("a2"),
        a3_mm=args.get("a3"),
        d5_mm=args.get("d5"),
        tool_offset_mm=args.get("tool"),
    )
    t = r.fk_matrix(qs)
    p = r.fk(qs)
    assert t.shape == (len(qs), 4, 4) and p.shape == (len(qs), 6)
    for k, q in enumerate(qs):
        ref = t5_numpy(q, **args)
        np.testing.assert_allclose(t[k], ref, atol=1e-9)
        np.testing.assert_allclose(p[k, :3], ref[:3, 3], atol=1e-9)
        np.testing.assert_allclose(rot_rpy(p[k, 3:]), ref[:3, :3], atol=1e-9)


def test_jacobian_equals_finite_differences(robot, qs):
    j = robot.jacobian(qs)
    assert j.shape == (len(qs), 6, 5) and j.dtype == np.float64
    for k, q in enumerate(qs):
        np.testing.assert_allclose(j[k], fd_jacobian(q), atol=1e-5, rtol=0)
        np.testing.assert_allclose(j[k, 3:], fd_jacobian(q)[3:], atol=1e-7)


def test_jacobian_with_a_lateral_tool_offset_equals_finite_differences(qs):
    tool = (25.0, 15.0, 60.0)
    r = irb6.Robot(tool_offset_mm=tool)
    j = r.jacobian(qs[:16])
    for k, q in enumerate(qs[:16]):
        np.testing.assert_allclose(j[k], fd_jacobian(q, tool=tool), atol=1e-5, rtol=0)


def test_fk_jacobian_equals_the_separate_calls(robot, qs):
    t, j = robot.fk_jacobian(qs)
    np.testing.assert_array_equal(t, robot.fk_matrix(qs))
    np.testing.assert_allclose(j, robot.jacobian(qs), rtol=0, atol=1e-12)


def test_ik_of_fk_recovers_q_on_its_branch(robot, qs):
    poses = robot.fk(qs)
    q_all, within = robot.ik(poses)
    assert q_all.shape == (len(qs), 4, 5) and within.shape == (len(qs), 4)
    assert within.dtype == np.bool_
    nearest = robot.ik_nearest(poses, qs)
    np.testing.assert_allclose(nearest, qs, atol=1e-8)
    # the original q is one of the four branches, and every branch reproduces the pose
    for k in range(len(qs)):
        d = np.abs(np.angle(np.exp(1j * (q_all[k] - qs[k])))).max(axis=1)
        assert d.min() < 1e-8
        for b in range(4):
            np.testing.assert_allclose(
                t5_numpy(q_all[k, b]), t5_numpy(qs[k]), atol=1e-7
            )
    assert irb6.IK_BRANCHES[0] == ("front", "up")


def test_ik_nearest_broadcasts_a_single_reference(robot):
    q = np.array([0.3, 0.1, 0.2, -0.4, 0.5])
    poses = robot.fk(np.tile(q, (5, 1)))
    out = robot.ik_nearest(poses, q)
    assert out.shape == (5, 5)
    np.testing.assert_allclose(out, np.tile(q, (5, 1)), atol=1e-9)
    np.testing.assert_allclose(robot.ik_nearest(poses[0], q), q, atol=1e-9)


def test_motor_joint_round_trip_and_printed_linear_maps(robot, qs):
    m = robot.joint_to_motor(qs)
    np.testing.assert_allclose(robot.motor_to_joint(m), qs, atol=1e-9)
    np.testing.assert_allclose(robot.joint_to_motor(np.zeros(5)), 0.0, atol=1e-11)
    # (2.5), (2.17), (2.19) as in transforms.rs::joint_1_4_5_are_the_printed_linear_maps
    q = robot.motor_to_joint([158.0, 0.0, 0.0, -128.0, 76.0])
    np.testing.assert_allclose(np.degrees(q[[0, 3, 4]]), [-1.0, 1.0, 1.0 + 1.6842], atol=1e-12)


def test_thesis_printed_linkage_is_off_zero_by_the_documented_amount():
    # transforms.rs::printed_constant_set_is_off_zero_by_the_documented_amount
    r = irb6.Robot(linkage="thesis_printed")
    assert r.linkage == "thesis_printed"
    q = np.degrees(r.motor_to_joint(np.zeros(5)))
    assert abs(q[1] - 0.003882) < 1e-5
    assert abs(q[1] + q[2] + 0.001480) < 1e-5


def test_motor_rates_equal_finite_differences_of_joint_to_motor(robot, qs):
    rng = np.random.default_rng(1)
    dq = rng.normal(size=qs.shape)
    rates = robot.motor_rates(qs, dq)
    h = 1e-6
    fd = (robot.joint_to_motor(qs + h * dq) - robot.joint_to_motor(qs - h * dq)) / (2 * h)
    np.testing.assert_allclose(rates, fd, rtol=1e-6, atol=1e-6)


def test_resolve_velocity_equals_weighted_least_squares(robot, qs):
    rng = np.random.default_rng(2)
    du = np.hstack([rng.normal(0, 50, (len(qs), 3)), rng.normal(0, 0.2, (len(qs), 3))])
    cfg = irb6.VelocityConfig()
    step = robot.resolve_velocity(qs, du, cfg)
    assert step.dq_rad_s.shape == (len(qs), 5)
    assert step.motor_rates_deg_s.shape == (len(qs), 5)
    assert step.manipulability.shape == (len(qs),)
    assert step.damped.dtype == np.bool_
    w = np.array([1, 1, 1, 500, 500, 500.0])
    j = robot.jacobian(qs)
    for k in range(len(qs)):
        if step.damped[k]:
            continue
        ref, *_ = np.linalg.lstsq(w[:, None] * fd_jacobian(qs[k]), w * du[k], rcond=None)
        np.testing.assert_allclose(step.dq_rad_s[k], ref, rtol=1e-5, atol=1e-7)
        jw = w[:, None] * j[k]
        np.testing.assert_allclose(step.det_jtj[k], np.linalg.det(jw.T @ jw), rtol=1e-7)
    assert (~step.damped).sum() > len(qs) // 2
    np.testing.assert_allclose(
        step.motor_rates_deg_s, robot.motor_rates(qs, step.dq_rad_s), rtol=1e-12, atol=1e-9
    )
    np.testing.assert_allclose(step.manipulability, robot.manipulability(qs, cfg), rtol=1e-12)


def test_singular_configuration_is_damped_without_nan(robot):
    # Stretched elbow (q3 = -90 deg), cf. velocity.rs::elbow_singularities_are_detected...
    q = np.array([0.0, 0.2, -HALF_PI, 0.3, 0.0])
    s = robot.resolve_joint_velocity(q, [10.0, 0, 10.0, 0, 0, 0])
    assert isinstance(s.manipulability, float) and s.manipulability < 1e-6
    assert s.damped is True and s.damping_mm > 0 and s.motor_rates_deg_s is None
    assert np.all(np.isfinite(s.dq_rad_s))
    # there the joint-3 screw linkage is beyond its dead point: motor rates are refused, typed
    with pytest.raises(irb6.LinkageError, match="joint 3 linkage angle"):
        robot.resolve_velocity(q, [10.0, 0, 10.0, 0, 0, 0])
    # with q2 = 40 deg the stretched elbow is inside the linkage range (psi3 = 0.54 deg)
    q = np.array([0.0, np.radians(40.0), -HALF_PI, 0.3, 0.0])
    s = robot.resolve_velocity(q, [10.0, 0, 10.0, 0, 0, 0])
    assert s.damped is True and s.manipulability < 1e-6
    assert np.all(np.isfinite(s.dq_rad_s)) and np.all(np.isfinite(s.motor_rates_deg_s))


def test_unweighted_config_is_the_thesis_2_69(robot):
    q = np.array([0.3, 0.1, 0.2, -0.4, 0.5])
    du = np.array([5.0, -3.0, 10.0, 0.01, 0.02, -0.03])
    s = robot.resolve_joint_velocity(q, du, irb6.VelocityConfig.thesis_unweighted())
    assert s.motor_rates_deg_s is None
    ref, *_ = np.linalg.lstsq(fd_jacobian(q), du, rcond=None)
    np.testing.assert_allclose(s.dq_rad_s, ref, rtol=1e-5)


def test_rpy_helpers_round_trip():
    rpy = [0.4, -0.3, 1.2]
    r = irb6.rpy_to_rotation(rpy)
    np.testing.assert_allclose(r, rot_rpy(rpy), atol=1e-15)
    np.testing.assert_allclose(irb6.rotation_to_rpy(r), rpy, atol=1e-12)


def test_joint_limits(robot):
    q = np.array([[0, 0, 0, 0, 0], [0, 0, 0, np.radians(95), 0]], dtype=float)
    np.testing.assert_array_equal(robot.within_limits(q), [True, False])
    assert robot.within_limits(q[0]) is True
    robot.check_joint_limits(q[0])
    with pytest.raises(irb6.JointLimitError, match=r"row 1: joint 4 angle"):
        robot.check_joint_limits(q)


# --- batched == scalar ------------------------------------------------------------------------
def test_batched_calls_equal_scalar_loops(robot, qs):
    du = np.tile([1.0, 2.0, 3.0, 0.01, 0.0, -0.02], (len(qs), 1))
    batched = {
        "fk": robot.fk(qs),
        "fk_matrix": robot.fk_matrix(qs),
        "jacobian": robot.jacobian(qs),
        "joint_to_motor": robot.joint_to_motor(qs),
        "ik_nearest": robot.ik_nearest(robot.fk(qs), qs),
    }
    step = robot.resolve_velocity(qs, du)
    for k, q in enumerate(qs):
        assert np.array_equal(batched["fk"][k], robot.fk(q))
        assert np.array_equal(batched["fk_matrix"][k], robot.fk_matrix(q))
        assert np.array_equal(batched["jacobian"][k], robot.jacobian(q))
        assert np.array_equal(batched["joint_to_motor"][k], robot.joint_to_motor(q))
        assert np.array_equal(batched["ik_nearest"][k], robot.ik_nearest(robot.fk(q), q))
        s = robot.resolve_velocity(q, du[k])
        assert np.array_equal(step.dq_rad_s[k], s.dq_rad_s)
        assert np.array_equal(step.motor_rates_deg_s[k], s.motor_rates_deg_s)
        assert step.det_jtj[k] == s.det_jtj and step.manipulability[k] == s.manipulability


def test_large_batches_split_over_threads_equal_scalar_results(robot):
    # 20000 rows > the per-thread minimum (2048): the batch runs on every core.
    q = random_q(np.random.default_rng(3), 20000)
    t, j = robot.fk_jacobian(q)
    for k in [0, 1, 4999, 10000, 19999]:
        assert np.array_equal(t[k], robot.fk_matrix(q[k]))
        assert np.array_equal(j[k], robot.fk_jacobian(q[k])[1])
    s = robot.resolve_velocity(q, [0, 0, 10.0, 0, 0, 0])
    for k in [0, 12345, 19999]:
        assert np.array_equal(s.dq_rad_s[k], robot.resolve_velocity(q[k], [0, 0, 10.0, 0, 0, 0]).dq_rad_s)


def test_out_arrays_are_written_in_place(robot, qs):
    t, j = np.full((len(qs), 4, 4), np.nan), np.full((len(qs), 6, 5), np.nan)
    rt, rj = robot.fk_jacobian(qs, out=(t, j))
    assert rt is t and rj is j
    ref_t, ref_j = robot.fk_jacobian(qs)
    assert np.array_equal(t, ref_t) and np.array_equal(j, ref_j)
    p = np.empty((len(qs), 6))
    assert robot.fk(qs, out=p) is p and np.array_equal(p, robot.fk(qs))
    one = np.empty((6, 5))
    assert robot.jacobian(qs[0], out=one) is one and np.array_equal(one, ref_j[0])
    m = np.empty((len(qs), 4, 4))
    assert np.array_equal(robot.fk_matrix(qs, out=m), ref_t)


@pytest.mark.parametrize(
    "bad",
    [
        np.empty((3, 6, 4)),  # wrong shape
        np.empty((3, 6, 5), dtype=np.float32),  # wrong dtype
        np.empty((3, 5, 6)).transpose(0, 2, 1),  # not C-contiguous
        [[0.0] * 5] * 6,  # not an array
    ],
)
def test_bad_out_arrays_are_input_errors(robot, qs, bad):
    with pytest.raises(irb6.InputError, match="`out`"):
        robot.jacobian(qs[:3], out=bad)


def test_read_only_out_array_is_an_input_error(robot, qs):
    o = np.empty((3, 6))
    o.setflags(write=False)
    with pytest.raises(irb6.InputError, match="writeable"):
        robot.fk(qs[:3], out=o)


def test_empty_batch(robot):
    assert robot.fk(np.zeros((0, 5))).shape == (0, 6)
    assert robot.jacobian(np.zeros((0, 5))).shape == (0, 6, 5)


# --- inputs: conversion, shapes, dtypes, NaN ----------------------------------------------------
def test_lists_ints_float32_and_non_contiguous_inputs_are_converted(robot, qs):
    ref = robot.fk(qs[:3])
    assert np.array_equal(robot.fk(qs[:3].tolist()), ref)
    np.testing.assert_allclose(robot.fk(qs[:3].astype(np.float32)), ref, atol=1e-3)
    assert np.array_equal(robot.fk(np.zeros(5, dtype=np.int64)), robot.fk(np.zeros(5)))
    wide = np.zeros((3, 10))
    wide[:, ::2] = qs[:3]
    assert np.array_equal(robot.fk(wide[:, ::2]), ref)
    assert np.array_equal(robot.fk(np.asfortranarray(qs[:3])), ref)


@pytest.mark.parametrize(
    "bad", [np.zeros(4), np.zeros((3, 6)), np.zeros((2, 3, 5)), np.zeros(()), [[1, 2], [3]]]
)
def test_wrong_shape_is_an_input_error(robot, bad):
    with pytest.raises(irb6.InputError):
        robot.fk(bad)
    with pytest.raises(ValueError):  # InputError is a ValueError
        robot.jacobian(bad)


@pytest.mark.parametrize("bad", [np.zeros(5, dtype=complex), np.array(["a"] * 5), np.zeros(5, dtype=bool), [None] * 5])
def test_wrong_dtype_is_an_input_error(robot, bad):
    with pytest.raises(irb6.InputError):
        robot.fk(bad)


def test_nan_and_inf_are_input_errors_naming_the_row(robot, qs):
    q = qs[:10].copy()
    q[7, 2] = np.nan
    for f in (robot.fk, robot.jacobian, robot.fk_matrix, robot.joint_to_motor):
        with pytest.raises(irb6.InputError, match=r"row 7: input `q_rad\[2\]` must be finite"):
            f(q)
    with pytest.raises(irb6.InputError, match="must be finite"):
        robot.fk([0, 0, np.inf, 0, 0])
    with pytest.raises(irb6.InputError):
        robot.resolve_velocity(qs[0], [0, 0, np.nan, 0, 0, 0])


def test_mismatched_batch_sizes_are_input_errors(robot, qs):
    with pytest.raises(irb6.InputError, match="batch sizes differ"):
        robot.resolve_velocity(qs[:3], np.zeros((4, 6)))


def test_unreachable_pose_is_an_unreachable_error(robot):
    far = [3000.0, 0.0, 1000.0, 0.0, -HALF_PI, np.pi]
    with pytest.raises(irb6.UnreachableError, match="out of workspace") as e:
        robot.ik(far)
    assert isinstance(e.value, irb6.KinematicsError) and isinstance(e.value, ValueError)
    poses = robot.fk(np.zeros((3, 5)))
    poses[2] = far
    with pytest.raises(irb6.UnreachableError, match="row 2:"):
        robot.ik_nearest(poses, np.zeros(5))
    # orientation outside the arm plane: not achievable by the 5-DOF arm
    p = robot.fk([0.3, 0.1, 0.2, -0.4, 0.5])
    p[3] += 0.3
    with pytest.raises(irb6.UnreachableError, match="orientation not achievable"):
        robot.ik(p)


def test_linkage_dead_point_is_a_linkage_error(robot):
    with pytest.raises(irb6.LinkageError, match="dead point"):
        robot.joint_to_motor([0.0, -1.3, 0.0, 0.0, 0.0])
    with pytest.raises(irb6.LinkageError, match="screw length"):
        robot.motor_to_joint([0, 1e6, 0, 0, 0])


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"a2_mm": -1.0}, "dh.a2_mm"),
        ({"a3_mm": float("nan")}, "dh.a3_mm"),
        ({"tool_offset_mm": [0, float("inf"), 0]}, "tool_offset_mm"),
        ({"k2": 0.0}, "k2_motor_deg_per_mm"),
        ({"joint_min_rad": [1, 0, 0, 0, 0], "joint_max_rad": [0, 0, 0, 0, 0]}, "joint 1 range"),
    ],
)
def test_invalid_description_is_a_description_error(kw, match):
    with pytest.raises(irb6.DescriptionError, match=match):
        irb6.Robot(**kw)


def test_invalid_velocity_config_and_linkage_name():
    with pytest.raises(irb6.DescriptionError, match="rotation_length_mm"):
        irb6.VelocityConfig(rotation_length_mm=0.0)
    with pytest.raises(irb6.DescriptionError, match="manipulability_threshold"):
        irb6.VelocityConfig(manipulability_threshold=1.5)
    with pytest.raises(irb6.InputError, match="linkage"):
        irb6.Robot(linkage="nope")


def test_robot_params_round_trip_and_pickle():
    r = irb6.Robot(a2_mm=460.0, tool_offset_mm=[1, 2, 3], linkage="thesis_printed", k5b=1.7)
    assert irb6.Robot(**r.params()) == r
    r2 = pickle.loads(pickle.dumps(r))
    assert r2 == r and r2.dh_mm["a2_mm"] == 460.0 and r2.gears["k5b"] == 1.7
    assert r2 != irb6.Robot()
    assert abs(irb6.Robot().reach_mm - (450 + 670 + 95)) < 1e-12
    cfg = irb6.VelocityConfig(rotation_length_mm=250.0, max_damping_mm=20.0)
    back = pickle.loads(pickle.dumps(cfg))
    assert back == cfg and back.rotation_length_mm == 250.0 and back != irb6.VelocityConfig()


def test_help_is_useful():
    doc = irb6.Robot.__doc__ + irb6.Robot.fk.__doc__ + irb6.Robot.resolve_velocity.__doc__
    for word in ("mm", "rad", "(N, 5)", "GIL", "InputError", "(2.69)"):
        assert word in doc
    assert "psi_z" in irb6.Robot.ik.__doc__ and "branch" in irb6.Robot.ik.__doc__
