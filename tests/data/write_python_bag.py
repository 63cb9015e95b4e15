#!/usr/bin/python3
"""Writes a small ROS1 bag with Debian's python3-rosbag (another
implementation than the C++ writer) for bag_io_test. Values are deterministic
so the C++ test can check every one of them.

usage: write_python_bag.py OUT.bag
"""
import struct
import sys

import rosbag
import rospy
from sensor_msgs.msg import Image, Imu, PointCloud2, PointField

T0 = 1500000000  # s


def stamp(sec, nsec):
    t = rospy.Time()
    t.secs, t.nsecs = sec, nsec
    return t


def main(path):
    with rosbag.Bag(path, "w") as bag:
        for i in range(50):
            m = Imu()
            m.header.stamp = stamp(T0, i * 5000000)  # 200 Hz
            m.header.frame_id = "imu"
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = 0.001 * i, -0.5, 0.25
            m.linear_acceleration.x = 0.0
            m.linear_acceleration.y = 0.125 * i
            m.linear_acceleration.z = 9.80
            bag.write("/imu0", m, m.header.stamp)
        for k in range(3):
            # Velodyne-like, big-endian, fields in an unusual order:
            # time (float32) @0, ring (uint16) @4, x y z (float32) @8/12/16,
            # intensity (float32) @20, point_step 24.
            c = PointCloud2()
            c.header.stamp = stamp(T0, k * 100000000)
            c.header.frame_id = "velodyne"
            c.height, c.width = 1, 5
            c.fields = [
                PointField("time", 0, PointField.FLOAT32, 1),
                PointField("ring", 4, PointField.UINT16, 1),
                PointField("x", 8, PointField.FLOAT32, 1),
                PointField("y", 12, PointField.FLOAT32, 1),
                PointField("z", 16, PointField.FLOAT32, 1),
                PointField("intensity", 20, PointField.FLOAT32, 1),
            ]
            c.is_bigendian = True
            c.point_step = 24
            c.row_step = 24 * 5
            data = b""
            for p in range(5):
                data += struct.pack(">fHxxffff", 0.015625 * p, p, 1.0 + p, -2.0 * k, 0.5, 10.0 * p)
            c.data = data
            c.is_dense = True
            bag.write("/velodyne_points", c, c.header.stamp)
        im = Image()
        im.header.stamp = stamp(T0, 20000000)
        im.height, im.width = 2, 3
        im.encoding = "rgb8"
        im.step = 9
        im.data = bytes([10, 20, 30, 40, 50, 60, 70, 80, 90, 1, 2, 3, 4, 5, 6, 7, 8, 9])
        bag.write("/camera/image", im, im.header.stamp)


if __name__ == "__main__":
    main(sys.argv[1])
