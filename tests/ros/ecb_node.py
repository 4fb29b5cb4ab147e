#!/usr/bin/env python3
"""Plays the lab's ECB current-driver node for the ROS tests: subscribes to
/ECB/desired_currents_block (ecb_msgs/CurrentsBlockStamped) and to /emns/currents
(mag_msgs/CurrentsStamped) as raw messages (rospy.AnyMsg: no generated Python classes are
needed), decodes them by the ROS 1 serialisation rules, and writes what it received — with the
md5sum and type each publisher declared in its connection header — as JSON when it ends.

    ecb_node.py --duration 10 --report out.json [--ecb-topic T] [--currents-topic T]
"""
import argparse
import json
import struct
import sys
import time

import rospy


def header(buf):
    seq, secs, nsecs, n = struct.unpack_from("<IIII", buf, 0)
    frame_id = buf[16:16 + n].decode()
    return seq, secs + nsecs * 1e-9, frame_id, 16 + n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--report", required=True)
    ap.add_argument("--ecb-topic", default="/ECB/desired_currents_block")
    ap.add_argument("--currents-topic", default="/emns/currents")
    a = ap.parse_args(rospy.myargv(argv=sys.argv)[1:])
    rospy.init_node("ECB", anonymous=False, disable_signals=True)
    rep = {"ecb": [], "currents": [], "ecb_conn": None, "currents_conn": None}

    def on_ecb(m):
        c = m._connection_header
        rep["ecb_conn"] = {"md5sum": c.get("md5sum"), "type": c.get("type"), "callerid": c.get("callerid")}
        seq, stamp, frame_id, at = header(m._buff)
        ma = list(struct.unpack_from("<320i", m._buff, at))
        direct = bool(m._buff[at + 1280])
        rep["ecb"].append({"t": time.time(), "seq": seq, "stamp": stamp, "frame_id": frame_id,
                           "mA": ma, "direct": direct, "len": len(m._buff)})

    def on_currents(m):
        c = m._connection_header
        rep["currents_conn"] = {"md5sum": c.get("md5sum"), "type": c.get("type")}
        seq, stamp, frame_id, at = header(m._buff)
        (n,) = struct.unpack_from("<I", m._buff, at)
        cur = list(struct.unpack_from("<%dd" % n, m._buff, at + 4))
        rep["currents"].append({"t": time.time(), "seq": seq, "stamp": stamp, "currents": cur})

    rospy.Subscriber(a.ecb_topic, rospy.AnyMsg, on_ecb, queue_size=1000)
    rospy.Subscriber(a.currents_topic, rospy.AnyMsg, on_currents, queue_size=1000)
    end = time.time() + a.duration
    while time.time() < end and not rospy.is_shutdown():
        time.sleep(0.01)
    with open(a.report, "w") as f:
        json.dump(rep, f)


if __name__ == "__main__":
    main()
