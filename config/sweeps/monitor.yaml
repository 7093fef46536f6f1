# The sweep the reference monitor is scored on (doc/monitor.md).
#
#   dataset config/sweeps/monitor.yaml --out monitor_dataset
#
# 16 runs of 3 s: healthy, outer and inner race spall on RB1, pinion
# tooth crack; at 40 and 50 Hz supply; two seeds (sensor noise). The
# faults start at 1.2 s, after the run-up.
description: >-
  Scoring sweep of the reference monitor: healthy, outer spall, inner
  spall and pinion tooth crack at two speeds and two seeds.
duration: 3.0
seeds: 2
seed: 11
fixed:
  accel.rb1_noise_density: 1.0e-3
  accel.rb2_noise_density: 1.0e-3
grid:
  motor.supply_frequency: [40.0, 50.0]
  fault:
    healthy: {}
    outer: {fault.bearing_kind: outer, fault.bearing_location: rb1,
            fault.bearing_depth: 5.0e-6, fault.bearing_onset: 1.2}
    inner: {fault.bearing_kind: inner, fault.bearing_location: rb1,
            fault.bearing_depth: 5.0e-6, fault.bearing_onset: 1.2}
    crack: {fault.gear_kind: crack, fault.gear_tooth: 3,
            fault.gear_severity: 0.3, fault.gear_onset: 1.2}
outputs: [parquet]
