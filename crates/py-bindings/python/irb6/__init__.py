"""irb6 — the ASEA IRb 6 digital twin from Python.

A thin skin over the Rust crates of the project (no kinematics or control math in Python):

Kinematics (``kinematics`` crate, Kamnik 1995 §2.3–2.4)
    :class:`Robot` — ``fk``, ``fk_matrix``, ``jacobian``, ``fk_jacobian``, ``ik`` (all four
    branches), ``ik_nearest``, ``joint_to_motor``, ``motor_to_joint``, ``motor_rates``,
    ``resolve_velocity``, ``resolve_joint_velocity``, ``manipulability``,
    ``check_joint_limits``, ``within_limits``. Each takes one vector (``(5,)`` joint angles in
    rad, ``(6,)`` poses ``[x, y, z mm, psi_z, psi_y, psi_x rad]``) or a float64 batch
    ``(N, 5)`` / ``(N, 6)``; batches run with the GIL released over all cores.
    :class:`VelocityConfig`, :class:`VelocityStep`, :func:`rpy_to_rotation`,
    :func:`rotation_to_rpy`, ``IK_BRANCHES``.

Force control (``mrac`` crate, Kamnik 1995 §3–§5)
    :class:`AxisConfig`, :class:`AxisController`, :class:`CartesianForceController`,
    :class:`AxisState`, :class:`CartesianState`, :func:`butterworth`, :func:`iir_filter`,
    ``STATE_FIELDS``, ``FAULT_BITS``, :func:`fault_names`.

Simulator (``sim`` crate; see :mod:`irb6.sim`)
    :class:`Scenario` (load by name or path, ``get``/``set``/``replace`` any field, ``run``),
    :func:`irb6.sim.run` (traces as numpy arrays + the CLI's metrics), :func:`irb6.sim.sweep`
    (serial or on a Dask client).

System identification (``sim::identify``, as ``sim identify``; Kamnik 1995 §4.2)
    :func:`excite_joint` (a step or chirp experiment on one LM628 channel of the twin) and
    :func:`identify_arx` (ARX least squares with validation fit and poles).

Errors (all derive from ``ValueError``)
    :class:`InputError` (shape, dtype, NaN), :class:`KinematicsError` with
    :class:`DescriptionError`, :class:`UnreachableError`, :class:`JointLimitError`,
    :class:`LinkageError`, :class:`SingularityError`; :class:`ForceControlError` with
    :class:`ForceControlConfigError`, :class:`ForceControlFault`; :class:`SimError` with
    :class:`ScenarioError`, :class:`IdentificationError`.

Units are in the names: ``_mm``, ``_rad``, ``_deg``, ``_n`` (newton), ``_s``, ``_hz``.

>>> import irb6
>>> irb6.Robot().fk([0, 0, 0, 0, 0])[:3]          # home pose: a3 + d5 forward, d1 + a2 up
array([ 765.,    0., 1150.])
"""

from ._irb6 import (  # noqa: F401
    FAULT_BITS,
    IK_BRANCHES,
    STATE_FIELDS,
    AxisConfig,
    AxisController,
    AxisState,
    CartesianForceController,
    CartesianState,
    DescriptionError,
    ForceControlConfigError,
    ForceControlError,
    ForceControlFault,
    IdentificationError,
    InputError,
    JointLimitError,
    KinematicsError,
    LinkageError,
    Robot,
    Scenario,
    ScenarioError,
    SimError,
    SingularityError,
    UnreachableError,
    VelocityConfig,
    VelocityStep,
    __version__,
    butterworth,
    excite_joint,
    fault_names,
    identify_arx,
    iir_filter,
    rotation_to_rpy,
    rpy_to_rotation,
)

from . import sim  # noqa: E402,F401

__all__ = [
    "FAULT_BITS",
    "IK_BRANCHES",
    "STATE_FIELDS",
    "AxisConfig",
    "AxisController",
    "AxisState",
    "CartesianForceController",
    "CartesianState",
    "DescriptionError",
    "ForceControlConfigError",
    "ForceControlError",
    "ForceControlFault",
    "IdentificationError",
    "InputError",
    "JointLimitError",
    "KinematicsError",
    "LinkageError",
    "Robot",
    "Scenario",
    "ScenarioError",
    "SimError",
    "SingularityError",
    "UnreachableError",
    "VelocityConfig",
    "VelocityStep",
    "__version__",
    "butterworth",
    "excite_joint",
    "fault_names",
    "identify_arx",
    "iir_filter",
    "rotation_to_rpy",
    "rpy_to_rotation",
    "sim",
]
