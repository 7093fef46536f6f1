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
Speed of ``batch --out``: the model written to a rosbag2 (MCAP) bag.

Runs what ``batch --duration D --out DIR`` runs (the default configuration,
the paper's scenario, the node's block size and every topic), in process
after a short warm-up (numba's cached kernel load and the first imports
are start-up, not throughput), and reports simulated seconds per wall
second including the message encoding and the bag writing, the same per
CPU second (the machine may be shared: CPU time is the steadier figure),
and the bag size per simulated minute. Each figure is the median of
``--repeat`` runs. The target is 20x real time (an hour of data in under
3 minutes).

Usage: ``python bench/bench_batch.py [--duration 20] [--repeat 3] [--json]``
"""

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..'))

from spindle_sim_ros.cli.batch import run_batch  # noqa: E402
from spindle_sim_ros.model import SpindleModel  # noqa: E402
from spindle_sim_ros.node_params import NodeParams  # noqa: E402
from spindle_sim_ros.recording import BagRecorder  # noqa: E402

TARGET = 20.0


def one_run(duration, workdir, name):
    """Return (wall s, cpu s, bag bytes, messages) of one bag run."""
    model = SpindleModel()
    node = NodeParams()
    path = os.path.join(workdir, name)
    recorder = BagRecorder(path, model.config, node.block_size)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        run_batch(model, duration, block_size=node.block_size,
                  progress=False, sink=recorder.write_block, keep=False)
    finally:
        recorder.close()
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    size = recorder.size_bytes
    messages = sum(recorder.counts.values())
    shutil.rmtree(path)
    return wall, cpu, size, messages


def main():
    """Run the benchmark and print the table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=20.0,
                        help='simulated seconds per run (default 20)')
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args()
    workdir = tempfile.mkdtemp(prefix='bench_batch_')
    try:
        one_run(0.2, workdir, 'warmup')
        runs = [one_run(args.duration, workdir, f'run{k}')
                for k in range(args.repeat)]
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    rtf_wall = [args.duration / r[0] for r in runs]
    rtf_cpu = [args.duration / r[1] for r in runs]
    size = statistics.median(r[2] for r in runs)
    result = {
        'duration_s': args.duration,
        'repeat': args.repeat,
        'real_time_factor_wall': statistics.median(rtf_wall),
        'real_time_factor_wall_min': min(rtf_wall),
        'real_time_factor_wall_max': max(rtf_wall),
        'real_time_factor_cpu': statistics.median(rtf_cpu),
        'target_real_time_factor': TARGET,
        'bag_mb_per_sim_minute': size / 1e6 * 60.0 / args.duration,
        'messages_per_sim_second': statistics.median(r[3] for r in runs)
        / args.duration,
        'wall_minutes_per_sim_hour': 60.0 / statistics.median(rtf_wall),
    }
    if args.json:
        print(json.dumps(result))
        return 0
    print(f'batch --out (MCAP), defaults, {args.duration:g} s simulated, '
          f'median of {args.repeat}')
    print(f'{"quantity":42s} {"value":>12s}')
    rows = [
        ('simulated s per wall s (real-time factor)',
         f'{result["real_time_factor_wall"]:.1f}x'),
        ('  spread over the runs (min - max)',
         f'{min(rtf_wall):.1f}-{max(rtf_wall):.1f}x'),
        ('simulated s per CPU s', f'{result["real_time_factor_cpu"]:.1f}x'),
        ('target (incl. serialisation)', f'>= {TARGET:g}x'),
        ('wall minutes per simulated hour',
         f'{result["wall_minutes_per_sim_hour"]:.2f}'),
        ('bag size per simulated minute',
         f'{result["bag_mb_per_sim_minute"]:.0f} MB'),
        ('messages per simulated second',
         f'{result["messages_per_sim_second"]:.0f}'),
    ]
    for label, value in rows:
        print(f'{label:42s} {value:>12s}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
