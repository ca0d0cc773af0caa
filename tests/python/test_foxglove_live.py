"""`sim run … --foxglove HOST:PORT` read by a real WebSocket client (PyPI `websockets`) speaking
the Foxglove WebSocket protocol: server info with the time/services/parameters capabilities,
channel and service advertisements, a subscription that delivers ≥ 200 `irb6.State` messages in
order (decoded with the advertised protobuf schema), the set-force service whose new reference
shows in the stream within 2 cycles, a rejected value that returns its reason, parameters, and
a second client at the same time.

Needs the `sim` binary: $SIM_BIN, else `cargo build --release -p sim` (honours CARGO_TARGET_DIR).
"""

import asyncio
import base64
import json
import re
import struct
import subprocess

import pytest

websockets = pytest.importorskip("websockets")
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory  # noqa: E402

from sim_cli import sim_bin  # noqa: E402

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]


def message_class(channel):
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


class Client:
    def __init__(self, ws):
        self.ws = ws
        self.info, self.channels, self.services, self.json = None, {}, {}, []
        self.binary = []

    async def pump_until(self, pred, timeout=20.0):
        """Reads frames until pred() holds."""
        loop = asyncio.get_running_loop()
        end = loop.time() + timeout
        while not pred():
            left = end - loop.time()
            assert left > 0, "timed out waiting on the server"
            frame = await asyncio.wait_for(self.ws.recv(), left)
            if isinstance(frame, bytes):
                self.binary.append(frame)
                continue
            m = json.loads(frame)
            op = m.get("op")
            if op == "serverInfo":
                self.info = m
            elif op == "advertise":
                for c in m["channels"]:
                    self.channels[c["topic"]] = c
            elif op == "advertiseServices":
                for s in m["services"]:
                    self.services[s["name"]] = s
            else:
                self.json.append(m)

    def states(self, sub_id, cls):
        out = []
        for f in self.binary:
            if f[0] == 0x01 and struct.unpack_from("<I", f, 1)[0] == sub_id:
                (t,) = struct.unpack_from("<Q", f, 5)
                out.append((t, cls.FromString(f[13:])))
        return out

    async def call(self, service, call_id, args):
        sid = self.services[service]["id"]
        enc = b"json"
        payload = json.dumps({"args": args}).encode()
        frame = struct.pack("<BIII", 0x02, sid, call_id, len(enc)) + enc + payload
        await self.ws.send(frame)
        reply = {}

        def done():
            for m in self.json:
                if m.get("op") == "serviceCallFailure" and m.get("callId") == call_id:
                    reply["error"] = m["message"]
            for f in self.binary:
                if f[0] == 0x03 and struct.unpack_from("<I", f, 5)[0] == call_id:
                    (n,) = struct.unpack_from("<I", f, 9)
                    reply["ok"] = json.loads(f[13 + n :])
            return bool(reply)

        await self.pump_until(done)
        return reply


@pytest.fixture()
def server():
    proc = subprocess.Popen(
        [sim_bin(), "run", "fig5_2", "--quiet", "--realtime", "1", "--foxglove", "127.0.0.1:0", "--out", "/tmp/irb6-fox-live"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stderr.readline()
    m = re.search(r"ws://([\d.]+):(\d+)", line)
    assert m, line
    yield f"ws://{m.group(1)}:{m.group(2)}"
    proc.kill()
    proc.wait()


def test_two_clients_stream_states_call_services_and_read_parameters(server):
    async def main():
        async with websockets.connect(server, subprotocols=SUBPROTOCOLS) as a, websockets.connect(
            server, subprotocols=SUBPROTOCOLS
        ) as b:
            ca, cb = Client(a), Client(b)
            topic = "/irb6/v0/state"
            await ca.pump_until(lambda: ca.info and topic in ca.channels and "set-force" in ca.services)
            assert {"time", "services", "parameters"} <= set(ca.info["capabilities"])
            assert set(ca.services) >= {"set-force", "set-force-axes", "set-impedance", "set-gains", "stop"}
            ch = ca.channels[topic]
            assert ch["encoding"] == "protobuf" and ch["schemaName"] == "irb6.State"
            cls = message_class(ch)
            await cb.pump_until(lambda: topic in cb.channels)
            for c, sub in ((a, 1), (b, 7)):
                cid = (ca if c is a else cb).channels[topic]["id"]
                await c.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": sub, "channelId": cid}]}))
            await ca.pump_until(lambda: len(ca.states(1, cls)) >= 200, timeout=30)
            got = ca.states(1, cls)
            seqs = [m.run_seq for _, m in got]
            assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), "in order, none lost"
            assert all(t2 > t1 for (t1, _), (t2, _) in zip(got, got[1:]))
            # log time = experiment time: the firmware clock minus its value at the first cycle
            off = round(got[0][1].time_s * 1e9) - got[0][0]
            assert off >= 0
            assert all(abs(round(m.time_s * 1e9) - t - off) <= 1 for t, m in got), "one time base"
            # the second client streams the same records
            await cb.pump_until(lambda: len(cb.states(7, cls)) >= 20)
            first_b = cb.states(7, cls)[0][1]
            assert first_b.run_seq in seqs or first_b.run_seq > seqs[-1]
            # set-force: the new reference within 2 cycles of the reply's effective_run_seq
            r = await ca.call("set-force", 41, ["30"])
            assert r["ok"]["accepted"] is True, r
            eff = r["ok"]["effective_run_seq"]
            await ca.pump_until(lambda: any(m.run_seq >= eff + 1 for _, m in ca.states(1, cls)))
            by_seq = {m.run_seq: m for _, m in ca.states(1, cls)}
            assert by_seq[eff].force_ref_n.z == 30.0 or by_seq[eff + 1].force_ref_n.z == 30.0
            assert by_seq[eff - 1].force_ref_n.z != 30.0
            # rejected values return their reason
            r = await ca.call("set-force", 42, ["nan"])
            assert "error" in r and "rejected" in r["error"] and "finite" in r["error"].lower(), r
            r = await ca.call("set-force", 43, ["1000"])
            assert "error" in r and "rejected" in r["error"], r
            r = await ca.call("set-force", 44, ["abc"])
            assert "error" in r and "abc" in r["error"], r
            # parameters: the running reference; a bad set keeps it and says why
            await a.send(json.dumps({"op": "getParameters", "parameterNames": [], "id": "g1"}))
            pv = lambda: [m for m in ca.json if m.get("op") == "parameterValues" and m.get("id") == "g1"]  # noqa: E731
            await ca.pump_until(lambda: pv())
            params = {p["name"]: p["value"] for p in pv()[0]["parameters"]}
            assert params["force_ref_n"][2] == 30.0
            assert set(params) == {"force_ref_n", "kp_mm_per_n", "kd_mm_s_per_n"}
            await a.send(json.dumps({"op": "setParameters", "parameters": [{"name": "kp_mm_per_n", "value": [1, 2, 3]}], "id": "s1"}))
            st = lambda: [m for m in ca.json if m.get("op") == "status" and "read-only" in m.get("message", "")]  # noqa: E731
            await ca.pump_until(lambda: st())
            # the time capability carries simulated time
            times = [struct.unpack_from("<Q", f, 1)[0] for f in ca.binary if f[0] == 0x02]
            assert times and max(times) <= round(got[-1][1].time_s * 1e9) + 10**9
        # both clients gone: the run goes on (the server still accepts a new client)
        async with websockets.connect(server, subprotocols=SUBPROTOCOLS) as c:
            cc = Client(c)
            await cc.pump_until(lambda: cc.info is not None)

    asyncio.run(main())


def test_the_live_clock_channel_stamps_each_cycle_with_the_wall_clock(server):
    # /irb6/live_clock (JSON): per cycle the state message's log time and the server's wall
    # clock as it sent it; the latency is our receive wall time minus that stamp
    import time

    async def main():
        async with websockets.connect(server, subprotocols=SUBPROTOCOLS) as a:
            c = Client(a)
            topic = "/irb6/live_clock"
            await c.pump_until(lambda: c.info and topic in c.channels and "/irb6/v0/state" in c.channels)
            ch = c.channels[topic]
            assert ch["encoding"] == "json" and ch["schemaName"] == "irb6.LiveClock"
            assert ch["schemaEncoding"] == "jsonschema"
            schema = json.loads(ch["schema"])
            assert set(schema["required"]) == {"sim_time_ns", "wall_time_ns", "run_seq", "variant"}
            state = c.channels["/irb6/v0/state"]
            cls = message_class(state)
            await a.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 3, "channelId": ch["id"]}, {"id": 4, "channelId": state["id"]}]}))
            got = []  # (log time, message, our receive wall ns)
            loop = asyncio.get_running_loop()
            end = loop.time() + 30
            while len(got) < 200:
                assert loop.time() < end, "timed out waiting on the clock channel"
                f = await asyncio.wait_for(a.recv(), end - loop.time())
                recv_ns = time.time_ns()
                if isinstance(f, bytes):
                    c.binary.append(f)
                    if f[0] == 0x01 and struct.unpack_from("<I", f, 1)[0] == 3:
                        (t,) = struct.unpack_from("<Q", f, 5)
                        got.append((t, json.loads(f[13:]), recv_ns))
            walls = [m["wall_time_ns"] for _, m, _ in got]
            assert all(b >= a for a, b in zip(walls, walls[1:])), "wall clock went backwards"
            for t, m, recv in got:
                assert m["sim_time_ns"] == t, "sim_time_ns is the message's log time"
                assert 0 <= recv - m["wall_time_ns"] <= 5 * 10**9, (recv, m)
            seqs = [m["run_seq"] for _, m, _ in got]
            assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), "one per cycle, in order"
            # the clock pairs with the state message of the same cycle (same log time)
            states = {m.run_seq: t for t, m in c.states(4, cls)}
            common = [m for _, m, _ in got if m["run_seq"] in states]
            assert common, "no state message of the same cycles"
            assert all(states[m["run_seq"]] == m["sim_time_ns"] for m in common)
            # paced at 1x: 200 cycles of 4.9 ms take about 1 s of wall time, not 0
            assert (walls[-1] - walls[0]) * 1e-9 > 0.5

    asyncio.run(main())
