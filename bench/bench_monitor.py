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
Score the reference monitor on a sweep, offline (doc/monitor.md).

    python bench/bench_monitor.py [SWEEP] [--out DIR] [--seed N] [--json]

Builds the sweep (default ``config/sweeps/monitor.yaml``; ``--seed`` and
``--supply`` replace its base seed and supply frequencies, for held-out
sweeps) with ``dataset``, runs the monitor's core over every run, scores
the detections and prints recall, false detections, the share of healthy
windows with an alarm, delays, and the monitor's CPU time per simulated
second.
"""

import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(
    __file__))))

from spindle_sim_ros.dataset.build import build  # noqa: E402
from spindle_sim_ros.dataset.score import load_truth, score  # noqa: E402
from spindle_sim_ros.dataset.sweep import expand  # noqa: E402
from spindle_sim_ros.monitor.core import MonitorParams  # noqa: E402
from spindle_sim_ros.monitor.offline import false_alarm_rate, \
    monitor_dataset  # noqa: E402
import yaml  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main() -> int:
    """Build, monitor, score; print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[1])
    ap.add_argument('sweep', nargs='?', default=os.path.join(
        ROOT, 'config', 'sweeps', 'monitor.yaml'))
    ap.add_argument('--out', help='dataset directory (default: temporary)')
    ap.add_argument('--seed', type=int, help="replace the sweep's seed")
    ap.add_argument('--supply', type=float, nargs='+',
                    help='replace the supply frequencies, Hz')
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    with open(args.sweep, encoding='utf-8') as f:
        doc = yaml.safe_load(f)
    if args.seed is not None:
        doc['seed'] = args.seed
    if args.supply:
        doc['grid']['motor.supply_frequency'] = list(args.supply)
    out = args.out or tempfile.mkdtemp(prefix='bench_monitor_')
    build(expand(doc, args.sweep), out, workers=args.workers,
          progress=False)
    params = MonitorParams()
    cpu, wall = time.process_time(), time.perf_counter()
    result = monitor_dataset(out, params)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    runs = load_truth(out)
    report = score(runs, result['detections'])
    fa = false_alarm_rate(out, params, result)
    sim_s = sum(r['end'] for r in runs)
    o = report['overall']
    figures = {
        'runs': len(runs), 'faults': o['faults'], 'tp': o['tp'],
        'fn': o['fn'], 'fp': o['fp'], 'detections': o['detections'],
        'recall': o['recall'], 'precision': o['precision'],
        'false_detection_share': o['fp'] / o['detections']
        if o['detections'] else 0.0,
        'healthy_windows': fa['healthy_windows'],
        'healthy_windows_with_alarm': fa['windows_with_alarm'],
        'delay_s': o['delay_s'],
        'per_kind': {k: {'tp': v['tp'], 'fn': v['fn'], 'fp': v['fp'],
                         'delay_mean_s': v['delay_s']['mean']}
                     for k, v in report['per_kind'].items()},
        'monitor_cpu_s_per_sim_s': cpu / sim_s if sim_s else None,
        'monitor_wall_s': wall, 'dataset': out,
        'load_average': os.getloadavg()[0]}
    if args.json:
        print(json.dumps(figures, indent=1))
    else:
        for key, value in figures.items():
            print(f'{key}: {value}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
