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
``modal``: eigenfrequencies of the mean-stiffness system (paper Table 3).

Usage: ``ros2 run spindle_sim_ros modal [--json] [--params FILE]
[--set name=value ...]``.
"""

import argparse
import json

from .common import add_config_arguments, config_from_args, parse
from ..model.calibration import TABLE3_HZ
from ..model.structure import build_structure, eigenfrequencies


def main(argv=None):
    """Print the eigenfrequencies, Hz, as a table or as JSON."""
    parser = argparse.ArgumentParser(
        prog='modal', description='Eigenfrequencies (Hz) of the spindle '
        'drive at its mean mesh stiffness (paper Table 3).')
    add_config_arguments(parser)
    parser.add_argument('--json', action='store_true',
                        help='print {"eigenfrequencies_hz": [...]}')
    args = parse(parser, argv)
    config = config_from_args(args, check_model=False)
    freqs = [float(f) for f in eigenfrequencies(build_structure(config))]
    if args.json:
        print(json.dumps({'eigenfrequencies_hz': freqs}))
        return 0
    print(f'{"mode":>4}  {"model (Hz)":>10}  {"Table 3 (Hz)":>12}  '
          f'{"deviation":>9}')
    for i, (got, paper) in enumerate(zip(freqs, TABLE3_HZ)):
        dev = '' if paper == 0 else f'{100 * (got / paper - 1):+8.2f}%'
        print(f'F{i + 1:<3}  {got:10.1f}  {paper:12.1f}  {dev:>9}')
    return 0


if __name__ == '__main__':  # pragma: no cover
    raise SystemExit(main())
