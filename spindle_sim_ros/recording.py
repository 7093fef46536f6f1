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
rosbag2 (MCAP) recordings of model runs, and reading them back.

:class:`BagRecorder` writes what the ``sim`` node would publish for the same
blocks: the messages come from the node's own
:class:`~spindle_sim_ros.messages.BlockEncoder` and are serialized by
rclpy's serializer, except the two hot streams, each with a packer that
is checked against rclpy at start (the Imu stream by the encoder's numpy
serializer, the PointCloud2 clouds by :class:`_CloudCdr`), so topic names,
types, field layouts and header stamps are the node's. The log time of
every message is its header stamp (simulated time), so a bag starts at
t = 0 and its time axis is the simulation's.

Topics the node publishes on a wall-clock timer are written on the
simulated clock instead: ``diagnostics`` once per simulated second (same
key-values as the node; the achieved real-time factor is the batch
run's), ``/clock`` once per block when ``publish_clock`` is set.
``fault_labels`` (transient-local, as the node's) holds the labels of
:mod:`spindle_sim_ros.fault_topics` at t = 0 and then whenever they change
(evaluated at each block's last sample with the block-mean motor speed
and the model configuration in force, so a scenario's fault events show
up).

:func:`read_truth` reads the ``truth`` topic of a bag back into numpy
arrays with rosbags alone (no rclpy).
"""

from collections import defaultdict
from io import BytesIO
import json
import math
import os
import struct
from typing import Any, Dict, Iterable, Optional

import numpy as np

from .model import Block, Commands, SIGNALS, SpindleConfig
from .model.kernel import C_OMEGA_SYNC

#: relative topic -> ROS 2 type, as the node creates them
TOPIC_TYPES = {
    'vibration': 'sensor_msgs/msg/PointCloud2',
    'truth': 'sensor_msgs/msg/PointCloud2',
    'joint_states': 'sensor_msgs/msg/JointState',
    'mesh_force': 'geometry_msgs/msg/WrenchStamped',
    'accel/rb1': 'sensor_msgs/msg/Imu',
    'accel/rb2': 'sensor_msgs/msg/Imu',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    'fault_labels': 'diagnostic_msgs/msg/DiagnosticArray',
}
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
#: custom_data keys of the bag's metadata.yaml
META_CONFIG = 'spindle_sim_ros.config'
META_SCENARIO = 'spindle_sim_ros.scenario'


def resolve(namespace: str, topic: str) -> str:
    """Return the absolute name of a relative topic in ``namespace``."""
    if topic.startswith('/'):
        return topic
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return f'{ns}/{topic}'


def _qos(depth: int, transient_local: bool = False):
    from rosbags.interfaces import Qos, QosDurability, QosHistory, \
        QosLiveliness, QosReliability, QosTime
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if transient_local
               else QosDurability.VOLATILE, zero, zero,
               QosLiveliness.AUTOMATIC, zero, False)


class RunState:
    """
    The node's run-state classification (stopped/run-up/steady/coast-down).

    Same rule and thresholds as ``SpindleSimNode._classify``: steady when
    the block-mean motor speed changes by less than ``STEADY_SLOPE`` of the
    synchronous speed per second.
    """

    def __init__(self):
        from .node import STEADY_SLOPE, STOPPED_SPEED
        self.steady_slope, self.stopped_speed = STEADY_SLOPE, STOPPED_SPEED
        self.state = 'stopped'
        self._prev: Optional[float] = None

    def update(self, block: Block, commands: Commands, model) -> str:
        """Classify one block and return the state."""
        speed = block['motor_speed']
        mean = float(speed.mean())
        sync = model.command_vector(commands)[C_OMEGA_SYNC]
        if not commands.motor_on:
            self.state = 'stopped' if abs(speed[-1]) < \
                self.stopped_speed * sync else 'coast-down'
        elif self._prev is not None and abs(mean - self._prev) * \
                block.rate / len(block) < self.steady_slope * sync:
            self.state = 'steady'
        else:
            self.state = 'run-up'
        self._prev = mean
        return self.state


class BagRecorder:
    """
    Write model blocks as the node's messages into a rosbag2 (MCAP).

    Parameters
    ----------
    path : str
        Bag directory to create (must not exist).
    config : SpindleConfig
        Model configuration (rates; stored in the bag's custom_data).
    block_size : int
        Samples per block (the node's ``block_size``), for the QoS depths
        the node offers.
    frame_prefix, hardware_id : str
        The node's parameters of the same names.
    publish_clock : bool
        Also write ``/clock`` (as the node does when ``publish_clock``).
    namespace : str
        Namespace the relative topics resolve in (the node's ``__ns``).
    custom_data : dict, optional
        Extra ``{key: str}`` for the bag's metadata.
    compression : str
        ``'none'`` or ``'zstd'`` (zstd-compressed MCAP chunks).

    Notes
    -----
    Use as a context manager, or call :meth:`close`: an MCAP file has its
    index at the end, and ``metadata.yaml`` is written on close.

    """

    def __init__(self, path: str, config: SpindleConfig,
                 block_size: int = 1024, frame_prefix: str = '',
                 hardware_id: str = 'virtual_spindle',
                 publish_clock: bool = False, namespace: str = '/',
                 custom_data: Optional[Dict[str, str]] = None,
                 compression: str = 'none'):
        from rclpy.serialization import serialize_message
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import get_typestore, Stores

        from . import messages
        self._messages = messages
        self._serialize = serialize_message
        self.config = config
        self.rate = config.sensor.daq_rate_hz
        self.encoder = messages.BlockEncoder(config, frame_prefix)
        self.hardware_id = hardware_id
        self.namespace = namespace
        self.run_state = RunState()
        self.counts: Dict[str, int] = {}
        self._next_diag = 0  # sample index of the next diagnostics message
        self._blocks = 0
        self.path = path
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self._typestore = typestore
        # version 9 is what Jazzy's rosbag2 writes
        self.writer = Writer(path, version=9,
                             storage_plugin=StoragePlugin.MCAP)
        self.writer.set_custom_data(META_CONFIG, json.dumps(config.flat()))
        for key, value in (custom_data or {}).items():
            self.writer.set_custom_data(key, value)
        if compression == 'zstd':
            # zstd inside the MCAP chunks (rosbags' storage mode): the file
            # stays an ordinary .mcap that every MCAP reader opens
            from rosbags.rosbag2 import CompressionFormat, CompressionMode
            self.writer.set_compression(CompressionMode.STORAGE,
                                        CompressionFormat.ZSTD)
        elif compression != 'none':
            raise ValueError(f'compression={compression!r}: expected none '
                             'or zstd')
        self.writer.open()
        self._open = True
        # the node's writer history: HISTORY_SECONDS of simulated time
        from .node import HISTORY_SECONDS
        blocks = max(10, int(math.ceil(HISTORY_SECONDS * self.rate
                                       / block_size)))
        imu = max(100, int(math.ceil(HISTORY_SECONDS
                                     * config.sensor.imu_rate_hz)))
        self.connections = {}
        for topic, msgtype in TOPIC_TYPES.items():
            if topic == 'fault_labels':
                qos = _qos(1, True)
            elif topic == 'diagnostics':
                qos = _qos(10)
            else:
                qos = _qos(imu if topic.startswith('accel/') else blocks)
            self.connections[topic] = self.writer.add_connection(
                resolve(namespace, topic), msgtype, typestore=typestore,
                offered_qos_profiles=[qos])
        if publish_clock:
            self.connections['/clock'] = self.writer.add_connection(
                '/clock', CLOCK_TYPE, typestore=typestore,
                offered_qos_profiles=[_qos(10)])
        self._bulk = _BulkMcap.attach(self.writer)
        self._clouds = {'vibration': _CloudCdr(serialize_message),
                        'truth': _CloudCdr(serialize_message)}
        # fault labels: at t = 0, then whenever they change (fault_topics'
        # tracker), evaluated at each block's last sample
        from .fault_topics import current_labels, label_array, LabelTracker
        self._current_labels, self._label_array = current_labels, label_array
        self._labels = LabelTracker()
        self._write_labels(0, config, 0.0)

    # -- writing -------------------------------------------------------------

    def _write_labels(self, index: int, config: SpindleConfig,
                      motor_speed: float) -> None:
        labels = self._current_labels(config, index / self.rate, motor_speed)
        if self._labels.changed(labels):
            self._write('fault_labels', int(self._messages.sample_times_ns(
                index, self.rate)[0]), self._label_array(
                    labels, self._messages.index_to_time(index, self.rate),
                    self.hardware_id))

    def _write(self, topic: str, stamp_ns: int, msg) -> None:
        if isinstance(msg, bytes):
            data = msg
        else:
            # rclpy leaves the CDR alignment padding uninitialised (bytes
            # of whatever was in memory), so the same message could be
            # written as different bytes; rosbags' serializer zeroes it
            # and a run's bag is reproducible byte for byte
            conn = self.connections[topic]
            ts = self._typestore
            data = ts.serialize_cdr(ts.deserialize_cdr(
                self._serialize(msg), conn.msgtype), conn.msgtype)
        self.writer.write(self.connections[topic], int(stamp_ns), data)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def write_block(self, block: Block, commands: Commands, model,
                    achieved_rtf: float = 0.0) -> None:
        """
        Write every message of one block.

        Parameters
        ----------
        block : Block
            The next block (blocks must be contiguous).
        commands : Commands
            Commands in force at the end of the block (diagnostics).
        model : SpindleModel
            Model in force at the end of the block (run state).
        achieved_rtf : float
            Simulated seconds per wall second so far (diagnostics).

        """
        # the configuration in force: the encoder's sensor stage (readings
        # on vibration and accel/<sensor>, tacho) follows accel.* changes
        msgs = self.encoder.encode(block, model.config)
        ns = self._messages.sample_times_ns
        t0 = int(ns(block.start_index, self.rate)[0])
        for topic, msg in msgs.items():
            if isinstance(msg, list):
                # the encoder gives all bytes (checked CDR) or all objects
                if msg and self._bulk is not None and \
                        isinstance(msg[0], bytes):
                    self._bulk.write(self.connections[topic], msg)
                    self.counts[topic] = self.counts.get(topic, 0) + len(msg)
                    continue
                for m in msg:
                    self._write(topic, _imu_stamp(m), m)
            elif topic == 'joint_states':
                last = block.start_index + len(block) - 1
                self._write(topic, int(ns(last, self.rate)[0]), msg)
            elif topic in self._clouds:
                self._write(topic, t0, self._clouds[topic].serialize(msg))
            else:
                self._write(topic, t0, msg)
        self._blocks += 1
        state = self.run_state.update(block, commands, model)
        end = block.start_index + len(block)
        if '/clock' in self.connections:
            last = end - 1
            from rosgraph_msgs.msg import Clock
            self._write('/clock', int(ns(last, self.rate)[0]), Clock(
                clock=self._messages.index_to_time(last, self.rate)))
        # the block-mean speed: the label frequencies follow the speed,
        # not its mesh-frequency ripple (which would republish every block)
        self._write_labels(end - 1, model.config,
                           float(np.mean(block['motor_speed'])))
        while self._next_diag < end:
            self._write_diagnostics(end, block, commands, state,
                                    achieved_rtf)
            self._next_diag += int(round(self.rate))

    def _write_diagnostics(self, index: int, block: Block,
                           commands: Commands, state: str,
                           achieved_rtf: float) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus
        rpm = 60.0 / (2.0 * math.pi)
        motor = float(block['motor_speed'][-1])
        spindle = float(block['spindle_speed'][-1])
        rate = self.rate
        values = {
            'state': state,
            'sim_time_s': index / rate,
            'samples': index,
            'blocks': self._blocks,
            'motor_on': commands.motor_on,
            'motor_speed_rpm': motor * rpm,
            'spindle_speed_rpm': spindle * rpm,
            'mesh_frequency_hz': abs(motor) / (2.0 * math.pi)
            * self.config.gear.z1,
            'real_time_factor': achieved_rtf,
            'achieved_real_time_factor': achieved_rtf,
            'overruns': 0,
            'max_lateness_ms': 0.0,
            'rejected_commands': 0,
            'rejected_parameters': 0,
            'numerical_errors': 0,
            'load_torque_cmd_nm': commands.load_torque,
            'cutting_force_tangential_n': commands.cutting_force_tangential,
            'cutting_force_normal_n': commands.cutting_force_normal,
            'cutting_torque_nm': commands.cutting_torque,
            'daq_rate_hz': rate,
            'imu_rate_hz': self.config.sensor.imu_rate_hz,
        }
        name = resolve(self.namespace, 'spindle_sim').lstrip('/')
        status = self._messages.diagnostic_status(
            f'/{name}: simulation', self.hardware_id, DiagnosticStatus.OK,
            state, values)
        self._write('diagnostics', int(self._messages.sample_times_ns(
            index, rate)[0]), self._messages.diagnostic_array(
                self._messages.index_to_time(index, rate), [status]))

    # -- closing -------------------------------------------------------------

    def close(self) -> None:
        """Write the MCAP index and metadata.yaml (idempotent)."""
        if self._open:
            self._open = False
            self.writer.close()

    def __enter__(self) -> 'BagRecorder':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def size_bytes(self) -> int:
        """Return the bag's size on disk, bytes."""
        return directory_size(self.path)


#: encapsulation header of XCDR1 little-endian (what rclpy writes)
_CDR_LE = b'\x00\x01\x00\x00'


class _CloudCdr:
    """
    Serialize the PointCloud2 of one stream (CDR), checked against rclpy.

    A stream's clouds differ only in stamp, width and data, so everything
    else is packed once. rclpy's serializer converts the 90 kB ``truth``
    data of every block element by element and was a quarter of a batch
    run's CPU time; here the data is one bytes copy. The first cloud is
    serialized both ways and the result kept only if rclpy deserializes
    it to an equal message; otherwise (another rclpy or message layout)
    every cloud goes through rclpy. The alignment padding is zeros (rclpy
    leaves it uninitialised).

    Parameters
    ----------
    serialize : callable
        rclpy's ``serialize_message``, for the check and the fallback.

    """

    def __init__(self, serialize):
        self._rclpy = serialize
        self._key = None
        self._ok = None

    def serialize(self, msg) -> bytes:
        """Return the CDR bytes of ``msg`` (a PointCloud2)."""
        key = (msg.header.frame_id, msg.height,
               tuple((f.name, f.offset, f.datatype, f.count)
                     for f in msg.fields),
               msg.is_bigendian, msg.point_step, msg.is_dense)
        if self._ok is False:
            return self._rclpy(msg)
        if key != self._key:
            self._key, self._parts = key, self._layout(msg)
            self._ok = None
        head, middle, tail = self._parts
        data = memoryview(msg.data).cast('B')
        stamp = struct.pack('<iI', msg.header.stamp.sec,
                            msg.header.stamp.nanosec)
        out = b''.join((
            _CDR_LE, stamp, head, struct.pack('<I', msg.width), middle,
            struct.pack('<II', msg.row_step, len(data)), data, tail))
        if self._ok is None:
            self._ok = self._check(msg, out)
            if not self._ok:
                return self._rclpy(msg)
        return out

    @staticmethod
    def _layout(msg):
        """Return the constant parts around stamp, width and the data."""
        buf = bytearray(_CDR_LE)

        def align(n):
            # alignment is relative to the payload (after the 4 bytes)
            buf.extend(b'\x00' * (-(len(buf) - 4) % n))

        def string(text):
            raw = text.encode() + b'\x00'
            align(4)
            buf.extend(struct.pack('<I', len(raw)) + raw)

        buf.extend(b'\x00' * 8)  # stamp, filled per message
        string(msg.header.frame_id)
        align(4)
        buf.extend(struct.pack('<I', msg.height))
        head = bytes(buf[12:])
        buf.extend(b'\x00' * 4)  # width
        mark = len(buf)
        buf.extend(struct.pack('<I', len(msg.fields)))
        for f in msg.fields:
            string(f.name)
            align(4)
            buf.extend(struct.pack('<I', f.offset))
            buf.extend(struct.pack('<B', f.datatype))
            align(4)
            buf.extend(struct.pack('<I', f.count))
        buf.extend(struct.pack('<?', msg.is_bigendian))
        align(4)
        buf.extend(struct.pack('<I', msg.point_step))
        middle = bytes(buf[mark:])
        # row_step and the data length follow (aligned: the buffer is at
        # a multiple of 4 here), then the data and is_dense
        tail = struct.pack('<?', msg.is_dense)
        return head, middle, tail

    def _check(self, msg, out: bytes) -> bool:
        from rclpy.serialization import deserialize_message
        try:
            back = deserialize_message(out, type(msg))
        except Exception:  # noqa: B902 - any failure means: use rclpy
            return False
        return (back.header == msg.header and back.height == msg.height
                and back.width == msg.width and back.fields == msg.fields
                and back.is_bigendian == msg.is_bigendian
                and back.point_step == msg.point_step
                and back.row_step == msg.row_step
                and back.is_dense == msg.is_dense
                and bytes(back.data) == bytes(msg.data))


class _BulkMcap:
    """
    Append many equally long serialized messages to a rosbags MCAP chunk.

    The Imu stream is 3200 messages per simulated second, and rosbags'
    per-message ``write`` (about 5 us each) would be a third of a batch
    run's time. This writes a block's messages of one topic as one numpy
    array of MCAP Message records into the writer's open chunk and updates
    the same indexes and counters ``Writer.write`` does. It also replaces
    the storage's ``close_chunk`` by one that writes the chunk's message
    index with numpy. The file is byte for byte the one ``Writer.write``
    would give (a test compares them). It relies on rosbags' MCAP writer
    internals (checked in :meth:`attach`; rosbags is pinned in
    requirements.txt); when they differ, the recorder falls back to
    ``Writer.write``. Tests also read the bags back with rosbags and with
    the independent ``mcap`` reader.
    """

    #: MCAP Message record: opcode, length, channel id, sequence,
    #: log time, publish time, then the data
    HEADER = 1 + 8 + 2 + 4 + 8 + 8

    def __init__(self, writer):
        self.writer = writer
        self.storage = writer.storage
        # rosbags writes a chunk's message index one uint64 at a time
        # (70000 Python calls per simulated 10 s); the same bytes from numpy
        self.storage.close_chunk = self._close_chunk

    def _close_chunk(self) -> None:
        """Close the pending chunk: rosbags' close_chunk, index by numpy."""
        from rosbags.rosbag2 import storage_mcap as sm
        st = self.storage
        chunk = st.chunk
        rec = BytesIO()
        sm.write_uint64(rec, chunk.message_start_time)
        sm.write_uint64(rec, chunk.message_end_time)
        sm.write_uint64(rec, chunk.bio.tell())
        sm.write_uint32(rec, 0)
        compressed = st.compressor(chunk.bio.getvalue())
        sm.write_string(rec, st.compression)
        sm.write_uint64(rec, len(compressed))
        rec.write(compressed)
        chunk_start = st.bio.tell()
        sm.write_record(st.bio, 0x06, rec)
        chunk_end = st.bio.tell()
        offsets = []
        for cid, msgs in chunk.msgs.items():
            offsets.append((cid, st.bio.tell()))
            rec = BytesIO()
            sm.write_uint16(rec, cid)
            sm.write_uint32(rec, len(msgs) * 16)
            rec.write(np.asarray(msgs, dtype='<u8').tobytes())
            sm.write_record(st.bio, 0x07, rec)
        rec = BytesIO()
        sm.write_uint64(rec, chunk.message_start_time)
        sm.write_uint64(rec, chunk.message_end_time)
        sm.write_uint64(rec, chunk_start)
        sm.write_uint64(rec, chunk_end - chunk_start)
        sm.write_uint32(rec, len(offsets) * 10)
        for cid, offset in offsets:
            sm.write_uint16(rec, cid)
            sm.write_uint64(rec, offset)
        sm.write_uint64(rec, st.bio.tell() - chunk_end)
        sm.write_string(rec, st.compression)
        sm.write_uint64(rec, len(compressed))
        sm.write_uint64(rec, chunk.bio.tell())
        st.chunks.append(rec)
        st.chunk = type(chunk)(2 ** 63 - 1, 0, BytesIO(), defaultdict(list))

    @classmethod
    def attach(cls, writer) -> Optional['_BulkMcap']:
        """Return a bulk writer for ``writer``, or None if unsupported."""
        storage = getattr(writer, 'storage', None)
        chunk = getattr(storage, 'chunk', None)
        from rosbags.rosbag2 import storage_mcap as sm
        helpers = all(hasattr(sm, f) for f in (
            'write_uint16', 'write_uint32', 'write_uint64', 'write_string',
            'write_record'))
        needed = (helpers and hasattr(storage, 'close_chunk')
                  and hasattr(storage, 'compressor')
                  and hasattr(storage, 'compression')
                  and hasattr(storage, 'chunks')
                  and hasattr(storage, 'bio')
                  and hasattr(storage, 'channel_stats')
                  and hasattr(storage, 'message_start_time')
                  and hasattr(chunk, 'bio') and hasattr(chunk, 'msgs')
                  and hasattr(chunk, 'message_start_time')
                  and hasattr(writer, 'counts')
                  and hasattr(writer, 'min_timestamp')
                  and type(storage).__name__ == 'McapWriter')
        return cls(writer) if needed else None

    def write(self, connection, payloads) -> None:
        """Write serialized Imu messages, log time = their header stamp."""
        size, n = len(payloads[0]), len(payloads)
        joined = b''.join(payloads)
        # one frame_id per stream: every message has the template's size
        if len(joined) != n * size:
            for p in payloads:
                self.writer.write(connection, _imu_stamp(p), p)
            return
        body = np.frombuffer(joined, np.uint8).reshape(n, size)
        # header.stamp: sec, nanosec after the 4-byte CDR encapsulation
        stamp = body[:, 4:12].copy().view('<u4')
        times = stamp[:, 0].astype(np.int64) * 10 ** 9 + stamp[:, 1]
        rec_size = self.HEADER + size
        dtype = np.dtype({'names': ['op', 'length', 'channel', 'sequence',
                                    'log_time', 'publish_time'],
                          'formats': ['u1', '<u8', '<u2', '<u4', '<u8',
                                      '<u8'],
                          'offsets': [0, 1, 9, 11, 15, 23],
                          'itemsize': rec_size})
        raw = np.empty((n, rec_size), np.uint8)
        rec = raw.view(dtype).reshape(n)
        rec['op'] = 0x05
        rec['length'] = rec_size - 9
        rec['channel'] = connection.id
        rec['sequence'] = 0  # rosbags writes 0 too
        rec['log_time'] = times
        rec['publish_time'] = times
        raw[:, self.HEADER:] = body
        st = self.storage
        chunk = st.chunk
        base = chunk.bio.tell()
        chunk.bio.write(raw.tobytes())
        first, last = int(times.min()), int(times.max())
        chunk.msgs[connection.id].extend(
            zip(times.tolist(), range(base, base + n * rec_size, rec_size)))
        chunk.message_start_time = min(first, chunk.message_start_time)
        chunk.message_end_time = max(last, chunk.message_end_time)
        st.message_start_time = min(first, st.message_start_time)
        st.message_end_time = max(last, st.message_end_time)
        st.channel_stats[connection.id] += n
        w = self.writer
        w.counts[connection.id] += n
        w.min_timestamp = min(first, w.min_timestamp)
        w.max_timestamp = max(last, w.max_timestamp)
        if chunk.bio.tell() > 2 ** 20:
            st.close_chunk()


def _imu_stamp(msg) -> int:
    if isinstance(msg, bytes):
        # CDR: 4-byte encapsulation header, then header.stamp sec, nanosec
        sec, nanosec = struct.unpack_from('<iI', msg, 4)
    else:
        sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
    return sec * 10 ** 9 + nanosec


def directory_size(path: str) -> int:
    """Return the total size of the files under ``path``, bytes."""
    total = 0
    for root, _, files in os.walk(path):
        for name in files:
            total += os.path.getsize(os.path.join(root, name))
    return total


# -- reading -------------------------------------------------------------------

_POINTFIELD_NUMPY = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4',
                     7: 'f4', 8: 'f8'}


def cloud_to_array(msg) -> np.ndarray:
    """
    Decode a (rosbags or rclpy) PointCloud2 into a numpy structured array.

    Works on any message object with the PointCloud2 fields; needs numpy
    only.
    """
    order = '>' if msg.is_bigendian else '<'
    dtype = np.dtype({'names': [f.name for f in msg.fields],
                      'formats': [order + _POINTFIELD_NUMPY[f.datatype]
                                  for f in msg.fields],
                      'offsets': [f.offset for f in msg.fields],
                      'itemsize': msg.point_step})
    return np.frombuffer(memoryview(msg.data).cast('B'), dtype=dtype,
                         count=msg.width * msg.height)


def read_truth(path: str, topic: Optional[str] = None
               ) -> Dict[str, np.ndarray]:
    """
    Read the ``truth`` topic of a bag into ``{signal: array}``.

    Parameters
    ----------
    path : str
        Bag directory (MCAP or SQLite 3).
    topic : str, optional
        Absolute topic name; default: the one topic named ``.../truth``.

    Returns
    -------
    dict
        Every field of the clouds by name (SI units; the signals of
        :data:`~spindle_sim_ros.model.SIGNALS` for this version's bags) as
        float64, ``t`` in seconds since t = 0 (stamp + per-point offset).

    Raises
    ------
    ValueError
        When the bag has no (or several) truth topics.

    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    chunks = []
    with AnyReader([_as_path(path)],
                   default_typestore=get_typestore(Stores.ROS2_JAZZY)
                   ) as reader:
        conns = [c for c in reader.connections
                 if (c.topic == topic if topic else
                     c.topic.rsplit('/', 1)[-1] == 'truth')
                 and c.msgtype == TOPIC_TYPES['truth']]
        if len({c.topic for c in conns}) != 1:
            raise ValueError(f'{path}: expected one truth topic, found '
                             f'{sorted({c.topic for c in conns}) or "none"}')
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            rec = cloud_to_array(msg)
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            chunks.append((stamp, rec))
    chunks.sort(key=lambda c: c[0])
    if not chunks:
        return {name: np.zeros(0) for name in SIGNALS}
    out = {}
    for name in chunks[0][1].dtype.names:
        if name == 't':
            out['t'] = np.concatenate([s + rec['t'] for s, rec in chunks])
        else:
            out[name] = np.concatenate([rec[name].astype(np.float64)
                                        for _, rec in chunks])
    return out


def read_config(path: str) -> Optional[SpindleConfig]:
    """Return the configuration stored in a bag by :class:`BagRecorder`."""
    import yaml
    meta_path = os.path.join(path, 'metadata.yaml')
    try:
        with open(meta_path, encoding='utf-8') as f:
            meta = yaml.safe_load(f)['rosbag2_bagfile_information']
        flat = json.loads((meta.get('custom_data') or {})[META_CONFIG])
    except (OSError, KeyError, TypeError, ValueError):
        return None
    return SpindleConfig().replace(**flat)


def _as_path(path: str):
    from pathlib import Path
    return Path(path)


def topic_counts(connections: Iterable[Any]) -> Dict[str, int]:
    """Return ``{topic: message count}`` of rosbags connections."""
    return {c.topic: c.msgcount for c in connections}
