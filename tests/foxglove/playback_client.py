"""A Foxglove client driving `emns view LOG --foxglove` the way the app's playback bar does:
it checks the server info (the playbackControl capability and the recording's time range),
subscribes to every advertised channel, sees nothing while paused, plays at 4× (the log times
advance at 4× the wall clock from the start), seeks forward (the answer says did_seek, and no
message older than the seek time follows), and pauses (the messages stop).

usage: playback_client.py URL SEEK_S   (prints one JSON summary line)
"""
import asyncio
import json
import struct
import sys
import time

import websockets


def request(command: int, speed: float, seek_ns, rid: str) -> bytes:
    b = rid.encode()
    return struct.pack("<BBfBQI", 3, command, speed, 1 if seek_ns is not None else 0,
                       seek_ns or 0, len(b)) + b


async def run(url: str, seek_s: float) -> dict:
    out = {"states": []}
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        info = json.loads(await ws.recv())
        assert info["op"] == "serverInfo", info
        out["capabilities"] = info["capabilities"]
        out["data_start"] = info.get("dataStartTime")
        out["data_end"] = info.get("dataEndTime")
        subs, topics = {}, {}
        data = []  # (wall, topic, log_time_ns)

        async def pump(seconds: float):
            end = time.monotonic() + seconds
            while True:
                left = end - time.monotonic()
                if left <= 0:
                    return
                try:
                    msg = await asyncio.wait_for(ws.recv(), timeout=left)
                except asyncio.TimeoutError:
                    return
                if isinstance(msg, str):
                    m = json.loads(msg)
                    if m["op"] == "advertise":
                        new = []
                        for c in m["channels"]:
                            k = len(subs) + 1
                            subs[k] = c["topic"]
                            topics[c["topic"]] = c["schemaName"]
                            new.append({"id": k, "channelId": c["id"]})
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                    continue
                if msg[0] == 1:
                    sub, t = struct.unpack_from("<IQ", msg, 1)
                    data.append((time.monotonic(), subs[sub], t))
                elif msg[0] == 5:
                    status, cur, speed, did_seek, n = struct.unpack_from("<BQfBI", msg, 1)
                    rid = msg[19:19 + n].decode()
                    out["states"].append({"status": status, "current_time": cur, "speed": speed,
                                          "did_seek": bool(did_seek), "request_id": rid})

        await pump(1.0)
        out["paused_messages"] = len(data)
        t0 = int(out["data_start"]["sec"]) * 10**9 + int(out["data_start"]["nsec"]) if isinstance(out["data_start"], dict) else 0
        await ws.send(request(0, 4.0, None, "play"))
        w0 = time.monotonic()
        await pump(1.5)
        loop = [(w, t) for w, topic, t in data if topic == "/loop"]
        out["play_first_s"] = loop[0][1] / 1e9 if loop else None
        out["play_last_s"] = loop[-1][1] / 1e9 if loop else None
        out["play_wall_s"] = (loop[-1][0] - w0) if loop else None
        out["play_loop_messages"] = len(loop)
        out["topics_played"] = sorted({topic for _, topic, _ in data})
        seek_ns = int(seek_s * 1e9)
        await ws.send(request(0, 4.0, seek_ns, "seek"))
        await pump(1.0)
        # messages already on their way when the seek was asked for may still arrive; after
        # the first message at or past the seek time, none may be older than it
        at = next((i for i, d in enumerate(data) if d[1] == "/loop" and d[2] >= seek_ns), None)
        after = [t for _, topic, t in data[at:] if topic == "/loop"] if at is not None else []
        out["after_seek_first_s"] = after[0] / 1e9 if after else None
        out["after_seek_min_s"] = min(after) / 1e9 if after else None
        out["older_after_seek"] = sum(1 for t in after if t < seek_ns)
        await ws.send(request(1, 4.0, None, "pause"))
        await pump(0.3)
        n_paused = len(data)
        await pump(0.7)
        out["after_pause_messages"] = len(data) - n_paused
        out["topics"] = topics
    return out


if __name__ == "__main__":
    print(json.dumps(asyncio.run(run(sys.argv[1], float(sys.argv[2])))))
