#!/usr/bin/env python3
"""CI check: the official Python `mcap` package reads emns recordings.

usage: check_mcap.py complete RUN.mcap SCRIPT.rhai
       check_mcap.py recovered FIXED.mcap KILLED_AFTER_S
       check_mcap.py validate RUN.mcap [RUN.mcap ...]
       check_mcap.py protobuf RUN_PROTOBUF.mcap RUN_JSON.mcap

complete:  every emns channel is present with a JSON Schema, /coils/command has one
           message per tick (= /loop, = the recorded tick count), every message is JSON
           with a {sec, nsec} timestamp equal to its log time, the script log uses
           foxglove.Log, and the metadata holds the script source; the 3D scene channels
           (/scene/transforms, /scene/entities: protobuf in either encoding) decode with
           Foxglove's published schemas (`foxglove-schemas-protobuf`) and with the file's own
           descriptors (`mcap-protobuf-support`), at 30 Hz and 5 Hz, naming every agent's frames.
validate:  every message of every channel validates against that channel's own JSON
           Schema (Python `jsonschema`), and every channel kind and event kind appears in
           at least one of the files.
protobuf:  the same run recorded with --record-encoding protobuf decodes with the official
           `mcap-protobuf-support` decoder (schemas from the file's FileDescriptorSets), and
           every message equals the JSON recording's message field by field (NaN = null).
recovered: a run killed with SIGKILL and repaired by `emns recover` keeps all but at most
           1.5 s of the run, with no tick missing.
"""
import json
import sys

SCENE = ("/scene/transforms", "/scene/entities")

from mcap.reader import make_reader

CHANNELS = ["/coils/command", "/coils/measured", "/allocation", "/safety", "/loop",
            "/script/log", "/events"]


def read(path):
    with open(path, "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        meta = {m.name: dict(m.metadata) for m in r.iter_metadata()}
        msgs = {}
        for schema, channel, message in r.iter_messages():
            if channel.topic in SCENE:
                continue  # Foxglove's protobuf messages: scene()
            body = json.loads(message.data)
            ts = body["timestamp"]
            assert ts["sec"] * 10**9 + ts["nsec"] == message.log_time, (channel.topic, ts)
            msgs.setdefault(channel.topic, []).append(body)
        schemas = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    return meta, msgs, schemas


def complete(path, script):
    meta, msgs, schemas = read(path)
    agents = json.loads(meta["emns.run"]["agents"])
    expected = CHANNELS + [f"/agent/{a}/{k}" for a in agents for k in ("state", "setpoint", "control")]
    for t in expected:
        assert t in schemas, f"missing channel {t}"
        assert schemas[t].encoding == "jsonschema", t
        json.loads(schemas[t].data)
    ticks = len(msgs["/loop"])
    assert ticks == int(meta["emns.end"]["ticks_recorded"]), (ticks, meta["emns.end"])
    for t in expected:
        if t.startswith("/agent/") or t.startswith("/coils/") or t in ("/allocation", "/loop"):
            assert len(msgs[t]) == ticks, f"{t}: {len(msgs[t])} messages for {ticks} ticks"
    ticks_seen = [m["tick"] for m in msgs["/loop"]]
    assert ticks_seen == list(range(ticks)), "ticks in order, none missing"
    scene(path, agents, msgs["/loop"][-1]["t_s"])
    assert schemas["/script/log"].name == "foxglove.Log"
    with open(script, encoding="utf-8") as f:
        assert meta["emns.script"]["source"] == f.read(), "script source in the metadata"
    print(f"python mcap: {path}: {len(expected)} channels, {ticks} ticks, "
          f"{sum(map(len, msgs.values()))} messages, metadata {sorted(meta)}")


def scene(path, agents, duration_s):
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
    from mcap_protobuf.decoder import DecoderFactory
    published = {"/scene/transforms": FrameTransforms, "/scene/entities": SceneUpdate}
    got = {t: [] for t in SCENE}
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, own in r.iter_decoded_messages(topics=list(SCENE)):
            assert (schema.encoding, channel.message_encoding) == ("protobuf", "protobuf"), channel.topic
            assert schema.name == published[channel.topic].DESCRIPTOR.full_name, schema.name
            p = published[channel.topic]()
            p.ParseFromString(message.data)
            # Foxglove's own schema and the file's descriptors read the same message
            assert p.SerializeToString(deterministic=True) == \
                published[channel.topic].FromString(own.SerializeToString()).SerializeToString(deterministic=True)
            stamp = None
            if channel.topic == "/scene/transforms":
                stamp = p.transforms[0].timestamp
            else:
                stamp = p.entities[0].timestamp
            assert stamp.seconds * 10**9 + stamp.nanos == message.log_time, channel.topic
            got[channel.topic].append(p)
    tf, ent = got["/scene/transforms"], got["/scene/entities"]
    rate_tf = len(tf) / duration_s
    rate_ent = len(ent) / duration_s
    assert 28.0 < rate_tf < 32.0, f"/scene/transforms at {rate_tf:.1f} Hz"
    assert 4.5 < rate_ent < 6.5, f"/scene/entities at {rate_ent:.1f} Hz"
    frames = {t.child_frame_id for m in tf for t in m.transforms}
    for a in agents:
        for k in ("pivot", "actuator", "joint", "pendulum"):
            assert f"{a}/{k}" in frames, (a, k, sorted(frames))
    ids = {e.id for m in ent for e in m.entities}
    for want in ["workspace", "coils", "coil_labels"] + [f"{a}/{x}" for a in agents for x in ("actuator", "pendulum", "wrench")]:
        assert want in ids, (want, sorted(ids))
    print(f"scene: {len(tf)} FrameTransforms ({rate_tf:.1f} Hz), {len(ent)} SceneUpdates ({rate_ent:.1f} Hz) "
          f"decode with foxglove-schemas-protobuf and the file's descriptors")


def recovered(path, killed_after_s):
    meta, msgs, _ = read(path)
    cmd = msgs["/coils/command"]
    last = cmd[-1]["t_s"]
    assert last >= float(killed_after_s) - 1.5, f"recovered {last} s of a run killed after {killed_after_s} s"
    assert len(cmd) == round(last / 0.005) + 1, "no tick missing"
    assert "emns.script" in meta
    print(f"python mcap: {path}: recovered {last:.2f} s of a run killed after {killed_after_s} s")




def validate(paths):
    import jsonschema
    seen_topics, seen_events, n = set(), set(), 0
    validators = {}
    for path in paths:
        with open(path, "rb") as f:
            r = make_reader(f)
            for schema, channel, message in r.iter_messages():
                if channel.topic in SCENE:
                    continue  # protobuf: checked by scene()
                body = json.loads(message.data)
                v = validators.get((path, schema.id))
                if v is None:
                    s = json.loads(schema.data)
                    v = jsonschema.validators.validator_for(s)(s)
                    validators[(path, schema.id)] = v
                err = next(iter(v.iter_errors(body)), None)
                if err is not None:
                    raise SystemExit(f"{path}: {channel.topic}: {err.message} in {body}")
                seen_topics.add(channel.topic.split("/")[-1] if channel.topic.startswith("/agent/") else channel.topic)
                if channel.topic == "/events":
                    seen_events.add(body["kind"])
                if channel.topic == "/safety" and "event" in body:
                    seen_events.add("safety-event")
                n += 1
    for t in CHANNELS + ["state", "setpoint", "control"]:
        assert t in seen_topics, f"no message on {t}"
    for k in ["mark", "release", "control", "param", "expect", "safety", "preflight", "safety-event"]:
        assert k in seen_events, f"no event of kind {k}"
    print(f"jsonschema: {n} messages of {len(seen_topics)} channel kinds and {len(seen_events)} event kinds valid")


def same(proto_value, json_value, where):
    """A protobuf field (python-protobuf) equals the JSON encoding's value."""
    import math
    if isinstance(json_value, dict):
        if set(json_value) == {"sec", "nsec"}:
            assert (proto_value.seconds, proto_value.nanos) == (json_value["sec"], json_value["nsec"]), where
            return
        for k, v in json_value.items():
            same(getattr(proto_value, k), v, f"{where}.{k}")
    elif isinstance(json_value, list):
        assert len(proto_value) == len(json_value), where
        for i, (p, j) in enumerate(zip(proto_value, json_value)):
            if isinstance(j, list):  # field_t rows: emns.Vector3
                p = [p.x, p.y, p.z]
            same(p, j, f"{where}[{i}]")
    elif json_value is None:
        assert isinstance(proto_value, float) and not math.isfinite(proto_value), (where, proto_value)
    elif isinstance(json_value, bool) or isinstance(json_value, str):
        assert proto_value == json_value, (where, proto_value, json_value)
    else:
        assert float(proto_value) == float(json_value), (where, proto_value, json_value)


def protobuf(proto_path, json_path):
    from mcap_protobuf.decoder import DecoderFactory
    with open(proto_path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = [(c.topic, s.encoding, c.message_encoding, s.name, p)
                   for s, c, _, p in r.iter_decoded_messages()]
    _, msgs, _ = read(json_path)
    n = 0
    seen = {}
    for topic, schema_enc, msg_enc, name, p in decoded:
        assert (schema_enc, msg_enc) == ("protobuf", "protobuf"), topic
        assert p.DESCRIPTOR.full_name == name, (topic, name)
        if topic in SCENE:
            continue  # the same Foxglove messages in both encodings: scene()
        k = seen.get(topic, 0)
        seen[topic] = k + 1
        same(p, msgs[topic][k], f"{topic}[{k}]")
        n += 1
    assert seen == {t: len(m) for t, m in msgs.items()}, "the same messages on every channel"
    print(f"mcap-protobuf-support: {proto_path}: {n} messages on {len(seen)} channels decode "
          f"and equal the JSON recording's")


if __name__ == "__main__" and sys.argv[1] == "validate":
    validate(sys.argv[2:])
elif __name__ == "__main__":
    {"complete": complete, "recovered": recovered, "protobuf": protobuf}[sys.argv[1]](*sys.argv[2:])
