cam0:
  camera_model: pinhole
  intrinsics: [20.0, 20.0, 8.0, 6.0]
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  rostopic: /cam0
  resolution: [16, 12]
