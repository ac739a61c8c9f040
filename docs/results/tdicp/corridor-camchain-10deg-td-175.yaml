# The corridor (../shared/data/openvins_sim_corridor_td25, true td +25 ms): T_cam_imu 10 deg
# about (1,-1,1)/sqrt3 (in C) and 2 cm off the truth, td -175 ms (200 ms off): the basin test of RESULTS sec. 10.
cam0:
  camera_model: pinhole
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
  timeshift_cam_imu: -0.175
  T_cam_imu:
    - [0.119628224237, 0.985409317092, -0.121068434178, 0.076769914920]
    - [-0.988774949766, 0.107256859320, -0.104019540676, -0.009159380109]
    - [-0.089516404529, 0.132153107860, 0.987178995625, -0.019601607844]
    - [0.000000000000, 0.000000000000, 0.000000000000, 1.000000000000]
