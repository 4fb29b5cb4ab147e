#!/usr/bin/env python3
"""Plays vicon_bridge for the ROS tests: publishes geometry_msgs/TransformStamped on the given
topics at a rate, each a fixed pose (the actuator tilted by --tilt-deg about world y, the
pendulum upright, by the lab's convention: upright is the quaternion (w,x,y,z) = (0,1,0,0)),
stamped with the current time. Runs under Debian's /usr/bin/python3 with rospy.

    vicon_node.py --rate 200 --tilt-deg 1.0 --duration 10 TOPIC_ACTUATOR TOPIC_PENDULUM ...
"""
import argparse
import math
import sys

import rospy
from geometry_msgs.msg import TransformStamped


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--tilt-deg", type=float, default=1.0)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("topics", nargs="+")
    a = ap.parse_args(rospy.myargv(argv=sys.argv)[1:])
    rospy.init_node("vicon", anonymous=False, disable_signals=True)
    pubs = [rospy.Publisher(t, TransformStamped, queue_size=4) for t in a.topics]
    half = math.radians(a.tilt_deg) / 2.0
    # R_y(tilt) * R_x(pi) = (0, cos, 0, -sin) as (w, x, y, z)
    tilted = (0.0, math.cos(half), 0.0, -math.sin(half))
    upright = (0.0, 1.0, 0.0, 0.0)
    rate = rospy.Rate(a.rate)
    end = rospy.get_time() + a.duration
    seq = 0
    while not rospy.is_shutdown() and rospy.get_time() < end:
        now = rospy.Time.now()
        for j, p in enumerate(pubs):
            m = TransformStamped()
            m.header.stamp = now
            m.header.frame_id = "world"
            m.child_frame_id = a.topics[j].strip("/")
            w, x, y, z = tilted if j % 2 == 0 else upright
            m.transform.rotation.w, m.transform.rotation.x = w, x
            m.transform.rotation.y, m.transform.rotation.z = y, z
            p.publish(m)
        seq += 1
        rate.sleep()


if __name__ == "__main__":
    main()
