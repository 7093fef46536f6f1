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
Peak memory of ``plot`` against the length of the bag (issue 12.13).

Writes a bag of each ``--lengths`` simulated seconds with ``batch --out``
(the default configuration), then runs ``plot BAG --json`` in a fresh
process per bag and reports its peak resident set size (``ru_maxrss``) and
wall time. ``plot`` streams the bag and keeps the first HEAD_SAMPLES
samples at the full rate plus at most OVERVIEW_POINTS block means of the
whole run, so the peak should not grow with the length past the head
(20.5 s at 25.6 kHz). ``--source DIR`` runs another source tree's ``plot``
on the same bags (e.g. a checkout of main, for the figure before).

Usage: ``python bench/bench_plot.py [--lengths 30 120] [--source DIR]
[--json]``
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: run in the child: plot, then print its peak RSS (Linux: KiB) as JSON
CHILD = """
import json, resource, sys, time
from spindle_sim_ros.cli import plot
start = time.perf_counter()
code = plot.main([sys.argv[1], '--outdir', sys.argv[2], '--json'])
wall = time.perf_counter() - start
print(json.dumps({'code': code, 'wall_s': wall,
                  'peak_rss_mb': resource.getrusage(
                      resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def _env(source):
    env = dict(os.environ)
    env['PYTHONPATH'] = source + os.pathsep + env.get('PYTHONPATH', '')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return env


def make_bag(seconds, path):
    """Write a ``seconds`` long bag with batch; return its size, bytes."""
    subprocess.run([sys.executable, '-m', 'spindle_sim_ros.cli.batch',
                    '--duration', str(seconds), '--out', path, '--progress',
                    'off', '--json'], check=True, env=_env(ROOT), cwd=ROOT,
                   stdout=subprocess.DEVNULL)
    return sum(os.path.getsize(os.path.join(path, f))
               for f in os.listdir(path))


def measure(bag, outdir, source):
    """Return plot's summary line (code, wall_s, peak_rss_mb)."""
    # cwd = the tree: ``python -c`` puts the working directory first on
    # sys.path, ahead of PYTHONPATH
    res = subprocess.run([sys.executable, '-c', CHILD, bag, outdir],
                         capture_output=True, text=True, env=_env(source),
                         cwd=source, timeout=3600)
    if res.returncode != 0:
        raise RuntimeError(res.stderr[-2000:])
    return json.loads(res.stdout.strip().splitlines()[-1])


def main():
    """Run the benchmark and print the table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--lengths', type=float, nargs='+',
                        default=[30.0, 120.0],
                        help='simulated seconds of each bag (default 30 '
                        '120)')
    parser.add_argument('--source', action='append', default=[],
                        help='another source tree to measure too')
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args()
    workdir = tempfile.mkdtemp(prefix='bench_plot_')
    rows = []
    try:
        for seconds in args.lengths:
            bag = os.path.join(workdir, f'bag_{seconds:g}')
            t0 = time.perf_counter()
            size = make_bag(seconds, bag)
            made = time.perf_counter() - t0
            for source in [ROOT] + [os.path.abspath(s) for s in args.source]:
                got = measure(bag, os.path.join(workdir, 'figs'), source)
                rows.append({'sim_seconds': seconds, 'bag_mb': size / 1e6,
                             'bag_write_s': made, 'source': source, **got})
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    if args.json:
        print(json.dumps({'runs': rows}))
        return 0
    print(f'{"sim s":>7} {"bag MB":>8} {"plot s":>7} {"peak RSS MB":>12}  '
          'source')
    for r in rows:
        print(f'{r["sim_seconds"]:7g} {r["bag_mb"]:8.1f} {r["wall_s"]:7.1f} '
              f'{r["peak_rss_mb"]:12.0f}  {r["source"]}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
