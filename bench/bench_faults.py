# Copyright 2026 spindle_sim_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Cost of each fault: simulated seconds per CPU second, healthy and faulty.

Runs the model (default step, one core) with no fault and with each
fault of :mod:`spindle_sim_ros.model.faults` alone, and prints the rate
and its ratio to the healthy rate (``--json``: the figures as JSON). Each
figure is the median of ``--repeat`` runs.

Usage: ``python bench/bench_faults.py [--duration 2] [--repeat 3] [--json]``
"""

import argparse
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..'))

from spindle_sim_ros.model import SpindleConfig, SpindleModel  # noqa: E402

#: one configuration per fault (``fault.*`` values)
CASES = {
    'healthy': {},
    'gear crack': {'fault.gear_kind': 'crack'},
    'outer race spall': {'fault.bearing_kind': 'outer'},
    'unbalance (both shafts)': {'fault.unbalance_motor': 1e-4,
                                'fault.unbalance_spindle': 1e-4},
    'misalignment': {'fault.misalignment_offset': 5e-4,
                     'fault.misalignment_angle': 2.0},
    'looseness (rb1, with unbalance)': {
        'fault.looseness_location': 'rb1', 'fault.looseness_clearance': 1e-3,
        'fault.looseness_preload': 3.0, 'fault.unbalance_motor': 3e-4},
    'gear eccentricity + wear': {'fault.eccentricity_wheel': 2e-5,
                                 'fault.wear_depth': 1e-6},
    'broken rotor bar': {'fault.rotor_bar_pulsation': 0.05},
}


def rate(values, duration, repeat):
    """Return the median simulated s per CPU s of one configuration."""
    model = SpindleModel(SpindleConfig().replace(**values))
    model.advance(model.initial_state(), 10)  # compile / load the cache
    rates = []
    for _ in range(repeat):
        state = model.initial_state()
        start = time.process_time()
        model.run(duration, state=state)
        rates.append(duration / (time.process_time() - start))
    return statistics.median(rates)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--duration', type=float, default=2.0)
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args()
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    figures = {name: rate(values, args.duration, args.repeat)
               for name, values in CASES.items()}
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    healthy = figures['healthy']
    print(f'{"fault":32s} {"sim s / CPU s":>14s} {"vs healthy":>11s}')
    for name, value in figures.items():
        print(f'{name:32s} {value:14.1f} {value / healthy:11.2f}')


if __name__ == '__main__':
    main()
