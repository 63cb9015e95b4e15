#include "common_flags.h"

DEFINE_string(bag, "", "Recording: a ROS1 .bag file or a folder (docs/folder_format.md).");
DEFINE_string(cam, "", "Kalibr camchain.yaml (cam0 is used).");
DEFINE_string(imu, "", "Kalibr imu.yaml.");
DEFINE_string(target, "", "Kalibr target yaml (checkerboard).");
DEFINE_string(rig, "", "Rig YAML (configs/rig.example.yaml): LiDAR topic, time field, priors.");
DEFINE_string(lidar_topic, "", "PointCloud2 topic of the LiDAR (overrides the rig YAML).");
DEFINE_string(out, "", "Output folder (created if missing).");
DEFINE_int32(threads, 0, "Worker threads (0: all cores).");
