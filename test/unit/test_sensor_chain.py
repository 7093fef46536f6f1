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

"""Vibration-grade accelerometer chain and sensor faults (issue 9.3)."""

import math

import numpy as np
import pytest
import scipy.signal
from spindle_sim_ros.model import kernel, SpindleConfig
from spindle_sim_ros.model.faults import active_faults
from spindle_sim_ros.model.sensors import SensorArray
from spindle_sim_ros.model.simulator import Block

RATE = 25600.0


def _block(ax, ay=None, start=0):
    data = np.zeros((len(ax), kernel.N_CHANNELS))
    data[:, kernel.CHANNELS.index('rb1_ax')] = ax
    if ay is not None:
        data[:, kernel.CHANNELS.index('rb1_ay')] = ay
    return Block(start, RATE, data)


def _read(config, ax, ay=None, blocks=1):
    array = SensorArray(config)
    parts = []
    for k, (a, b) in enumerate(zip(np.array_split(ax, blocks),
                                   np.array_split(ay if ay is not None
                                                  else np.zeros_like(ax),
                                                  blocks))):
        start = sum(len(p) for p in parts)
        parts.append(array.process(_block(a, b, start), ('rb1',))['rb1'][1])
    return np.concatenate(parts)


def _config(**values):
    return SpindleConfig().replace(**{f'chain.{k}': v
                                      for k, v in values.items()})


def _peak_of_transfer(x, y):
    f, pxy = scipy.signal.csd(x, y, fs=RATE, nperseg=4096)
    _, pxx = scipy.signal.welch(x, fs=RATE, nperseg=4096)
    h = np.abs(pxy / pxx)
    return f[np.argmax(h[1:]) + 1]


def test_default_chain_is_neutral():
    config = SpindleConfig()
    array = SensorArray(config)
    assert all(s.chain is None for s in array.sensors.values())
    x = np.random.default_rng(1).standard_normal(1000)
    np.testing.assert_array_equal(_read(config, x)[:, 0], x)


def test_magnet_mount_resonance_measured_from_the_output():
    x = np.random.default_rng(2).standard_normal(int(4 * RATE))
    out = _read(_config(rb1_mount='magnet'), x)[:, 0]
    # the magnet's typical 8 kHz, measured within 5 % (the bin is 6 Hz)
    assert _peak_of_transfer(x, out) == pytest.approx(8000.0, rel=0.05)


def test_stud_resonance_above_the_band_is_left_out():
    x = np.random.default_rng(3).standard_normal(4096)
    out = _read(_config(rb1_mount='stud'), x)[:, 0]
    np.testing.assert_array_equal(out, x)  # 25 kHz > 0.45 x 25.6 kHz


def test_highpass_corner_measured_from_the_output():
    t = np.arange(int(40 * RATE)) / RATE
    f = 1.0
    x = np.sin(2 * np.pi * f * t)
    out = _read(_config(rb1_highpass_hz=0.5), x)[:, 0]
    tail = slice(int(20 * RATE), None)  # past the 0.3 s time constant
    gain = np.std(out[tail]) / np.std(x[tail])
    # first order: |H| = f / sqrt(f^2 + fc^2) gives the corner
    corner = f * math.sqrt(1.0 / gain ** 2 - 1.0)
    assert corner == pytest.approx(0.5, rel=0.05)


def test_quantisation_step_measured_from_the_output():
    x = np.linspace(-100.0, 100.0, 20000)
    out = _read(_config(rb1_adc_bits=12), x)[:, 0]
    steps = np.diff(np.unique(out))
    want = 2 * 4905.0 / 2 ** 12  # +/- accel.rb1_range over 12 bits
    assert np.median(steps) == pytest.approx(want, rel=0.05)
    assert np.max(np.abs(out - x)) <= 0.5 * want * (1 + 1e-9)


def test_cross_axis_sensitivity():
    x = np.random.default_rng(4).standard_normal(1000)
    out = _read(_config(rb1_cross_axis=0.04), x)
    np.testing.assert_allclose(out[:, 1], 0.04 * x, rtol=1e-12)


def test_bias_drift_is_a_random_walk_of_the_stated_density():
    n = int(20 * RATE)
    out = _read(_config(rb1_drift=0.01), np.zeros(n))[:, 0]
    lag = int(RATE)  # 1 s: the walk's increments have std 0.01 m/s^2
    inc = out[lag::lag] - out[:-lag:lag]
    assert np.std(inc) == pytest.approx(0.01, rel=0.35)  # 19 increments


def test_chain_output_does_not_depend_on_the_block_cut():
    config = _config(rb1_mount='magnet', rb1_highpass_hz=0.5,
                     rb1_drift=0.01, rb1_adc_bits=16,
                     fault_kind='intermittent', fault_onset=0.1)
    x = np.random.default_rng(5).standard_normal(int(0.5 * RATE))
    np.testing.assert_allclose(_read(config, x, blocks=1),
                               _read(config, x, blocks=7), atol=1e-12)


def _labels(config, t):
    return [lab for lab in active_faults(config, t, 150.0)
            if lab['name'] == 'sensor']


@pytest.mark.parametrize('kind', ['cable_break', 'intermittent',
                                  'saturation', 'loose_mount'])
def test_sensor_fault_signature_and_label(kind):
    onset = 1.0
    config = _config(fault_kind=kind, fault_onset=onset)
    x = 100.0 * np.random.default_rng(6).standard_normal(int(3 * RATE))
    out = _read(config, x)[:, 0]
    before, after = slice(0, int(onset * RATE)), slice(int(onset * RATE),
                                                       None)
    np.testing.assert_array_equal(out[before], x[before])
    if kind == 'cable_break':
        assert np.all(out[after] == 0.0)
    elif kind == 'intermittent':
        lost = np.mean(out[after] == 0.0)
        # 20 dropouts/s of 2 ms: 4 % of the samples (Poisson: 40 events)
        assert lost == pytest.approx(20 * 2e-3, rel=0.4)
    elif kind == 'saturation':
        level = 0.05 * 4905.0
        assert np.max(np.abs(out[after])) == pytest.approx(level)
        assert np.max(np.abs(out[before])) > level  # unclipped before
    else:
        assert _peak_of_transfer(x[after], out[after]) == pytest.approx(
            1500.0, rel=0.05)
    assert _labels(config, onset - 0.01) == []
    (label,) = _labels(config, onset)
    assert (label['kind'], label['location'], label['onset']) == (
        kind, 'rb1', onset)
