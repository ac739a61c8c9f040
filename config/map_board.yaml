# tdvio estimator options for calibrating against an AprilGrid board held in front of the
# camera (map mode, landmarks in the board frame B whose tilt to gravity is unknown).
# Keys not given keep their defaults; tdvio_replay prints the effective configuration.
mode: map
estimate_td: true
estimate_extrinsics: true
td_model: constant
prior:
  td_sigma_s: 0.03                    # a hand-set offset: tens of milliseconds
  extrinsic_rotation_sigma_deg: 5     # a hand-measured rotation: several degrees per axis
  extrinsic_translation_sigma_m: 0.05 # a hand-measured lever arm: several centimetres per axis
update:
  pixel_sigma_px: 1.0
  gating_probability: 0.99
