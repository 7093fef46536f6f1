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
Scheduling stalls of this machine, without ROS: the baseline for overruns.

A plain Python loop with the node's duty cycle at real_time_factor 10
(about 1 ms of work every 4 ms) measures how late each cycle ends. Stalls
longer than the node's overrun limit (36 ms at 10x) seen here come from
the machine (a shared VM: the process is not scheduled), not from the
node; ``bench_node.py``'s overrun counts should be read against them.

Usage: ``python bench/bench_jitter.py [--seconds 10] [--json]``
"""

import argparse
import json
import os
import time

import numpy as np

WORK_S = 0.001
PERIOD_S = 0.004
OVERRUN_LIMIT_MS = 36.0


def measure(seconds):
    """Return the extra delay of every cycle beyond its period, ms."""
    gaps = []
    start = last = time.perf_counter()
    while last - start < seconds:
        busy = time.perf_counter()
        while time.perf_counter() - busy < WORK_S:
            pass
        time.sleep(PERIOD_S - WORK_S)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    return (np.array(gaps) - PERIOD_S) * 1000.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args()
    extra = measure(args.seconds)
    result = {
        'cycles': int(len(extra)),
        'extra_delay_ms_median': float(np.median(extra)),
        'extra_delay_ms_p99': float(np.percentile(extra, 99)),
        'extra_delay_ms_max': float(extra.max()),
        'cycles_over_overrun_limit': int(np.sum(extra > OVERRUN_LIMIT_MS)),
        'overrun_limit_ms': OVERRUN_LIMIT_MS,
        'load_average_1min': os.getloadavg()[0],
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f'{"quantity":44} {"value":>10}')
    print(f'{"cycles of 1 ms work every 4 ms":44} {result["cycles"]:10d}')
    for key in ('median', 'p99', 'max'):
        value = result[f'extra_delay_ms_{key}']
        print(f'{"extra delay, " + key + " (ms)":44} {value:10.2f}')
    print(f'{"cycles late by more than 36 ms":44} '
          f'{result["cycles_over_overrun_limit"]:10d}')
    print(f'(load average {result["load_average_1min"]:.2f})')


if __name__ == '__main__':
    main()
