#!/usr/bin/env python3
"""A real DDS peer for the ROS 2 tests (Eclipse Cyclone DDS, the PyPI `cyclonedds` package),
speaking ROS 2's names: topics `rt/…`, types `pkg::msg::dds_::Type_`, CDR, and services as
rmw_cyclonedds maps them (`rq/<name>Request`, `rr/<name>Reply`, a 16-byte request header
echoed in the reply). Written from ROS 2's conventions and the lab's message definitions
only.

It plays a Vicon bridge (geometry_msgs/TransformStamped per body at --rate: actuators tilted
by --tilt-deg about world y, pendulums upright: (w, x, y, z) = (0, 1, 0, 0)), the ECB node's
input (ecb_msgs/CurrentsBlockStamped on /ECB/desired_currents_block, mag_msgs/CurrentsStamped
on /emns/currents) and, with --services, the ECB node's services. It reads ros_discovery_info
(how ROS 2 tools find nodes). At the end it writes a JSON report.

    peer.py --duration 12 --report R.json [--services] [--poses-until T] ACT_TOPIC PEND_TOPIC ...
"""
import argparse
import json
import math
import time
import types
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, bounded_str, int32, int64, sequence, uint8, uint32, uint64, float64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class CurrentsStamped(IdlStruct, typename="mag_msgs::msg::dds_::CurrentsStamped_"):
    header: Header
    currents: sequence[float64]


@dataclass
class CurrentsBlock(IdlStruct, typename="ecb_msgs::msg::dds_::CurrentsBlock_"):
    currents_mA: array[int32, 320]
    direct: bool


@dataclass
class CurrentsBlockStamped(IdlStruct, typename="ecb_msgs::msg::dds_::CurrentsBlockStamped_"):
    header: Header
    block: CurrentsBlock


@dataclass
class StringMsg(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str


@dataclass
class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    data: array[uint8, 16]


@dataclass
class NodeEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    node_namespace: bounded_str[256]
    node_name: bounded_str[256]
    reader_gid_seq: sequence[Gid]
    writer_gid_seq: sequence[Gid]


@dataclass
class ParticipantEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"):
    gid: Gid
    node_entities_info_seq: sequence[NodeEntitiesInfo]


def service_types(name, req_fields, res_fields):
    """The request and response types of ecb_msgs/srv/NAME as rmw_cyclonedds puts them on the
    wire: the request header (client guid, sequence number) first."""
    def struct(suffix, fields):
        def body(ns):
            ns["__annotations__"] = {"guid": uint64, "seq": int64, **fields}
        cls = types.new_class(f"{name}_{suffix}", (IdlStruct,),
                              {"typename": f"ecb_msgs::srv::dds_::{name}_{suffix}_"}, body)
        return dataclass(cls)
    return struct("Request", req_fields), struct("Response", res_fields)


EMPTY = {"structure_needs_at_least_one_member": uint8}
SERVICES = {
    # key: (type, request fields, response fields)
    "enable_currents": ("EnableCurrents", {"enable": bool}, {"ret_code": uint8}),
    "set_heartbeat_timeout": ("SetHeartbeatTimeout", {"timeout": uint32}, {"ret_code": uint8}),
    "get_heartbeat_timeout": ("GetHeartbeatTimeout", EMPTY, {"ret_code": uint8, "timeout": uint32}),
    "set_max_current": ("SetMaxCurrent", {"max_current_mA": uint32}, {"ret_code": uint8}),
    "get_max_current": ("GetMaxCurrent", EMPTY, {"ret_code": uint8, "max_current_mA": uint32}),
    "get_act_currents": ("GetActCurrents", EMPTY, {"ret_code": uint8, "currents_mA": array[int32, 8]}),
    "get_coil_temp": ("GetCoilTemp", EMPTY, {"ret_code": uint8, "coil_temps": array[uint32, 8]}),
    "get_drive_temp": ("GetDriveTemp", EMPTY, {"ret_code": uint8, "drive_temps": array[uint32, 8]}),
    "get_ecb_status": ("GetECBStatus", EMPTY, {"ret_code": uint8, "ecb_status": uint32}),
}
# the OctoMag's coils on the ECB's channels (the system file's driver_channels)
CHANNELS = [0, 1, 2, 3, 4, 5, 7, 8]


def stamp(now):
    return Time(int(now), int((now % 1.0) * 1e9))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--tilt-deg", type=float, default=1.0)
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--poses-until", type=float, default=1e9)
    ap.add_argument("--services", action="store_true")
    ap.add_argument("--report", required=True)
    ap.add_argument("topics", nargs="+")
    a = ap.parse_args()

    dp = DomainParticipant(0)
    reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=1)), Policy.History.KeepLast(10))
    writers = [DataWriter(dp, Topic(dp, "rt" + t, TransformStamped)) for t in a.topics]
    block_r = DataReader(dp, Topic(dp, "rt/ECB/desired_currents_block", CurrentsBlockStamped), qos=reliable)
    cur_r = DataReader(dp, Topic(dp, "rt/emns/currents", CurrentsStamped), qos=reliable)
    rel_r = DataReader(dp, Topic(dp, "rt/emns/release", StringMsg), qos=reliable)
    disc_qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=1)), Policy.Durability.TransientLocal,
                   Policy.History.KeepLast(1))
    disc_r = DataReader(dp, Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo), qos=disc_qos)

    board = {"enabled": False, "heartbeat_ms": 0, "max_mA": 16000, "act": [0] * 8, "calls": {}}
    servers = []
    if a.services:
        for key, (ty, req_f, res_f) in SERVICES.items():
            req_t, res_t = service_types(ty, req_f, res_f)
            name = "/ECB/" + key
            rq = DataReader(dp, Topic(dp, "rq" + name + "Request", req_t), qos=reliable)
            rr = DataWriter(dp, Topic(dp, "rr" + name + "Reply", res_t), qos=reliable)
            servers.append((key, rq, rr, res_t))

    def answer(key, q, res_t):
        board["calls"][key] = board["calls"].get(key, 0) + 1
        h = {"guid": q.guid, "seq": q.seq}
        if key == "enable_currents":
            board["enabled"] = bool(q.enable)
            board.setdefault("enables", []).append(bool(q.enable))
            return res_t(**h, ret_code=0)
        if key == "set_heartbeat_timeout":
            board["heartbeat_ms"] = int(q.timeout)
            return res_t(**h, ret_code=0)
        if key == "get_heartbeat_timeout":
            return res_t(**h, ret_code=0, timeout=board["heartbeat_ms"])
        if key == "set_max_current":
            board["max_mA"] = int(q.max_current_mA)
            return res_t(**h, ret_code=0)
        if key == "get_max_current":
            return res_t(**h, ret_code=0, max_current_mA=board["max_mA"])
        if key == "get_act_currents":
            act = board["act"] if board["enabled"] else [0] * 8
            return res_t(**h, ret_code=0, currents_mA=list(act))
        if key == "get_coil_temp":
            return res_t(**h, ret_code=0, coil_temps=[31] * 8)
        if key == "get_drive_temp":
            return res_t(**h, ret_code=0, drive_temps=[29] * 8)
        return res_t(**h, ret_code=0, ecb_status=0)

    half = math.radians(a.tilt_deg) / 2.0
    tilted = Quaternion(x=math.cos(half), y=0.0, z=-math.sin(half), w=0.0)
    upright = Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)
    blocks, currents, releases, nodes = [], 0, [], set()
    t0 = time.time()
    next_pose = t0
    period = 1.0 / a.rate
    while time.time() - t0 < a.duration:
        now = time.time()
        if now >= next_pose:
            next_pose += period
            if now - t0 < a.poses_until:
                for j, w in enumerate(writers):
                    q = tilted if j % 2 == 0 else upright
                    w.write(TransformStamped(Header(stamp(now), "world"), a.topics[j].strip("/"),
                                             Transform(Vector3(0.0, 0.0, 0.0), q)))
        for s in block_r.take(N=64):
            if not isinstance(s, CurrentsBlockStamped):
                continue
            mA = list(s.block.currents_mA)
            blocks.append((time.time() - t0, [mA[c] for c in CHANNELS], sum(1 for v in mA if v != 0)))
            board["act"] = [mA[c] for c in CHANNELS]
        for s in cur_r.take(N=64):
            if isinstance(s, CurrentsStamped):
                currents += 1
        for s in rel_r.take(N=8):
            if hasattr(s, "data"):
                releases.append(s.data)
        for s in disc_r.take(N=8):
            if isinstance(s, ParticipantEntitiesInfo):
                for n in s.node_entities_info_seq:
                    nodes.add((n.node_namespace, n.node_name))
        for key, rq, rr, res_t in servers:
            for q in rq.take(N=16):
                if hasattr(q, "guid"):
                    rr.write(answer(key, q, res_t))
        time.sleep(0.0005)
    times = [b[0] for b in blocks]
    gaps = [y - x for x, y in zip(times, times[1:])]
    report = {
        "blocks": len(blocks),
        "first_block_s": times[0] if times else None,
        "last_block_s": times[-1] if times else None,
        "max_gap_s": max(gaps) if gaps else None,
        "max_gap_at_s": times[gaps.index(max(gaps))] if gaps else None,
        "gaps_over_25ms": [[round(times[k], 3), round(g, 4)] for k, g in enumerate(gaps) if g > 0.025],
        "last_block_mA": blocks[-1][1] if blocks else None,
        "nonzero_channels_max": max((b[2] for b in blocks), default=0),
        "peak_mA": max((max(abs(v) for v in b[1]) for b in blocks), default=0),
        "currents_msgs": currents,
        "releases": releases,
        "nodes": sorted([list(n) for n in nodes]),
        "board": {k: v for k, v in board.items() if k != "act"},
    }
    with open(a.report, "w") as f:
        json.dump(report, f)


if __name__ == "__main__":
    main()
