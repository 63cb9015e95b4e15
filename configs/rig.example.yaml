# lvicalib rig YAML: every key, with its unit. Paths are relative to this file.
# Unknown keys are errors, so a typo cannot silently drop a prior.
camchain: camchain.yaml      # Kalibr camchain (intrinsics, rostopic, optional T_cam_imu prior)
imu: imu.yaml                # Kalibr imu.yaml (rostopic, update_rate, noise densities)
target: target.yaml          # Kalibr target yaml (checkerboard)
lidar:
  topic: /os_cloud_node/points
  # Per-point time: 'auto' detects Ouster t, Velodyne time, Livox offset_time,
  # Nebula time_stamp and Hesai timestamp. Otherwise {name, unit: s|ms|us|ns,
  # base: relative (to the header stamp) | absolute (same clock as the stamp)}.
  time_field: auto
  min_range_m: 0.5
  max_range_m: 120.0
  # range_noise_m: 0.03      # optional: 1-sigma range noise (datasheet); unset, it is measured on the first sweep
# The board's outline in its frame B (origin at the first inner corner, x along
# a row of corners, y along a column): [x_min, x_max, y_min, y_max] in metres.
# For a checkerboard with square s and white border m: [-s-m, cols*s+m, -s-m, rows*s+m].
board_extent_m: [-0.14, 0.94, -0.14, 0.70]
gravity_m_s2: 9.81           # local gravity magnitude, m/s^2 (9.78 .. 9.83 on Earth)
priors:                      # optional; omitted means no prior (initialised from the data)
  T_I_L:                     # pose of the LiDAR in the IMU frame: p_I = T_I_L * p_L
    rpy_deg: [0.0, 0.0, 0.0] # R = Rz(yaw) Ry(pitch) Rx(roll)
    xyz_m: [0.0, 0.0, 0.1]
    sigma_rpy_deg: [10, 10, 10]
    sigma_xyz_m: [0.2, 0.2, 0.2]
solver:
  max_iterations: 50
  threads: 0                 # 0: all cores
  linear_solver: sparse_normal_cholesky   # or sparse_schur
  loss: huber                # huber | cauchy | none
  loss_scale_px: 1.0
# Optional: any estimation tunable (calib/estimation_settings.h lists them all
# with their units; results.yaml echoes every value a run used, in this form,
# so a run can be reproduced from its output). Sections: calibrate,
# measurement, filter, batch, matcher, still, quality. Unknown keys are
# errors. Flags given on the command line win over this block.
# estimation:
#   filter:
#     gate_probability: 0.999        # innovation gate (chi-square probability)
#     scan_rotation_floor_deg: 0.03  # the filter's scan poses: added to the rotation 1-sigma
#   matcher:
#     min_inliers: 30                # a scan match needs this many inliers
