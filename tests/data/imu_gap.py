#!/usr/bin/python3
"""Copies a ROS1 bag with its IMU stream broken, for the IMU-gap test: the
IMU messages stamped within [GAP_START, GAP_START + GAP_LEN) seconds after the
first are dropped, and one extra IMU message stamped 0 is put first (the
outside probe's "single IMU stamp of 0"). Debian's python3-rosbag.

usage: imu_gap.py IN.bag OUT.bag GAP_START_S GAP_LEN_S
"""
import copy
import sys

import rosbag
import rospy


def main(src, dst, gap_start, gap_len):
    t_first = None
    wrote_zero = False
    with rosbag.Bag(src) as inp, rosbag.Bag(dst, "w") as out:
        for topic, msg, t in inp.read_messages():
            if msg._type == "sensor_msgs/Imu":
                s = msg.header.stamp.to_sec()
                if t_first is None:
                    t_first = s
                if not wrote_zero:
                    zero = copy.deepcopy(msg)
                    zero.header.stamp = rospy.Time(0, 0)
                    out.write(topic, zero, t)
                    wrote_zero = True
                if gap_start <= s - t_first < gap_start + gap_len:
                    continue
            out.write(topic, msg, t)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]))
