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

"""Shared command-line handling: ``--params FILE`` and ``--set name=value``."""

import argparse
import sys
from typing import Optional

from ..model.config_io import load_config
from ..model.params import ParameterError, SpindleConfig
from ..node_params import node_fields


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--params`` and ``--set`` to a parser."""
    parser.add_argument('--params', metavar='FILE',
                        help="ROS parameter file (the node's YAML, e.g. "
                        'config/spindle.yaml)')
    parser.add_argument('--set', metavar='NAME=VALUE', action='append',
                        default=[], dest='assignments',
                        help='override one parameter, e.g. '
                        'motor.supply_frequency=40 (repeatable)')


def config_from_args(args: argparse.Namespace) -> SpindleConfig:
    """Build the configuration, or exit 2 with a one-line error."""
    try:
        return load_config(args.params, args.assignments,
                           extra_fields=node_fields(),
                           namespace=getattr(args, 'namespace', '/'))
    except ParameterError as err:
        fail(str(err))


def fail(message: str, code: int = 2) -> None:
    """Print ``error: message`` on one line to stderr and exit."""
    print(f'error: {message}', file=sys.stderr)
    sys.exit(code)


def parse(parser: argparse.ArgumentParser, argv: Optional[list]):
    """Parse ``argv`` (default: ``sys.argv``), dropping ROS arguments."""
    if argv is None:
        argv = sys.argv[1:]
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    return parser.parse_args(argv)
