# Run-up, a cut, a load step and a coast-down, as one scripted run.
#
# batch --scenario config/scenarios/runup_cut_coastdown.yaml --out run1
# ros2 run spindle_sim_ros sim --ros-args -p scenario:=<this file>
#
# Times are simulated seconds; an event takes effect at the first DAQ
# sample at or after its t. Format: spindle_sim_ros/model/scenario.py.
description: >-
  Start-up transient from rest (the paper's Fig. 6, steady at 1440 rpm
  after about 0.185 s), a cut with the eq. 16-17 forces, a load torque
  step during the cut, then the motor de-energised: coast-down on the
  pump load.
duration: 2.0
events:
  - {t: 0.0, start: true}
  # steady state from about 0.2 s; the cut: h = 0.2 mm, w = 2 mm
  - {t: 0.5, cutting: {chip_thickness: 2.0e-4, width: 2.0e-3}}
  # a harder material halfway through the cut (runtime parameter)
  - {t: 0.65, set: {cutting.kt: 1000.0}}
  # load torque step on the spindle, N m
  - {t: 0.8, load_torque: 4.0}
  - {t: 1.0, cutting: off}
  - {t: 1.1, load_torque: 0.0}
  - {t: 1.2, stop: true}
