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
    python bench/bench_monitor.py config/sweeps/monitor_heldout.yaml

Builds the sweep (default ``config/sweeps/monitor_tuning.yaml``, the wide
case set; ``monitor_heldout.yaml`` is its held-out twin; ``--seed`` and
``--supply`` replace the base seed and supply frequencies) with
``dataset``, runs the monitor's core over every run, scores the
detections and prints recall, false detections, the share of healthy
windows with an alarm, delays, the monitor's CPU time per simulated
second, and the same per case of the sweep's case axis (e.g. ``fault``:
``outer_rb2_1um``), with what the false detections of a case were.
"""

import argparse
import collections
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(
    __file__))))

from spindle_sim_ros.dataset.build import build  # noqa: E402
from spindle_sim_ros.dataset.manifest import PARQUET, \
    read_manifest  # noqa: E402
from spindle_sim_ros.dataset.score import load_truth, score  # noqa: E402
from spindle_sim_ros.dataset.sweep import expand  # noqa: E402
from spindle_sim_ros.monitor.core import MonitorParams  # noqa: E402
from spindle_sim_ros.monitor.offline import false_alarm_rate, \
    monitor_dataset  # noqa: E402
import yaml  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _case_of(row, axes):
    return ' '.join(str(row[f'swept.{a}']) for a in axes)


def per_case(directory, result, report):
    """
    Return the figures of each case of the sweep's case axes.

    A case is the label of the grid's case axes (``fault: {outer_rb1_1um:
    ...}``), over all values of its parameter axes (speeds, seeds).

    Returns
    -------
    dict
        ``{case: {'runs', 'faults', 'tp', 'fn', 'false', 'false_kinds',
        'windows', 'delay_s': [min, mean, max] or None}}``.

    """
    rows = [r for r in read_manifest(os.path.join(directory, PARQUET))
            if r.get('status') == 'ok']
    axes = [k[len('swept.'):] for k in rows[0] if k.startswith('swept.') and
            not k.startswith('swept.seed') and isinstance(rows[0][k], str)]
    case = {str(r['run_id']): _case_of(r, axes) for r in rows}
    out = collections.OrderedDict()
    for r in rows:
        c = out.setdefault(case[str(r['run_id'])], {
            'runs': 0, 'faults': 0, 'tp': 0, 'fn': 0, 'false': 0,
            'false_kinds': collections.Counter(), 'windows': 0,
            'delays': []})
        c['runs'] += 1
        c['windows'] += result['windows'].get(str(r['run_id']), 0)
    for f in report['faults']:
        c = out[case[f['run_id']]]
        c['faults'] += 1
        c['tp' if f['detected'] else 'fn'] += 1
        if f['delay_s'] is not None:
            c['delays'].append(f['delay_s'])
    for d in report['false_detections']:
        c = out[case[d['run_id']]]
        c['false'] += 1
        c['false_kinds'][f"{d['kind']}@{d['location']}"] += 1
    for c in out.values():
        delays = c.pop('delays')
        c['delay_s'] = [min(delays), sum(delays) / len(delays),
                        max(delays)] if delays else None
        c['false_kinds'] = dict(c['false_kinds'])
    return out


def main() -> int:
    """Build, monitor, score; print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[1])
    ap.add_argument('sweep', nargs='?', default=os.path.join(
        ROOT, 'config', 'sweeps', 'monitor_tuning.yaml'))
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
        'load_average': os.getloadavg()[0],
        'per_case': per_case(out, result, report)}
    if args.json:
        print(json.dumps(figures, indent=1))
        return 0
    for key, value in figures.items():
        if key != 'per_case':
            print(f'{key}: {value}')
    print(f"{'case':28s} runs faults  tp  fn false windows  delay s "
          '(min/mean/max)  false detections')
    for name, c in figures['per_case'].items():
        delay = '/'.join(f'{v:.2f}' for v in c['delay_s']) \
            if c['delay_s'] else '-'
        kinds = ', '.join(f'{k} x{n}' for k, n in c['false_kinds'].items())
        print(f"{name:28s} {c['runs']:4d} {c['faults']:6d} {c['tp']:3d} "
              f"{c['fn']:3d} {c['false']:5d} {c['windows']:7d}  "
              f'{delay:22s} {kinds}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
