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
Shared tools of the reliability benchmarks and tests (issue 6).

- :class:`NodeProcess`: the ``sim`` node in its own process (the installed
  executable or ``python -m spindle_sim_ros.node``), its resident memory
  (``VmRSS`` of ``/proc/<pid>/status``) and a timed stop by signal.
- :class:`BusyLoad`: busy-loop processes that load every core for a
  bounded time (each process ends by itself even if its parent dies).
- :class:`StreamChecker`: a subscriber that checks every message of every
  topic of one node as it arrives: sample indices of ``vibration``,
  ``truth`` and ``accel/<sensor>`` contiguous (every sample exactly once,
  in order), every published number finite, and the ``diagnostics``
  key-values kept for the caller.

The checker takes messages straight from its subscriptions
(``take_message``) instead of running an executor: an rclpy executor
costs ~100 us per callback, too much for 3200 Imu messages per second on a
shared 2-core machine, and a checker that falls behind would report losses
of its own as the node's. Imu messages are taken serialized and decoded in
batches with numpy.

The module is imported by ``bench/*.py`` (which run with ``bench/`` on
``sys.path``) and by ``test/test_reliability.py`` (``from bench import
streamcheck``; ``conftest.py`` puts the repository root on ``sys.path``).
"""

import gc
import math
import os
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: the node's topics and message types (design.md section 4)
DATA_TOPICS = ('vibration', 'truth', 'accel/rb1', 'accel/rb2',
               'joint_states', 'mesh_force', 'diagnostics', 'fault_labels')

#: diagnostics levels by byte value
LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


def ros_environment(domain: Optional[int] = None, base=None) -> dict:
    """
    Return an environment that keeps DDS on this machine.

    Parameters
    ----------
    domain : int, optional
        ``ROS_DOMAIN_ID``; default: the caller's, else derived from the pid.
    base : dict, optional
        Environment to extend (default ``os.environ``).

    """
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_STATIC_PEERS', None)
    if domain is not None:
        env['ROS_DOMAIN_ID'] = str(domain)
    elif not env.get('ROS_DOMAIN_ID'):
        env['ROS_DOMAIN_ID'] = str(150 + os.getpid() % 80)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def pin_this_process(env: dict) -> None:
    """Apply the network settings of ``env`` to this process (before rclpy)."""
    for key in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID'):
        os.environ[key] = env[key]
    os.environ.pop('ROS_STATIC_PEERS', None)
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)


def rss_mb(pid: int) -> float:
    """Return the resident memory (VmRSS) of a process, MB (2^20 bytes)."""
    with open(f'/proc/{pid}/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f'no VmRSS for pid {pid}')


class NodeProcess:
    """
    The ``sim`` node in its own process.

    Parameters
    ----------
    ros_args : list of str
        Arguments after ``--ros-args`` (``-p name:=value``, ...).
    env : dict
        Environment (see :func:`ros_environment`).
    exe : str, optional
        Executable to run (e.g. the colcon-installed ``sim``); default
        ``python -m spindle_sim_ros.node`` with the repository on
        ``PYTHONPATH``.
    log : str, optional
        File that receives the node's output (default: discarded).
    extra_env : dict, optional
        Added to ``env`` for this process only.

    """

    def __init__(self, ros_args=(), env=None, exe=None, log=None,
                 extra_env=None):
        env = dict(env or ros_environment())
        if exe is None:
            cmd = [sys.executable, '-m', 'spindle_sim_ros.node']
            env['PYTHONPATH'] = ROOT + (os.pathsep + env['PYTHONPATH']
                                        if env.get('PYTHONPATH') else '')
        else:
            cmd = [exe]
        if ros_args:
            cmd += ['--ros-args', *ros_args]
        env.update(extra_env or {})
        self.log_path = log
        self._log = open(log, 'w') if log else subprocess.DEVNULL
        self.proc = subprocess.Popen(cmd, env=env, stdout=self._log,
                                     stderr=subprocess.STDOUT)
        self.pid = self.proc.pid

    def alive(self) -> bool:
        """Return whether the process is still running."""
        return self.proc.poll() is None

    def rss_mb(self) -> float:
        """Return the node's resident memory, MB."""
        return rss_mb(self.pid)

    def stop(self, sig=signal.SIGINT, timeout=10.0):
        """
        Send ``sig`` and wait for the exit.

        Returns
        -------
        tuple of (int or None, float)
            Exit code (None when it had to be killed) and the seconds from
            the signal to the exit.

        """
        start = time.monotonic()
        code = self.proc.poll()
        if code is None:
            self.proc.send_signal(sig)
            try:
                code = self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                code = None
        seconds = time.monotonic() - start
        if self._log is not subprocess.DEVNULL:
            self._log.close()
        return code, seconds

    def text(self) -> str:
        """Return what the node printed so far ('' without a log file)."""
        if not self.log_path:
            return ''
        if self._log is not subprocess.DEVNULL and not self._log.closed:
            self._log.flush()
        with open(self.log_path) as f:
            return f.read()


_BUSY = ('import time\n'
         'end = time.monotonic() + {seconds!r}\n'
         'while time.monotonic() < end:\n'
         '    pass\n')


class BusyLoad:
    """
    Busy-loop processes for a bounded time.

    Parameters
    ----------
    processes : int
        Number of processes (each takes one core while it runs).
    seconds : float
        How long each runs; every process stops by itself then, so an
        interrupted benchmark cannot leave the machine loaded.

    """

    def __init__(self, processes: int, seconds: float):
        self.seconds = seconds
        self.procs = [subprocess.Popen([sys.executable, '-c',
                                        _BUSY.format(seconds=float(seconds))])
                      for _ in range(processes)]
        self.started = time.monotonic()

    def running(self) -> bool:
        """Return whether any busy process is still running."""
        return any(p.poll() is None for p in self.procs)

    def stop(self) -> None:
        """End the processes now (idempotent)."""
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            p.wait()


class Contiguity:
    """
    Sample-index bookkeeping of one stream.

    Every message covers sample indices ``[start, start + n)`` on a grid
    of ``step`` DAQ samples; the next message must start where the
    previous ended. Anything else is counted: ``missing`` samples (a gap)
    or ``repeated`` ones (a duplicate or a reordered message).
    """

    def __init__(self, step: int = 1):
        self.step = step
        self.next: Optional[int] = None
        self.first: Optional[int] = None
        self.messages = 0
        self.samples = 0
        self.missing = 0
        self.repeated = 0
        self.events: List[str] = []

    def add(self, start: int, n: int) -> None:
        """Account for one message of ``n`` grid points from ``start``."""
        if self.next is None:
            self.first = start
        elif start > self.next:
            self.missing += (start - self.next) // self.step
            self._event(f'gap: expected sample {self.next}, got {start}')
        elif start < self.next:
            self.repeated += min(n, (self.next - start) // self.step)
            self._event(f'repeat: expected sample {self.next}, got {start}')
        self.next = start + n * self.step if self.next is None else \
            max(self.next, start + n * self.step)
        self.messages += 1
        self.samples += n

    def _event(self, text: str) -> None:
        if len(self.events) < 20:
            self.events.append(text)

    def summary(self) -> dict:
        """Return the counts as a dict."""
        return {'messages': self.messages, 'samples': self.samples,
                'missing': self.missing, 'repeated': self.repeated,
                'first_index': self.first, 'next_index': self.next,
                'events': list(self.events)}


def _stamp_ns(stamp) -> int:
    return stamp.sec * 10 ** 9 + stamp.nanosec


def _numeric(text: str) -> Optional[float]:
    try:
        return float(text)
    except ValueError:
        return None


class StreamChecker:
    """
    Subscribe to one node's topics and check every message.

    Parameters
    ----------
    namespace : str
        The node's namespace ('' for the root).
    topics : sequence of str
        Relative topic names out of :data:`DATA_TOPICS`.
    daq_rate : float
        ``sensor.daq_rate_hz`` of the node (stamps -> sample indices).
    name : str
        Name of the checker's ROS node.

    Notes
    -----
    Call :meth:`spin` (or :meth:`poll` often enough: the reader queues hold
    a few seconds of messages) while the node runs. :attr:`diagnostics`
    holds ``(arrival time, level name, message, {key: value})`` of every
    diagnostics status received; :meth:`summary` the counts.

    """

    def __init__(self, namespace='', topics=DATA_TOPICS, daq_rate=25600.0,
                 name='stream_checker'):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, \
            ReliabilityPolicy
        from spindle_sim_ros.messages import decode_cloud
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import WrenchStamped
        from sensor_msgs.msg import Imu, JointState, PointCloud2
        from rclpy.serialization import deserialize_message
        # a full collection over a big heap (a hypothesis run in the same
        # process) pauses for long enough to let DDS writer histories
        # overflow during a catch-up burst: keep what exists out of it
        gc.freeze()
        self._rclpy = rclpy
        self._decode_cloud = decode_cloud
        self._deserialize = deserialize_message
        self._imu_type = Imu
        self.rate = float(daq_rate)
        self.ns = namespace
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        # subscriptions live on a node no executor sees (taken directly);
        # publishers and service clients on a second node with an executor
        self.node = Node(name, context=self.context)
        self.client_node = Node(name + '_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.client_node)
        types = {'vibration': PointCloud2, 'truth': PointCloud2,
                 'joint_states': JointState, 'mesh_force': WrenchStamped,
                 'diagnostics': DiagnosticArray,
                 'fault_labels': DiagnosticArray}
        deep = QoSProfile(depth=20000, history=HistoryPolicy.KEEP_LAST,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
        latched = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._subs = []
        for topic in topics:
            if topic.startswith('accel/'):
                msg_type, raw = Imu, True
            else:
                msg_type, raw = types[topic], False
            qos = latched if topic == 'fault_labels' else deep
            sub = self.node.create_subscription(
                msg_type, f'{namespace}/{topic}', lambda m: None, qos,
                raw=raw)
            self._subs.append((topic, sub))
        self.streams: Dict[str, Contiguity] = {}
        for topic in topics:
            if topic in ('vibration', 'truth'):
                self.streams[topic] = Contiguity(1)
        self.imu_step: Optional[int] = None
        self._imu_batches: Dict[str, List[bytes]] = {
            t: [] for t in topics if t.startswith('accel/')}
        self._imu_last: Dict[str, Optional[int]] = dict.fromkeys(
            self._imu_batches)
        self.nonfinite: Dict[str, int] = dict.fromkeys(topics, 0)
        self.nonfinite_events: List[str] = []
        self.counts: Dict[str, int] = dict.fromkeys(topics, 0)
        self.values_checked = 0
        self.diagnostics: List[tuple] = []
        self.resync_markers: List[int] = []
        self.last_truth: Optional[np.ndarray] = None
        self.last_truth_start: Optional[int] = None
        self.sim_end = 0  # sample index after the last truth/vibration

    # -- receiving ---------------------------------------------------------

    def index(self, stamp) -> int:
        """Return the DAQ sample index of a stamp."""
        return int(round(_stamp_ns(stamp) * self.rate / 1e9))

    def poll(self) -> int:
        """Take every queued message; return how many there were."""
        total = 0
        for topic, sub in self._subs:
            while True:
                with sub.handle:
                    info = sub.handle.take_message(sub.msg_type, sub.raw)
                if info is None:
                    break
                total += 1
                self.counts[topic] += 1
                self._handle(topic, info[0])
        for topic, batch in self._imu_batches.items():
            if len(batch) >= 1000:
                self._flush_imu(topic)
        return total

    def spin(self, seconds: float, until=None, period=0.005) -> bool:
        """
        Take messages for ``seconds`` of wall time.

        Parameters
        ----------
        seconds : float
            Longest time to spin.
        until : callable, optional
            Stop as soon as it returns true.
        period : float
            Sleep between polls, s.

        Returns
        -------
        bool
            Whether ``until`` became true (True without ``until``).

        """
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.poll()
            self.executor.spin_once(timeout_sec=0.0)
            if until is not None and until():
                return True
            time.sleep(period)
        self.flush()
        return until is None or bool(until())

    def flush(self) -> None:
        """Decode the Imu messages taken so far."""
        for topic in self._imu_batches:
            self._flush_imu(topic)

    def _bad(self, topic: str, what: str) -> None:
        self.nonfinite[topic] += 1
        if len(self.nonfinite_events) < 20:
            self.nonfinite_events.append(f'{topic}: {what}')

    def _handle(self, topic: str, msg) -> None:
        if topic in ('vibration', 'truth'):
            self._cloud(topic, msg)
        elif topic.startswith('accel/'):
            self._imu_batches[topic].append(msg)
        elif topic == 'joint_states':
            values = list(msg.position) + list(msg.velocity) + \
                list(msg.effort)
            self._finite(topic, values)
        elif topic == 'mesh_force':
            w = msg.wrench
            self._finite(topic, [w.force.x, w.force.y, w.force.z,
                                 w.torque.x, w.torque.y, w.torque.z])
        else:  # diagnostics, fault_labels
            now = time.monotonic()
            for status in msg.status:
                values = {kv.key: kv.value for kv in status.values}
                for key, text in values.items():
                    number = _numeric(text)
                    self.values_checked += 1
                    if number is not None and not math.isfinite(number):
                        self._bad(topic, f'{key}={text}')
                if topic == 'diagnostics':
                    level = status.level[0] if isinstance(
                        status.level, bytes) else int(status.level)
                    self.diagnostics.append(
                        (now, LEVELS.get(level, str(level)),
                         status.message, values))

    def _finite(self, topic: str, values) -> None:
        arr = np.asarray(values, dtype=float)
        self.values_checked += arr.size
        if not np.all(np.isfinite(arr)):
            self._bad(topic, f'{arr[~np.isfinite(arr)][:4]}')

    def _cloud(self, topic: str, msg) -> None:
        pts = self._decode_cloud(msg)
        start = self.index(msg.header.stamp)
        self.streams[topic].add(start, len(pts))
        self.sim_end = max(self.sim_end, start + len(pts))
        for name in pts.dtype.names:
            col = pts[name]
            self.values_checked += col.size
            if not np.all(np.isfinite(col)):
                self._bad(topic, f'{name} at sample {start}')
        expected_t = np.arange(len(pts)) / self.rate
        if not np.allclose(pts['t'], expected_t, rtol=0.0, atol=1e-12):
            self.streams[topic]._event(f'field t of the block at {start} '
                                       'is not k / daq_rate')
            self.streams[topic].repeated += 1
        if topic == 'truth':
            self.last_truth, self.last_truth_start = pts, start
            if 'resync' in pts.dtype.names:
                hits = np.nonzero(pts['resync'])[0]
                self.resync_markers.extend(int(start + k) for k in hits)

    def _flush_imu(self, topic: str) -> None:
        batch = self._imu_batches[topic]
        if not batch:
            return
        self._imu_batches[topic] = []
        stamps, values = self._decode_imu(batch)
        self.values_checked += values.size
        bad = ~np.isfinite(values)
        if bad.any():
            rows = np.nonzero(bad.any(axis=1))[0]
            for r in rows[:5]:
                self._bad(topic, f'Imu stamped {stamps[r]} ns')
            self.nonfinite[topic] += max(0, len(rows) - 5)
        idx = np.rint(stamps * (self.rate / 1e9)).astype(np.int64)
        last = self._imu_last[topic]
        seq = idx if last is None else np.concatenate([[last], idx])
        steps = np.diff(seq)
        if self.imu_step is None and steps.size:
            # the decimation factor (16 at 25600/1600 Hz): the most common step
            vals, counts = np.unique(steps, return_counts=True)
            self.imu_step = int(vals[np.argmax(counts)])
        stream = self.streams.setdefault(topic, Contiguity(self.imu_step or 1))
        stream.step = self.imu_step or 1
        if stream.first is None:
            stream.first = int(idx[0])
        for k in np.nonzero(steps != stream.step)[0]:
            if steps[k] > stream.step:
                stream.missing += int(steps[k] // stream.step) - 1
                stream._event(f'gap before Imu sample {seq[k + 1]}')
            else:
                stream.repeated += 1
                stream._event(f'repeat/reorder at Imu sample {seq[k + 1]}')
        stream.messages += len(idx)
        stream.samples += len(idx)
        stream.next = int(idx[-1]) + stream.step
        self._imu_last[topic] = int(idx[-1])

    def _decode_imu(self, batch: List[bytes]):
        # XCDR1 little endian: 4-byte encapsulation, then sec, nanosec, the
        # frame_id (length incl. NUL, chars), 37 float64 aligned to 8 from
        # the payload start (orientation, covariances, velocities)
        first = batch[0]
        size = len(first)
        if first[:2] == b'\x00\x01' and all(len(b) == size for b in batch):
            strlen = int.from_bytes(first[12:16], 'little')
            doubles = 4 + (-(-(12 + strlen) // 8) * 8)
            if doubles + 37 * 8 <= size:
                raw = np.frombuffer(b''.join(batch), np.uint8).reshape(
                    len(batch), size)
                sec = raw[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64)
                nsec = raw[:, 8:12].copy().view('<u4')[:, 0].astype(np.int64)
                values = raw[:, doubles:doubles + 37 * 8].copy().view('<f8')
                return sec * 10 ** 9 + nsec, values
        # another encoding: deserialize one by one (slow but exact)
        stamps, values = [], []
        for data in batch:
            m = self._deserialize(data, self._imu_type)
            stamps.append(_stamp_ns(m.header.stamp))
            values.append(list(m.orientation_covariance) + list(
                m.angular_velocity_covariance) + [
                m.linear_acceleration.x, m.linear_acceleration.y,
                m.linear_acceleration.z])
        return np.array(stamps, np.int64), np.array(values, float)

    # -- helpers for callers -----------------------------------------------

    def last_diagnostics(self) -> Optional[dict]:
        """Return the key-values of the newest diagnostics status."""
        return self.diagnostics[-1][3] if self.diagnostics else None

    def sim_time(self) -> float:
        """Return the simulated time at the end of the last block, s."""
        return self.sim_end / self.rate

    def wait_for_data(self, timeout: float = 60.0) -> bool:
        """Spin until vibration or truth blocks arrive."""
        return self.spin(timeout, until=lambda: self.sim_end > 0)

    def lost(self) -> int:
        """Return missing + repeated samples over every stream."""
        self.flush()
        return sum(s.missing + s.repeated for s in self.streams.values())

    def summary(self) -> dict:
        """Return every count as a JSON-ready dict."""
        self.flush()
        levels: Dict[str, int] = {}
        for _, level, _, _ in self.diagnostics:
            levels[level] = levels.get(level, 0) + 1
        return {
            'streams': {t: s.summary() for t, s in self.streams.items()},
            'messages': dict(self.counts),
            'nonfinite': dict(self.nonfinite),
            'nonfinite_events': list(self.nonfinite_events),
            'values_checked': self.values_checked,
            'diagnostics_levels': levels,
            'resync_markers': list(self.resync_markers),
        }

    def close(self) -> None:
        """Destroy the checker's nodes and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.client_node.destroy_node()
        self._rclpy.shutdown(context=self.context)


def print_rows(rows, out) -> None:
    """Print ``(name, value)`` rows as a two-column table to ``out``."""
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f'{name:<{width}}  {value}', file=out)


def diag_float(values: Optional[dict], key: str, default=float('nan')
               ) -> float:
    """Return a diagnostics value as a float (``default`` when absent)."""
    if not values or key not in values:
        return default
    number = _numeric(values[key])
    return default if number is None else number
