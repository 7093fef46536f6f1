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
Broken rotor bar (issue 10.5): the eq. 19 torque pulsating at 2 s f.

Line frequencies are measured on 10 s records (0.1 Hz bins) with the
parabola through the log amplitudes of the three Hann-window bins around
a peak, which places a steady line to about 1e-3 of a bin.
"""

import math

import numpy as np
import pytest

from spindle_sim_ros.model.faults import active_faults
import steady_runs

RATE = 25600.0


def steady(values, duration=10.0):
    """Return (model, signals) of ``duration`` s after a 1 s run-up."""
    return steady_runs.steady(values, duration, run_up=1.0)


def peak_frequency(x, lo, hi):
    """Return the interpolated frequency of the largest line in [lo, hi]."""
    x = np.asarray(x) - np.mean(x)
    win = np.hanning(len(x))
    amp = np.abs(np.fft.rfft(x * win))
    freq = np.fft.rfftfreq(len(x), 1.0 / RATE)
    idx = np.flatnonzero((freq >= lo) & (freq <= hi))
    i = idx[int(np.argmax(amp[idx]))]
    a, b, c = np.log(amp[i - 1:i + 2])
    return freq[i] + 0.5 * (a - c) / (a - 2.0 * b + c) * (freq[1] - freq[0])


def rotor_bar_label(model, sig):
    """Return the broken rotor bar's label at the record's mean speed."""
    labels = active_faults(model.config, 11.0, np.mean(sig['motor_speed']))
    (label,) = [lab for lab in labels if lab['name'] == 'broken_rotor_bar']
    return label


@pytest.mark.parametrize('load', [0.0, 4.0])
def test_rotor_bar_speed_pulsation_at_twice_slip_frequency(load):
    """The speed oscillates at 2 s f (1 %), s from the mean speed."""
    model, sig = steady({'fault.rotor_bar_pulsation': 0.05,
                         'load.torque': load})
    label = rotor_bar_label(model, sig)
    twice = label['characteristic_frequency_hz']
    slip = 1.0 - np.mean(sig['motor_speed']) / (2.0 * math.pi * 50.0 / 2.0)
    assert twice == pytest.approx(2.0 * slip * 50.0, rel=1e-9)
    got = peak_frequency(sig['motor_speed'], 0.5, 30.0)
    # 1 % (issue 10); measured 1e-4
    assert got == pytest.approx(twice, rel=0.01)
    FIGURES[f'speed, load {load} N m'] = (got, twice)


def test_rotor_bar_sidebands_around_1x():
    """With an unbalance, 1x carries sidebands at 1x -/+ 2 s f (1 %)."""
    model, sig = steady({'fault.rotor_bar_pulsation': 0.05,
                         'fault.unbalance_motor': 1e-4})
    label = rotor_bar_label(model, sig)
    freqs = label['frequencies_hz']
    fs, twice = freqs['shaft'], freqs['twice_slip']
    for name in ('shaft_minus_twice_slip', 'shaft_plus_twice_slip'):
        f0 = freqs[name]
        got = peak_frequency(sig['rb1_y'], f0 - 0.5 * twice,
                             f0 + 0.5 * twice)
        assert got == pytest.approx(f0, rel=0.01), name
        FIGURES[name] = (got, f0)
    assert fs - twice == pytest.approx(freqs['shaft_minus_twice_slip'])


def test_rotor_bar_off_has_no_pulsation():
    """Without the fault the speed has no line near 2 s f."""
    _, healthy = steady({})
    _, faulty = steady({'fault.rotor_bar_pulsation': 0.05})
    lines = []
    for sig in (healthy, faulty):
        x = sig['motor_speed'] - np.mean(sig['motor_speed'])
        amp = np.abs(np.fft.rfft(x * np.hanning(len(x))))
        freq = np.fft.rfftfreq(len(x), 1.0 / RATE)
        lines.append(amp[(freq > 3.5) & (freq < 4.5)].max())
    assert lines[1] > 1e3 * lines[0]


FIGURES = {}


def test_report_rotor_bar():
    """Print measured and expected frequencies (run with -s)."""
    for key, (got, want) in FIGURES.items():
        print('rotor bar', key, f'{got:.5f} Hz, expected {want:.5f} Hz '
              f'({got / want - 1:+.2e})')
