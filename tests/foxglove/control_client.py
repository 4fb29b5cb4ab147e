"""A Foxglove client using a run's parameters and the operator's services (`emns script …
--foxglove PORT --foxglove-control`) the way the app's parameter and service-call panels do:
reads the parameters, tries to set one (refused: the value comes back unchanged), confirms
the hardware release prompts (`/emns/release_confirm`) as they open, pauses and resumes the
schedules, asks for an abort without and then with {"confirm": true}, and waits for the end.

usage: control_client.py URL RELEASES   (prints one JSON summary line)
"""
import asyncio
import json
import struct
import sys
import time

import websockets


async def run(url: str, releases: int) -> dict:
    out = {"calls": [], "params": None, "set_reply": None}
    try:
        await session(url, releases, out)
    except websockets.ConnectionClosed as e:
        # the server went away before the client was done: say where, keep what was seen
        out["closed_early"] = {"reason": str(e), "after_calls": len(out["calls"])}
    return out


async def session(url: str, releases: int, out: dict) -> None:
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        services, pending = {}, {}
        call_id = [0]

        async def handle(msg):
            if isinstance(msg, str):
                m = json.loads(msg)
                if m["op"] == "serverInfo":
                    out["capabilities"] = m["capabilities"]
                elif m["op"] == "advertiseServices":
                    for s in m["services"]:
                        services[s["name"]] = s["id"]
                elif m["op"] == "parameterValues":
                    if m.get("id") == "get":
                        out["params"] = {p["name"]: p.get("value") for p in m["parameters"]}
                    elif m.get("id") == "set":
                        out["set_reply"] = {p["name"]: p.get("value") for p in m["parameters"]}
                elif m["op"] == "serviceCallFailure":
                    pending[m["callId"]] = ("error", m["message"])
            elif msg[0] == 3:
                sid, cid, n = struct.unpack_from("<III", msg, 1)
                pending[cid] = ("ok", json.loads(msg[13 + n:].decode()))

        async def pump(seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                try:
                    await handle(await asyncio.wait_for(ws.recv(), timeout=max(0.01, end - time.monotonic())))
                except asyncio.TimeoutError:
                    return

        async def call(name, body):
            call_id[0] += 1
            cid = call_id[0]
            payload = json.dumps(body).encode()
            await ws.send(struct.pack("<BIII", 2, services[name], cid, 4) + b"json" + payload)
            end = time.monotonic() + 5
            while cid not in pending and time.monotonic() < end:
                await pump(0.05)
            r = pending.pop(cid, ("timeout", None))
            out["calls"].append([name, body, r[0], r[1]])
            return r

        await pump(1.0)
        # the parameters exist once the script has read them
        for _ in range(100):
            await ws.send(json.dumps({"op": "getParameters", "parameterNames": [], "id": "get"}))
            await pump(0.2)
            if out["params"]:
                break
        await ws.send(json.dumps({"op": "setParameters", "id": "set",
                                  "parameters": [{"name": "hold_s", "value": 99.0}]}))
        await pump(0.5)
        confirmed = []
        end = time.monotonic() + 60
        while len(confirmed) < releases and time.monotonic() < end:
            status, body = await call("/emns/release_confirm", {})
            if status == "ok":
                confirmed.append(body["confirmed"])
            await pump(0.2)
        out["confirmed"] = confirmed
        await pump(1.0)
        out["pause"] = (await call("/emns/pause", {"paused": True}))[1]
        out["resume"] = (await call("/emns/pause", {"paused": False}))[1]
        out["abort_unconfirmed"] = list(await call("/emns/abort", {}))
        await pump(1.0)
        out["abort"] = list(await call("/emns/abort", {"confirm": True}))
        try:
            await pump(20.0)
        except websockets.ConnectionClosed:
            out["closed"] = True


if __name__ == "__main__":
    print(json.dumps(asyncio.run(run(sys.argv[1], int(sys.argv[2])))))
