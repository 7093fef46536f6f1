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
``batch``: run the model offline, as fast as it goes.

Usage: ``ros2 run spindle_sim_ros batch --duration S [--npz FILE]
[--json] [--params FILE] [--set name=value ...]``.

With no options but ``--duration`` and ``--npz`` it runs the paper's
scenario: the motor energised at t = 0 from rest, pump load, no cutting
(cutting only if ``cutting.enabled`` is set).
"""

import argparse
import json
import sys
import time

import numpy as np

from .common import add_config_arguments, config_from_args, fail, parse
from ..model import Commands, NumericalError, SIGNALS, SpindleModel


def run_batch(model, duration, block_size=25600, progress=True):
    """
    Run ``duration`` seconds of the paper's scenario.

    Returns
    -------
    (dict, float)
        Every signal of ``SIGNALS`` at the DAQ rate, and the wall time, s.

    """
    from tqdm import tqdm
    total = int(round(duration * model.rate))
    state = model.initial_state(Commands())
    chunks = []
    start = time.perf_counter()
    with tqdm(total=total, unit='sample', unit_scale=True,
              disable=not progress, file=sys.stderr,
              desc='simulating') as bar:
        done = 0
        while done < total:
            n = min(block_size, total - done)
            chunks.append(model.advance(state, n, Commands()).data)
            done += n
            bar.update(n)
    wall = time.perf_counter() - start
    data = np.concatenate(chunks) if chunks else np.empty((0, 17))
    signals = {'t': np.arange(total) / model.rate}
    for i, name in enumerate(SIGNALS[1:]):
        signals[name] = data[:, i]
    return signals, wall


def main(argv=None):
    """Run the model and write/print what was asked."""
    parser = argparse.ArgumentParser(
        prog='batch', description='Run the spindle model offline for '
        'DURATION seconds of simulated time, as fast as it can.')
    add_config_arguments(parser)
    parser.add_argument('--duration', type=float, required=True,
                        help='simulated time, s')
    parser.add_argument('--npz', metavar='FILE',
                        help='write every signal at the DAQ rate (numpy '
                        '.npz, SI units, names as the truth topic)')
    parser.add_argument('--json', action='store_true',
                        help='print a JSON summary on stdout')
    args = parse(parser, argv)
    if not (args.duration > 0 and np.isfinite(args.duration)):
        fail(f'--duration={args.duration}: must be a positive number of '
             'seconds')
    config = config_from_args(args)
    model = SpindleModel(config)
    try:
        signals, wall = run_batch(model, args.duration,
                                  progress=sys.stderr.isatty())
    except NumericalError as err:
        fail(str(err), code=1)
    if args.npz:
        np.savez(args.npz, **signals)
    rpm = 60.0 / (2.0 * np.pi)
    summary = {
        'sim_seconds': args.duration,
        'wall_seconds': wall,
        'real_time_factor': args.duration / wall if wall > 0 else None,
        'samples': int(len(signals['t'])),
        'daq_rate_hz': model.rate,
        'final_motor_rpm': float(signals['motor_speed'][-1] * rpm),
        'npz': args.npz,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(f'simulated {summary["sim_seconds"]:g} s in {wall:.2f} s '
              f'({summary["real_time_factor"]:.1f}x real time), '
              f'{summary["samples"]} samples at {model.rate:g} Hz; final '
              f'motor speed {summary["final_motor_rpm"]:.1f} rpm'
              + (f'; wrote {args.npz}' if args.npz else ''))
    return 0


if __name__ == '__main__':  # pragma: no cover
    raise SystemExit(main())
