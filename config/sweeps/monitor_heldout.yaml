# The held-out case set of the reference monitor (doc/monitor.md): the
# fault cases of monitor_tuning.yaml (same kinds, places and severities)
# at other speeds (45 and 55 Hz supply), another seed and other healthy
# operating conditions. Never tune on this one: it is run after the
# settings are fixed, and its figures are reported as they come.
#
#   python bench/bench_monitor.py config/sweeps/monitor_heldout.yaml
description: >-
  Held-out sweep of the reference monitor: bearing faults at RB1/RB2,
  gear faults on pinion/wheel, at several severities; healthy runs at
  several operating conditions.
duration: 3.0
seeds: 1
seed: 41
fixed:
  accel.rb1_noise_density: 1.0e-3
  accel.rb2_noise_density: 1.0e-3
grid:
  motor.supply_frequency: [45.0, 55.0]
  fault:
    healthy: {}
    healthy_load: {load.torque: 2.0}
    healthy_cut: {cutting.enabled: true}
    healthy_cut_load: {cutting.enabled: true, cutting.chip_thickness: 4.0e-4,
        load.torque: 8.0}
    outer_rb1_1um: {fault.bearing_kind: outer, fault.bearing_location: rb1,
        fault.bearing_depth: 1.0e-06, fault.bearing_onset: 1.2}
    outer_rb1_2.5um: {fault.bearing_kind: outer, fault.bearing_location: rb1,
        fault.bearing_depth: 2.5e-06, fault.bearing_onset: 1.2}
    outer_rb1_5um: {fault.bearing_kind: outer, fault.bearing_location: rb1,
        fault.bearing_depth: 5.0e-06, fault.bearing_onset: 1.2}
    inner_rb1_1um: {fault.bearing_kind: inner, fault.bearing_location: rb1,
        fault.bearing_depth: 1.0e-06, fault.bearing_onset: 1.2}
    inner_rb1_2.5um: {fault.bearing_kind: inner, fault.bearing_location: rb1,
        fault.bearing_depth: 2.5e-06, fault.bearing_onset: 1.2}
    inner_rb1_5um: {fault.bearing_kind: inner, fault.bearing_location: rb1,
        fault.bearing_depth: 5.0e-06, fault.bearing_onset: 1.2}
    ball_rb1_1um: {fault.bearing_kind: ball, fault.bearing_location: rb1,
        fault.bearing_depth: 1.0e-06, fault.bearing_onset: 1.2}
    ball_rb1_2.5um: {fault.bearing_kind: ball, fault.bearing_location: rb1,
        fault.bearing_depth: 2.5e-06, fault.bearing_onset: 1.2}
    ball_rb1_5um: {fault.bearing_kind: ball, fault.bearing_location: rb1,
        fault.bearing_depth: 5.0e-06, fault.bearing_onset: 1.2}
    outer_rb2_1um: {fault.bearing_kind: outer, fault.bearing_location: rb2,
        fault.bearing_depth: 1.0e-06, fault.bearing_onset: 1.2}
    outer_rb2_2.5um: {fault.bearing_kind: outer, fault.bearing_location: rb2,
        fault.bearing_depth: 2.5e-06, fault.bearing_onset: 1.2}
    outer_rb2_5um: {fault.bearing_kind: outer, fault.bearing_location: rb2,
        fault.bearing_depth: 5.0e-06, fault.bearing_onset: 1.2}
    inner_rb2_1um: {fault.bearing_kind: inner, fault.bearing_location: rb2,
        fault.bearing_depth: 1.0e-06, fault.bearing_onset: 1.2}
    inner_rb2_2.5um: {fault.bearing_kind: inner, fault.bearing_location: rb2,
        fault.bearing_depth: 2.5e-06, fault.bearing_onset: 1.2}
    inner_rb2_5um: {fault.bearing_kind: inner, fault.bearing_location: rb2,
        fault.bearing_depth: 5.0e-06, fault.bearing_onset: 1.2}
    ball_rb2_1um: {fault.bearing_kind: ball, fault.bearing_location: rb2,
        fault.bearing_depth: 1.0e-06, fault.bearing_onset: 1.2}
    ball_rb2_2.5um: {fault.bearing_kind: ball, fault.bearing_location: rb2,
        fault.bearing_depth: 2.5e-06, fault.bearing_onset: 1.2}
    ball_rb2_5um: {fault.bearing_kind: ball, fault.bearing_location: rb2,
        fault.bearing_depth: 5.0e-06, fault.bearing_onset: 1.2}
    crack_pinion_0.1: {fault.gear_kind: crack, fault.gear_wheel: pinion,
        fault.gear_tooth: 3, fault.gear_severity: 0.1, fault.gear_onset: 1.2}
    crack_pinion_0.3: {fault.gear_kind: crack, fault.gear_wheel: pinion,
        fault.gear_tooth: 3, fault.gear_severity: 0.3, fault.gear_onset: 1.2}
    pit_pinion_0.1: {fault.gear_kind: pit, fault.gear_wheel: pinion,
        fault.gear_tooth: 3, fault.gear_severity: 0.1, fault.gear_onset: 1.2}
    pit_pinion_0.3: {fault.gear_kind: pit, fault.gear_wheel: pinion,
        fault.gear_tooth: 3, fault.gear_severity: 0.3, fault.gear_onset: 1.2}
    crack_wheel_0.1: {fault.gear_kind: crack, fault.gear_wheel: wheel,
        fault.gear_tooth: 3, fault.gear_severity: 0.1, fault.gear_onset: 1.2}
    crack_wheel_0.3: {fault.gear_kind: crack, fault.gear_wheel: wheel,
        fault.gear_tooth: 3, fault.gear_severity: 0.3, fault.gear_onset: 1.2}
    pit_wheel_0.1: {fault.gear_kind: pit, fault.gear_wheel: wheel,
        fault.gear_tooth: 3, fault.gear_severity: 0.1, fault.gear_onset: 1.2}
    pit_wheel_0.3: {fault.gear_kind: pit, fault.gear_wheel: wheel,
        fault.gear_tooth: 3, fault.gear_severity: 0.3, fault.gear_onset: 1.2}
outputs: [parquet]
