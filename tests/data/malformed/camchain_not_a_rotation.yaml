cam0:
  camera_model: pinhole
  intrinsics: [20.0, 20.0, 8.0, 6.0]
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  rostopic: /cam0/image_raw
  resolution: [16, 12]
  T_cam_imu:
  - [1, 1, 0, 0]
  - [0, 1, 0, 0]
  - [0, 0, 1, 0]
  - [0, 0, 0, 1]
