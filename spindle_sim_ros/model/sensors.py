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
Sensor realism: accelerometers as a real DAQ would record them, tachometer.

The model's bearing accelerations (``rb1_ax`` ... ``rb2_ay``) are exact.
An :class:`Accelerometer` turns the pair of one bearing housing into what
a real sensor mounted there reads, in this order:

1. axes: the sensor's x axis is at ``orientation`` from the bearing's x
   axis, ``a_s = R(-orientation) a``;
2. sensitivity error: ``(1 + error) a_s``;
3. bias and white noise of one-sided density ``noise_density``
   (m/s^2/sqrt(Hz)): a standard deviation of
   ``noise_density sqrt(daq_rate / 2)`` per sample;
4. range: readings clip at ``+/- range``.

Every sensor reads at the DAQ rate (``sensor.daq_rate_hz``): that is what
the ``vibration`` topic carries, one point per sample; the slower
``accel/<sensor>`` Imu streams (``sensor.imu_rate_hz``) are anti-aliased
and decimated from these readings by the message encoder.

The noise comes from a :class:`numpy.random.Generator` per sensor, seeded
from ``accel.seed`` (``SeedSequence(seed).spawn``), and is drawn sample by
sample in order, so a run repeats exactly and does not depend on how it
is cut into blocks.

The :class:`Tachometer` gives a once-per-revolution pulse: 1 while the
chosen shaft's angle, modulo 2 pi, is below ``tacho_width`` (a reflective
tape passing the probe), else 0, at the DAQ rate; :func:`pulse_times`
recovers the revolution start times for order tracking.
"""

import math
from typing import Dict, Optional, Tuple

import numpy as np

from .params import SpindleConfig
from .simulator import Block

#: accelerometer names, in the order of the vibration fields; each is
#: mounted on the housing of the same name unless ``accel.<name>_location``
#: says otherwise (the one list: ``interface.SENSOR_NAMES`` is this)
SENSOR_NAMES: Tuple[str, ...] = ('rb1', 'rb2')
#: bearing housing -> model channels of its x and y accelerations, m/s^2
HOUSING_CHANNELS = {'rb1': ('rb1_ax', 'rb1_ay'), 'rb2': ('rb2_ax', 'rb2_ay')}


class Accelerometer:
    """
    One two-axis accelerometer on a bearing housing.

    Parameters
    ----------
    name : str
        Sensor name, ``'rb1'`` or ``'rb2'`` (the ``accel.<name>_*``
        parameters).
    config : SpindleConfig
        Configuration.
    rng : numpy.random.Generator
        Noise source (see :class:`SensorArray` for the seeding).

    """

    def __init__(self, name: str, config: SpindleConfig,
                 rng: np.random.Generator):
        self.name = name
        self.rng = rng
        self.rate = config.sensor.daq_rate_hz
        self.configure(config)

    def configure(self, config: SpindleConfig) -> None:
        """Take the runtime parameters (housing, axes, errors, range)."""
        a = config.accel
        get = lambda field: getattr(a, f'{self.name}_{field}')  # noqa: E731
        self.location = get('location')
        self.channels = HOUSING_CHANNELS[self.location]
        angle = math.radians(get('orientation'))
        c, s = math.cos(angle), math.sin(angle)
        gain = 1.0 + get('sensitivity_error')
        # rows: sensor x and y axes in bearing coordinates, times the gain
        self.matrix = gain * np.array([[c, s], [-s, c]])
        self.noise_density = get('noise_density')
        self.bias = get('bias')
        self.range = get('range')

    @property
    def noise_std(self) -> float:
        """Return the noise standard deviation per sample, m/s^2."""
        return self.noise_density * math.sqrt(0.5 * self.rate)

    def process(self, block: Block) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return the readings for the next consecutive block.

        Parameters
        ----------
        block : Block
            Model output; blocks must follow each other without gaps.

        Returns
        -------
        index : ndarray of int64, shape (n,)
            Global DAQ sample index of each reading (time ``index /
            daq_rate``): every sample of the block.
        readings : ndarray, shape (n, 2)
            Sensor x and y readings, m/s^2, clipped to the range.

        """
        acc = np.column_stack([block[ch] for ch in self.channels]) \
            @ self.matrix.T
        index = block.start_index + np.arange(len(block), dtype=np.int64)
        noise = self.rng.standard_normal(acc.shape) * self.noise_std \
            if self.noise_density > 0.0 else 0.0
        out = np.clip(acc + self.bias + noise, -self.range, self.range)
        return index, out


class Tachometer:
    """
    Once-per-revolution pulse of the spindle or the motor shaft.

    Parameters
    ----------
    config : SpindleConfig
        ``accel.tacho_shaft`` and ``accel.tacho_width``.

    """

    def __init__(self, config: SpindleConfig):
        self.configure(config)

    def configure(self, config: SpindleConfig) -> None:
        """Take the runtime parameters."""
        self.shaft = config.accel.tacho_shaft
        self.width = math.radians(config.accel.tacho_width)

    def angle(self, block: Block) -> np.ndarray:
        """Return the shaft's forward angle, rad (the spindle's is negated)."""
        if self.shaft == 'motor':
            return block['motor_angle']
        # the wheel/spindle angle runs negative in the DOF convention
        return -block['spindle_angle']

    def process(self, block: Block) -> np.ndarray:
        """Return the pulse (1.0 high, 0.0 low) at every DAQ sample."""
        return (np.mod(self.angle(block), 2.0 * math.pi) < self.width
                ).astype(float)


def pulse_times(pulse: np.ndarray, rate: float, t0: float = 0.0
                ) -> np.ndarray:
    """
    Return the times of the rising edges of a tachometer pulse, s.

    Parameters
    ----------
    pulse : ndarray
        Pulse samples (see :meth:`Tachometer.process`).
    rate : float
        Sample rate, Hz.
    t0 : float
        Time of the first sample, s.

    """
    p = np.asarray(pulse) > 0.5
    rising = np.flatnonzero(p[1:] & ~p[:-1]) + 1
    return t0 + rising / rate


class SensorArray:
    """
    Every accelerometer and the tachometer, fed block by block.

    Parameters
    ----------
    config : SpindleConfig
        Configuration; ``accel.seed`` seeds one noise Generator per sensor
        (``numpy.random.SeedSequence(seed).spawn``), so adding draws to one
        sensor never shifts another's.

    """

    def __init__(self, config: SpindleConfig):
        seeds = np.random.SeedSequence(config.accel.seed).spawn(
            len(SENSOR_NAMES))
        self.sensors: Dict[str, Accelerometer] = {
            name: Accelerometer(name, config, np.random.default_rng(seq))
            for name, seq in zip(SENSOR_NAMES, seeds)}
        self.tacho = Tachometer(config)

    def configure(self, config: SpindleConfig) -> None:
        """Apply runtime parameter changes; the noise streams go on."""
        for sensor in self.sensors.values():
            sensor.configure(config)
        self.tacho.configure(config)

    def process(self, block: Block,
                names: Optional[Tuple[str, ...]] = None
                ) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
        """Return ``{name: (index, readings)}`` for the next block."""
        return {name: self.sensors[name].process(block)
                for name in (names or SENSOR_NAMES)}


class SensorStage:
    """
    What the node's sensor topics carry: readings at the DAQ rate, and tacho.

    ``vibration`` has one point per DAQ sample for every sensor, and the
    ``accel/<sensor>`` Imu streams are decimated from these readings
    (``sensor.imu_rate_hz``, anti-aliased by the message encoder).
    ``truth`` keeps the model's exact values: the stage never changes a
    block.

    Parameters
    ----------
    config : SpindleConfig
        ``accel.*`` parameters and the DAQ rate.

    """

    def __init__(self, config: SpindleConfig):
        self.sensors = SensorArray(config)

    def configure(self, config: SpindleConfig) -> None:
        """Apply runtime ``accel.*`` changes (the noise streams go on)."""
        self.sensors.configure(config)

    def measure(self, block: Block) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return the readings and the tachometer pulse of the next block.

        Returns
        -------
        readings : ndarray, shape (n, 2 len(SENSOR_NAMES))
            Sensor x and y readings, m/s^2, sensor by sensor in
            :data:`SENSOR_NAMES` order, at every sample of ``block``.
        pulse : ndarray, shape (n,)
            Tachometer pulse (1.0 high, 0.0 low) at every sample.

        """
        readings = np.empty((len(block), 2 * len(SENSOR_NAMES)))
        for k, (_, values) in enumerate(self.sensors.process(block).values()):
            readings[:, 2 * k:2 * k + 2] = values
        return readings, self.sensors.tacho.process(block)
