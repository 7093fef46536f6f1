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
Dataset output formats besides the rosbag2: Parquet and CWRU-style .mat.

Each writer is a ``run_batch`` sink, ``sink(block, commands, model, rtf)``,
fed the model's blocks in order, with a :meth:`close` that finishes the
file. Both apply the same sensor stage as the node and the bag writer
(``model.sensors.SensorStage``, seeded by ``accel.seed``), so the readings
are those a bag of the same run carries on ``vibration``.

Parquet (:class:`ParquetSink`): one file per run, one column per signal:
``t`` (s, float64), every model signal under its truth-topic name (SI
units; the angles float64, the rest float32 as on ``truth``) and the
sensor readings as ``vibration.<sensor>_x``/``_y`` (m/s^2) and
``vibration.tacho``. Each column's field metadata holds ``units``; the
file's key-value metadata holds ``spindle_sim_ros.config`` (the flat
configuration, JSON), ``spindle_sim_ros.run`` (the run's swept values and
seed) and ``spindle_sim_ros.labels`` (the fault-label timeline, JSON).

CWRU-style .mat (:class:`MatSink`), as the Case Western Reserve University
bearing data files: ``X<nnn>_DE_time`` (drive end: the ``rb1`` sensor's x
reading) and ``X<nnn>_FE_time`` (fan end: ``rb2``), column vectors of
float64 in g (9.80665 m/s^2), and ``X<nnn>RPM``, the motor speed (mean
over the last quarter of the run). It also holds ``sample_rate_hz``, the
y readings (``X<nnn>_DE_time_y``, ``_FE_time_y``) and the tachometer
``X<nnn>_tacho``. The file's header text is fixed (scipy writes the
date there), so the same run gives the same bytes.
"""

import io
import json
from typing import Any, Dict, List, Optional

import numpy as np

from ..model import Block, SpindleConfig
from ..model.kernel import CHANNEL_UNITS, CHANNELS
from ..model.sensors import SENSOR_NAMES, SensorStage

#: columns stored as float64 (as on the truth topic)
FLOAT64 = ('t', 'motor_angle', 'spindle_angle')
#: rows buffered per Parquet row group (about 10 s at 25.6 kHz)
ROW_GROUP = 1 << 18
#: standard gravity, m/s^2 (CWRU files are in g)
G = 9.80665
META_CONFIG = 'spindle_sim_ros.config'
META_RUN = 'spindle_sim_ros.run'
META_LABELS = 'spindle_sim_ros.labels'


def reading_columns() -> List[str]:
    """Return the Parquet names of the sensor readings and the tachometer."""
    return [f'vibration.{s}_{axis}' for s in SENSOR_NAMES for axis in 'xy'] \
        + ['vibration.tacho']


def column_units() -> Dict[str, str]:
    """Return ``{column: units}`` of every Parquet column."""
    units = {'t': 's'}
    units.update({name: CHANNEL_UNITS.get(name, '') for name in CHANNELS})
    units.update(dict.fromkeys(reading_columns(), 'm/s^2'))
    units['vibration.tacho'] = ''
    return units


class _Readings:
    """The sensor stage of the node, applied block by block."""

    def __init__(self, config: SpindleConfig):
        self.stage = SensorStage(config)
        self._config = config

    def __call__(self, block: Block, config: SpindleConfig) -> np.ndarray:
        """Return the readings, shape (n, 2 per sensor + tacho)."""
        if config is not self._config:
            self._config = config
            self.stage.configure(config)
        readings, pulse = self.stage.measure(block)
        return np.column_stack([readings, pulse])


class ParquetSink:
    """
    Write one run to a Parquet file (module docstring for the layout).

    Parameters
    ----------
    path : str
        File to create.
    config : SpindleConfig
        Configuration at t = 0.
    run : dict
        The run's description (stored as ``spindle_sim_ros.run``).

    """

    def __init__(self, path: str, config: SpindleConfig,
                 run: Optional[Dict[str, Any]] = None):
        import pyarrow as pa
        import pyarrow.parquet as pq
        self._pa = pa
        self.path = path
        self.readings = _Readings(config)
        units = column_units()
        names = ['t'] + list(CHANNELS) + reading_columns()
        self.names = names
        self.schema = pa.schema(
            [pa.field(n, pa.float64() if n in FLOAT64 else pa.float32(),
                      metadata={'units': units[n]}) for n in names],
            metadata={META_CONFIG: json.dumps(config.flat(), sort_keys=True),
                      META_RUN: json.dumps(run or {}, sort_keys=True,
                                           default=str)})
        # no dictionary encoding: float signals have few repeated values,
        # and trying it cost 8x the write time (0.59 s against 0.07 s for
        # 3 s of samples) for a larger file
        self.writer = pq.ParquetWriter(path, self.schema, compression='zstd',
                                       use_dictionary=False)
        self._buf: List[np.ndarray] = []
        self._rows = 0
        self.labels: List[Any] = []

    def __call__(self, block: Block, commands, model, rtf=0.0) -> None:
        """Buffer one block; write a row group every :data:`ROW_GROUP`."""
        t = (block.start_index + np.arange(len(block))) / block.rate
        self._buf.append(np.column_stack(
            [t, block.data, self.readings(block, model.config)]))
        self._rows += len(block)
        if self._rows >= ROW_GROUP:
            self._flush()

    def _flush(self) -> None:
        if not self._buf:
            return
        data = np.concatenate(self._buf)
        pa = self._pa
        arrays = [pa.array(data[:, k].astype(
            np.float64 if n in FLOAT64 else np.float32))
            for k, n in enumerate(self.names)]
        self.writer.write_table(pa.Table.from_arrays(arrays,
                                                     schema=self.schema))
        self._buf, self._rows = [], 0

    def close(self, labels: Any = None) -> None:
        """Write the rest and the footer (with the label timeline)."""
        if self.writer is None:
            return
        self._flush()
        self.writer.add_key_value_metadata(
            {META_LABELS: json.dumps(labels or [], sort_keys=True)})
        self.writer.close()
        self.writer = None


def read_parquet(path: str):
    """
    Return ``(columns, units, metadata)`` of a run's Parquet file.

    ``columns`` is ``{name: ndarray}``, ``units`` ``{name: str}``,
    ``metadata`` the decoded ``config``, ``run`` and ``labels``.
    """
    import pyarrow.parquet as pq
    table = pq.read_table(path)
    cols = {n: table.column(n).to_numpy() for n in table.column_names}
    units = {f.name: (f.metadata or {}).get(b'units', b'').decode()
             for f in table.schema}
    meta = pq.read_metadata(path).metadata or {}
    out = {}
    for key, name in ((META_CONFIG, 'config'), (META_RUN, 'run'),
                      (META_LABELS, 'labels')):
        raw = meta.get(key.encode())
        out[name] = json.loads(raw) if raw is not None else None
    return cols, units, out


class MatSink:
    """
    Write one run as a CWRU-style .mat file (module docstring).

    Parameters
    ----------
    path : str
        File to create.
    config : SpindleConfig
        Configuration at t = 0.
    number : int
        The ``<nnn>`` of the variable names (the run's index).

    """

    def __init__(self, path: str, config: SpindleConfig, number: int):
        self.path = path
        self.prefix = f'X{number:03d}'
        self.rate = config.sensor.daq_rate_hz
        self.readings = _Readings(config)
        self._chunks: List[np.ndarray] = []

    def __call__(self, block: Block, commands, model, rtf=0.0) -> None:
        """Keep the readings of one block."""
        self._chunks.append(self.readings(block, model.config))

    def close(self, rpm: float) -> None:
        """Write the file; ``rpm`` is the motor speed of ``X<nnn>RPM``."""
        from scipy.io import savemat
        data = np.concatenate(self._chunks) if self._chunks else \
            np.zeros((0, 2 * len(SENSOR_NAMES) + 1))
        p = self.prefix
        # rb1: drive end (motor side), rb2: fan end, as CWRU's DE/FE
        doc = {f'{p}_DE_time': data[:, [0]] / G,
               f'{p}_DE_time_y': data[:, [1]] / G,
               f'{p}_FE_time': data[:, [2]] / G,
               f'{p}_FE_time_y': data[:, [3]] / G,
               f'{p}_tacho': data[:, [4]],
               f'{p}RPM': np.array([[float(rpm)]]),
               'sample_rate_hz': np.array([[self.rate]])}
        buf = io.BytesIO()
        savemat(buf, doc, do_compression=False)
        raw = bytearray(buf.getvalue())
        # the 116-byte descriptive text holds the creation date: fixed here
        text = b'MATLAB 5.0 MAT-file, Platform: posix, written by ' \
            b'spindle_sim_ros dataset'
        raw[:116] = text.ljust(116, b' ')
        with open(self.path, 'wb') as f:
            f.write(bytes(raw))
