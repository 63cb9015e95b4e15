#!/usr/bin/python3
"""Copies a ROS1 bag with NaN and Inf injected, for the numerical-guard test:
every Nth IMU message gets a NaN (gyro) or an Inf (accelerometer) value, and
every cloud gets NaN and Inf coordinates in every Mth point. Written with
Debian's python3-rosbag.

usage: inject_nan.py IN.bag OUT.bag IMU_EVERY POINT_EVERY
"""
import math
import struct
import sys

import rosbag


def poison_cloud(msg, every):
    fields = {f.name: f for f in msg.fields}
    x = fields["x"]
    data = bytearray(msg.data)
    fmt = (">" if msg.is_bigendian else "<") + "f"
    n = msg.width * msg.height
    for i in range(0, n, every):
        off = i * msg.point_step + x.offset
        value = float("nan") if (i // every) % 2 == 0 else float("inf")
        struct.pack_into(fmt, data, off, value)
    msg.data = bytes(data)


def main(src, dst, imu_every, point_every):
    imu_seen = 0
    with rosbag.Bag(src) as inp, rosbag.Bag(dst, "w") as out:
        for topic, msg, t in inp.read_messages():
            kind = msg._type
            if kind == "sensor_msgs/Imu":
                if imu_seen % imu_every == imu_every - 1:
                    if (imu_seen // imu_every) % 2 == 0:
                        msg.angular_velocity.y = float("nan")
                    else:
                        msg.linear_acceleration.z = math.inf
                imu_seen += 1
            elif kind == "sensor_msgs/PointCloud2":
                poison_cloud(msg, point_every)
            out.write(topic, msg, t)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
