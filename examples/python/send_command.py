"""Send a command to a running `sim run NAME --live SERVICE` from Python (PyPI `iceoryx2`).

    python examples/python/send_command.py irb6/demo set-force 30
    python examples/python/send_command.py irb6/demo set-impedance z 1 5 3
    python examples/python/send_command.py irb6/demo stop abrupt

The request/response types mirror `Irb6CommandV1` / `Irb6CommandReplyV1` of
crates/sim/src/command/protocol.rs (layout in crates/sim/README.md); the service is `SERVICE/cmd`
(request-response) with the run's QoS. Exit code 0 accepted, 3 rejected, 1 no reply.
"""

import argparse
import ctypes
import os
import sys
import time

import iceoryx2 as iox2

F64, U64, U32, U8 = ctypes.c_double, ctypes.c_uint64, ctypes.c_uint32, ctypes.c_uint8

KINDS = {"set-force": 1, "set-force-axes": 2, "set-impedance": 3, "set-gains": 4, "stop": 5}
AXES = {"x": 0, "y": 1, "z": 2}
STOPS = {"smooth": 0, "abrupt": 1, "motor-off": 2}


class Irb6CommandV1(ctypes.Structure):
    """Mirror of sim::remote::Irb6CommandV1 (96 bytes)."""

    _fields_ = [("seq", U64), ("kind", U32), ("arg", U32), ("values", F64 * 10)]

    @staticmethod
    def type_name() -> str:
        return "Irb6CommandV1"


class Irb6CommandReplyV1(ctypes.Structure):
    """Mirror of sim::remote::Irb6CommandReplyV1 (248 bytes)."""

    _fields_ = [
        ("seq", U64),
        ("received_run_seq", U64),
        ("effective_run_seq", U64),
        ("effective_index", U64),
        ("value", F64),
        ("min", F64),
        ("max", F64),
        ("status", U32),
        ("reason", U32),
        ("kind", U32),
        ("variant", U32),
        ("message", U8 * 176),
    ]

    @staticmethod
    def type_name() -> str:
        return "Irb6CommandReplyV1"

    def text(self) -> str:
        return bytes(self.message).split(b"\0", 1)[0].decode("utf-8", "replace")


def command(words, seq=1) -> Irb6CommandV1:
    """`["set-force", "30"]` etc. (as `sim command`) → a request."""
    verb, rest = words[0], list(words[1:])
    c = Irb6CommandV1(seq=seq, kind=KINDS[verb])
    if verb in ("set-impedance", "set-gains"):
        c.arg = AXES[rest.pop(0)]
    if verb == "stop":
        c.arg = STOPS[rest[0] if rest else "smooth"]
        rest = []
    for i, w in enumerate(rest):
        c.values[i] = float(w)
    return c


class CommandClient:
    """A client of `SERVICE/cmd` with the run's QoS (the run creates the service)."""

    def __init__(self, service: str):
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
        self.service = (
            self.node.service_builder(iox2.ServiceName.new(service + "/cmd"))
            .request_response(Irb6CommandV1, Irb6CommandReplyV1)
            .enable_safe_overflow_for_requests(True)
            .enable_safe_overflow_for_responses(True)
            .max_active_requests_per_client(4)
            .max_response_buffer_size(2)
            .max_clients(8)
            .max_servers(1)
            .open()
        )
        self.client = self.service.client_builder().create()

    def send(self, req: Irb6CommandV1, timeout_s: float = 10.0):
        """Sends `req`; the reply (a copy) or None after `timeout_s`."""
        pending = self.client.send_copy(req)
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            r = pending.receive()
            if r is not None:
                reply = Irb6CommandReplyV1()
                ctypes.memmove(ctypes.byref(reply), ctypes.addressof(r.payload().contents), ctypes.sizeof(reply))
                return reply
            time.sleep(0.001)
        return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("service")
    ap.add_argument("words", nargs=argparse.REMAINDER, help="set-force F | set-force-axes FX FY FZ | ...")
    ap.add_argument("--timeout", type=float, default=10.0)
    a = ap.parse_args(argv)
    reply = CommandClient(a.service).send(command(a.words, seq=os.getpid()), a.timeout)
    if reply is None:
        print("no reply", file=sys.stderr)
        return 1
    print(reply.text())
    print(
        f"status={'accepted' if reply.status == 0 else 'rejected'} reason={reply.reason} "
        f"effective_run_seq={reply.effective_run_seq} effective_index={reply.effective_index}"
    )
    return 0 if reply.status == 0 else 3


if __name__ == "__main__":
    sys.exit(main())
