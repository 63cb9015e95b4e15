camchain: camchain.yaml
imu: imu.yaml
target: target.yaml
lidar:
  topic: /points
  time_field: auto
  min_range_m: 0.5
  max_range_m: 120.0
board_extent_m: [-0.14, 0.44, -0.14, 0.50]
gravity_m_s2: 9.81
priors:
  T_I_L:
    rpy_deg: [0.0, 0.0, 0.0]
    xyz_m: [0.0, 0.0, 0.1]
    sigma_rpy_deg: [10, 10, 10]
    sigma_xyz_m: [0.2, 0.2, 0.2]
