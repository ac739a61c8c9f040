# Effective config of scenario 'lm-drift' (tdvio_sim --scenario lm-drift --print-only ...).
# Use as: tdvio_sim --config config/sim/lm-drift.yaml --seed S --out DIR; or copy and keep only
# the keys to override (every key is optional; unknown keys are errors).
scenario: lm-drift
duration_s: 500
t0_ns: 1600000000000000000
trajectory:
  position_m:
    x:
      offset: 0
      rate: 0
      terms:
        - [300, 0.0033333333333333335, 1.5707963267948966]
    y:
      offset: 0
      rate: 0
      terms:
        - [200, 0.0033333333333333335, 0]
        - [30, 0.01, 0]
    z:
      offset: 0
      rate: 0
      terms:
        - [0.5, 0.02, 0]
        - [0.02, 1.1, 0.4]
  yaw_rad:
    offset: 0
    rate: 0
    terms:
      - [0.03, 0.3, 0]
      - [0.01, 1.3, 0.6]
  pitch_rad:
    offset: 0
    rate: 0
    terms:
      - [0.02, 0.05, 0]
      - [0.01, 0.7, 1.2]
  roll_rad:
    offset: 0
    rate: 0
    terms:
      - [0.02, 0.03, 0.5]
      - [0.01, 0.9, 0.3]
  yaw_follows_velocity: true
  R_Y_I:
    - [0, 0, 1]
    - [0, -1, 0]
    - [1, 0, 0]
imu:
  rate_hz: 100
  internal_rate_hz: 1000
  output: average
  gyroscope_noise_density: 0.00087
  gyroscope_random_walk: 2e-05
  accelerometer_noise_density: 0.002
  accelerometer_random_walk: 0.003
  bg0_rad_s: [0.001, -0.0015, 8e-04]
  ba0_mps2: [0.02, -0.03, 0.05]
  bg0_sigma_rad_s: 0
  ba0_sigma_mps2: 0
  gravity_mps2: 9.81
camera:
  rate_hz: 10
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
  T_cam_imu:
    - [0.014865542981799207, 0.9995572490081818, -0.025774436697085117, 0.065222909536]
    - [-0.999880929698289, 0.0149672133247023, 0.003756188357658466, -0.020706385493]
    - [0.004140296793906968, 0.025715529947652655, 0.999660727177961, -0.00805460246]
    - [0, 0, 0, 1]
  pixel_noise_px: 1
  timestamp_jitter_s: 0
  margin_s: 0.5
  border_px: 0
  min_depth_m: 0.1
time_offset:
  model: linear
  td0_s: 0.02
  rate_s_per_s: 0.001
  random_walk_s_per_sqrt_s: 0
landmarks:
  layout: none
  room_min_m: [-3.5, -6, 0]
  room_max_m: [3.5, 6, 5]
  wall_landmarks: 50
  tag_rows: 6
  tag_cols: 6
  tag_size_m: 0.088
  tag_spacing: 0.3
  board_center_G_m: [1, 0, 1.2]
  board_tilt_ypr_deg: [0, 0, 0]
  features_per_frame: 60
  spawn_min_depth_m: 3
  spawn_max_depth_m: 40
  max_track_length: 15
