"""run.mcap read by the PyPI `mcap` reader (an implementation independent of the Rust writer):
every channel's message count equals the run's cycles (the CSV traces; the 3-D channels of the
firmware scenarios at their documented decimated rates), every protobuf message decodes with
its channel's schema (PyPI `mcap-protobuf-support`), every JSON message validates against
its channel's JSON schema (`jsonschema`), log times increase per channel
(strictly for the state; events of one cycle share its time), chunks are uncompressed, the summary
and the metadata records are there.

Needs the `sim` binary: $SIM_BIN, else `cargo build --release -p sim` (honours CARGO_TARGET_DIR).
"""

import csv
import json
import math
import subprocess
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from sim_cli import sim_bin

ROOT = Path(__file__).resolve().parents[2]
# chapter 4 (no firmware), §5.1 firmware 1-DOF (two variants), §5.2 firmware 3-axis
SCENARIOS = {"fig4_4": "ForceZ1Dof", "fig5_2": "ForceZ1Dof", "fig5_5": "Force3Axis"}




@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    exe = sim_bin()
    out = {}
    for name in SCENARIOS:
        d = tmp_path_factory.mktemp(name)
        subprocess.run([exe, "run", name, "--quiet", "--seed", "5", "--out", str(d)], check=True)
        out[name] = d
    return out


def csv_rows(d):
    rows = {}
    for p in sorted(d.glob("trace_*.csv")):
        i = int(p.name.split("_")[1])
        with p.open() as f:
            rows[i] = list(csv.DictReader(f))
    return rows


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_channel_counts_validates_and_is_monotonic(runs, name):
    d = runs[name]
    rows = csv_rows(d)
    assert rows, "the run wrote its CSV traces"
    with (d / "run.mcap").open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.chunk_indexes and all(c.compression == "" for c in summary.chunk_indexes)
        topics = {c.topic for c in summary.channels.values()}
        kinds = ("state", "log", "wrench")
        if name != "fig4_4":
            kinds += ("tf", "scene", "joints", "force")
        expected = {f"/irb6/v{i}/{k}" for i in rows for k in kinds}
        if name != "fig4_4":
            expected.add("/robot_description")
        assert topics == expected
        schema_names = {s.name for s in summary.schemas.values()}
        if name != "fig4_4":
            assert {"foxglove.FrameTransforms", "foxglove.SceneUpdate"} <= schema_names
        validators = {}
        for sid, s in summary.schemas.items():
            if s.encoding == "jsonschema":
                schema = json.loads(s.data)
                jsonschema.Draft202012Validator.check_schema(schema)
                validators[sid] = jsonschema.Draft202012Validator(schema)
            else:
                assert s.encoding == "protobuf", s.encoding
        decoders = DecoderFactory()
        counts, last_time, last_seq, msgs = {}, {}, {}, {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "json":
                doc = json.loads(message.data)
                v = validators[channel.schema_id]
                if not v.is_valid(doc):
                    pytest.fail(f"{channel.topic}: {next(v.iter_errors(doc)).message}")
            else:
                assert channel.message_encoding == "protobuf"
                doc = to_py(decoders.decoder_for("protobuf", schema)(message.data))
            t = channel.topic
            # state: strictly increasing; log: never decreasing (events of one cycle share its time)
            if t.endswith("/state"):
                assert message.log_time > last_time.get(t, -1), t
            else:
                assert message.log_time >= last_time.get(t, -1), t
            assert message.sequence == last_seq.get(t, -1) + 1, t
            last_time[t], last_seq[t] = message.log_time, message.sequence
            counts[t] = counts.get(t, 0) + 1
            msgs.setdefault(t, []).append(doc)
        assert sum(counts.values()) == summary.statistics.message_count
        for i, r in rows.items():
            state = msgs[f"/irb6/v{i}/state"]
            assert counts[f"/irb6/v{i}/state"] == len(r), "one state message per cycle"
            # the recorded values are the run's: f and e of the 1-DOF axis (z), the flag
            # (the 3-axis trace turns z into the 1-DOF form: compared through the time only)
            for k in range(0, len(r), max(1, len(r) // 50)):
                if SCENARIOS[name] == "Force3Axis":
                    assert state[k]["variant"] == i
                    continue
                assert state[k]["f_mm"]["z"] == pytest.approx(float(r[k]["f_mm"]), rel=1e-12, abs=1e-12)
                assert state[k]["e_n"]["z"] == pytest.approx(float(r[k]["e_n"]), rel=1e-12, abs=1e-12)
                assert state[k]["contact_z"] == int(r[k]["in_contact"])
                assert state[k]["variant"] == i
            assert all(math.isfinite(s["f_mm"]["z"]) for s in state), "no non-finite values"
            check_absent_fields(summary, i, state, chapter4=name == "fig4_4")
            logs = [m["message"] for m in msgs[f"/irb6/v{i}/log"]]
            assert logs[0].startswith(f"variant {i} starts in mode {SCENARIOS[name]} (t = 0 s is"), logs
            assert any(m.startswith("contact z made") for m in logs), logs
            assert logs[-1] == f"variant {i} finished"
        if name != "fig4_4":
            check_3d(msgs, rows, name)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["irb6_run"]["scenario"] == name
        assert meta["irb6_run"]["seed"] == "5"
        assert json.loads(meta["irb6_run"]["variants"]) and len(json.loads(meta["irb6_run"]["variants"])) == len(rows)
        assert int(meta["irb6_recording"]["state_messages"]) == sum(len(r) for r in rows.values())
        # the writer's timing (how often the loop waited for it) is not part of the run
        assert "queue_full_waits" not in meta["irb6_recording"]


# what the chapter-4 model has no counterpart for (experiments::chapter4_model::ABSENT_FIELDS)
CHAPTER4_ABSENT = {
    "q_rad", "motor_deg", "rpy_rad", "motor_rate_cmd_deg_s", "manipulability", "compute_time_s",
    "period_measured_s", "faults_total", "fault_bits", "new_fault_bits", "velocity_word",
    "lm628_status", "dio_inputs", "compute_ticks",
}


def check_absent_fields(summary, i, state, chapter4):
    """A chapter-4 state channel names the fields it leaves out, and they read back empty (an
    array), unset (a vector of named components) or 0; every other array has its full length
    and every other vector all its components. A firmware channel leaves none out."""
    ch = next(c for c in summary.channels.values() if c.topic == f"/irb6/v{i}/state")
    absent = set(filter(None, ch.metadata.get("absent_fields", "").split(",")))
    assert absent == (CHAPTER4_ABSENT if chapter4 else set()), absent
    lengths = {"q_rad": 5, "motor_deg": 5, "motor_target_deg": 5, "velocity_word": 5,
               "lm628_status": 5}
    vectors = {"x_mm": {"x", "y", "z"}, "rpy_rad": {"x", "y", "z"},
               "force_n": {"fx", "fy", "fz", "mz"}}
    for s in state[:: max(1, len(state) // 20)]:
        for k, n in lengths.items():
            assert len(s[k]) == (0 if k in absent else n), (k, s[k])
        for k, names in vectors.items():
            assert (s[k] is None) if k in absent else (set(s[k]) == names), (k, s[k])
        for k in absent - lengths.keys() - vectors.keys():
            assert s[k] == ([] if isinstance(s[k], list) else 0), (k, s[k])


def to_py(m):
    """A decoded protobuf message as plain Python (every declared field, defaults included;
    an unset sub-message is None)."""
    out = {}
    for f in m.DESCRIPTOR.fields:
        v = getattr(m, f.name)
        repeated = f.is_repeated if hasattr(f, "is_repeated") else f.label == f.LABEL_REPEATED
        if f.type == f.TYPE_MESSAGE:
            if repeated:
                out[f.name] = [to_py(x) for x in v]
            else:
                out[f.name] = to_py(v) if m.HasField(f.name) else None
        elif repeated:
            out[f.name] = list(v)
        else:
            out[f.name] = v
    return out


def quat_rot(q):
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def compose(tfs):
    """world -> tool: p = R_acc t + p_acc, R_acc = R_acc R (plain Python, no Rust code)."""
    r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    p = [0.0, 0.0, 0.0]
    for t in tfs:
        tr = [t["translation"][k] for k in "xyz"]
        p = [p[i] + sum(r[i][k] * tr[k] for k in range(3)) for i in range(3)]
        rq = quat_rot(t["rotation"])
        r = [[sum(r[i][k] * rq[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return p


def check_3d(msgs, rows, name):
    """FrameTransforms every n-th cycle (n = round(1 / (30 Hz dt))), a scene about once a
    second, the frame chain world -> base_link -> link1..link5 -> tool, and the composed tool
    frame on the recorded tool position x_mm of the same cycle."""
    for i, r in rows.items():
        state = msgs[f"/irb6/v{i}/state"]
        dt = state[1]["time_s"] - state[0]["time_s"]
        n = max(1, round(1 / (30 * dt)))
        tf = msgs[f"/irb6/v{i}/tf"]
        assert len(tf) == math.ceil(len(r) / n), (len(tf), len(r), n)
        scene_every = math.ceil(round(1 / dt) / n) * n
        scene = msgs[f"/irb6/v{i}/scene"]
        assert len(scene) == math.ceil(len(r) / scene_every)
        names = ["base_link", "link1", "link2", "link3", "link4", "link5", "tool"]
        chain = [("world", f"v{i}/base_link")] + [
            (f"v{i}/{a}", f"v{i}/{b}") for a, b in zip(names, names[1:])
        ]
        worst = 0.0
        for k, m in enumerate(tf):
            ts = m["transforms"]
            assert [(t["parent_frame_id"], t["child_frame_id"]) for t in ts] == chain
            for t in ts:
                q = t["rotation"]
                assert abs(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2 - 1) < 1e-12
            st = state[k * n]
            stamp = ts[0]["timestamp"]
            # stamps are experiment time: the firmware clock minus its value at the first cycle
            t_exp_ns = (st["time_s"] - state[0]["time_s"]) * 1e9
            assert abs(stamp["seconds"] * 10**9 + stamp["nanos"] - t_exp_ns) <= 1
            p = compose(ts)
            for a in range(3):
                worst = max(worst, abs(p[a] * 1000 - st["x_mm"]["xyz"[a]]))
        assert worst < 1e-6, f"composed tool frame vs recorded x_mm: {worst} mm"
        # the table: its top face (cube centre + half thickness along its z axis) touches the
        # composed tool point while the run is in contact
        cube = scene[-1]["entities"][-1]["cubes"][0]
        rz = quat_rot(cube["pose"]["orientation"])
        normal = [rz[i][2] for i in range(3)]
        top = [cube["pose"]["position"][k] + normal[i] * cube["size"]["z"] / 2 for i, k in enumerate("xyz")]
        last = max(k for k in range(len(tf)) if state[k * n]["contact_z"] == 1)
        p = compose(tf[last]["transforms"])
        gap_mm = 1000 * sum(normal[a] * (p[a] - top[a]) for a in range(3))
        assert abs(gap_mm) < 3.0, f"tool {gap_mm} mm from the table in contact"
        ids = [e["id"] for e in scene[0]["entities"]]
        assert ids == ["link1", "link2", "link3", "link4", "link5", "tool", "surface"], ids
        surf = scene[0]["entities"][-1]
        assert surf["frame_id"] == "world" and not surf["frame_locked"]
        assert all(e["frame_locked"] for e in scene[0]["entities"][:-1])
