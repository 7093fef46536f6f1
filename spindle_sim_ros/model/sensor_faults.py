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
Sensor faults as ground truth (issue 9): when one is active, its label.

Apart from :mod:`.sensors` so that :mod:`.faults` can label sensor faults
beside machine faults without importing the sensor stage (which builds on
the simulator, which builds on the faults).
"""

from .params import SpindleConfig


def sensor_fault_active(config: SpindleConfig, name: str, t: float) -> bool:
    """Return True when sensor ``name`` has its fault at time t, s."""
    c = config.chain
    return c.fault_kind != 'none' and c.fault_sensor == name \
        and t >= c.fault_onset


def sensor_fault_labels(config: SpindleConfig, t: float):
    """
    Return the active sensor fault as ground-truth labels (0 or 1 dict).

    Same keys as :func:`.faults.active_faults`; ``name`` is ``'sensor'``,
    ``location`` the sensor and the severity the fault's defining figure
    (loose mount: its resonance, Hz; saturation: the clipping level,
    m/s^2; dropouts: their rate, 1/s; cable break: 1).
    """
    c = config.chain
    if not sensor_fault_active(config, c.fault_sensor, t):
        return []
    rng = getattr(config.accel, f'{c.fault_sensor}_range')
    severity, units, freq = {
        'loose_mount': (c.fault_loose_frequency, 'Hz',
                        c.fault_loose_frequency),
        'cable_break': (1.0, '', 0.0),
        'intermittent': (c.fault_dropout_rate, '1/s', 0.0),
        'saturation': (c.fault_saturation_level * rng, 'm/s^2', 0.0),
    }[c.fault_kind]
    return [{'name': 'sensor', 'kind': c.fault_kind,
             'location': c.fault_sensor, 'severity': float(severity),
             'severity_units': units, 'onset': c.fault_onset,
             'characteristic_frequency_hz': float(freq),
             'frequencies_hz': {}}]
