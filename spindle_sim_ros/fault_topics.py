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
Fault labels and sensor realism for the node's topics.

ROS-side helpers (messages only, no node) that the ``sim`` node and an
offline bag writer share:

- :func:`label_array` turns the ground truth of
  :func:`spindle_sim_ros.model.faults.active_faults` into the
  ``fault_labels`` DiagnosticArray: one status per active fault, named
  ``fault/gear`` or ``fault/bearing``, level WARN, key-values ``kind``,
  ``location``, ``severity``, ``severity_units``, ``onset``,
  ``characteristic_frequency_hz`` and ``<name>_hz`` for every related
  frequency. An empty array means a healthy spindle.
- :class:`LabelTracker` decides when to republish: when the set of
  faults, a text value, or a number by more than 1 % changes (the
  frequencies follow the shaft frequency); :func:`label_speed` is the
  speed they are evaluated at, once per block.
- :class:`SensorStage` applies :mod:`spindle_sim_ros.model.sensors` to a
  block: the accelerometer channels of the returned block are the
  readings (``vibration`` and ``accel/<sensor>`` are encoded from it),
  while ``truth`` keeps the model's exact values; it also gives the
  tachometer pulse, published as the ``tacho`` field of ``vibration``.
"""

import math
from typing import Dict, List, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
from sensor_msgs.msg import PointCloud2

from .messages import BlockEncoder, CloudLayout, diagnostic_array, \
    diagnostic_status, SENSORS
from .model import Block, SpindleConfig
from .model.faults import active_faults
from .model.kernel import CHANNELS
from .model.sensors import SensorArray

#: relative change of a label's number that triggers a republication: the
#: characteristic frequencies scale with the shaft frequency, so a label is
#: republished when the shaft frequency moves by more than 1 % (and at most
#: once per block: the node and the bag writer evaluate it once per block)
LABEL_TOLERANCE = 1e-2

#: the ``vibration`` cloud with the tachometer
VIBRATION_LAYOUT = CloudLayout([('t', np.float64)]
                               + [(f'{s}_{axis}', np.float32)
                                  for s in SENSORS for axis in 'xy']
                               + [('tacho', np.float32)])


_END_WEIGHTS: Dict[int, np.ndarray] = {}


def label_speed(motor_speed: np.ndarray) -> float:
    """
    Return the motor speed at a block's last sample, without the ripple.

    The value of the least-squares parabola through the block's motor
    speed, at the last sample. The instantaneous speed ripples by about
    1.4 % peak to peak at the mesh frequency in steady state (a 1 % rule on
    it would republish the labels every few blocks), while the block mean
    lags a run-up by half a block (17-49 % during the first 0.12 s from
    rest at the defaults). The fit follows the run-up within 0.5 % and
    varies by 0.05 % from block to block in steady state.

    Parameters
    ----------
    motor_speed : ndarray
        Motor speed at every sample of the block, rad/s.

    Returns
    -------
    float
        rad/s; the last value for blocks of fewer than 3 samples.

    """
    speed = np.asarray(motor_speed, dtype=np.float64)
    n = len(speed)
    if n < 3:
        return float(speed[-1]) if n else 0.0
    weights = _END_WEIGHTS.get(n)
    if weights is None:
        # the fit's value at the end is a fixed linear combination of the
        # samples: the last row of the hat matrix V (V^T V)^-1 V^T
        x = np.linspace(-1.0, 1.0, n)
        v = np.vander(x, 3)
        weights = v[-1] @ np.linalg.pinv(v)
        _END_WEIGHTS[n] = weights
    value = float(weights @ speed)
    return value if math.isfinite(value) else 0.0


def label_values(label: Dict[str, object]) -> Dict[str, object]:
    """Return the key-values of one fault label (flat, str or float)."""
    values = {key: label[key] for key in (
        'kind', 'location', 'severity', 'severity_units', 'onset',
        'characteristic_frequency_hz')}
    for name, freq in label['frequencies_hz'].items():
        values[f'{name}_hz'] = float(freq)
    values.update(label.get('details', {}))
    return values


def current_labels(config: SpindleConfig, t: float, motor_speed: float
                   ) -> List[Dict[str, object]]:
    """Return the flat key-values of every fault active at time t."""
    return [dict(label_values(lab), name=lab['name'])
            for lab in active_faults(config, t, motor_speed)]


def label_array(labels: Sequence[Dict[str, object]], stamp,
                hardware_id: str) -> DiagnosticArray:
    """Return the ``fault_labels`` message for :func:`current_labels`."""
    statuses = []
    for lab in labels:
        values = {k: v for k, v in lab.items() if k != 'name'}
        statuses.append(diagnostic_status(
            f"fault/{lab['name']}", hardware_id, DiagnosticStatus.WARN,
            f"{lab['kind']} at {lab['location']}", values))
    return diagnostic_array(stamp, statuses)


class LabelTracker:
    """Remember the last published labels; say when they have changed."""

    def __init__(self):
        self._last: Optional[List[Dict[str, object]]] = None

    def changed(self, labels: List[Dict[str, object]]) -> bool:
        """Return True (and remember them) when ``labels`` differ."""
        if self._last is not None and _same(self._last, labels):
            return False
        self._last = [dict(lab) for lab in labels]
        return True


def _same(a: List[Dict[str, object]], b: List[Dict[str, object]]) -> bool:
    if len(a) != len(b):
        return False
    for la, lb in zip(a, b):
        if la.keys() != lb.keys():
            return False
        for key, va in la.items():
            vb = lb[key]
            if isinstance(va, float) and isinstance(vb, float):
                if not math.isclose(va, vb, rel_tol=LABEL_TOLERANCE,
                                    abs_tol=1e-12):
                    return False
            elif va != vb:
                return False
    return True


class SensorStage:
    """
    Accelerometer readings and the tachometer for the node's topics.

    Parameters
    ----------
    config : SpindleConfig
        ``accel.*`` parameters; sensors read at the DAQ rate here (the
        ``vibration`` topic is one point per DAQ sample), whatever
        ``accel.<name>_rate_hz`` says.

    """

    def __init__(self, config: SpindleConfig):
        daq_rate = config.replace(**{f'accel.{s}_rate_hz': 0.0
                                     for s in SENSORS})
        self.sensors = SensorArray(daq_rate)
        self._cols = {s: [CHANNELS.index(ch) for ch in SENSORS[s]]
                      for s in SENSORS}

    def configure(self, config: SpindleConfig) -> None:
        """Apply runtime ``accel.*`` changes (the noise streams go on)."""
        self.sensors.configure(config)

    def apply(self, block: Block) -> Block:
        """Return a copy of ``block`` with the accelerometer readings."""
        data = block.data.copy()
        for name, (_, readings) in self.sensors.process(block).items():
            data[:, self._cols[name]] = readings
        return Block(block.start_index, block.rate, data)

    def tacho(self, block: Block) -> np.ndarray:
        """Return the tachometer pulse at every sample of ``block``."""
        return self.sensors.tacho.process(block)


def vibration_with_tacho(encoder: BlockEncoder, measured: Block,
                         pulse: np.ndarray) -> PointCloud2:
    """
    Return the ``vibration`` cloud with a ``tacho`` field appended.

    Fields: ``t`` (float64), ``<sensor>_x``, ``<sensor>_y`` (float32,
    m/s^2, the readings) and ``tacho`` (float32, 1 while the pulse is
    high).
    """
    n = len(measured)
    cols = [CHANNELS.index(ch) for s in SENSORS for ch in SENSORS[s]]
    return VIBRATION_LAYOUT.pack(
        encoder.header(measured.start_index, encoder.frame_spindle),
        [np.arange(n) / encoder.rate]
        + [measured.data[:, c] for c in cols] + [pulse])
