# MSCKF on EuRoC V1_01 tracks from a static start (docs/RESULTS.md, MSCKF section).
# The MAV stands on the ground with its rotors spinning for ~5 s, then takes off. The filter
# waits for the take-off (init.wait_for_motion) and starts from the rest state estimated
# over the 3 s before it (docs/math/static_init.md): started earlier, the 2 s of rest give
# VIO nothing (no parallax) while the velocity sigma grows to ~1 m/s, and the first dynamic
# frames are linearised so far off that with camera stamps +20 ms the filter lost track.
mode: msckf
prior:
  extrinsic_rotation_sigma_deg: 2.0
  extrinsic_translation_sigma_m: 0.03
init:
  static_window_s: 3.0
  sigma_velocity_mps: 0.05
  sigma_gyro_bias_rad_s: 0.01
  sigma_accel_bias_mps2: 0.2
  # Rotor vibration: per-sample specific-force norm std up to ~1 m/s^2 at rest; the rest
  # test that matters is on the 0.1 s means (motion_* below).
  max_static_accel_std_mps2: 2.0
  sigma_position_m: 0.001
  sigma_yaw_deg: 0.05
  wait_for_motion: true
  motion_window_s: 0.2
  motion_margin_s: 0.1
  # At rest the 0.1 s means stay within 0.2 m/s^2 / 0.015 rad/s of the 3 s mean; at
  # take-off (t0 + 5.0 s) they depart by 0.35 m/s^2 / 0.05 rad/s and more.
  motion_gyro_threshold_rad_s: 0.03
  motion_accel_threshold_mps2: 0.3
