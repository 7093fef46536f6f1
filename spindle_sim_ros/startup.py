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
Start-up of the ``sim`` executable.

Parameter files are checked before rcl reads them (one-line errors), then
the node spins until a signal stops it (exit 0).
"""

import gc
import os
import sys
from typing import Callable, List, Optional, Tuple

from .model import ParameterError, SpindleConfig
from .model.config_io import check_file_values, read_parameter_file
from .model.params import all_fields
from .model.scenario import load_scenario, ScenarioError, ScenarioRunner
from .node_params import node_fields
from .ros_params import StartupError

NODE_NAME = 'spindle_sim'


def _ros_args(args: List[str]) -> List[List[str]]:
    """Return the ``(flag, value)`` pairs of every ``--ros-args`` section."""
    pairs = []
    in_ros = False
    k = 0
    while k < len(args):
        arg = args[k]
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg in ('--params-file', '-r', '--remap') and \
                k + 1 < len(args):
            pairs.append([arg, args[k + 1]])
            k += 1
        k += 1
    return pairs


def node_identity(args: List[str]) -> Tuple[str, str]:
    """
    Return the node's (name, namespace) after the command line's remaps.

    Only ``__node``/``__name`` and ``__ns`` rules, plain or prefixed with
    this node's name (``spindle_sim:__ns:=/x``), as rcl applies them.
    """
    name, namespace = NODE_NAME, '/'
    for flag, rule in _ros_args(args):
        if flag == '--params-file':
            continue
        left, sep, rhs = rule.partition(':=')
        target, _, lhs = left.rpartition(':')
        if not sep or (target and target != NODE_NAME):
            continue
        if lhs in ('__node', '__name'):
            name = rhs
        elif lhs == '__ns':
            namespace = rhs
    return name, namespace


def precheck_params_files(args: List[str]) -> None:
    """
    Validate every ``--params-file`` before rcl parses it.

    rcl reports a broken file with several log lines and no parameter
    name; reading it here first gives one line naming the parameter.
    Values are typed as rcl types them (``5e-06`` is a double) and only
    the sections that apply to this node (``/**``, ``/**/spindle_sim``,
    ``/ns/spindle_sim``, ... after the command line's ``__ns`` and
    ``__node`` remaps) are checked, as rcl applies them.

    Raises
    ------
    StartupError
        On an unreadable file, an unknown name or a bad value.

    """
    infos = dict(node_fields())
    infos.update(all_fields())
    name, namespace = node_identity(args)
    for flag, path in _ros_args(args):
        if flag != '--params-file':
            continue
        try:
            check_file_values(read_parameter_file(path, name, namespace,
                                                  require=False), infos)
        except ParameterError as err:
            raise StartupError(f'{path}: {err}') from None


def scenario_runner(path: str, config: SpindleConfig
                    ) -> Optional[ScenarioRunner]:
    """
    Return the runner of the ``scenario`` file (None for ``''``).

    Raises
    ------
    StartupError
        On a bad scenario file (one line naming the event).

    """
    if not path:
        return None
    try:
        scenario = load_scenario(path, config)
    except ScenarioError as err:
        raise StartupError(str(err)) from None
    return ScenarioRunner(scenario, config.sensor.daq_rate_hz)


def run(factory: Callable[[], object], args: Optional[List[str]] = None
        ) -> int:
    """
    Run the node ``factory()`` builds; return the exit code.

    1 on a configuration error (one line on stderr), 0 on SIGINT/SIGTERM.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    argv = list(sys.argv if args is None else args)
    # rcutils buffers log lines when stderr is not a terminal; the status
    # line is how a user (or a pipe) sees the node is alive, so unbuffer
    os.environ.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '0')
    try:
        precheck_params_files(argv)
    except StartupError as err:
        print(f'{NODE_NAME}: {err}', file=sys.stderr)
        return 1
    try:
        rclpy.init(args=argv)
    except Exception as err:  # noqa: B902 - RCLError on a bad --ros-args
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        print(f'{NODE_NAME}: cannot start: {first}', file=sys.stderr)
        return 1
    node = None
    try:
        node = factory()
        # numba, scipy and rclpy leave ~10^5 long-lived objects: a full
        # collection through them stalls a tick by ~40 ms; freezing them
        # keeps collections to the objects the loop creates
        gc.collect()
        gc.freeze()
        rclpy.spin(node)
    except StartupError as err:
        print(f'{NODE_NAME}: {err}', file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # SIGINT / SIGTERM: a normal way to stop the node
    except Exception:  # noqa: B902
        # a signal shuts the context down while a callback may still be
        # publishing (its 'context is invalid' error is part of stopping)
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
