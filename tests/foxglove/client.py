"""A Foxglove WebSocket client (the `websockets` package, subprotocol foxglove.sdk.v1) that
checks a running emns server the way the Foxglove app uses it: the server info, an
advertisement of every channel with its schema, a subscription to every channel, messages at
their advertised rates, each validated against its schema — JSON messages against the JSON
Schema the channel advertises (`jsonschema`), the scene's protobuf messages decoded with
Foxglove's published schemas (`foxglove-schemas-protobuf`).

usage: client.py URL SECONDS [--slow]   (prints one JSON summary line; exit 1 on a failure)
--slow: read nothing for most of the time (a client that falls behind), then count.
"""
import asyncio
import base64
import json
import struct
import sys
import time

import jsonschema
import websockets
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

PROTO = {"foxglove.FrameTransforms": FrameTransforms, "foxglove.SceneUpdate": SceneUpdate}


async def run(url: str, seconds: float, slow: bool) -> dict:
    out = {"server_info": None, "channels": {}, "counts": {}, "invalid": [], "times": 0,
           "first_t": {}, "last_t": {}, "bad_schema": []}
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1", ws.subprotocol
        subs = {}
        validators = {}
        t_end = time.monotonic() + seconds
        next_sub = 1
        while time.monotonic() < t_end:
            if slow and time.monotonic() < t_end - 1.0:
                await asyncio.sleep(0.5)
            try:
                msg = await asyncio.wait_for(ws.recv(), timeout=max(0.05, t_end - time.monotonic()))
            except asyncio.TimeoutError:
                break
            except websockets.ConnectionClosed:
                out["closed"] = True
                break
            if isinstance(msg, str):
                m = json.loads(msg)
                if m["op"] == "serverInfo":
                    out["server_info"] = m
                elif m["op"] == "advertise":
                    new = []
                    for c in m["channels"]:
                        out["channels"][c["topic"]] = {k: c[k] for k in ("encoding", "schemaName", "schemaEncoding")}
                        if c["schemaEncoding"] == "jsonschema":
                            s = json.loads(c["schema"])
                            validators[c["id"]] = ("json", jsonschema.validators.validator_for(s)(s))
                        elif c["schemaEncoding"] == "protobuf" and c["schemaName"] in PROTO:
                            base64.b64decode(c["schema"])  # a FileDescriptorSet
                            validators[c["id"]] = ("proto", PROTO[c["schemaName"]])
                        else:
                            out["bad_schema"].append(c["topic"])
                        subs[next_sub] = c
                        new.append({"id": next_sub, "channelId": c["id"]})
                        next_sub += 1
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                continue
            op = msg[0]
            if op == 2:  # time
                out["times"] += 1
                continue
            if op != 1:
                continue
            sub, log_time = struct.unpack_from("<IQ", msg, 1)
            payload = msg[13:]
            c = subs[sub]
            topic = c["topic"]
            out["counts"][topic] = out["counts"].get(topic, 0) + 1
            out["first_t"].setdefault(topic, log_time / 1e9)
            out["last_t"][topic] = log_time / 1e9
            kind, v = validators.get(c["id"], (None, None))
            try:
                if kind == "json":
                    v.validate(json.loads(payload))
                elif kind == "proto":
                    p = v()
                    p.ParseFromString(payload)
                    if topic == "/scene/transforms":
                        assert len(p.transforms) > 0 and p.transforms[0].parent_frame_id
                    else:
                        assert all(e.id for e in p.entities)
            except Exception as e:  # noqa: BLE001 - every failure is reported
                if len(out["invalid"]) < 5:
                    out["invalid"].append(f"{topic}: {e}")
    return out


def main() -> int:
    url, seconds = sys.argv[1], float(sys.argv[2])
    slow = "--slow" in sys.argv
    out = asyncio.run(run(url, seconds, slow))
    print(json.dumps(out))
    return 1 if out["invalid"] or out["bad_schema"] else 0


if __name__ == "__main__":
    sys.exit(main())
