# Example of a partial override: Qin & Shen's 30 ms case with a jittery camera clock.
#   tdvio_sim --scenario qs-vio --config config/sim/qs-vio-td30-override.yaml --seed 1 --out /tmp/qs30
scenario: qs-vio
time_offset:
  model: constant
  td0_s: 0.030
camera:
  timestamp_jitter_s: 0.0005
