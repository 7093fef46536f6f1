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
The ``sim`` node, run as a separate process from a colcon install.

Real rclpy and DDS on loopback (``conftest.py`` pins the discovery range
and the domain id). The executable is the one ``ros2 run spindle_sim_ros
sim`` would run: ``install/spindle_sim_ros/lib/spindle_sim_ros/sim``. A
probe node in this process subscribes, calls the services and sets
parameters. Wall time is kept short: the live run records 4 s at real
time (rates are what it checks); content checks run faster than real time.
"""

import math
import os
import re
import signal
import subprocess
import time

from conftest import installed_env
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Wrench, WrenchStamped
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, PointCloud2
from spindle_sim_ros.messages import decode_cloud
from spindle_sim_ros.model import SpindleConfig
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

DEFAULTS = SpindleConfig()
RATE = DEFAULTS.sensor.daq_rate_hz
IMU_RATE = DEFAULTS.sensor.imu_rate_hz
RPM = 60.0 / (2.0 * math.pi)

TOPICS = {
    'vibration': 'sensor_msgs/msg/PointCloud2',
    'truth': 'sensor_msgs/msg/PointCloud2',
    'accel/rb1': 'sensor_msgs/msg/Imu',
    'accel/rb2': 'sensor_msgs/msg/Imu',
    'joint_states': 'sensor_msgs/msg/JointState',
    'mesh_force': 'geometry_msgs/msg/WrenchStamped',
    'fault_labels': 'diagnostic_msgs/msg/DiagnosticArray',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
TYPES = {'vibration': PointCloud2, 'truth': PointCloud2, 'accel/rb1': Imu,
         'accel/rb2': Imu, 'joint_states': JointState,
         'mesh_force': WrenchStamped, 'fault_labels': DiagnosticArray,
         'diagnostics': DiagnosticArray}


def stamp_ns(stamp):
    """Return a builtin_interfaces/Time in integer nanoseconds."""
    return stamp.sec * 10 ** 9 + stamp.nanosec


@pytest.fixture(scope='module')
def sim_exe(colcon_install):
    """Return (path of the installed sim executable, its environment)."""
    exe = os.path.join(colcon_install, 'spindle_sim_ros', 'lib',
                       'spindle_sim_ros', 'sim')
    assert os.access(exe, os.X_OK), exe
    return exe, installed_env(colcon_install)


class SimProcess:
    """The sim executable in its own process, stopped with a signal."""

    def __init__(self, sim_exe, tmp_path, *ros_args, name='sim'):
        exe, env = sim_exe
        self.log = tmp_path / f'{name}.log'
        self._log = open(self.log, 'w')
        cmd = [exe]
        if ros_args:
            cmd += ['--ros-args', *ros_args]
        self.proc = subprocess.Popen(cmd, env=env, stdout=self._log,
                                     stderr=subprocess.STDOUT)

    def stop(self, sig=signal.SIGINT, timeout=15.0):
        """Send ``sig``, wait, and return the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                self._log.close()
                raise AssertionError(f'sim did not exit on {sig!r}')
        self._log.close()
        return self.proc.returncode

    def text(self):
        """Return what the process printed so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log.read_text()


class Probe:
    """A test node that records what the spindle publishes."""

    def __init__(self, ns='', topics=TOPICS, name='probe'):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.ns = ns
        self.msgs = {t: [] for t in topics}
        self.recv = {t: [] for t in topics}
        # deep reliable queues: a Python subscriber takes Imu bursts of 64
        reliable = QoSProfile(depth=5000,
                              reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for topic in topics:
            qos = latched if topic == 'fault_labels' else reliable
            self.node.create_subscription(TYPES[topic], self.name(topic),
                                          self._callback(topic), qos)

    def name(self, rel):
        """Return the absolute name of a relative one."""
        return f'{self.ns}/{rel}'

    def _callback(self, topic):
        def store(msg):
            self.recv[topic].append(time.monotonic())
            self.msgs[topic].append(msg)
        return store

    def spin_until(self, predicate, timeout, what='condition'):
        """Spin until ``predicate()`` is true; fail after ``timeout`` s."""
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                raise AssertionError(f'timed out waiting for {what}')
            self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds):
        """Spin for ``seconds`` of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def call(self, srv_type, rel, request, timeout=10.0):
        """Call a service of the spindle and return the response."""
        client = self.node.create_client(srv_type, self.name(rel))
        self.spin_until(client.service_is_ready, 20.0, f'service {rel}')
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f'response of {rel}')
        self.node.destroy_client(client)
        return future.result()

    def set_param(self, name, value):
        """Set one parameter of the spindle; return the SetParametersResult."""
        if isinstance(value, bool):
            pv = ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                bool_value=value)
        elif isinstance(value, int):
            pv = ParameterValue(type=ParameterType.PARAMETER_INTEGER,
                                integer_value=value)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                double_value=value)
        req = SetParameters.Request(
            parameters=[ParameterMsg(name=name, value=pv)])
        return self.call(SetParameters, 'spindle_sim/set_parameters',
                         req).results[0]

    def sim_time(self):
        """Return the end time of the last truth block received, s."""
        if not self.msgs['truth']:
            return -1.0
        last = self.msgs['truth'][-1]
        return stamp_ns(last.header.stamp) * 1e-9 + last.width / RATE

    def truth_window(self, t_from, duration, timeout=30.0):
        """Return truth samples with t in [t_from, t_from + duration)."""
        self.spin_until(lambda: self.sim_time() >= t_from + duration, timeout,
                        f'sim time {t_from + duration:.2f} s')
        parts = []
        for msg in self.msgs['truth']:
            t0 = stamp_ns(msg.header.stamp) * 1e-9
            if t0 + msg.width / RATE <= t_from or t0 >= t_from + duration:
                continue
            pts = decode_cloud(msg)
            t = t0 + pts['t']
            parts.append(pts[(t >= t_from) & (t < t_from + duration)])
        return np.concatenate(parts)

    def last_diagnostics(self):
        """Return the key-values of the latest diagnostics message."""
        status = self.msgs['diagnostics'][-1].status[0]
        return {kv.key: kv.value for kv in status.values}

    def close(self):
        """Destroy the node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


# -- a live run at real time -------------------------------------------------

RECORD = 4.0  # s of wall time recorded at real time


@pytest.fixture(scope='module')
def live(sim_exe, tmp_path_factory):
    """Record a real-time run: motor started by the test, 4 s recorded."""
    tmp = tmp_path_factory.mktemp('live')
    probe = Probe()
    sim = SimProcess(sim_exe, tmp, '-p', 'autostart:=false')
    try:
        probe.spin_until(lambda: len(probe.msgs['vibration']) >= 3, 30.0,
                         'the first vibration blocks')
        graph = dict(probe.node.get_topic_names_and_types())
        subs = dict(probe.node.get_subscriber_names_and_types_by_node(
            'spindle_sim', '/'))
        services = dict(probe.node.get_service_names_and_types_by_node(
            'spindle_sim', '/'))
        descr = probe.call(DescribeParameters,
                           'spindle_sim/describe_parameters',
                           DescribeParameters.Request(
                               names=['gear.z1', 'cutting.width']))
        start_sim_time = probe.sim_time()
        response = probe.call(Trigger, 'start', Trigger.Request())
        rec_start = time.monotonic()
        probe.spin_for(RECORD)
        code = sim.stop(signal.SIGINT)
        log = sim.text()
    finally:
        if sim.proc.poll() is None:
            sim.stop(signal.SIGKILL)
        probe.close()
    return {'msgs': probe.msgs, 'recv': probe.recv, 'graph': graph,
            'subs': subs, 'services': services, 'start': start_sim_time,
            'rec': rec_start, 'response': response, 'code': code, 'log': log,
            'descr': descr}


def test_every_topic_with_its_documented_type(live):
    graph = live['graph']
    for topic, type_name in TOPICS.items():
        assert graph.get('/' + topic) == [type_name], topic
        assert live['msgs'][topic], f'nothing received on {topic}'
    assert '/clock' not in graph  # publish_clock defaults to false
    assert live['subs']['/cmd/cutting'] == ['geometry_msgs/msg/Wrench']
    assert live['subs']['/cmd/load_torque'] == ['std_msgs/msg/Float64']
    for srv in ('start', 'stop', 'reset'):
        assert live['services']['/' + srv] == ['std_srvs/srv/Trigger']
    assert live['response'].success


def test_parameter_descriptors(live):
    z1, width = live['descr'].descriptors
    assert z1.read_only and 'read-only' in z1.additional_constraints
    assert (z1.integer_range[0].from_value, z1.integer_range[0].to_value) \
        == (5, 400)
    assert not width.read_only and '[m]' in width.description
    assert width.floating_point_range[0].to_value == pytest.approx(0.05)


def test_vibration_blocks_are_contiguous_at_the_daq_rate(live):
    blocks = live['msgs']['vibration']
    names = [f.name for f in blocks[0].fields]
    assert names == ['t', 'rb1_x', 'rb1_y', 'rb2_x', 'rb2_y', 'tacho']
    assert [f.datatype for f in blocks[0].fields] == [8, 7, 7, 7, 7, 7]
    starts = [stamp_ns(b.header.stamp) for b in blocks]
    widths = [b.width for b in blocks]
    for k in range(1, len(blocks)):
        # next block starts where the previous ended: stamps are rounded
        # to the nanosecond, so allow 1 ns
        expected = starts[k - 1] + widths[k - 1] * 1e9 / RATE
        assert starts[k] == pytest.approx(expected, abs=1.0), k
    for b in blocks[:3]:
        pts = decode_cloud(b)
        assert b.height == 1 and len(pts) == b.width
        np.testing.assert_array_equal(pts['t'], np.arange(b.width) / RATE)
    # samples received per wall second: slope of cumulative samples over
    # arrival time (robust to delivery jitter); 0.5 % as the issue asks
    # (from 0.5 s into the recording: the first blocks arrive in a burst
    # queued while the probe was busy with discovery and service calls)
    recv = np.array(live['recv']['vibration'])
    use = recv > live['rec'] + 0.5
    recv, total = recv[use], np.cumsum(widths)[use]
    # deliveries can only be late, never early, and a loaded machine (or
    # this Python probe) delays some by tens of ms: fit the line through
    # the least delayed block of each quarter of the recording
    picks = [chunk[np.argmin(recv[chunk] - total[chunk] / RATE)]
             for chunk in np.array_split(np.arange(len(recv)), 4)]
    slope = np.polyfit(recv[picks], total[picks], 1)[0]
    assert slope == pytest.approx(RATE, rel=5e-3)
    # the node's own measure in its status lines (the first one includes
    # the start-up): median within 2 %, one status period being ~25 blocks
    achieved = [float(m) for m in re.findall(
        r'real-time factor ([0-9.]+) \(requested', live['log'])]
    assert len(achieved) >= 3
    assert float(np.median(achieved[1:])) == pytest.approx(1.0, rel=0.02)


def test_accel_streams_at_the_imu_rate_without_loss(live):
    step = 1e9 / IMU_RATE
    for sensor in ('rb1', 'rb2'):
        msgs = live['msgs'][f'accel/{sensor}']
        stamps = np.array([stamp_ns(m.header.stamp) for m in msgs])
        # every sample on the 1/imu_rate grid, none missing or repeated
        np.testing.assert_allclose(np.diff(stamps), step, atol=1.0)
        assert len(msgs) > 0.9 * RECORD * IMU_RATE
        # keeping pace with the DAQ stream (whose wall rate is checked
        # above): the Imu stream ends close to the last vibration block;
        # 0.3 s allows for the filter latency (< 1 block) and for the probe
        # still working through the last Imu bursts when the node stopped
        vib = live['msgs']['vibration'][-1]
        end = stamp_ns(vib.header.stamp) + vib.width * 1e9 / RATE
        assert (end - stamps[-1]) * 1e-9 < 0.3
        m = msgs[-1]
        assert m.header.frame_id == sensor
        assert m.orientation_covariance[0] == -1.0
        assert m.angular_velocity_covariance[0] == -1.0


def test_run_up_from_rest_to_nominal_speed(live):
    speeds, times = [], []
    for msg in live['msgs']['truth']:
        pts = decode_cloud(msg)
        speeds.append(pts['motor_speed'])
        times.append(stamp_ns(msg.header.stamp) * 1e-9 + pts['t'])
    speed, t = np.concatenate(speeds) * RPM, np.concatenate(times)
    before = speed[t < live['start']]
    assert len(before) and np.all(np.abs(before) < 1e-6)  # at rest: motor off
    # about 1440 rpm after the run-up (the model's calibration target is
    # 1 %; 2 % here leaves room for calibration updates)
    assert speed[-1] == pytest.approx(1440.0, rel=0.02)
    assert speed.max() < 1.1 * 1500.0  # below ~synchronous speed + overshoot
    joint = live['msgs']['joint_states'][-1]
    assert joint.name == ['motor', 'spindle']
    assert joint.velocity[0] * RPM == pytest.approx(1440.0, rel=0.02)


def test_values_are_finite_and_stop_exits_cleanly(live):
    for topic in ('vibration', 'truth'):
        for msg in live['msgs'][topic]:
            pts = decode_cloud(msg)
            for name in pts.dtype.names:
                assert np.all(np.isfinite(pts[name])), (topic, name)
    for sensor in ('rb1', 'rb2'):
        acc = [(m.linear_acceleration.x, m.linear_acceleration.y)
               for m in live['msgs'][f'accel/{sensor}']]
        assert np.all(np.isfinite(acc))
    assert all(math.isfinite(m.wrench.force.x)
               for m in live['msgs']['mesh_force'])
    assert live['code'] == 0, live['log'][-2000:]  # SIGINT: clean exit


def test_diagnostics_and_fault_labels(live):
    diag = live['msgs']['diagnostics'][-1]
    status = diag.status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert status.hardware_id == 'virtual_spindle'
    assert status.level in (b'\x00', b'\x01')
    for key in ('state', 'sim_time_s', 'achieved_real_time_factor',
                'overruns', 'rejected_commands'):
        assert key in values
    assert values['state'] in ('run-up', 'steady')
    # no fault model yet: an empty list of active faults, latched
    assert live['msgs']['fault_labels'][0].status == []
    assert 'mesh' in live['log'] and 'rpm' in live['log']


# -- commands, services and parameters, faster than real time ----------------

def test_commands_services_and_parameters(sim_exe, tmp_path):
    probe = Probe(topics=['truth', 'diagnostics'])
    sim = SimProcess(sim_exe, tmp_path, '-p', 'real_time_factor:=3.0')
    try:
        probe.spin_until(lambda: probe.sim_time() > 0.6 and
                         probe.msgs['diagnostics'], 40.0, 'the run-up')

        def node_time():
            # the node's own simulated time in its latest diagnostics: a
            # command it has applied took effect at or before it (the truth
            # stream seen here may lag behind the node)
            return max(probe.sim_time(),
                       float(probe.last_diagnostics()['sim_time_s']))

        def loads(settle=0.25, span=0.3):
            # mean mesh force and motor speed once a change has settled
            w = probe.truth_window(node_time() + settle, span)
            return w['mesh_force'].mean(), w['motor_speed'].mean()

        def wait_diag(key, value):
            probe.spin_until(lambda: probe.last_diagnostics()[key] == value,
                             15.0, f'{key} {value}')

        f0, w0 = loads(0.0)
        pub_cut = probe.node.create_publisher(Wrench, '/cmd/cutting', 10)
        pub_load = probe.node.create_publisher(Float64, '/cmd/load_torque', 10)
        probe.spin_until(lambda: pub_cut.get_subscription_count() > 0 and
                         pub_load.get_subscription_count() > 0, 10.0,
                         'command subscriptions')

        def command(pub, msg, key, value):
            # publish until diagnostics shows it: a message sent before the
            # node's reader has matched this writer (discovery is one-sided
            # for a moment) would be lost
            def applied():
                pub.publish(msg)
                probe.spin_for(0.2)
                return probe.msgs['diagnostics'] and \
                    probe.last_diagnostics()[key] == value
            probe.spin_until(applied, 15.0, f'{key} = {value}')

        cut = Wrench()
        cut.force.x, cut.force.y, cut.torque.z = 300.0, 100.0, 3.0
        command(pub_cut, cut, 'cutting_torque_nm', '3')
        f1, w1 = loads()
        # 3 N m at the tool is ~27 N more at the mesh (rb2 = 0.11 m)
        assert f1 > f0 + 10.0 and w1 < w0
        command(pub_cut, Wrench(), 'cutting_torque_nm', '0')
        command(pub_load, Float64(data=5.0), 'load_torque_cmd_nm', '5')
        f2, w2 = loads()
        assert f2 > f0 + 20.0 and w2 < w0 - 0.5

        # bad commands: rejected, counted, previous value kept, still running
        pub_load.publish(Float64(data=float('nan')))
        bad = Wrench()
        bad.force.x = float('inf')
        pub_cut.publish(bad)
        pub_load.publish(Float64(data=-1.0))
        probe.spin_until(
            lambda: probe.msgs['diagnostics'] and
            probe.last_diagnostics()['rejected_commands'] == '3', 10.0,
            'three rejected commands in diagnostics')
        assert probe.last_diagnostics()['load_torque_cmd_nm'] == '5'
        f3, w3 = loads()
        assert w3 == pytest.approx(w2, rel=1e-3)  # same load as before

        # parameters: out of range, non-finite, read-only rejected
        for name, value in (('cutting.width', -1.0),
                            ('cutting.width', float('nan')),
                            ('real_time_factor', 0.0),
                            ('gear.z1', 30)):
            result = probe.set_param(name, value)
            assert not result.successful, (name, value)
            assert result.reason
        assert 'cutting.width' in probe.set_param('cutting.width',
                                                  1.0).reason
        # a valid run-time change: eq. 16-17 cutting switched on
        command(pub_load, Float64(data=0.0), 'load_torque_cmd_nm', '0')
        assert probe.set_param('cutting.enabled', True).successful
        f4, w4 = loads()
        assert f4 > f0 + 10.0 and w4 < w0

        assert probe.set_param('cutting.enabled', False).successful
        assert probe.call(Trigger, 'stop', Trigger.Request()).success
        wait_diag('motor_on', 'false')
        w_stop = probe.truth_window(node_time() + 0.3, 0.1)['motor_speed']
        assert w_stop.mean() < 0.8 * w0  # coasting down
        # reset from a running spindle: at rest at once, not coasting
        assert probe.call(Trigger, 'start', Trigger.Request()).success
        wait_diag('motor_on', 'true')
        assert probe.call(Trigger, 'reset', Trigger.Request()).success
        wait_diag('state', 'stopped')
        w_rest = probe.truth_window(node_time() + 0.05, 0.1)
        # (a coast-down with the pump load alone takes seconds to get
        # below 1 rad/s; 1e-3 rad/s absolute: at rest up to round-off)
        assert np.max(np.abs(w_rest['motor_speed'])) < 1e-3
        code = sim.stop(signal.SIGTERM)
        assert code == 0, sim.text()[-2000:]
        assert 'rejected' in sim.text()
    finally:
        if sim.proc.poll() is None:
            sim.stop(signal.SIGKILL)
        probe.close()


# -- two spindles side by side -----------------------------------------------

def test_two_spindles_in_namespaces(sim_exe, tmp_path):
    topics = ['joint_states', 'vibration']
    probe_a = Probe('/spindle_a', topics, 'probe_a')
    probe_b = Probe('/spindle_b', topics, 'probe_b')
    clock = []
    probe_b.node.create_subscription(Clock, '/clock', clock.append, 100)
    a = SimProcess(sim_exe, tmp_path, '-r', '__ns:=/spindle_a', '-p',
                   'real_time_factor:=2.0', name='a')
    b = SimProcess(sim_exe, tmp_path, '-r', '__ns:=/spindle_b', '-p',
                   'real_time_factor:=2.0', '-p', 'motor.supply_frequency:=40',
                   '-p', 'publish_clock:=true', '-p', 'frame_prefix:=b/',
                   name='b')
    try:
        def run_up_done():
            probe_a.executor.spin_once(timeout_sec=0.02)
            return all(p.msgs['joint_states'] and stamp_ns(
                p.msgs['joint_states'][-1].header.stamp) > 6e8
                for p in (probe_a, probe_b))
        probe_b.spin_until(run_up_done, 60.0, 'both run-ups')
        graph = dict(probe_a.node.get_topic_names_and_types())
        assert '/spindle_a/vibration' in graph and \
            '/spindle_b/vibration' in graph
        assert '/vibration' not in graph
        speed_a = probe_a.msgs['joint_states'][-1].velocity[0] * RPM
        speed_b = probe_b.msgs['joint_states'][-1].velocity[0] * RPM
        # 50 Hz vs 40 Hz supply: ~1440 vs ~1150 rpm, never mixed up
        assert speed_a == pytest.approx(1440.0, rel=0.02)
        assert speed_b == pytest.approx(1440.0 * 0.8, rel=0.03)
        assert all(m.header.frame_id == 'spindle'
                   for m in probe_a.msgs['vibration'])
        assert all(m.header.frame_id == 'b/spindle'
                   for m in probe_b.msgs['vibration'])
        # /clock (absolute) from b only, carrying simulated time: the time
        # of the last sample of each block, increasing

        def clock_publishers():
            # node names reach the graph a little after the endpoints
            return [(p.node_name, p.node_namespace) for p in
                    probe_b.node.get_publishers_info_by_topic('/clock')]
        probe_b.spin_until(lambda: '_NODE_NAME_UNKNOWN_' not in str(
            clock_publishers()), 10.0, 'the /clock publisher name')
        assert clock_publishers() == [('spindle_sim', '/spindle_b')]
        probe_b.spin_until(lambda: len(clock) > 10, 10.0, '/clock messages')
        ticks = np.array([stamp_ns(c.clock) for c in clock])
        assert len(ticks) > 10 and np.all(np.diff(ticks) > 0)
        ends = {stamp_ns(m.header.stamp) + round((m.width - 1) * 1e9 / RATE)
                for m in probe_b.msgs['vibration']}
        # the same times as b's blocks while both were received (1 ns:
        # independent rounding of the two)
        inside = [t for t in ticks if min(ends) <= t <= max(ends)]
        assert len(inside) >= 5
        assert max(min(abs(t - e) for e in ends) for t in inside) <= 1
        assert a.stop(signal.SIGTERM) == 0
        assert b.stop(signal.SIGINT) == 0
    finally:
        for p in (a, b):
            if p.proc.poll() is None:
                p.stop(signal.SIGKILL)
        probe_a.close()
        probe_b.close()


# -- bad configuration at start ----------------------------------------------

BAD_FILES = {
    'motor.poles': '/**:\n  ros__parameters:\n    motor:\n      poles: 100\n',
    'cutting.width': '/**:\n  ros__parameters:\n    cutting.width: .nan\n',
    'bearing.n_ballz': '/**:\n  ros__parameters:\n    bearing:\n'
                       '      n_ballz: 9\n',
    'gear.z1': '/**:\n  ros__parameters:\n    gear:\n      z1: abc\n',
    'params.yaml': '/**:\n  ros__parameters:\n    motor: [\n',
}


@pytest.mark.parametrize('name', sorted(BAD_FILES))
def test_invalid_parameter_file_exits_with_one_line(sim_exe, tmp_path, name):
    path = tmp_path / 'params.yaml'
    path.write_text(BAD_FILES[name])
    exe, env = sim_exe
    result = subprocess.run([exe, '--ros-args', '--params-file', str(path)],
                            env=env, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert name in lines[0]


@pytest.mark.parametrize('arg,name', [('cutting.width:=-1.0', 'cutting.width'),
                                      ('real_time_factor:=0.0',
                                       'real_time_factor'),
                                      ('gear.z1:=abc', 'gear.z1')])
def test_invalid_override_exits_with_one_line(sim_exe, arg, name):
    exe, env = sim_exe
    result = subprocess.run([exe, '--ros-args', '-p', arg], env=env,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0], result.stderr
