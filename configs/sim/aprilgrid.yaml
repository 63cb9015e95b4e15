# paper_suite with Kalibr's AprilGrid in place of the checkerboard: 6x6
# tag36h11 tags of 11 cm, spacing 0.3 (0.83 m across), at the same place.
name: aprilgrid
seed: 1
duration_s: 60
start_time_s: 1700000000     # stamp of the first IMU sample (Unix time, s)
gravity_m_s2: 9.81
bag_compression: none        # none | lz4 | bz2

# Sensor mounts in the rig frame R (origin at the IMU; at rest x points at the
# board, z up). R = Rz(yaw) Ry(pitch) Rx(roll); the camera is its optical frame.
rig:
  imu:    {rpy_deg: [25, -15, 100]}
  lidar:  {rpy_deg: [3, -2, 40], xyz_m: [0.06, 0.03, 0.22]}
  camera: {rpy_deg: [-88, 0, -89], xyz_m: [0.14, -0.09, 0.04]}

imu:                          # VN-300-like, Kalibr densities
  topic: /vectornav/imu
  frame_id: imu
  rate_hz: 400
  gyroscope_noise_density: 1.0e-4       # rad/s/sqrt(Hz)
  gyroscope_random_walk: 5.0e-6         # rad/s^2/sqrt(Hz)
  accelerometer_noise_density: 1.4e-3   # m/s^2/sqrt(Hz)
  accelerometer_random_walk: 5.0e-5     # m/s^3/sqrt(Hz)
  initial_gyro_bias: [0.002, -0.003, 0.0015]   # rad/s
  initial_accel_bias: [0.05, -0.04, 0.08]      # m/s^2

lidar:                        # Ouster OS-128-like
  topic: /os_cloud_node/points
  frame_id: os_lidar
  layout: ouster              # ouster (t, uint32 ns) | velodyne (time, float32 s) | hesai | livox
  organized: true             # Ouster publishes beams x columns with zero no-returns
  beams: 128
  elevation_deg: [-22.5, 22.5]
  columns: 1024
  rate_hz: 10
  range_noise_m: 0.01         # 1-sigma along the ray
  dropout: 0.01               # probability of no return (zeros in an organized cloud)
  min_range_m: 0.3
  max_range_m: 100
  dt_I_L_s: 0.0               # LiDAR clock: t_I = t_L + dt_I_L

camera:                       # Basler Ace-like, global shutter
  topic: /camera/image_raw
  frame_id: camera
  encoding: mono8             # mono8 (sensor_msgs/Image) | png (CompressedImage)
  rate_hz: 30
  resolution: [1600, 1200]
  intrinsics: [1100.0, 1100.0, 800.5, 600.3]   # fu, fv, pu, pv (px)
  distortion_model: radtan
  distortion_coeffs: [-0.12, 0.08, 0.0002, -0.0001]
  blur_sigma_px: 0.6
  noise_sigma: 1.5            # gray levels
  supersampling: 8            # per axis, in pixels on an edge
  gray_levels: [25, 230, 110] # black square, white square, background
  dt_I_C_s: 0.0               # camera clock: t_I = t_C + dt_I_C

board:                        # Kalibr AprilGrid on a stand, facing the rig
  type: aprilgrid
  tag_cols: 6                 # tags along the board x axis
  tag_rows: 6
  tag_size_m: 0.11            # a tag's black square, edge to edge
  tag_spacing: 0.3            # gap between tags over tag_size_m
  margin_m: 0.06
  center_m: [3.0, 0.0, 1.4]
  yaw_deg: 0
  stand_radius_m: 0.025

scene:                        # the room (metres, z up) and what stands in it
  room: {min: [-4.0, -4.0, 0.0], max: [6.0, 4.0, 3.2]}
  boxes:
    - {min: [4.5, 2.0, 0.0], max: [5.5, 3.0, 1.0]}
    - {min: [-3.0, -3.5, 0.0], max: [-2.0, -2.5, 1.5]}
    - {min: [1.0, 2.8, 0.0], max: [1.8, 3.6, 0.8]}
    - {min: [-1.0, -3.8, 0.0], max: [0.5, -3.0, 2.0]}
  pillars:                    # [x, y, radius], floor to ceiling
    - [2.0, -2.5, 0.2]
    - [-1.5, 2.5, 0.25]
    - [4.5, -2.8, 0.15]

motion:                       # smooth, all 6 DoF, with a still start
  center_m: [0.2, 0.0, 1.3]
  static_start_s: 2.0
  ramp_s: 1.5
  translation_amplitude_m: [0.25, 0.25, 0.15]
  translation_frequency_hz: [0.21, 0.17, 0.29]
  rotation_amplitude_deg: [18, 15, 20]
  rotation_frequency_hz: [0.37, 0.29, 0.43]
