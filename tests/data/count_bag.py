#!/usr/bin/python3
"""Prints one line per topic of a bag, read with Debian's python3-rosbag:
'<topic> <type> <count> [<width>x<height> <time field or encoding>]'."""
import sys

import rosbag

counts, extra, types = {}, {}, {}
with rosbag.Bag(sys.argv[1]) as bag:
    for topic, msg, _ in bag.read_messages():
        counts[topic] = counts.get(topic, 0) + 1
        types[topic] = msg._type
        if topic not in extra:
            if msg._type == "sensor_msgs/PointCloud2":
                names = [f.name for f in msg.fields]
                extra[topic] = "%dx%d %s" % (msg.width, msg.height, "t" if "t" in names else names)
            elif msg._type == "sensor_msgs/Image":
                extra[topic] = "%dx%d %s" % (msg.width, msg.height, msg.encoding)
for topic in sorted(counts):
    print(topic, types[topic], counts[topic], extra.get(topic, ""))
