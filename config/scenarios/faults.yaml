# Faults appearing during a run, for testing a condition monitor.
#
# batch --scenario config/scenarios/faults.yaml --out run_faults
# ros2 run spindle_sim_ros sim --ros-args -p scenario:=<this file>
#
# The fault_labels topic (and faults.active_faults) reports each fault
# from the sample its event takes effect; README "Faults and sensors".
description: >-
  Run-up to 1440 rpm, healthy steady state, then a crack on pinion tooth
  3 (30 % of its pair stiffness) and later an outer race spall on RB1
  that deepens from 2 um at 2 um/s.
duration: 3.0
events:
  - {t: 0.0, start: true}
  - {t: 1.0, set: {fault.gear_kind: crack, fault.gear_tooth: 3,
                   fault.gear_severity: 0.3}}
  - {t: 2.0, set: {fault.bearing_kind: outer, fault.bearing_location: rb1,
                   fault.bearing_depth: 2.0e-6,
                   fault.bearing_growth_rate: 2.0e-6,
                   fault.bearing_onset: 2.0}}
