"""The twin's simulator (``crates/sim``) from Python.

>>> from irb6 import sim
>>> sc = sim.Scenario.load("fig4_5")           # a built-in name, or a path to a TOML file
>>> sc.set("surface.stiffness_n_per_mm", 32.0)  # any field, re-validated by the simulator
>>> res = sim.run(sc)                           # GIL released during the run
>>> res["variants"][0]["traces"]["force_n"]     # (N,) float64, one sample per controller cycle
>>> res["metrics"]["variants"][0]["metrics"]["peak_force_n"]   # == the CLI's metrics.json

``run(..., out_dir=...)`` also writes what ``sim run`` writes (``metrics.json``, CSV traces,
PNG plots, the ``run.mcap`` recording) and returns their paths in ``res["files"]``. ``sweep`` runs many variations of a
scenario, serially or on a ``dask.distributed`` client (scenarios and results pickle).
"""

import json

from ._irb6 import (
    Scenario,
    ScenarioError,
    SimError,
    _law_config,
    _live_state_fields,
    _replay,
    _run_with_controller,
)

__all__ = [
    "Scenario",
    "ScenarioError",
    "SimError",
    "run",
    "sweep",
    "replay",
    "builtins",
    "live_state_fields",
    "law_config",
    "DEFAULT_MAX_STEP_MM",
    "ContactEnv",
    "ContactVectorEnv",
]

#: Largest change of the external setpoint ``XC`` per controller cycle the firmware accepts by
#: default, mm (0.5 mm per 4.9 ms: 100 mm/s).
DEFAULT_MAX_STEP_MM = 0.5


def live_state_fields():
    """The fields of the live state payload ``Irb6StateRecordV1`` in layout order (C layout,
    no padding): ``(name, "f64" | "u64" | "u32", count, description)`` — the firmware's record
    table (``firmware::StateRecord::FIELDS``) then the payload's own fields."""
    return _live_state_fields()


def builtins():
    """Names of the built-in scenarios (``crates/sim/scenarios``)."""
    return Scenario.builtins()


def run(scenario, seed=None, out_dir=None, record_bus=False, controller=None,
        max_step_mm=DEFAULT_MAX_STEP_MM):
    """Runs ``scenario`` (a ``Scenario`` or a built-in name / TOML path).

    ``record_bus=True`` (needs ``out_dir``; firmware scenarios) records every port access of
    the firmware in ``out_dir/run.mcap`` as ``sim run --record-bus`` does, for ``replay``.

    Returns the dict of ``Scenario.run`` plus ``metrics``: the parsed ``metrics_json`` (the
    same document the CLI writes to ``metrics.json``), and per variant its ``metrics`` dict.

    **Your controller in the loop** (``firmware_1dof`` scenarios, e.g. ``fig5_2``): with
    ``controller`` (a callable) the firmware runs its external-setpoint mode on the §5.1 axis
    -- sensing, tare, Butterworth, the joint-3 output, the limits and the whole supervisor as
    in the built-in mode -- and calls ``controller(obs)`` inside each controller cycle, after
    sensing; its return value (a float) is that cycle's ``XC`` on the axis ``X`` (mm,
    downwards from the home height, as the thesis's ``X``). ``obs`` is a dict: ``variant``,
    ``t_s``, ``dt_s``, ``force_filtered_n`` (the firmware's filtered pressing force, N),
    ``force_raw_n`` (tared, unfiltered), ``reference_force_n`` (the scenario's, its steps
    applied), ``xc_mm`` (the last accepted ``XC``; before the first, the start point),
    ``tool_mm`` and ``tool_velocity_mm_s`` (the tool point read back, on ``X``) and
    ``in_contact`` (filtered force at or above the variant's ``contact_on_n``). Traces,
    metrics and, with ``out_dir``, ``metrics.json``, the CSVs, the PNG plots and ``run.mcap``
    are those of a built-in run. The run holds the GIL (the callable needs it).

    A setpoint the firmware rejects -- non-finite (fault ``Controller``), a step above
    ``max_step_mm`` per cycle (``SpeedLimit``), out of joint 3's range or the workspace
    (``JointLimit`` / ``Workspace``) -- stops the robot as any fault does: that variant's
    traces end with the fault's cycle and ``res["variants"][i]["fault"]`` is a dict ``kind``
    (the firmware's ``FaultKind``), ``name``, ``value``, ``t_s``, ``message`` (``None`` when
    the variant ran to its end). An exception raised by ``controller`` (or a return value that
    is not a float) aborts the run: ``SimError`` naming the variant and time, chained to it
    (``__cause__``).
    """
    if not isinstance(scenario, Scenario):
        scenario = Scenario.load(str(scenario))
    if controller is not None:
        if record_bus:
            raise ValueError("record_bus=True is not available with a controller")
        res = _run_with_controller(
            scenario,
            controller,
            seed=seed,
            out_dir=None if out_dir is None else str(out_dir),
            max_step_mm=max_step_mm,
        )
    else:
        res = scenario.run(
            seed=seed, out_dir=None if out_dir is None else str(out_dir), record_bus=record_bus
        )
    res["metrics"] = json.loads(res["metrics_json"])
    for v, m in zip(res["variants"], res["metrics"]["variants"]):
        v["metrics"] = m["metrics"]
    return res


def law_config(scenario, variant=0):
    """The built-in §5.1 adaptive law of ``variant`` of a ``firmware_1dof`` scenario, as the
    firmware's own mode runs it: ``(AxisConfig, approach_speed_mm_s)`` (Euler integration,
    the force filter the identity since the firmware filters the force first). With
    ``ctrl = irb6.AxisController(cfg, x0_mm)`` (``x0_mm``: the first ``obs["xc_mm"]``),
    ``ctrl.step_tracking(obs["force_filtered_n"], x0_mm + speed * (obs["t_s"] + obs["dt_s"]),
    obs["dt_s"]).xc_mm`` is the built-in law's ``XC`` for ``run(controller=...)``."""
    if not isinstance(scenario, Scenario):
        scenario = Scenario.load(str(scenario))
    return _law_config(scenario, variant)


def replay(path, changes=None, scenario=None, out_dir=None):
    """Replays the bus recording ``path`` (the ``run.mcap`` of ``sim run --record-bus`` or of
    ``run(..., record_bus=True)``), as ``sim replay`` does: the firmware runs against the
    recorded port reads, without the plant (GIL released).

    ``scenario``: the scenario the recording ran (a ``Scenario``, a built-in name or a TOML
    path); default the built-in named in the recording.

    Without ``changes`` the writes and state records are checked bit for bit. Returns
    ``identical`` (bool), ``segments``, ``accesses``, ``records``, ``digests`` (per variant
    ``(StateDigest hex, records)``) and ``divergence``: ``None``, or the first divergence as a
    dict ``variant, kind ("startup" | "setup" | "cycle"), cycle, time_s, index, port,
    expected, actual`` (the first differing bus access of that segment; ``None`` if only state
    fields differ), ``fields`` (``"name: expected → actual"``), ``read`` (when only state fields
    differ: the recorded read the recorded state contradicts, a dict ``index, port, expected,
    actual`` — e.g. an altered JR3 A/D byte — or ``None``) and ``message``. A divergence is a
    result, not an exception.

    With ``changes`` (a dict ``{"controller.impedance": [1, 5, 3]}`` or a list of
    ``"PATH=VALUE"`` strings, as ``sim replay --set``): the what-if replay, OPEN LOOP (the
    plant does not react to the changed commands). Returns ``open_loop`` (True),
    ``identical``, ``first_differences`` (``(variant, cycle, t_s)``), ``misaligned``, and one
    entry per experiment cycle as numpy arrays: ``variant``, ``cycle``, ``t_s``,
    ``xc_mm_recorded`` / ``xc_mm_what_if`` ``(N, 3)``, ``velocity_word_recorded`` /
    ``velocity_word_what_if`` ``(N, 5)`` uint32, ``contact_z`` and ``differs`` (bool); with
    ``out_dir`` also ``what_if.csv``, ``what_if.png`` and ``what_if.md`` there (``files``).

    Bad input (a missing file, a recording without a bus trace, a chapter-4 scenario, a bad
    change) raises ``SimError`` / ``ScenarioError`` with the simulator's message.
    """
    return _replay(
        str(path),
        changes=changes,
        scenario=scenario,
        out_dir=None if out_dir is None else str(out_dir),
    )


def _run_changed(scenario, changes, seed):
    return run(scenario.replace(changes), seed=seed)


def sweep(scenario, changes, seed=None, client=None):
    """Runs ``scenario.replace(c)`` for every dict ``c`` in ``changes`` (dotted field paths,
    e.g. ``{"controller.omega_rad_s": 5.0}``) and returns the results in that order. With a
    ``dask.distributed.Client`` the runs are distributed over its workers (which need the
    ``irb6`` wheel installed); without, they run here one after the other."""
    if not isinstance(scenario, Scenario):
        scenario = Scenario.load(str(scenario))
    changes = [dict(c) for c in changes]
    for c in changes:
        scenario.replace(c)  # validate every change before distributing anything
    if client is None:
        return [_run_changed(scenario, c, seed) for c in changes]
    futures = client.map(_run_changed, [scenario] * len(changes), changes, seed=seed, pure=False)
    return client.gather(futures)


def __getattr__(name):
    # the Gymnasium environments import gymnasium only when asked for
    if name in ("ContactEnv", "ContactVectorEnv"):
        from . import env

        return getattr(env, name)
    raise AttributeError(f"module 'irb6.sim' has no attribute {name!r}")
