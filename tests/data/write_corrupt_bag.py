#!/usr/bin/python3
"""Writes a ROS1 bag whose /imu0 topic holds 20 valid sensor_msgs/Imu
messages at 200 Hz and, after the 10th, one whose payload is cut to 10 bytes
(deserialising it overruns the buffer), with Debian's python3-rosbag.

usage: write_corrupt_bag.py OUT.bag
"""
import io
import sys

import rosbag
import rospy
from sensor_msgs.msg import Imu

T0 = 1500000000  # s


def main(path):
    with rosbag.Bag(path, "w") as bag:
        for i in range(20):
            m = Imu()
            m.header.stamp = rospy.Time(T0, i * 5000000)
            m.header.frame_id = "imu"
            m.linear_acceleration.z = 9.81
            bag.write("/imu0", m, m.header.stamp)
            if i == 9:
                buf = io.BytesIO()
                m.serialize(buf)
                raw = (m._type, buf.getvalue()[:10], m._md5sum, None, Imu)
                bag.write("/imu0", raw, rospy.Time(T0, i * 5000000 + 2500000), raw=True)


if __name__ == "__main__":
    main(sys.argv[1])
