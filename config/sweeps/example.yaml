# An example dataset: healthy and two faults at two speeds, one seed each.
#
#   dataset config/sweeps/example.yaml --out example_dataset
#
# 6 runs of 2 s (run-up, then steady state) with accelerometer noise;
# about a minute on 2 cores. doc/dataset.md explains every key.
description: >-
  Healthy, pinion tooth crack and outer race spall on RB1, at a supply
  frequency of 40 and 50 Hz (about 1150 and 1440 rpm).
duration: 2.0
seeds: 1
seed: 0
fixed:
  accel.rb1_noise_density: 1.0e-3
  accel.rb2_noise_density: 1.0e-3
grid:
  motor.supply_frequency: [40.0, 50.0]
  fault:
    healthy: {}
    crack: {fault.gear_kind: crack, fault.gear_tooth: 3,
            fault.gear_severity: 0.3, fault.gear_onset: 1.0}
    outer: {fault.bearing_kind: outer, fault.bearing_location: rb1,
            fault.bearing_depth: 5.0e-6, fault.bearing_onset: 1.0}
outputs: [mcap, parquet, mat]
mcap: {compression: zstd}
