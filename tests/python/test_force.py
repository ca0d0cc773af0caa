"""irb6 force control from Python: Butterworth and IIR against scipy, the impedance filter
against an independent numpy Euler loop, the section 4 contact against the steady state
(3.7) pinned by the Rust tests of crates/mrac, batched runs against step loops, and the
typed exceptions."""

import pickle

import numpy as np
import pytest
from scipy import signal

import irb6

DT_204 = 1.0 / 204.0


def spring_loop(ctrl, k_e=64.0, x_e=30.0, x0=25.0, v=20.0, dt=DT_204, t_end=20.0):
    """Ideal position loop against a spring surface (the section 4 simulation): the robot is
    where the controller commands it, the force is k_e (x - x_e) in contact."""
    x = x0
    states = []
    for n in range(int(t_end / dt)):
        force = k_e * (x - x_e) if x > x_e else 0.0
        s = ctrl.step_tracking(force, x0 + v * dt * n, dt)
        x = s.xc_mm
        states.append(s)
    return states


# --- Butterworth / IIR --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "order, fc, fs", [(1, 5.0, 100.0), (2, 10.0, 204.0), (3, 10.0, 204.0), (3, 8.0, 120.0), (4, 30.0, 1000.0), (8, 0.5, 50.0)]
)
def test_butterworth_equals_scipy(order, fc, fs):
    b, a = irb6.butterworth(order, fc, fs)
    bs, as_ = signal.butter(order, fc, fs=fs)
    assert b.shape == (order + 1,) and a.shape == (order + 1,) and b.dtype == np.float64
    np.testing.assert_allclose(b, bs, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(a, as_, rtol=1e-9, atol=1e-12)


def test_iir_filter_equals_scipy_lfilter():
    rng = np.random.default_rng(4)
    x = rng.normal(size=500)
    b, a = irb6.butterworth(3, 10.0, 204.0)
    np.testing.assert_allclose(irb6.iir_filter(b, a, x), signal.lfilter(b, a, x), rtol=1e-9, atol=1e-12)
    # the printed (5.1) coefficients, used verbatim (its DC gain is 1.032, see errata/mrac.md)
    b51, a51 = [0.0004, 0.0012, 0.0012, 0.0004], [1, -2.6923, 2.4301, -0.7347]
    np.testing.assert_allclose(irb6.iir_filter(b51, a51, x), signal.lfilter(b51, a51, x), rtol=1e-9, atol=1e-12)
    assert abs(irb6.iir_filter(b51, a51, np.ones(5000))[-1] - 1.032) < 5e-4


@pytest.mark.parametrize("args, match", [((0, 10.0, 100.0), "order"), ((9, 10.0, 100.0), "order"), ((-1, 10.0, 100.0), "order"), ((2, 60.0, 100.0), "cut-off"), ((2, float("nan"), 100.0), "cut-off"), ((2, 10.0, -1.0), "sample rate")])
def test_invalid_butterworth_is_a_config_error(args, match):
    with pytest.raises(irb6.ForceControlConfigError, match=match):
        irb6.butterworth(*args)


# --- the impedance filter against an independent implementation ----------------------------------
def test_impedance_filter_in_free_motion_equals_a_numpy_euler_loop():
    m, b, k, fr, dt = 2.0, 9.0, 15.0, 10.0, 0.004
    cfg = irb6.AxisConfig(
        mass_n_s2_per_mm=m,
        damping_n_s_per_mm=b,
        stiffness_n_per_mm=k,
        adaptation="off",
        free_motion="filter",
        contact_on_n=1e9,
        contact_off_n=0.0,
        reference_force_n=fr,
    )
    c = irb6.AxisController(cfg, 5.0)
    rng = np.random.default_rng(5)
    n = 3000
    force = rng.normal(0, 2.0, n)
    xd = 5.0 + 10.0 * np.sin(np.linspace(0, 3, n))
    tr = c.run(force, dt, xd)
    # (3.1) E = M xc'' + B xc' + K (xc - xr), explicit Euler, E = fR - F, xr = x_desired
    x, v = 5.0, 0.0
    ref = np.empty(n)
    for i in range(n):
        e = fr - force[i]
        a = (e - b * v - k * (x - xd[i])) / m
        x, v = x + dt * v, v + dt * a
        ref[i] = x
    np.testing.assert_allclose(tr["xc_mm"], ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tr["e_n"], fr - force, rtol=0, atol=1e-12)
    assert not tr["in_contact"].any()


def test_exact_zoh_impedance_settles_at_xr_plus_e_over_k():
    cfg = irb6.AxisConfig(adaptation="off", free_motion="filter", contact_on_n=1e9, contact_off_n=0.0, impedance_method="exact_zoh")
    c = irb6.AxisController(cfg, 5.0)
    tr = c.run(np.zeros(20000), 1e-3, np.full(20000, 5.0))
    # fR = 10 N against k = 10 N/mm: 1 mm beyond the reference (3.1), as mrac's doc test
    assert abs(tr["xc_mm"][-1] - 6.0) < 1e-9


# --- the section 4 contact ------------------------------------------------------------------------
def test_section_4_contact_converges_to_the_surface_plus_fr_over_ke():
    ctrl = irb6.AxisController(irb6.AxisConfig("sec4"), 25.0)
    states = spring_loop(ctrl)
    s = ctrl.state
    assert s.in_contact and s.force_n == states[-1].force_n
    assert abs(s.force_n - 10.0) < 0.05  # fR = 10 N
    assert abs(s.f_mm - (30.0 + 10.0 / 64.0)) < 0.01  # (3.7): f -> xE + fR/kE
    first = next(i for i, st in enumerate(states) if st.in_contact)
    assert states[first].f0_mm == states[first - 1].xc_mm  # f(0) latched at contact


def test_printed_f_law_sign_backs_away_from_the_surface():
    # Erratum of (3.32)/(3.38) (docs/errata/mrac.md): with the printed sign the force does not
    # settle at fR.
    ctrl = irb6.AxisController(irb6.AxisConfig("sec4", f_sign="as_printed"), 25.0)
    spring_loop(ctrl, t_end=10.0)
    assert abs(ctrl.state.force_n - 10.0) > 1.0


def test_run_equals_a_step_loop():
    cfg = irb6.AxisConfig("sec5_1")
    rng = np.random.default_rng(7)
    force = np.concatenate([np.zeros(50), 5 + rng.normal(0, 1, 300)])
    xd = np.linspace(0, 10, len(force))
    a, b = irb6.AxisController(cfg, 0.0), irb6.AxisController(cfg, 0.0)
    tr = a.run(force, DT_204, xd)
    assert set(irb6.STATE_FIELDS) | {"in_contact", "rejected", "faults"} == set(tr)
    for name in irb6.STATE_FIELDS:
        assert tr[name].shape == (len(force),) and tr[name].dtype == np.float64
    assert tr["in_contact"].dtype == np.bool_ and tr["faults"].dtype == np.uint8
    for i in range(len(force)):
        s = b.step_tracking(force[i], xd[i], DT_204)
        assert np.array_equal(s.as_array(), np.array([tr[f][i] for f in irb6.STATE_FIELDS]))
        assert s.in_contact == tr["in_contact"][i]
    assert np.array_equal(a.state.as_array(), b.state.as_array())
    # and run() without a trajectory equals step()
    c, d = irb6.AxisController(cfg, 1.0), irb6.AxisController(cfg, 1.0)
    tr = c.run(force, DT_204)
    assert np.array_equal(tr["xc_mm"], [d.step(f, DT_204).xc_mm for f in force])


def test_state_array_order_is_state_fields():
    ctrl = irb6.AxisController(irb6.AxisConfig(), 3.0)
    s = ctrl.step(0.0, 0.01)
    arr = s.as_array()
    assert arr.shape == (16,)
    for i, name in enumerate(irb6.STATE_FIELDS):
        assert arr[i] == getattr(s, name)


def test_nan_force_is_rejected_and_the_output_held():
    ctrl = irb6.AxisController(irb6.AxisConfig(), 25.0)
    ok = ctrl.step_tracking(0.0, 26.0, 0.01)
    bad = ctrl.step(float("nan"), 0.01)
    assert bad.rejected and bad.xc_mm == ok.xc_mm and np.isfinite(bad.xc_mm)
    assert bad.fault_names == ["non_finite_force"] and ctrl.faults == 1
    bad = ctrl.step(1.0, 0.0)
    assert bad.rejected and "non_positive_dt" in bad.fault_names
    ctrl.clear_faults()
    assert ctrl.faults == 0 and not ctrl.step(0.0, 0.01).rejected
    assert irb6.fault_names(1 | 16) == ["non_finite_force", "non_finite_setpoint"]


def test_non_finite_setpoints_raise_force_control_fault():
    ctrl = irb6.AxisController(irb6.AxisConfig(), 25.0)
    with pytest.raises(irb6.ForceControlFault, match="setpoint"):
        ctrl.set_reference_force_n(float("inf"))
    with pytest.raises(irb6.ForceControlFault):
        ctrl.set_desired_position_mm(float("nan"))
    assert ctrl.faults == 16
    ctrl.set_reference_force_n(5.0)
    assert ctrl.step(0.0, 0.01).reference_force_n == 5.0


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"wp": 100.0}, r"Lyapunov condition \(3.31\)"),
        ({"mass_n_s2_per_mm": 0.0}, "impedance mass"),
        ({"damping_n_s_per_mm": -1.0}, "impedance damping"),
        ({"a1": float("nan")}, "a1"),
        ({"f_bounds_mm": (1.0, 2.0)}, "f\\(t\\) integral bounds"),
        ({"contact_on_n": 1.0, "contact_off_n": 2.0}, "contact-off threshold"),
        ({"force_filter": ([1.0, 2.0], [0.0, 1.0])}, "coefficients"),
        ({"reference_force_n": float("nan")}, "reference force"),
    ],
)
def test_invalid_config_is_a_force_control_config_error(kw, match):
    with pytest.raises(irb6.ForceControlConfigError, match=match) as e:
        irb6.AxisConfig(**kw)
    assert isinstance(e.value, irb6.ForceControlError) and isinstance(e.value, ValueError)


def test_unknown_option_names_are_input_errors():
    for kw in ({"impedance_method": "rk4"}, {"gains": "sec9"}, {"contact_polarity": "up"}, {"force_filter": "butter"}):
        with pytest.raises(irb6.InputError):
            irb6.AxisConfig(**kw)
    with pytest.raises(irb6.InputError):
        irb6.AxisConfig("sec7")
    with pytest.raises(irb6.InputError):
        irb6.AxisController(irb6.AxisConfig(), float("nan"))


def test_config_round_trip_replace_and_pickle():
    cfg = irb6.AxisConfig("sec5_2", a1=0.2, contact_latch="rearm", f_bounds_mm=(-5.0, 5.0), kp_bounds_mm_per_n=(-1.0, 1.0))
    d = cfg.to_dict()
    assert d["a1"] == 0.2 and d["omega_rad_s"] == 10.0 and d["reference_force_n"] == 40.0
    assert d["force_filter"] == ([0.0018, 0.0053, 0.0053, 0.0018], [1.0, -2.4778, 2.083, -0.5915])
    assert irb6.AxisConfig(**d).to_dict() == d
    assert pickle.loads(pickle.dumps(cfg)).to_dict() == d
    r = cfg.replace(a2=0.05)
    assert r.to_dict()["a2"] == 0.05 and r.to_dict()["a1"] == 0.2
    assert irb6.AxisConfig(gains="fig5_8").to_dict()["a1"] == 0.041


def test_designed_butterworth_filter_can_be_the_force_filter():
    b, a = irb6.butterworth(3, 10.0, 204.0)
    cfg = irb6.AxisConfig(force_filter=(b, a), contact_on_n=1e9, contact_off_n=0.0)
    c = irb6.AxisController(cfg, 0.0)
    x = np.random.default_rng(8).normal(size=200)
    np.testing.assert_allclose(c.run(x, DT_204)["force_n"], signal.lfilter(b, a, x), rtol=1e-9, atol=1e-12)


# --- Cartesian -----------------------------------------------------------------------------------
def test_cartesian_axes_regulate_their_own_forces():
    # Three independent springs, one per axis (section 5.2 gains at 120 Hz, ideal position
    # loop); each axis must settle at its own reference force.
    cfg = irb6.AxisConfig("sec4", force_filter="identity")
    fr = np.array([8.0, 12.0, 10.0])
    c = irb6.CartesianForceController(cfg, [0.0, 0.0, 0.0], contact="per_axis")
    c.set_reference_forces_n(fr)
    k_e, x_e, dt = np.array([40.0, 64.0, 80.0]), np.array([3.0, 4.0, 5.0]), DT_204
    x = np.zeros(3)
    for n in range(int(20.0 / dt)):
        f = np.where(x > x_e, k_e * (x - x_e), 0.0)
        s = c.step_tracking(f, 20.0 * dt * n * np.ones(3), dt)
        x = s.xc_mm
    assert x.shape == (3,) and x.dtype == np.float64
    forces = [a.force_n for a in c.state.axes]
    np.testing.assert_allclose(forces, fr, atol=0.1)
    np.testing.assert_allclose([a.f_mm for a in c.state.axes], x_e + fr / k_e, atol=0.01)
    assert c.state.as_array().shape == (3, 16)


def test_cartesian_common_z_contact_and_run_equals_steps():
    cfgs = [irb6.AxisConfig("sec5_2")] * 3
    a = irb6.CartesianForceController(cfgs, np.zeros(3))
    b = irb6.CartesianForceController(cfgs, np.zeros(3))
    f = np.zeros((200, 3))
    f[100:, 2] = -30.0  # z presses (|F| polarity): all three axes are in contact from then on
    tr = a.run(f, 1 / 120)
    assert tr["xc_mm"].shape == (200, 3) and tr["in_contact"].shape == (200, 3)
    contact = tr["in_contact"]
    # the (5.2) filter delays the 1 N threshold by a few samples; z decides for x and y
    assert not contact[:100].any() and contact[105:].all()
    assert (contact == contact[:, 2:3]).all()
    for i in range(200):
        s = b.step(f[i], 1 / 120)
        assert np.array_equal(s.as_array(), np.stack([tr[k][i] for k in irb6.STATE_FIELDS], axis=1))


def test_cartesian_path_law_is_the_impedance_around_the_path_point_with_the_hold():
    # Section 5.2 along a path, the law the firmware's 3-axis mode runs: z adaptive decides
    # contact; x, y: XC = path point + XP, XP the Euler impedance (3.1) of E = fR - F (xR = 0),
    # stepped in contact only; before a path point is given, the base is the x, y desired
    # position of the first contact sample (the hold).
    lat = irb6.AxisConfig("sec5_2", force_filter="identity", reference_force_n=2.0)
    z = irb6.AxisConfig("sec5_2", force_filter="identity", reference_force_n=-40.0)
    m, b, k = 1.0, 6.32, 10.0
    c = irb6.CartesianForceController([lat, lat, z], [0.0, 0.0, 102.0], lateral_impedance=(m, b, k))
    assert c.lateral == "path_impedance" and c.hold_xy_mm is None
    assert irb6.CartesianForceController(lat, [0, 0, 0]).lateral == "adaptive"
    dt, z_e, k_e, k_xy = 1 / 120, 100.0, 64.0, 20.0
    xp, vp = np.zeros(2), np.zeros(2)  # the independent lateral filters
    x, anchor, hold, start = np.array([0.0, 0.0, 102.0]), None, None, None
    for n in range(int(6.0 / dt)):
        fz = k_e * (x[2] - z_e) if x[2] < z_e else 0.0
        if fz != 0.0 and anchor is None:
            anchor = x[:2].copy()
        fxy = k_xy * (x[:2] - anchor) if anchor is not None and fz != 0.0 else np.zeros(2)
        f = np.array([fxy[0], fxy[1], fz])
        xd = np.array([3.0 * n * dt, -2.0 * n * dt, 102.0 - 20.0 * n * dt])  # a slanted approach
        if hold is not None and start is None:
            start = n + int(1.0 / dt)  # the slide starts 1 s after the contact
        point = None
        if start is not None and n >= start:
            point = hold + np.array([0.0, 50.0 * (n - start) * dt])  # 50 mm/s along y
        s = c.step_along_path(f, xd, dt, path_point_mm=point)
        contact = s.axes[2].in_contact
        assert all(a.in_contact == contact and not a.rejected for a in s.axes)
        if not contact:
            np.testing.assert_array_equal(s.xc_mm[:2], xd[:2])  # XP = 0 before contact
        else:
            if hold is None:
                hold = xd[:2].copy()
                np.testing.assert_array_equal(c.hold_xy_mm, hold)
            base = hold if point is None else point
            for i in range(2):
                e = 2.0 - f[i]
                a = (e - b * vp[i] - k * (xp[i] - 0.0)) * (1.0 / m)
                xp[i], vp[i] = xp[i] + dt * vp[i], vp[i] + dt * a
                vp[i] = 0.0 if abs(vp[i]) < 1e-200 else vp[i]
                assert s.axes[i].xc_mm == base[i] + xp[i]  # bit for bit
                assert s.axes[i].x_desired_mm == base[i] and s.axes[i].e_n == e
                assert s.axes[i].kp_mm_per_n == 0.0  # no adaptation on the lateral axes
        x = s.xc_mm
    assert start is not None and n > start + 100
    np.testing.assert_array_equal(c.hold_xy_mm, hold)
    assert abs(c.state.axes[2].force_n + 40.0) < 0.5
    # the lateral impedance changes online; the adaptive z axis is not touched by it
    c.set_impedance(1, 1.0, 5.0, 3.0)
    with pytest.raises(irb6.InputError):
        c.step_along_path(f, xd, dt, path_point_mm=[1.0, 2.0, 3.0])


def test_cartesian_bad_inputs():
    c = irb6.CartesianForceController(irb6.AxisConfig(), [0, 0, 0])
    with pytest.raises(irb6.InputError, match=r"shape \(3,\)"):
        c.step([1.0, 2.0], 0.01)
    with pytest.raises(irb6.InputError, match=r"\(N, 3\)"):
        c.run(np.zeros((5, 2)), 0.01)
    with pytest.raises(irb6.InputError):
        irb6.CartesianForceController([irb6.AxisConfig()] * 2, [0, 0, 0])
    with pytest.raises(irb6.ForceControlFault):
        c.set_reference_forces_n([0, float("nan"), 0])
    s = c.step([0.0, float("nan"), 0.0], 0.01)
    assert all(ax.rejected for ax in s.axes) and s.faults & 1
    with pytest.raises(irb6.ForceControlConfigError):
        c.set_impedance(2, 0.0, 1.0, 1.0)
    with pytest.raises(irb6.InputError):
        c.set_impedance(3, 1.0, 1.0, 1.0)


def test_help_is_useful():
    assert "N s^2/mm" in irb6.AxisConfig.__doc__ and "(3.31)" in irb6.AxisConfig.__doc__
    assert "GIL" in irb6.AxisController.run.__doc__
    assert "scipy.signal.butter" in irb6.butterworth.__doc__
