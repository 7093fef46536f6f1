# Run to failure: an outer race spall from onset to failure in one hour,
# for scoring prognostics (fault_labels carry time_to_failure).
#
# batch --scenario config/scenarios/spall_to_failure.yaml --out run_rtf
#
# The spall on RB1 appears at 60 s, 5 um deep, and deepens by the
# Paris-like law da/dt = r (a / a0)^2 (fault.growth_exponent 2) from
# r = 1.625 nm/s: a(t) = a0 / (1 - r (t - 60) / a0). It reaches the
# failure threshold of 200 um at 60 + a0 (1 - a0 / 200 um) / r = 3060 s
# and stays there to the end; the labels' time_to_failure counts down to
# 0 at 3060 s. doc/faults.md: the growth laws.
description: >-
  Run-up to 1440 rpm, healthy for a minute, then an outer race spall on
  RB1 growing from 5 um by a Paris-like law to failure (200 um) at
  3060 s; the last 9 minutes run failed.
duration: 3600.0
events:
  - {t: 0.0, start: true}
  - {t: 60.0, set: {fault.bearing_kind: outer, fault.bearing_location: rb1,
                    fault.bearing_depth: 5.0e-6,
                    fault.bearing_growth_rate: 1.625e-9,
                    fault.bearing_growth_law: paris,
                    fault.bearing_failure_threshold: 2.0e-4,
                    fault.bearing_onset: 60.0}}
