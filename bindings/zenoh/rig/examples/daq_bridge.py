"""A lab's DAQ bridge for the inchworm rig protocol (bindings/zenoh/README.md, "The robot rig").

It is the rig: it takes commands on ``inchworm/v1/robot/<id>/cmd``, acknowledges them, writes
each ramp sample to the power converters' analog inputs through a National Instruments DAQ
(``nidaqmx``; volts divided by the converters' gain), publishes a camera frame per sample on
``…/vision`` and a report on ``…/done``, a heartbeat at 10 Hz, and answers ``info``, ``frame``
and ``reset``. The camera is the lab's: replace ``Camera.frame``. With ``--dry-run`` nothing is
written: each DAQ write is printed as ``ao <seq> <k> v1 … v5`` (DAQ volts) and the camera
reports a flat strip, so the bridge runs against real rig traffic without hardware.

It stops safely on its own when its controller goes: when the driving controller's liveliness
token ``…/controller/<sender>`` disappears (its process died, its link dropped) or it sends no
command for ``--controller-timeout-s`` after a ramp (hung), while any output is non-zero, it
ramps the outputs to 0 V at ``--safe-stop-slew`` (one write per camera period, printed as
``ao safe <k> …`` in a dry run), publishes a fault naming the cause on ``…/fault`` (and prints
``fault <field> <message>``), and refuses commands until a ``reset``.

    python daq_bridge.py --id bench --listen tcp/127.0.0.1:7448 --gain 200 --dry-run
    inchworm replay --robot zenoh:bench@tcp/127.0.0.1:7448 --cycles 2 --log s.mcap
"""

import argparse
import json
import math
import struct
import sys
import threading
import time

import zenoh

MAGIC, VERSION = b"IWRP", 1
FLAG_REPLY, FLAG_ERROR = 1, 2
F64, U64, U8, JSON = 6, 4, 1, 7
# Section roles of the rig protocol (rig/src/protocol.rs).
TARGET, RAMP, TIMES, POSE, POINTS, VOLTAGES, PROGRESS, REPORT, STATE, ERROR, BACK_X = 1, 2, 5, 6, 7, 8, 9, 11, 13, 14, 15
ACK, FRAME, DONE, HEARTBEAT, FAULT = 65, 66, 67, 68, 69


def encode(kind, flags, request_id, group_id, sections):
    """A frame: the 40-byte header, then (role, dtype, dims, raw bytes) sections, 8-byte aligned."""
    out = bytearray(MAGIC + struct.pack("<HBBQQQIHH", VERSION, kind, flags, request_id, group_id, 0, 0, len(sections), 0))
    for role, dtype, dims, data in sections:
        out += struct.pack("<BBBB", role, dtype, len(dims), 0) + struct.pack(f"<{len(dims)}I", *dims)
        out += b"\0" * (-len(out) % 8) + data
        out += b"\0" * (-len(out) % 8)
    return bytes(out)


def f64s(role, values, dims=None):
    return (role, F64, dims or [len(values)], struct.pack(f"<{len(values)}d", *values))


def decode(payload):
    """Header fields (kind, flags, request id, group id, sender) and {role: (dtype, dims, bytes)};
    ValueError on anything malformed."""
    if len(payload) < 40 or payload[:4] != MAGIC:
        raise ValueError("not an inchworm frame")
    version, kind, flags, request_id, group_id, sender, _, count, _ = struct.unpack_from("<HBBQQQIHH", payload, 4)
    if version != VERSION:
        raise ValueError(f"protocol version {version}")
    pos, sections = 40, {}
    for _ in range(count):
        role, dtype, ndim, _ = struct.unpack_from("<BBBB", payload, pos)
        dims = struct.unpack_from(f"<{ndim}I", payload, pos + 4)
        pos += 4 + 4 * ndim
        pos += -pos % 8
        size = {F64: 8, U64: 8, U8: 1, JSON: 1}.get(dtype, 4)
        n = size
        for d in dims:
            n *= d
        sections[role] = (dtype, dims, payload[pos : pos + n])
        pos += n + (-n % 8)
    if pos != len(payload):
        raise ValueError("trailing bytes")
    return kind, flags, request_id, group_id, sender, sections


def error_frame(kind, request_id, code, field, message):
    text = json.dumps({"code": code, "field": field, "message": message}).encode()
    return encode(kind, FLAG_REPLY | FLAG_ERROR, request_id, 0, [(ERROR, JSON, [len(text)], text)])


class Daq:
    """The converters' inputs: nidaqmx analog outputs, or printed in a dry run."""

    def __init__(self, channels, gain, dry_run):
        self.gain, self.dry_run, self.task = gain, dry_run, None
        if not dry_run:
            import nidaqmx  # only needed on the rig

            self.task = nidaqmx.Task()
            self.task.ao_channels.add_ao_voltage_chan(channels, min_val=-10.0, max_val=10.0)

    def write(self, seq, k, volts):
        daq = [v / self.gain for v in volts]
        if any(abs(v) > 10.0 for v in daq):
            raise ValueError(f"{volts} V need more than ±10 V at the DAQ with gain {self.gain}")
        if self.dry_run:
            print("ao", seq, k, " ".join(f"{v:.6f}" for v in daq), flush=True)
        else:
            self.task.write(daq, auto_start=True)


class Camera:
    """The lab's vision pipeline goes here: return (back_x m, [(x, y) m body frame])."""

    def __init__(self, length_m):
        self.length_m = length_m

    def frame(self):
        n = 41
        return 0.0, [(self.length_m * i / (n - 1), 0.0) for i in range(n)]


class Bridge:
    def __init__(self, args, session):
        self.a, self.session = args, session
        self.daq = Daq(args.channels, args.gain, args.dry_run)
        self.camera = Camera(args.length_m)
        self.voltages, self.number, self.t, self.last_done = [0.0] * 5, 0, 0.0, 0
        key = f"inchworm/v1/robot/{args.id}"
        topics = ("ack", "vision", "done", "heartbeat", "fault")
        self.pub = {t: session.declare_publisher(f"{key}/{t}") for t in topics}
        self.lock = threading.Lock()
        # The controller watch: who drives, whether its token went, when it was last heard.
        self.driver, self.driver_gone, self.busy, self.heard = None, False, False, time.monotonic()
        self.stopped = None  # the fault of a safe stop, until a reset

    def frame_bytes(self, command, fraction, phase, flags=0):
        back_x, points = self.camera.frame()
        flat = [c for p in points for c in p]
        sections = [
            f64s(TIMES, [self.t, self.t]),
            f64s(POSE, [back_x, back_x + points[-1][0]]),
            f64s(POINTS, flat, [len(points), 2]),
            f64s(VOLTAGES, self.voltages),
            f64s(PROGRESS, [fraction, float(phase)]),
        ]
        return encode(FRAME, flags, self.number, command, sections)

    def on_command(self, sample):
        payload = bytes(sample.payload.to_bytes())
        try:
            kind, _, seq, _, sender, s = decode(payload)
            target = list(struct.unpack(f"<{len(s[TARGET][2]) // 8}d", s[TARGET][2]))
            samples, phase = struct.unpack("<2Q", s[RAMP][2])
        except (ValueError, KeyError, struct.error) as e:
            self.pub["ack"].put(error_frame(ACK, 0, "malformed", "command", str(e)))
            return
        lo, hi = self.a.limits
        if len(target) != 5 or any(not (lo <= v <= hi) for v in target):
            self.pub["ack"].put(error_frame(ACK, seq, "invalid_argument", "command.target", f"{target} V"))
            return
        with self.lock:
            if self.stopped:
                field, message = self.stopped
                refusal = f"the rig stopped on its own ({message}); reset it to drive it again"
                self.pub["ack"].put(error_frame(ACK, seq, "timeout", field, refusal))
                return
            if sender != self.driver:
                self.driver, self.driver_gone = sender, False
            self.busy = True
            self.pub["ack"].put(encode(ACK, FLAG_REPLY, seq, 0, []))
            n, start = samples or self.a.default_samples, list(self.voltages)
            for k in range(1, n + 1):
                self.voltages = [s0 + k / n * (t - s0) for s0, t in zip(start, target)]
                self.daq.write(seq, k, self.voltages)
                self.t += 1.0 / self.a.frame_rate_hz
                self.number += 1
                self.pub["vision"].put(self.frame_bytes(seq, k / n, phase))
            report = f64s(REPORT, [0.0, 0.0, float("nan"), 0.0, 0.0, 0.0])
            self.pub["done"].put(encode(DONE, FLAG_REPLY, seq, 0, [report]))
            self.last_done = seq
            self.busy, self.heard = False, time.monotonic()

    def on_token(self, sample):
        """A controller's liveliness token came or went."""
        hex_id = str(sample.key_expr).rsplit("/", 1)[-1]
        if sample.kind == zenoh.SampleKind.DELETE and len(hex_id) == 16 and int(hex_id, 16) == self.driver:
            self.driver_gone = True

    def stop_cause(self):
        """Why the outputs must go to 0 V now: (fault field, message), or None."""
        if self.driver is None or self.stopped or all(v == 0.0 for v in self.voltages):
            return None
        if self.driver_gone:
            return "controller.liveliness", f"controller {self.driver:016x} went away (its liveliness token disappeared)"
        silent = time.monotonic() - self.heard
        if not self.busy and silent > self.a.controller_timeout_s:
            return "controller.commands", f"controller {self.driver:016x} sent no command for {silent:.2f} s (silent or hung)"
        return None

    def safe_stop(self, field, cause):
        """Ramps the outputs to 0 V at the safe-stop slew, one write per camera period."""
        start = list(self.voltages)
        widest = max(abs(v) for v in start)
        n = max(1, math.ceil(widest * self.a.frame_rate_hz / self.a.safe_stop_slew * (1 - 1e-12)))
        for k in range(1, n + 1):
            self.voltages = [v * (1 - k / n) for v in start]
            self.daq.write("safe", k, self.voltages)
            self.t += 1.0 / self.a.frame_rate_hz
            self.number += 1
            self.pub["vision"].put(self.frame_bytes(0, k / n, 0))
            time.sleep(1.0 / self.a.frame_rate_hz)
        message = f"{cause}: ramped from {widest:.0f} V to 0 V at {self.a.safe_stop_slew:.0f} V/s in {n} writes"
        self.stopped, self.driver = (field, message), None
        print("fault", field, message, file=sys.stdout if self.a.dry_run else sys.stderr, flush=True)
        self.pub["fault"].put(error_frame(FAULT, 0, "timeout", field, message))

    def watch(self, stop):
        """Checks on the controller every 10 ms."""
        while not stop.wait(0.01):
            with self.lock:
                cause = self.stop_cause()
                if cause:
                    self.safe_stop(*cause)

    def on_query(self, query):
        topic = str(query.key_expr).rsplit("/", 1)[-1]
        with self.lock:
            if topic == "info":
                info = {
                    "protocol": VERSION, "software": "daq_bridge.py", "id": self.a.id, "actuators": 5,
                    "limits_v": list(self.a.limits), "length_m": self.a.length_m, "thickness_m": self.a.thickness_m,
                    "frame_rate_hz": self.a.frame_rate_hz, "default_samples": self.a.default_samples,
                    "slew_limit_v_per_s": None,
                }
                query.reply(query.key_expr, json.dumps(info).encode())
            elif topic == "reset":
                self.voltages, self.t, self.stopped, self.driver = [0.0] * 5, 0.0, None, None
                self.daq.write(0, 0, self.voltages)
                query.reply(query.key_expr, self.frame_bytes(0, 1.0, 0, FLAG_REPLY))
            else:
                query.reply(query.key_expr, self.frame_bytes(0, 1.0, 0, FLAG_REPLY))

    def heartbeat(self, stop):
        count = 0
        while not stop.is_set():
            count += 1
            state = (STATE, U64, [2], struct.pack("<2Q", self.last_done, int(self.stopped is not None)))
            self.pub["heartbeat"].put(encode(HEARTBEAT, 0, count, 0, [f64s(TIMES, [self.t, self.t]), state]))
            stop.wait(0.1)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--id", default="bench")
    p.add_argument("--listen", default="tcp/127.0.0.1:7448")
    p.add_argument("--channels", default="Dev1/ao0:4", help="the DAQ's analog outputs, one per actuator")
    p.add_argument("--gain", type=float, default=200.0, help="the converters' gain (V out per V in)")
    p.add_argument("--limits", type=float, nargs=2, default=(-1500.0, 1500.0), metavar=("MIN_V", "MAX_V"))
    p.add_argument("--length-m", type=float, default=0.05)
    p.add_argument("--thickness-m", type=float, default=0.001)
    p.add_argument("--frame-rate-hz", type=float, default=20.0)
    p.add_argument("--default-samples", type=int, default=8)
    p.add_argument("--controller-timeout-s", type=float, default=1.0,
                   help="silence of the controller after a ramp beyond which the outputs ramp to 0 V")
    p.add_argument("--safe-stop-slew", type=float, default=5000.0, metavar="V_PER_S",
                   help="the slew of the ramp to 0 V when the controller goes")
    p.add_argument("--dry-run", action="store_true", help="print the DAQ writes instead of making them")
    a = p.parse_args(argv)
    for name, value in (("--controller-timeout-s", a.controller_timeout_s), ("--safe-stop-slew", a.safe_stop_slew)):
        if not (math.isfinite(value) and value > 0):
            p.error(f"{name} {value} must be a positive number")
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("listen/endpoints", json.dumps([a.listen]))
    conf.insert_json5("connect/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    session = zenoh.open(conf)
    bridge = Bridge(a, session)
    key = f"inchworm/v1/robot/{a.id}"
    keep = [session.declare_subscriber(f"{key}/cmd", bridge.on_command)]
    keep += [session.declare_queryable(f"{key}/{t}", bridge.on_query) for t in ("info", "frame", "reset")]
    keep.append(session.liveliness().declare_subscriber(f"{key}/controller/*", bridge.on_token))
    stop = threading.Event()
    threading.Thread(target=bridge.heartbeat, args=(stop,), daemon=True).start()
    threading.Thread(target=bridge.watch, args=(stop,), daemon=True).start()
    token = session.liveliness().declare_token(f"{key}/alive")
    print("ready", a.listen, flush=True)
    try:
        sys.stdin.read()  # runs until its input closes (or Ctrl-C)
    except KeyboardInterrupt:
        pass
    stop.set()
    token.undeclare()
    del keep
    session.close()


if __name__ == "__main__":
    main()
