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
Speed of the physics core: simulated seconds per wall second.

Runs the full model at the default internal step (25600 Hz x 4 = 102.4 kHz)
on one core, and, in the same run, ``scipy.integrate.solve_ivp`` (DOP853,
rtol 1e-10 and a looser 1e-6) on the same equations
(:mod:`spindle_sim_ros.model.reference`). Prints a table; ``--json`` prints
the figures as JSON. Each figure is the median of ``--repeat`` runs; the
machine's CPU speed varies from run to run, so the spread is printed too.

Usage: ``python bench/bench_model.py [--duration 4] [--repeat 5] [--json]
[--params config/presets/physical.yaml]`` (``--params``: the Newmark runs
use that parameter file, e.g. the physical preset).
"""

import argparse
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..'))

from spindle_sim_ros.model import Commands, SpindleModel  # noqa: E402
from spindle_sim_ros.model import kernel  # noqa: E402
from spindle_sim_ros.model.config_io import load_config  # noqa: E402
from spindle_sim_ros.model.reference import reference_rhs  # noqa: E402


def pin_one_core():
    """Run on one core, as the node will."""
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})


def time_newmark(duration, repeat, params=None):
    model = SpindleModel(load_config(params))
    model.advance(model.initial_state(), 10)  # compile / load the cache
    rates = []
    for _ in range(repeat):
        state = model.initial_state()
        start = time.process_time()
        model.run(duration, state=state)
        rates.append(duration / (time.process_time() - start))
    return rates


def time_solve_ivp(duration, rtol):
    import numpy as np
    import scipy.integrate
    model = SpindleModel()
    rhs = reference_rhs(model, Commands())
    start = time.process_time()
    sol = scipy.integrate.solve_ivp(rhs, (0.0, duration), np.zeros(18),
                                    method='DOP853', rtol=rtol, atol=1e-16)
    wall = time.process_time() - start
    return duration / wall, int(sol.nfev)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--duration', type=float, default=4.0,
                        help='simulated seconds per Newmark run')
    parser.add_argument('--ivp-duration', type=float, default=0.05,
                        help='simulated seconds for solve_ivp (slow)')
    parser.add_argument('--repeat', type=int, default=5)
    parser.add_argument('--json', action='store_true')
    parser.add_argument('--params', metavar='FILE',
                        help='parameter file for the Newmark runs')
    args = parser.parse_args()
    pin_one_core()
    newmark = time_newmark(args.duration, args.repeat, args.params)
    ivp_tight, nfev_tight = time_solve_ivp(args.ivp_duration, 1e-10)
    ivp_loose, nfev_loose = time_solve_ivp(args.ivp_duration, 1e-6)
    model = SpindleModel()
    result = {
        'internal_step_hz': 1.0 / model.config.dt,
        'compiled_kernel': kernel.COMPILED,
        'newmark_real_time_factor_median': statistics.median(newmark),
        'newmark_real_time_factor_min': min(newmark),
        'newmark_real_time_factor_max': max(newmark),
        'newmark_runs': len(newmark),
        'newmark_sim_seconds_per_run': args.duration,
        'newmark_params': args.params or 'defaults',
        'solve_ivp_dop853_rtol1e-10_real_time_factor': ivp_tight,
        'solve_ivp_dop853_rtol1e-10_nfev': nfev_tight,
        'solve_ivp_dop853_rtol1e-6_real_time_factor': ivp_loose,
        'solve_ivp_dop853_rtol1e-6_nfev': nfev_loose,
        'solve_ivp_sim_seconds': args.ivp_duration,
        'target_real_time_factor': 100.0,
        'cpu_seconds_measured_with': 'time.process_time, one core',
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f'{"integrator":44} {"sim s / CPU s":>14}')
    label = f'Newmark (this package), {result["internal_step_hz"]:.0f} Hz step, median'
    print(f'{label:44} {result["newmark_real_time_factor_median"]:14.1f}')
    print(f'{"  spread over " + str(len(newmark)) + " runs (min - max)":44} '
          f'{min(newmark):6.1f} - {max(newmark):.1f}')
    print(f'{"solve_ivp DOP853 rtol 1e-10":44} {ivp_tight:14.4f}')
    print(f'{"solve_ivp DOP853 rtol 1e-6":44} {ivp_loose:14.4f}')
    print(f'target: >= {result["target_real_time_factor"]:.0f}x real time '
          f'for the Newmark integrator; compiled kernel: {kernel.COMPILED}')


if __name__ == '__main__':
    main()
