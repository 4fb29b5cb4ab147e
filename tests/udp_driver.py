#!/usr/bin/env python3
"""A driver-side bridge for the emns UDP protocol, written from docs/protocol.md alone.

It plays the lab's side of both links for one CI test: the driver (commands in, statuses out,
with the duties of §2.4: newer sequence numbers only, clamping, enable, the command timeout)
and a motion-capture source sending frames of fixed poses (§3). No physics: the "measured"
currents follow the applied set-points. At the end it writes a JSON report of what it saw.

    python3 tests/udp_driver.py --port 0 --mocap-to 127.0.0.1:PORT --coils 8 \
        --bodies 1,2 --tilt-deg 1.0 --limit-a 16 --duration 6 --report out.json --port-file F

Standard library only.
"""
import argparse
import json
import math
import socket
import struct
import time

# --- CRC-32C (Castagnoli), reflected polynomial 0x82F63B78, init/xorout 0xFFFFFFFF (§1) ---
_TABLE = []
for _i in range(256):
    _c = _i
    for _ in range(8):
        _c = (_c >> 1) ^ 0x82F63B78 if _c & 1 else _c >> 1
    _TABLE.append(_c)


def crc32c(data: bytes) -> int:
    c = 0xFFFFFFFF
    for b in data:
        c = _TABLE[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


assert crc32c(b"123456789") == 0xE3069283

MAGIC = b"EMNS"
VERSION = 1
HEADER = struct.Struct("<4sBBHQQQ")  # magic, version, kind, length, seq, stamp_ns, sent_ns
KIND_COMMAND, KIND_STATUS, KIND_FRAME, KIND_RELEASE = 1, 2, 3, 4
FAULT_CLAMPED, FAULT_TIMEOUT = 1 << 2, 1 << 3
FLAG_ENABLE, FLAG_END = 1 << 0, 1 << 1


def packet(kind: int, seq: int, stamp_ns: int, payload: bytes) -> bytes:
    length = HEADER.size + len(payload) + 4
    body = HEADER.pack(MAGIC, VERSION, kind, length, seq, stamp_ns, time.time_ns()) + payload
    return body + struct.pack("<I", crc32c(body))


def parse(d: bytes):
    """(kind, seq, stamp_ns, payload) or None when §1 says drop it."""
    if len(d) < HEADER.size + 4:
        return None
    magic, version, kind, length, seq, stamp_ns, _sent = HEADER.unpack_from(d)
    if magic != MAGIC or version != VERSION or length != len(d):
        return None
    if struct.unpack_from("<I", d, len(d) - 4)[0] != crc32c(d[:-4]):
        return None
    return kind, seq, stamp_ns, d[HEADER.size:-4]


def upright_tilted(tilt_rad: float):
    """Quaternion (w, x, y, z): upright is (0, 1, 0, 0) (§3.2); then `tilt` about world y."""
    # q = R_y(tilt) * R_x(pi)
    cy, sy = math.cos(tilt_rad / 2), math.sin(tilt_rad / 2)
    # R_x(pi) = (0, 1, 0, 0); product (cy, 0, sy, 0) * (0, 1, 0, 0)
    return (0.0, cy, 0.0, -sy)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, default=0)
    ap.add_argument("--port-file")
    ap.add_argument("--mocap-to", required=True)
    ap.add_argument("--coils", type=int, default=8)
    ap.add_argument("--bodies", default="1,2")
    ap.add_argument("--tilt-deg", type=float, default=1.0)
    ap.add_argument("--limit-a", type=float, default=16.0)
    ap.add_argument("--timeout-ms", type=float, default=50.0)
    ap.add_argument("--rate-hz", type=float, default=200.0)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--report", required=True)
    a = ap.parse_args()

    drv = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    drv.bind(("127.0.0.1", a.port))
    drv.setblocking(False)
    if a.port_file:
        with open(a.port_file, "w") as f:
            f.write(str(drv.getsockname()[1]))
    host, port = a.mocap_to.rsplit(":", 1)
    mocap_to = (host, int(port))
    mocap = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    bodies = [int(b) for b in a.bodies.split(",")]
    q_act = upright_tilted(math.radians(a.tilt_deg))
    q_pend = upright_tilted(0.0)

    applied_seq = 0
    outputs = [0.0] * a.coils
    enabled = False
    faults = 0
    heartbeat = 0
    peer = None
    ended = False
    last_cmd = None
    last_status = 0.0
    frame_no = 0
    next_frame = time.monotonic()
    rep = {"commands": 0, "dropped_old": 0, "rejected": 0, "releases": [], "timeouts": [],
           "max_abs_current_a": 0.0, "seq_increasing": True, "last_enable": None,
           "last_currents": None, "frames_sent": 0, "timeout_ms_seen": None,
           "sessions": 0, "ended": False, "max_gap_ms": 0.0, "first_enable_seq": None}
    end = time.monotonic() + a.duration
    while time.monotonic() < end:
        now = time.monotonic()
        while True:
            try:
                d, src = drv.recvfrom(2048)
            except BlockingIOError:
                break
            p = parse(d)
            if p is None:
                rep["rejected"] += 1
                continue
            kind, seq, _stamp, pl = p
            if kind == KIND_RELEASE:
                rep["releases"].append(pl[0])
                continue
            if kind != KIND_COMMAND or len(pl) < 4:
                rep["rejected"] += 1
                continue
            n, flags, timeout_ms = struct.unpack_from("<BBH", pl)
            if n != a.coils or len(pl) != 4 + 4 * n:
                rep["rejected"] += 1
                continue
            end_flag = bool(flags & FLAG_END)
            # §2.4.1: a new session (the first command, one after END, another source)
            # starts its numbers over
            if peer is None or src != peer or (ended and not end_flag):
                applied_seq = 0
                ended = False
                rep["sessions"] += 1
            if seq <= applied_seq:  # §2.4.1: newer only
                rep["dropped_old"] += 1
                continue
            applied_seq = seq
            peer = src
            if last_cmd is not None and not ended:
                rep["max_gap_ms"] = max(rep["max_gap_ms"], (now - last_cmd) * 1e3)
            # §2.4.4: END disarms the timeout
            last_cmd = None if end_flag else now
            if end_flag:
                ended = True
                rep["ended"] = True
            rep["timeout_ms_seen"] = timeout_ms
            currents = struct.unpack_from("<%df" % n, pl, 4)
            enabled = bool(flags & FLAG_ENABLE)
            if enabled and rep["first_enable_seq"] is None:
                rep["first_enable_seq"] = seq
            faults &= ~(FAULT_CLAMPED | FAULT_TIMEOUT)
            for k, i in enumerate(currents):
                if not math.isfinite(i):
                    i = 0.0
                if abs(i) > a.limit_a:  # §2.4.2: clamp
                    faults |= FAULT_CLAMPED
                    i = math.copysign(a.limit_a, i)
                outputs[k] = i if enabled else 0.0  # §2.4.3
                rep["max_abs_current_a"] = max(rep["max_abs_current_a"], abs(outputs[k]))
            rep["commands"] += 1
            rep["last_enable"] = enabled
            rep["last_currents"] = list(outputs)
            last_status = 0.0  # answer this command now
        # §2.4.4: the command timeout
        timeout_s = min(a.timeout_ms, rep["timeout_ms_seen"] or a.timeout_ms) * 1e-3
        if last_cmd is not None and now - last_cmd > timeout_s and not faults & FAULT_TIMEOUT:
            faults |= FAULT_TIMEOUT
            rep["timeouts"].append({"gap_ms": (now - last_cmd) * 1e3,
                                    "max_abs_before_a": max(abs(i) for i in outputs)})
            outputs = [0.0] * a.coils
        # §2.4.5: a status after each command and at least every 10 ms
        if peer is not None and not ended and now - last_status >= 0.01:
            heartbeat = (heartbeat + 1) & 0xFFFFFFFF
            pl = struct.pack("<QIIBBH", applied_seq, heartbeat, faults, a.coils,
                             1 if enabled else 0, 0)
            pl += struct.pack("<%df" % a.coils, *outputs)
            drv.sendto(packet(KIND_STATUS, heartbeat, time.time_ns(), pl), peer)
            last_status = now
        # §3.1: frames at the rate, two bodies (actuator tilted, pendulum upright)
        if now >= next_frame:
            next_frame += 1.0 / a.rate_hz
            frame_no += 1
            pl = struct.pack("<B3x", len(bodies))
            for j, bid in enumerate(bodies):
                q = q_act if j % 2 == 0 else q_pend
                pl += struct.pack("<HBx3d4d", bid, 1, 0.0, 0.0, 0.0, *q)
            mocap.sendto(packet(KIND_FRAME, frame_no, time.time_ns(), pl), mocap_to)
            rep["frames_sent"] += 1
        time.sleep(0.0005)
    with open(a.report, "w") as f:
        json.dump(rep, f)


if __name__ == "__main__":
    main()
