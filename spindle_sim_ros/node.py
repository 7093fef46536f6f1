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
The ``spindle_sim`` node: a virtual spindle streaming in real time.

The node is thin glue: ROS parameters -> :class:`SpindleConfig`, one
``model.advance`` of ``block_size`` samples per timer tick, and the block
-> messages conversion of :mod:`spindle_sim_ros.messages`. Topic,
parameter and service reference: doc/interface.md.

Timing. Sample ``i`` is at simulated time ``i / daq_rate_hz`` (t = 0 at
node start); every header stamp is that simulated time, never the wall
clock, so blocks are contiguous whatever the wall clock does. Blocks are
paced against a steady wall clock: the block ending at sample ``i`` is due
at ``anchor + i / (daq_rate_hz * real_time_factor)``. A tick runs every
block that is due; a block later than its tick's normal batch allows by
more than one block period (at least 20 ms) is an overrun, counted in
``diagnostics``. The node then runs the late blocks back to back until it
has caught up: it never drops or repeats samples.
"""

import gc
import math
import os
import sys
import time
from typing import Any, Dict, List, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Wrench, WrenchStamped
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, \
    ParameterDescriptor, ParameterType, SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, \
    ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState, PointCloud2
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from . import messages
from .fault_topics import current_labels, label_array, LabelTracker
from .interface import diagnostic_values
from .model import Commands, NumericalError, ParameterError, \
    SpindleConfig, SpindleModel
from .model.config_io import read_parameter_file
from .model.kernel import C_OMEGA_SYNC
from .model.params import all_fields, coerce, FieldInfo
from .model.scenario import load_scenario, ScenarioError, ScenarioRunner
from .node_params import node_fields, node_params_from

NODE_NAME = 'spindle_sim'

#: largest accepted cutting force component, N (|force.x|, |force.y|)
MAX_CUTTING_FORCE = 1e5
#: largest accepted cutting torque, N m: the load.torque upper bound
MAX_TORQUE = float(all_fields()['load.torque'].hi)

#: |d(speed)/dt| below this fraction of the synchronous speed per second
#: (1 %/s, 1.6 rad/s^2 at 50 Hz) counts as steady; block means of a steady
#: run vary by about 0.3 rad/s^2, a run-up accelerates at ~1000 rad/s^2
STEADY_SLOPE = 0.01
#: motor speed below this fraction of the synchronous speed, motor off:
#: stopped
STOPPED_SPEED = 0.01

READ_ONLY_MODEL = ('read-only: fixes the model structure, matrices, time step '
                   'or rates at start; set it in the parameter file '
                   '(--params-file) or with -p name:=value')
READ_ONLY_NODE = 'read-only: takes effect at start only'

LATE_MIN = 0.02  # s, smallest lateness counted as an overrun
#: test-only hook (environment variable): at the first block at or after
#: this simulated time, s, the node overwrites its state with NaN as a
#: diverging integration would, so the recovery (ERROR, reset) is testable
POISON_ENV = 'SPINDLE_SIM_TEST_POISON_AT'
#: depth of the command subscriptions: a burst of commands while a tick
#: catches up must be taken (and checked, and counted), not overwritten
COMMAND_DEPTH = 100
TICK_BUDGET = 0.05  # s of wall time a tick may spend catching up
#: shortest timer period, s: each executor wake-up costs ~0.5 ms of
#: Python, so above 25 blocks/s (real_time_factor > 2 at the defaults) a
#: tick runs several blocks instead of waking up more often
MIN_TICK = 0.02
HISTORY_SECONDS = 2.0  # s of simulated time kept by each data writer


def _qos(depth: int) -> QoSProfile:
    # REP 2003: system default reliability (reliable) and durability
    # (volatile); the depth is explicit because the RMW's default (1 for
    # Fast DDS) would let a reliable writer overwrite unacknowledged Imu
    # samples of a 64-message block burst (see HISTORY_SECONDS)
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


class StartupError(RuntimeError):
    """Bad configuration at start; the message is one line."""


def descriptor(info: FieldInfo, read_only_reason: str) -> ParameterDescriptor:
    """Return the ROS parameter descriptor of one parameter."""
    unit = f' [{info.units}]' if info.units else ''
    text = f'{info.description}{unit}'
    if info.type in (int, float):
        text += f'; range {info.range_text()}'
        if info.lo_open:
            text += ' (lower bound excluded)'
    elif getattr(info, 'choices', ()):
        text += f'; {info.range_text()}'
    kinds = {bool: ParameterType.PARAMETER_BOOL,
             int: ParameterType.PARAMETER_INTEGER,
             float: ParameterType.PARAMETER_DOUBLE,
             str: ParameterType.PARAMETER_STRING}
    d = ParameterDescriptor(name=info.name, type=kinds[info.type],
                            description=text, read_only=not info.runtime)
    if not info.runtime:
        d.additional_constraints = read_only_reason
    if info.type is float:
        d.floating_point_range = [FloatingPointRange(
            from_value=float(info.lo), to_value=float(info.hi), step=0.0)]
    elif info.type is int:
        d.integer_range = [IntegerRange(from_value=int(info.lo),
                                        to_value=int(info.hi), step=1)]
    return d


class SpindleSimNode(Node):
    """
    The virtual spindle node.

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``namespace``,
        ``parameter_overrides``, ``context``).

    Raises
    ------
    StartupError
        When a parameter value is invalid (one-line message naming it).

    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._model_infos = all_fields()
        self._node_infos = node_fields()
        self.config, self.params = self._declare_parameters()
        try:
            self.model = SpindleModel(self.config)
        except ParameterError as err:
            raise StartupError(str(err)) from None
        self.encoder = messages.BlockEncoder(self.config,
                                             self.params.frame_prefix)
        self._labels = LabelTracker()
        self.scenario = self._load_scenario()
        if self.scenario is not None:
            # the scenario's events drive the run from t = 0, as in batch
            # --scenario (the motor starts on a start event, not autostart)
            self.commands = self.scenario.initial
            self.state = self.model.initial_state(
                self.scenario.initial_commands())
        else:
            self.commands = Commands(motor_on=self.params.autostart)
            self.state = self.model.initial_state(self.commands)

        # counters for diagnostics
        self.overruns = 0
        self.rejected_commands = 0
        self.rejected_parameters = 0
        self.numerical_errors = 0
        self.resyncs = 0
        self._resync_info = (0.0, 0)  # lag abandoned (s), sample index
        self._resync_mark = False  # mark the next truth message
        self._param_requests = self._param_accepted = 0
        poison = os.environ.get(POISON_ENV)
        self._poison_index = None if not poison else int(round(
            float(poison) * self.config.sensor.daq_rate_hz))
        self.blocks = 0
        self._max_lateness = 0.0  # s, worst block lateness this period
        self.run_state = 'stopped'
        self._last_block = None
        self._prev_mean_speed: Optional[float] = None
        self._last_error = ''

        self._create_interfaces()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = None
        self._anchor_wall, self._anchor_index = None, 0
        self._start_timer()
        self._diag_mark = self._status_mark = self._mark()
        self._diag_timer = self.create_timer(1.0, self._publish_diagnostics,
                                             clock=self._steady)
        self._status_timer = None
        self._start_status_timer()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # count every refused set, including those rclpy refuses before
        # _on_set_parameters (type, range, read-only, undeclared)
        self.add_pre_set_parameters_callback(self._count_request)
        self.add_post_set_parameters_callback(self._count_accepted)
        self.get_logger().info(
            f'spindle_sim: {self.config.sensor.daq_rate_hz:g} Hz DAQ, '
            f'{self.params.block_size} samples/block, Imu '
            f'{self.config.sensor.imu_rate_hz:g} Hz, real-time factor '
            f'{self.params.real_time_factor:g}, motor '
            f'{"on" if self.commands.motor_on else "off (call start)"}')

    # -- parameters --------------------------------------------------------

    def _declare_parameters(self):
        overrides = self._parameter_overrides
        infos = dict(self._node_infos)
        infos.update(self._model_infos)
        for name in overrides:
            if name not in infos and name != 'use_sim_time' and \
                    not name.startswith('qos_overrides.'):
                raise StartupError(f'parameter {name}='
                                   f'{overrides[name].value!r}: unknown '
                                   'parameter')
        values: Dict[str, Any] = {}
        for name, info in infos.items():
            if name in overrides:
                self._accept_int_for_float(name, info)
            reason = READ_ONLY_NODE if name in self._node_infos \
                else READ_ONLY_MODEL
            try:
                param = self.declare_parameter(name, info.default,
                                               descriptor(info, reason))
            except Exception as err:  # noqa: B902 - rclpy raises several
                raise StartupError(self._declare_error(name, info, err)
                                   ) from None
            values[name] = param.value
        try:
            params = node_params_from({n: values[n]
                                       for n in self._node_infos})
            config = SpindleConfig().replace(
                **{n: values[n] for n in self._model_infos})
        except ParameterError as err:
            raise StartupError(str(err)) from None
        return config, params

    def _accept_int_for_float(self, name: str, info: FieldInfo) -> None:
        # YAML and -p give 50 for 50.0; rclpy would reject it as an integer
        # for a double parameter, so convert it (bools are not numbers)
        value = self._parameter_overrides[name].value
        if info.type is float and isinstance(value, int) and \
                not isinstance(value, bool):
            self._parameter_overrides[name] = Parameter(name,
                                                        value=float(value))

    def _declare_error(self, name: str, info: FieldInfo, err: Exception
                       ) -> str:
        value = self._parameter_overrides[name].value \
            if name in self._parameter_overrides else info.default
        try:
            coerce(info, value)
        except ParameterError as perr:
            return str(perr)
        expected = {bool: 'true or false', int: 'an integer',
                    float: 'a number', str: 'a string'}[info.type]
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        return f'parameter {name}={value!r}: expected {expected} ({first})'

    def _count_request(self, params: List[Parameter]) -> List[Parameter]:
        self._param_requests += len(params)
        return params

    def _count_accepted(self, params: List[Parameter]) -> None:
        self._param_accepted += len(params)

    def _on_set_parameters(self, params: List[Parameter]
                           ) -> SetParametersResult:
        model_changes, node_changes = {}, {}
        for p in params:
            if p.name in self._model_infos:
                model_changes[p.name] = p.value
            elif p.name in self._node_infos:
                node_changes[p.name] = p.value
        try:
            config = self.config.replace(**model_changes) \
                if model_changes else self.config
            node = node_params_from(node_changes, self.params)
            model = SpindleModel(config) if model_changes else self.model
        except ParameterError as err:
            self.rejected_parameters += 1
            self.get_logger().warning(f'rejected: {err}')
            return SetParametersResult(successful=False, reason=str(err))
        old = self.params
        self.config, self.params, self.model = config, node, model
        if node.real_time_factor != old.real_time_factor:
            self._anchor()
            self._start_timer()
        if node.status_period != old.status_period:
            self._start_status_timer()
        return SetParametersResult(successful=True)

    # -- interfaces --------------------------------------------------------

    def _create_interfaces(self) -> None:
        # Writer history: HISTORY_SECONDS of simulated time per stream. A
        # reliable KEEP_LAST writer drops what a reader has not
        # acknowledged once its history is full, so this is how far a
        # subscriber may lag (a busy machine, a catch-up burst) without
        # losing samples; 2 s is ~11 MB of messages at the defaults.
        blocks = max(10, int(math.ceil(HISTORY_SECONDS * self.config.sensor
                                       .daq_rate_hz / self.params.block_size)))
        imu = max(100, int(math.ceil(HISTORY_SECONDS *
                                     self.config.sensor.imu_rate_hz)))
        self.pubs = {
            'vibration': self.create_publisher(PointCloud2, 'vibration',
                                               _qos(blocks)),
            'truth': self.create_publisher(PointCloud2, 'truth',
                                           _qos(blocks)),
            'joint_states': self.create_publisher(JointState, 'joint_states',
                                                  _qos(blocks)),
            'mesh_force': self.create_publisher(WrenchStamped, 'mesh_force',
                                                _qos(blocks)),
        }
        for sensor in messages.SENSORS:
            self.pubs[f'accel/{sensor}'] = self.create_publisher(
                Imu, f'accel/{sensor}', _qos(imu))
        # The Imu streams publish serialized bytes, 128 per block: calling
        # the rclpy publisher's C handle directly skips the Python wrapper
        # (type dispatch and a context manager per message, about half the
        # cost); where rclpy lacks it, Publisher.publish(bytes) is used
        self._raw_publish = {}
        for topic, pub in self.pubs.items():
            handle = getattr(pub, '_Publisher__publisher', None)
            if topic.startswith('accel/') and \
                    hasattr(handle, 'publish_raw'):
                self._raw_publish[topic] = handle.publish_raw
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics',
                                              _qos(10))
        latched = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.fault_pub = self.create_publisher(DiagnosticArray,
                                               'fault_labels', latched)
        self._publish_labels(0, 0.0)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', _qos(10)) \
            if self.params.publish_clock else None
        self.create_subscription(Wrench, 'cmd/cutting', self._on_cutting,
                                 _qos(COMMAND_DEPTH))
        self.create_subscription(Float64, 'cmd/load_torque',
                                 self._on_load_torque, _qos(COMMAND_DEPTH))
        self.create_service(Trigger, 'start', self._srv_start)
        self.create_service(Trigger, 'stop', self._srv_stop)
        self.create_service(Trigger, 'reset', self._srv_reset)

    # -- commands ----------------------------------------------------------

    def _reject(self, topic: str, why: str) -> None:
        self.rejected_commands += 1
        self.get_logger().warning(f'{topic} rejected: {why}; keeping the '
                                  'previous value')

    def _on_cutting(self, msg: Wrench) -> None:
        values = (msg.force.x, msg.force.y, msg.force.z, msg.torque.x,
                  msg.torque.y, msg.torque.z)
        if not all(math.isfinite(v) for v in values):
            return self._reject('cmd/cutting', f'non-finite value in {values}')
        if abs(msg.force.x) > MAX_CUTTING_FORCE or \
                abs(msg.force.y) > MAX_CUTTING_FORCE:
            return self._reject('cmd/cutting', f'force ({msg.force.x:g}, '
                                f'{msg.force.y:g}) N beyond +/-'
                                f'{MAX_CUTTING_FORCE:g} N')
        if not 0.0 <= msg.torque.z <= MAX_TORQUE:
            return self._reject('cmd/cutting', f'torque.z {msg.torque.z:g} '
                                f'N m outside [0, {MAX_TORQUE:g}] N m')
        self.commands = self.commands.replace(
            cutting_force_tangential=float(msg.force.x),
            cutting_force_normal=float(msg.force.y),
            cutting_torque=float(msg.torque.z))

    def _on_load_torque(self, msg: Float64) -> None:
        value = msg.data
        if not math.isfinite(value):
            return self._reject('cmd/load_torque', f'{value} is not finite')
        if not 0.0 <= value <= MAX_TORQUE:
            return self._reject('cmd/load_torque', f'{value:g} N m outside '
                                f'[0, {MAX_TORQUE:g}] N m')
        self.commands = self.commands.replace(load_torque=float(value))

    def _srv_start(self, request, response):
        was_on = self.commands.motor_on
        self.commands = self.commands.replace(motor_on=True)
        response.success = True
        response.message = 'motor already energised' if was_on else \
            'motor energised'
        return response

    def _srv_stop(self, request, response):
        was_on = self.commands.motor_on
        self.commands = self.commands.replace(motor_on=False)
        response.success = True
        response.message = 'motor de-energised: coasting down' if was_on \
            else 'motor already de-energised'
        return response

    def _srv_reset(self, request, response):
        self._reset_to_rest()
        response.success = True
        response.message = ('at rest, motor de-energised, commands cleared; '
                            'call start to run up')
        return response

    def _reset_to_rest(self) -> None:
        # time runs on (stamps stay contiguous); the drive is back at rest
        self.commands = Commands(motor_on=False)
        index = self.state.sample_index
        self.state = self.model.initial_state(self.commands)
        self.state.sample_index = index
        self._prev_mean_speed = None

    # -- pacing ------------------------------------------------------------

    def _now(self) -> float:
        return time.monotonic()

    def _anchor(self) -> None:
        self._anchor_wall = self._now()
        self._anchor_index = self.state.sample_index

    def _samples_per_wall_second(self) -> float:
        return self.config.sensor.daq_rate_hz * self.params.real_time_factor

    def _block_period(self) -> float:
        return self.params.block_size / self._samples_per_wall_second()

    def _start_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._tick_period = max(self._block_period(), MIN_TICK)
        self._timer = self.create_timer(self._tick_period, self._tick,
                                        clock=self._steady)

    def _due(self, end_index: int) -> float:
        """Return the wall time at which the sample end_index is due, s."""
        return self._anchor_wall + (end_index - self._anchor_index) / \
            self._samples_per_wall_second()

    def _tick(self) -> None:
        start = self._now()
        if self._anchor_wall is None:
            # anchor on the first tick, not at construction: start-up
            # (imports, discovery) is not a simulation overrun
            self._anchor()
        period = self._block_period()
        # the first block of a tick is normally up to one tick minus one
        # block late; an overrun is a block later than that by more than
        # one block period (at least LATE_MIN)
        late_limit = self._tick_period - period + max(period, LATE_MIN)
        n = self.params.block_size
        while self.context.ok():  # SIGINT/SIGTERM shut it down: stop
            now = self._now()
            # run a block once the wall clock is within half a block of its
            # end: timer jitter then neither skips nor doubles ticks
            lateness = now - self._due(self.state.sample_index + n)
            if lateness < -0.5 * period:
                return
            if lateness > self.params.max_lag:
                self._resync(lateness)
                continue  # re-anchored: the next block is on time again
            if lateness > late_limit:
                self.overruns += 1
            self._max_lateness = max(self._max_lateness, lateness)
            self._step(n)
            if self._now() - start > TICK_BUDGET:
                return  # let services and subscriptions in; resume next tick

    def _resync(self, lag: float) -> None:
        # too far behind to catch up: restart the pace from this sample;
        # samples stay contiguous, only the wall-clock relation jumps
        self.resyncs += 1
        index = self.state.sample_index
        self._resync_info = (lag, index)
        self._resync_mark = True
        self._anchor()
        self.get_logger().error(
            f'{lag:.1f} s behind the wall clock, beyond max_lag '
            f'({self.params.max_lag:g} s): resynchronised at sample {index} '
            f'(t = {index / self.config.sensor.daq_rate_hz:.6f} s); no '
            'sample dropped, the backlog is abandoned (truth field resync)')

    def _load_scenario(self) -> Optional[ScenarioRunner]:
        """Return the runner of the ``scenario`` file, or None."""
        if not self.params.scenario:
            return None
        try:
            scenario = load_scenario(self.params.scenario, self.config)
        except ScenarioError as err:
            raise StartupError(str(err)) from None
        return ScenarioRunner(scenario, self.config.sensor.daq_rate_hz)

    def _advance(self, n: int):
        if self.scenario is None:
            return self.model.advance(self.state, n, self.commands)
        # events at their own samples, by the same calls as batch makes;
        # their parameter changes replace the model (not the ROS values)
        self.model, self.commands, block = self.scenario.advance(
            self.model, self.state, n, self.commands)
        self.config = self.model.config
        return block

    def _step(self, n: int) -> None:
        if self._poison_index is not None and \
                self.state.sample_index >= self._poison_index:
            self._poison_index = None
            self.state.x[:] = math.nan  # POISON_ENV: a diverged state
        try:
            block = self._advance(n)
        except NumericalError as err:
            self.numerical_errors += 1
            self._last_error = str(err)
            self.get_logger().error(f'{err}; back to rest, motor off')
            self._reset_to_rest()
            block = self._advance(n)
        self.blocks += 1
        self._last_block = block
        self._classify(block)

        if self.clock_pub is not None:
            last = block.start_index + len(block) - 1
            self.clock_pub.publish(ClockMsg(clock=messages.index_to_time(
                last, block.rate)))
        # the model's config: runtime accel.* changes (parameter sets,
        # scenario events) reach the sensor stage from this block
        msgs = self.encoder.encode(block, self.model.config)
        if self._resync_mark:
            # the first block after a resynchronisation: marked in truth
            self._resync_mark = False
            msgs['truth'] = self.encoder.truth(block, resync=True)
        for topic, msg in msgs.items():
            if isinstance(msg, list):
                publish = self._raw_publish.get(topic)
                if publish is not None and msg and isinstance(msg[0], bytes):
                    for m in msg:
                        publish(m)
                else:
                    for m in msg:
                        self.pubs[topic].publish(m)
            else:
                self.pubs[topic].publish(msg)
        # the block-mean speed: label frequencies follow the speed, not its
        # mesh-frequency ripple (which would republish every block)
        self._publish_labels(block.start_index + len(block) - 1,
                             float(np.mean(block['motor_speed'])))

    def _publish_labels(self, index: int, motor_speed: float) -> None:
        # fault_labels: at t = 0, then whenever the active faults change
        rate = self.config.sensor.daq_rate_hz
        labels = current_labels(self.model.config, index / rate, motor_speed)
        if self._labels.changed(labels):
            self.fault_pub.publish(label_array(
                labels, messages.index_to_time(index, rate),
                self.params.hardware_id))

    def _classify(self, block) -> None:
        speed = block['motor_speed']
        mean = float(speed.mean())
        sync = self.model.command_vector(self.commands)[C_OMEGA_SYNC]
        if not self.commands.motor_on:
            self.run_state = 'stopped' if abs(speed[-1]) < \
                STOPPED_SPEED * sync else 'coast-down'
        elif self._prev_mean_speed is not None and \
                abs(mean - self._prev_mean_speed) * block.rate / len(block) \
                < STEADY_SLOPE * sync:
            self.run_state = 'steady'
        else:
            self.run_state = 'run-up'
        self._prev_mean_speed = mean

    # -- status and diagnostics ---------------------------------------------

    def _mark(self):
        return (self._now(), self.state.sample_index, self.overruns,
                self.rejected_commands, self.numerical_errors, self.resyncs)

    def _achieved(self, mark) -> float:
        wall = self._now() - mark[0]
        sim = (self.state.sample_index - mark[1]) / \
            self.config.sensor.daq_rate_hz
        return sim / wall if wall > 0 else 0.0

    def speeds(self):
        """Return motor rpm, spindle rpm and mesh frequency (Hz), last sample."""
        if self._last_block is None:
            return 0.0, 0.0, 0.0
        motor = float(self._last_block['motor_speed'][-1])
        spindle = float(self._last_block['spindle_speed'][-1])
        rpm = 60.0 / (2.0 * math.pi)
        return motor * rpm, spindle * rpm, \
            abs(motor) / (2.0 * math.pi) * self.config.gear.z1

    def _start_status_timer(self) -> None:
        if self._status_timer is not None:
            self.destroy_timer(self._status_timer)
            self._status_timer = None
        if self.params.status_period > 0:
            self._status_timer = self.create_timer(
                self.params.status_period, self._log_status,
                clock=self._steady)

    def _log_status(self) -> None:
        achieved = self._achieved(self._status_mark)
        overruns = self.overruns - self._status_mark[2]
        self._status_mark = self._mark()
        motor, spindle, mesh = self.speeds()
        self.get_logger().info(
            f't={self.state.sample_index / self.config.sensor.daq_rate_hz:.1f}'
            f' s {self.run_state}: motor {motor:.1f} rpm, spindle '
            f'{spindle:.1f} rpm, mesh {mesh:.1f} Hz, real-time factor '
            f'{achieved:.2f} (requested {self.params.real_time_factor:g}), '
            f'overruns {overruns}')

    def _publish_diagnostics(self) -> None:
        mark = self._diag_mark
        achieved = self._achieved(mark)
        new_overruns = self.overruns - mark[2]
        new_rejected = self.rejected_commands - mark[3]
        new_errors = self.numerical_errors - mark[4]
        new_resyncs = self.resyncs - mark[5]
        # how far the simulation is behind its wall-clock schedule now
        lag = 0.0 if self._anchor_wall is None else max(
            0.0, self._now() - self._due(self.state.sample_index))
        self._diag_mark = self._mark()
        motor, spindle, mesh = self.speeds()
        rtf = self.params.real_time_factor
        max_lateness, self._max_lateness = self._max_lateness, 0.0
        level, message = DiagnosticStatus.OK, self.run_state
        if new_errors:
            level, message = DiagnosticStatus.ERROR, \
                f'model diverged, reset to rest: {self._last_error}'
        elif new_resyncs:
            lag_lost, index = self._resync_info
            level, message = DiagnosticStatus.ERROR, \
                f'resynchronised: {lag_lost:.1f} s behind the wall clock ' \
                f'(max_lag {self.params.max_lag:g} s); pace restarted at ' \
                f'sample {index}, no sample dropped'
        elif new_overruns or achieved < 0.9 * rtf:
            level, message = DiagnosticStatus.WARN, \
                f'{self.run_state}; {lag:.2f} s behind the wall clock ' \
                f'({new_overruns} overruns in the last period)'
        elif new_rejected:
            level, message = DiagnosticStatus.WARN, \
                f'{self.run_state}; {new_rejected} commands rejected'
        rate = self.config.sensor.daq_rate_hz
        values = {
            'state': self.run_state,
            'sim_time_s': self.state.sample_index / rate,
            'samples': self.state.sample_index,
            'blocks': self.blocks,
            'motor_on': self.commands.motor_on,
            'motor_speed_rpm': motor,
            'spindle_speed_rpm': spindle,
            'mesh_frequency_hz': mesh,
            'real_time_factor': rtf,
            'achieved_real_time_factor': achieved,
            'overruns': self.overruns,
            'max_lateness_ms': 1e3 * max_lateness,
            'rejected_commands': self.rejected_commands,
            'lag_s': lag,
            'max_lag_s': self.params.max_lag,
            'resyncs': self.resyncs,
            'last_resync_sample': self._resync_info[1],
            'last_resync_lag_s': self._resync_info[0],
            'rejected_parameters': self._param_requests -
            self._param_accepted,
            'numerical_errors': self.numerical_errors,
            'load_torque_cmd_nm': self.commands.load_torque,
            'cutting_force_tangential_n':
                self.commands.cutting_force_tangential,
            'cutting_force_normal_n': self.commands.cutting_force_normal,
            'cutting_torque_nm': self.commands.cutting_torque,
            'daq_rate_hz': rate,
            'imu_rate_hz': self.config.sensor.imu_rate_hz,
        }
        status = messages.diagnostic_status(
            f'{self.get_fully_qualified_name()}: simulation',
            self.params.hardware_id, level, message,
            diagnostic_values(values))
        self.diag_pub.publish(messages.diagnostic_array(
            messages.index_to_time(self.state.sample_index, rate), [status]))


# -- start-up ---------------------------------------------------------------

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
            values = read_parameter_file(path, name, namespace,
                                         require=False)
            for key, value in values.items():
                if key == 'use_sim_time' or key.startswith('qos_overrides.'):
                    continue
                if key not in infos:
                    raise ParameterError(key, value, 'unknown parameter')
                info = infos[key]
                if info.type is float and isinstance(value, int) and \
                        not isinstance(value, bool):
                    value = float(value)
                if info.type is not type(coerce(info, value)) or \
                        (info.type is not str and isinstance(value, str)):
                    raise ParameterError(key, value, 'expected a '
                                         f'{info.type.__name__}')
        except ParameterError as err:
            raise StartupError(f'{path}: {err}') from None


def main(args: Optional[List[str]] = None) -> int:
    """Run the node; return the exit code (1 on a configuration error)."""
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
        node = SpindleSimNode()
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


if __name__ == '__main__':
    sys.exit(main())
