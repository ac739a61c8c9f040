# MSCKF on EuRoC V1_01 tracks from a static start (docs/RESULTS.md, MSCKF section).
mode: msckf
prior:
  extrinsic_rotation_sigma_deg: 2.0
  extrinsic_translation_sigma_m: 0.03
init:
  static_window_s: 3.0
  sigma_velocity_mps: 0.05
  sigma_gyro_bias_rad_s: 0.01
  sigma_accel_bias_mps2: 0.2
  max_static_accel_std_mps2: 0.5
  sigma_position_m: 0.001
  sigma_yaw_deg: 0.05
