# Basin test of docs/RESULTS.md sec. 10: initial-camchain-imucam.yaml of data/euroc_imu_april
# rotated 5 deg further about the same axis (1,-1,1)/sqrt(3) on the camera side: 10 deg from
# the reference T_cam_imu, 5 cm off, td = 0.
cam0:
  camera_model: pinhole
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
  T_cam_imu:
  - [0.119628224237, 0.985409317091, -0.121068434178, 0.094635296194]
  - [-0.988774949767, 0.107256859321, -0.104019540676, -0.050118772151]
  - [-0.089516404529, 0.132153107860, 0.987178995625, 0.019691082288]
  - [0.000000000000, 0.000000000000, 0.000000000000, 1.000000000000]
  timeshift_cam_imu: 0.0
