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
CDR packing for the bag writer: the per-message Python cost taken out.

:class:`BagRecorder <spindle_sim_ros.recording.BagRecorder>` writes about
3,600 messages per simulated second. Building an rclpy message object,
serializing it with rclpy and again with rosbags (which zeroes the
alignment padding rclpy leaves uninitialised) costs tens of microseconds
each; the messages of a stream differ only in their stamp and a few
numbers, so here each stream has a template of the bytes the slow path
gives, and a chunk of blocks is packed with numpy:

- :class:`CloudCdr`: the PointCloud2 streams (``vibration``, ``truth``);
- :class:`FixedCdr`: messages of a fixed layout, a stamp and float64
  values (``joint_states``, ``mesh_force``, ``/clock``);
- :class:`ChunkPacker`: the messages of many blocks at once, in the order
  and with the bytes the per-block path writes them
  (:meth:`BagRecorder.write_block` with ``fast=False``; a test compares
  the two bags byte for byte).

Every template is checked once against the slow path; where a check
fails (another rclpy or message layout) that stream keeps the slow path.
"""

import struct
from typing import Callable, List, Optional, Sequence

from builtin_interfaces.msg import Time
import numpy as np

from .imu_encoder import stamped_copies
from .indicator_topics import block_speed
from .messages import fill_rows, joint_values, point_bytes, \
    sample_times_ns, vibration_accel
from .model import Block, SpindleConfig


def canonical_cdr(typestore, msgtype: str, serialize: Callable) -> Callable:
    """
    Return ``f(msg) -> bytes``: rclpy's CDR with zeroed padding.

    rclpy leaves the CDR alignment padding uninitialised (bytes of
    whatever was in memory), so the same message could be written as
    different bytes; rosbags' serializer zeroes it and a run's bag is
    reproducible byte for byte.
    """
    def convert(msg) -> bytes:
        return bytes(typestore.serialize_cdr(typestore.deserialize_cdr(
            serialize(msg), msgtype), msgtype))
    return convert


class FixedCdr:
    """
    Serialize messages of a fixed layout: a stamp and float64 values.

    The stamp (``header.stamp``, or ``Clock.clock``) is the first field
    of the payload; the values are found in the reference bytes by
    marker values and written into copies of a template, one row per
    message.

    Parameters
    ----------
    build : callable
        ``build(stamp, values) -> message`` (``stamp`` a
        ``builtin_interfaces/Time``).
    n_values : int
        Number of float64 values.
    reference : callable
        ``reference(msg) -> bytes``, the slow path (:func:`canonical_cdr`).
    decode : callable, optional
        ``decode(bytes) -> message``: compare the check's message decoded
        instead of byte for byte, for a ``reference`` that leaves the
        padding undefined (rclpy's ``serialize_message``: the node's
        publishing path, where only the decoded message matters).

    """

    def __init__(self, build: Callable, n_values: int,
                 reference: Callable, decode: Optional[Callable] = None):
        self.build, self.reference, self.n_values = build, reference, \
            n_values
        template = reference(build(Time(), [0.0] * n_values))
        self.template = np.frombuffer(template, np.uint8)
        self._template = bytes(template)
        offsets = []
        for j in range(n_values):
            marker = 0.123456789 + j
            values = [0.0] * n_values
            values[j] = marker
            offsets.append(reference(build(Time(), values)).find(
                struct.pack('<d', marker)))
        self.ok = template[:4] == CDR_LE and min(offsets, default=4) >= 4
        if self.ok:
            self.dtype = np.dtype({
                'names': ['sec', 'nanosec'] + [f'v{j}' for j in
                                               range(n_values)],
                'formats': ['<i4', '<u4'] + ['<f8'] * n_values,
                'offsets': [4, 8] + offsets,
                'itemsize': len(template)})
            self._offsets = offsets
            values = np.array([[-1.5e3 + 7.25 * j for j in range(n_values)]])
            stamp = Time(sec=1234, nanosec=567890123)
            mine = [self.pack(np.array([1234567890123]), values)[0].tobytes(),
                    self._struct_one(1234567890123, list(values[0]))]
            if decode is None:
                probe = reference(build(stamp, list(values[0])))
                self.ok = mine[0] == mine[1] == probe
            else:
                probe = build(stamp, list(values[0]))
                self.ok = all(decode(m) == probe for m in mine)

    def pack(self, times_ns: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Return one message per row of ``values`` (k, n), a uint8 row each."""
        raw, rec = stamped_copies(self.template, self.dtype, times_ns)
        for j in range(self.n_values):
            rec[f'v{j}'] = values[:, j]
        return raw

    def one(self, stamp_ns: int, values: Sequence[float]) -> bytes:
        """Return one message's bytes (the slow path if the check failed)."""
        if not self.ok:
            from .messages import ns_to_time
            return self.reference(
                self.build(ns_to_time(stamp_ns), list(values)))
        return self._struct_one(stamp_ns, values)

    def _struct_one(self, stamp_ns: int, values: Sequence[float]) -> bytes:
        # a few struct calls: one message costs less than numpy's setup
        out = bytearray(self._template)
        struct.pack_into('<iI', out, 4, *divmod(int(stamp_ns), 10 ** 9))
        for offset, value in zip(self._offsets, values):
            struct.pack_into('<d', out, offset, value)
        return bytes(out)


class ChunkPacker:
    """
    The messages of consecutive blocks, packed a chunk of blocks at once.

    Per block, :meth:`add` takes what must be taken in order (the sensor
    readings, whose noise streams move on, and the messages the recorder
    writes after the block's own: ``/clock``, ``fault_labels``,
    ``diagnostics``); :meth:`units` then encodes the chunk's streams with
    a few numpy operations each (the clouds' point rows, the indicators'
    velocity filter in one call, the fixed-layout messages as one array;
    the Imu decimator still block by block) and returns the records in
    the per-block order for :meth:`BulkMcap.write_units
    <spindle_sim_ros.private_api.BulkMcap.write_units>`.

    Parameters
    ----------
    recorder : BagRecorder
        Gives the encoders, the connections and the slow paths.

    """

    def __init__(self, recorder):
        from std_msgs.msg import Header

        from . import messages
        self.rec = recorder
        enc = recorder.encoder
        self.pending: List[dict] = []

        def ref(topic):
            return canonical_cdr(recorder._typestore,
                                 recorder.connections[topic].msgtype,
                                 recorder._serialize)

        self.joint = FixedCdr(
            lambda stamp, v: messages.joint_state(
                Header(stamp=stamp, frame_id=enc.frame_spindle), v),
            6, ref('joint_states'))
        self.mesh = FixedCdr(
            lambda stamp, v: messages.mesh_force(
                Header(stamp=stamp, frame_id=enc.frame_mesh), v[0]),
            1, ref('mesh_force'))
        # truth's columns in its layout's order (float64 ones first), as
        # slices of a block's samples
        self._truth = enc._truth_runs
        self._truth_types = enc._truth_types

    def add(self, block: Block, readings: np.ndarray, pulse: np.ndarray,
            config: SpindleConfig) -> list:
        """
        Take one block; return its list of late records (to append to).

        Parameters
        ----------
        block : Block
            The block (its samples are read when the chunk is packed;
            a view is copied, an array of its own must not change after
            this call).
        readings, pulse : ndarray
            :meth:`BlockEncoder.measure
            <spindle_sim_ros.messages.BlockEncoder.measure>` of the block.
        config : SpindleConfig
            Configuration in force (the frequencies topic).

        """
        late: list = []
        n = len(block)
        # a view may be of a buffer its owner reuses for the next block
        data = block.data if block.data.flags.owndata else block.data.copy()
        self.pending.append({
            'start': block.start_index, 'n': n, 'data': data,
            'readings': readings, 'pulse': pulse, 'config': config,
            'joint': joint_values(block.data[n - 1]),
            'mesh': float(np.mean(block['mesh_force'])),
            'speed': block_speed(block), 'late': late})
        return late

    def __len__(self) -> int:
        return len(self.pending)

    def units(self) -> list:
        """Return ``(topic, log time, payload)`` of the pending blocks."""
        blocks, self.pending = self.pending, []
        if not blocks:
            return []
        rec, enc = self.rec, self.rec.encoder
        rate = enc.rate
        sizes = [b['n'] for b in blocks]
        bounds = np.cumsum([0] + sizes)
        # one call per stamp: the old path's (exact for any rate)
        first = np.array([sample_times_ns(b['start'], rate)[0]
                          for b in blocks], np.int64)
        lasts = np.array([sample_times_ns(b['start'] + b['n'] - 1, rate)[0]
                          for b in blocks], np.int64)
        readings = np.concatenate([b['readings'] for b in blocks])
        # the clouds' point rows, block by block (each block's samples
        # are still in the cache): the per-block path's bytes
        vib = _rows(enc, bounds, [[b['readings'], b['pulse'][:, None]]
                                  for b in blocks], ('<f4', '<f4'))
        truth = _rows(enc, bounds, [[b['data'][:, c] for c in self._truth]
                                    for b in blocks], self._truth_types)
        # the indicators from the clouds' float32 samples, as the node's
        accel = vibration_accel(vib, readings.shape[1])
        a = np.ascontiguousarray(accel.T, dtype=np.float64)
        values = rec.indicators.stream.process_blocks(a, sizes)
        imu = self._imu(readings, bounds)
        joint = self.joint.pack(lasts, np.array([b['joint'] for b in blocks]))
        mesh = self.mesh.pack(first, np.array([[b['mesh']] for b in blocks]))
        out = []
        for k, b in enumerate(blocks):
            s, e = bounds[k], bounds[k + 1]
            t0 = int(first[k])
            sec, nanosec = divmod(t0, 10 ** 9)
            n = b['n']
            for topic, layout, rows in (
                    ('vibration', enc.vibration_layout, vib),
                    ('truth', enc.truth_layout, truth)):
                out.append((topic, t0, self._cloud(
                    topic, layout, b['start'], sec, nanosec, n,
                    rows[s:e])))
            out.append(('joint_states', int(lasts[k]), self._fixed(
                self.joint, joint[k], int(lasts[k]), b['joint'])))
            out.append(('mesh_force', t0, self._fixed(
                self.mesh, mesh[k], t0, [b['mesh']])))
            stamp = Time(sec=sec, nanosec=nanosec)
            for topic, msg in rec.indicators.messages(
                    values[k], stamp, b['speed'], b['config']).items():
                out.append((topic, t0, self._bytes(topic, msg)))
            out.extend(imu[k])
            out.extend(b['late'])
        return out

    # -- streams ---------------------------------------------------------------

    def _cloud(self, topic, layout, start, sec, nanosec, n, rows) -> bytes:
        cdr = self.rec._clouds[topic]
        if cdr.checked:
            return cdr.pack(sec, nanosec, n, layout.dtype.itemsize * n,
                            memoryview(rows.reshape(-1)))
        enc = self.rec.encoder
        return cdr.serialize(layout.message(
            enc.header(start, enc.frame_spindle), rows.tobytes(), n))

    def _fixed(self, cdr: FixedCdr, row, stamp_ns: int, values) -> bytes:
        return row.tobytes() if cdr.ok else cdr.one(stamp_ns, values)

    def _bytes(self, topic: str, msg) -> bytes:
        return msg if isinstance(msg, bytes) else self.rec._cdr(topic, msg)

    def _imu(self, readings: np.ndarray, bounds: np.ndarray) -> List[list]:
        # the decimator block by block, as the per-block path calls it
        # (the last bits of its dot products might depend on the size of
        # the call); the messages and their MCAP records for the chunk at
        # once, a slice per block
        rec, enc = self.rec, self.rec.encoder
        times, ys, cut = [], [], [0]
        for s, e in zip(bounds[:-1], bounds[1:]):
            index, y = enc.decimator.process(readings[s:e])
            if len(index):
                enc.imu_index = index + enc._offset
                times.append(sample_times_ns(enc.imu_index, enc.rate))
                ys.append(y)
            cut.append(cut[-1] + len(index))
        out: List[list] = [[] for _ in range(len(bounds) - 1)]
        if not times:
            return out
        times, y = np.concatenate(times), np.concatenate(ys)
        for j, sensor in enumerate(_sensors()):
            imu, topic = enc.imu[sensor], f'accel/{sensor}'
            ax, ay = y[:, 2 * j], y[:, 2 * j + 1]
            if imu.raw:
                rows = rec._bulk.records(rec.connections[topic],
                                         imu.pack(times, ax, ay), times)
                for k, (s, e) in enumerate(zip(cut[:-1], cut[1:])):
                    if e > s:
                        out[k].append((topic, times[s:e], rows[s:e]))
                continue
            msgs = imu.encode(times, ax, ay)
            for k, (s, e) in enumerate(zip(cut[:-1], cut[1:])):
                out[k].extend((topic, int(t), self.rec._cdr(topic, m))
                              for t, m in zip(times[s:e], msgs[s:e]))
        return out


def _sensors():
    from .model.sensors import SENSOR_NAMES
    return SENSOR_NAMES


def _rows(enc, bounds: np.ndarray, blocks, dtypes) -> np.ndarray:
    """
    Return the point rows of a chunk's clouds, (samples, point bytes).

    ``t`` (float64, s since the block's stamp), then per block its arrays
    cast into place (the per-block path's :func:`~.messages.fill_rows`).
    """
    width = 8 + point_bytes(blocks[0], dtypes)
    dtypes = ['<f8', *dtypes]
    out = np.empty((int(bounds[-1]), width), np.uint8)
    for s, e, arrays in zip(bounds[:-1], bounds[1:], blocks):
        fill_rows(out[s:e], [enc._offsets(e - s)[:, None], *arrays], dtypes)
    return out


#: encapsulation header of XCDR1 little-endian (what rclpy writes)
CDR_LE = b'\x00\x01\x00\x00'


class CloudCdr:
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
        out = self.pack(msg.header.stamp.sec, msg.header.stamp.nanosec,
                        msg.width, msg.row_step,
                        memoryview(msg.data).cast('B'))
        if self._ok is None:
            self._ok = self._check(msg, out)
            if not self._ok:
                return self._rclpy(msg)
        return out

    @property
    def checked(self) -> bool:
        """Whether a first cloud passed the check (:meth:`pack` may be used)."""
        return self._ok is True

    def pack(self, sec: int, nanosec: int, width: int, row_step: int,
             data) -> bytes:
        """Return the CDR bytes of a cloud of the checked layout."""
        head, middle, tail = self._parts
        return b''.join((
            CDR_LE, struct.pack('<iI', sec, nanosec), head,
            struct.pack('<I', width), middle,
            struct.pack('<II', row_step, len(data)), data, tail))

    @staticmethod
    def _layout(msg):
        """Return the constant parts around stamp, width and the data."""
        buf = bytearray(CDR_LE)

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
