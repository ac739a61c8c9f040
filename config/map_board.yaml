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
  # Corner noise of real AprilGrid detections plus what the model leaves out (board
  # flatness, motion blur at 3 rad/s). With 1.0 px the filter becomes overconfident while
  # the board is nearly still at the start and, for true offsets of +35 ms and more, gates
  # everything once the motion begins (docs/RESULTS.md, "Real data"); 2.0 px recovers every
  # injected shift from -50 to +50 ms with the same final accuracy.
  pixel_sigma_px: 2.0
  gating_probability: 0.99
