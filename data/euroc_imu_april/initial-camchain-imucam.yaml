# A user's initial guess for the demo: the reference T_cam_imu rotated by 5 deg (about the
# axis (1,-1,1)/sqrt(3), applied on the camera side) and translated by 5 cm, and td = 0.
# tdvio must recover the reference from here (docs/RESULTS.md).
cam0:
  camera_model: pinhole
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
  T_cam_imu:
  - [0.066206428469, 0.994988006912, -0.074937139855, 0.094635296194]
  - [-0.996828783616, 0.062631875417, -0.049087924556, -0.050118772151]
  - [-0.044148442610, 0.077949434136, 0.995979317422, 0.019691082288]
  - [0.000000000000, 0.000000000000, 0.000000000000, 1.000000000000]
  timeshift_cam_imu: 0.0
