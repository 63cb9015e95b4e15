#!/usr/bin/env python3
"""Reads the files `lvicalib calibrate` exports the way the tools they are
for read them, and prints what each reader got, one record per line, for
calibration_exports_test.cc to compare with the calibration:

  camchain-imucam.yaml, lidar-imu.yaml: yaml.safe_load, as Kalibr's
    ParametersBase reads a camchain, and the 4x4 as a numpy array (Kalibr
    builds its sm.Transformation from that array);
  tf_static.yaml: yaml.safe_load, as `rostopic pub -f` reads a message;
  static_transforms.launch, extrinsics.urdf: xml.etree.ElementTree, which
    refuses a file that is not well-formed XML (roslaunch and urdfdom parse
    them as XML too).

Usage: read_exports.py FOLDER
"""
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import yaml


def transform(rows, what):
    T = np.array(rows, dtype=float)
    if T.shape != (4, 4):
        sys.exit("%s: not 4x4 but %s" % (what, T.shape))
    R = T[:3, :3]
    if abs(np.linalg.det(R) - 1.0) > 1e-9 or np.abs(R.T @ R - np.eye(3)).max() > 1e-9:
        sys.exit("%s: not a rotation" % what)
    if np.abs(T[3] - [0, 0, 0, 1]).max() != 0:
        sys.exit("%s: last row is not 0 0 0 1" % what)
    return " ".join(repr(float(v)) for v in T.flatten())


def as_name(v):
    """A frame id as YAML typed it: a str, else marked (a frame id that YAML
    reads as a boolean, null or number would reach tf as the wrong type)."""
    return v if isinstance(v, str) else "not-a-string:%r" % (v,)


def main(folder):
    path = os.path.join(folder, "camchain-imucam.yaml")
    if os.path.exists(path):
        with open(path) as f:
            cam = yaml.safe_load(f)["cam0"]
        print("camchain", transform(cam["T_cam_imu"], path), repr(float(cam["timeshift_cam_imu"])),
              cam["camera_model"], cam["distortion_model"], " ".join(repr(float(v)) for v in cam["intrinsics"]),
              " ".join(repr(float(v)) for v in cam["distortion_coeffs"]),
              " ".join(str(int(v)) for v in cam["resolution"]), cam["rostopic"])
    path = os.path.join(folder, "lidar-imu.yaml")
    if os.path.exists(path):
        with open(path) as f:
            lidar = yaml.safe_load(f)["lidar0"]
        print("lidar", transform(lidar["T_lidar_imu"], path), repr(float(lidar["timeshift_lidar_imu"])),
              lidar["rostopic"])
    with open(os.path.join(folder, "tf_static.yaml")) as f:
        for t in yaml.safe_load(f)["transforms"]:
            tr, q = t["transform"]["translation"], t["transform"]["rotation"]
            print("tf", as_name(t["header"]["frame_id"]), as_name(t["child_frame_id"]),
                  " ".join(repr(float(v)) for v in (tr["x"], tr["y"], tr["z"], q["x"], q["y"], q["z"], q["w"])))
    launch = ET.parse(os.path.join(folder, "static_transforms.launch")).getroot()
    for node in launch.iter("node"):
        if node.get("pkg") != "tf2_ros" or node.get("type") != "static_transform_publisher":
            sys.exit("launch: unexpected node %s" % node.attrib)
        args = node.get("args").split()
        print("launch", args[7], args[8], " ".join(args[:7]))
    robot = ET.parse(os.path.join(folder, "extrinsics.urdf")).getroot()
    links = {l.get("name") for l in robot.iter("link")}
    for j in robot.iter("joint"):
        parent, child = j.find("parent").get("link"), j.find("child").get("link")
        if j.get("type") != "fixed" or parent not in links or child not in links:
            sys.exit("urdf: bad joint %s" % j.attrib)
        o = j.find("origin")
        print("urdf", parent, child, o.get("xyz"), o.get("rpy"))


if __name__ == "__main__":
    main(sys.argv[1])
