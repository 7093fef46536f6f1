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
Faults together (issue 10): every signature survives, labels follow.

Each signature of a combined run is compared with the same signature of
the run with that fault alone (difference to the healthy run, whole
revolutions or 1 Hz bins as in the single-fault tests).
"""

import math

import numpy as np
import pytest
import scipy.signal

from spindle_sim_ros.model import kernel, SpindleModel
from spindle_sim_ros.model.faults import active_faults
from spindle_sim_ros.model.scenario import parse_scenario, ScenarioRunner
import steady_runs

RATE = 25600.0

UNBALANCE = {'fault.unbalance_motor': 2e-4}
ECCENTRIC = {'fault.eccentricity_wheel': 20e-6}
SPALL = {'fault.bearing_kind': 'outer'}
MISALIGNED = {'fault.misalignment_offset': 5e-4,
              'fault.misalignment_angle': 6.0}
ROTOR_BAR = {'fault.rotor_bar_pulsation': 0.05}
WEAR = {'fault.wear_depth': 2e-6}


def steady(values, duration=2.0):
    """Return (model, signals) of ``duration`` s after a 0.3 s run-up."""
    return steady_runs.steady(values, duration)


def order_line(values, channel, order, angle='motor_angle'):
    """Return |order x shaft| of a run minus the healthy run."""
    _, sig = steady(values)
    _, healthy = steady({})
    theta = sig[angle]
    revs = math.floor((theta[-1] - theta[0]) / (2.0 * math.pi))
    sel = theta - theta[0] < 2.0 * math.pi * revs
    x = (sig[channel] - healthy[channel])[sel]
    return abs(2.0 * np.mean(x * np.exp(-1j * order * theta[sel])))


def envelope_peak(values, lo, hi):
    """Return the envelope spectrum's peak frequency in [lo, hi] Hz."""
    _, sig = steady(values)
    sos = scipy.signal.butter(4, (2500.0, 4500.0), 'bandpass', fs=RATE,
                              output='sos')
    env = np.abs(scipy.signal.hilbert(scipy.signal.sosfiltfilt(
        sos, sig['rb1_ay'])))
    env -= env.mean()
    amp = np.abs(np.fft.rfft(env * np.hanning(len(env))))
    freq = np.fft.rfftfreq(len(env), 1.0 / RATE)
    sel = (freq >= lo) & (freq <= hi)
    return float(freq[sel][np.argmax(amp[sel])])


def test_unbalance_eccentricity_and_spall_together():
    """1x, the mesh + wheel sideband and BPFO all stay where they were."""
    together = {**UNBALANCE, **ECCENTRIC, **SPALL}
    model, sig = steady(together)
    speed = float(np.mean(sig['motor_speed']))
    names = {lab['name'] for lab in active_faults(model.config, 2.0, speed)}
    assert names == {'unbalance_motor', 'eccentricity_wheel', 'bearing'}
    # 1x: the unbalance's line; the spall and the eccentricity add little
    # there (2 %: the linear-model tolerance of test_shaft_faults)
    assert order_line(together, 'rb1_y', 1) == pytest.approx(
        order_line(UNBALANCE, 'rb1_y', 1), rel=0.02)
    # the wheel's sidebands are orders 44 -/+ 1 of the spindle angle
    # (mesh = Z1 / rho = 44 wheel orders); on rb1 the spall's impacts
    # swamp them, in the transmission error they stay within 2 %
    for order in (43, 45):
        assert order_line(together, 'transmission_error', order,
                          'spindle_angle') == pytest.approx(order_line(
                              ECCENTRIC, 'transmission_error', order,
                              'spindle_angle'), rel=0.02)
    (bearing,) = [lab for lab in active_faults(model.config, 2.0, speed)
                  if lab['name'] == 'bearing']
    bpfo = bearing['characteristic_frequency_hz']
    assert envelope_peak(together, 0.5 * bpfo, 1.5 * bpfo) == \
        pytest.approx(bpfo, rel=0.02)


def hann(x, rate=RATE):
    """Return (freq, amplitude) of a Hann-windowed record."""
    x = np.asarray(x) - np.mean(x)
    win = np.hanning(len(x))
    return (np.fft.rfftfreq(len(x), 1.0 / rate),
            2.0 * np.abs(np.fft.rfft(x * win)) / win.sum())


def test_misalignment_rotor_bar_and_wear_together():
    """1x, 2x, the 2 s f speed line and the wear's mesh power all stay."""
    # at 4 N m the slip is 0.049: 2 s f (4.9 Hz) has no harmonic on a
    # shaft order (at no load 1x = 6 x 2 s f exactly), and 8 s records
    # (0.125 Hz bins) keep the lines apart
    load = {'load.torque': 4.0}
    runs = {name: steady({**values, **load}, duration=8.0) for name, values
            in (('healthy', {}), ('misaligned', MISALIGNED),
                ('no wear', {**MISALIGNED, **ROTOR_BAR}),
                ('wear', WEAR), ('together',
                                 {**MISALIGNED, **ROTOR_BAR, **WEAR}))}
    model, sig = runs['together']
    speed = float(np.mean(sig['motor_speed']))
    f_motor = speed / (2.0 * math.pi)
    labels = {lab['name']: lab for lab in active_faults(model.config, 9.0,
                                                        speed)}
    assert set(labels) == {'misalignment', 'broken_rotor_bar', 'wear'}

    def diff(a, b, channel):
        return hann(runs[a][1][channel] - runs[b][1][channel])

    freq, amp = diff('together', 'healthy', 'rb1_y')
    _, alone = diff('misaligned', 'healthy', 'rb1_y')
    for k in (1, 2):
        sel = np.abs(freq - k * f_motor) <= 0.2
        # 2 % (the single-fault tolerance); measured 1e-4
        assert amp[sel].max() == pytest.approx(alone[sel].max(), rel=0.02)
    twice = labels['broken_rotor_bar']['characteristic_frequency_hz']
    freq, amp = hann(sig['motor_speed'])
    sel = (freq > 0.5) & (freq < 15.0)
    # the bin of the peak: 0.125 Hz of 4.9 Hz is 2.5 %
    assert float(freq[sel][np.argmax(amp[sel])]) == pytest.approx(
        twice, abs=0.125)
    # the wear: what it adds to the mesh harmonics, here phase-modulated
    # by the rotor bar's speed ripple into sidebands 2 s f apart, has the
    # power it has alone (band mesh -/+ 15 Hz; 5 %)
    mesh = labels['wear']['characteristic_frequency_hz']
    freq, amp = diff('together', 'no wear', 'rb1_ay')
    _, alone = diff('wear', 'healthy', 'rb1_ay')
    for k in (1, 2):
        band = np.abs(freq - k * mesh) <= 15.0
        assert math.sqrt(np.sum(amp[band] ** 2)) == pytest.approx(
            math.sqrt(np.sum(alone[band] ** 2)), rel=0.05)


def test_labels_and_kernel_follow_faults_switched_on_during_the_run_up():
    """Labels (set, severity, frequencies) match what the kernel runs."""
    scenario = parse_scenario({
        'duration': 0.4,
        'events': [
            {'t': 0.0, 'start': True},
            {'t': 0.05, 'set': {'fault.unbalance_motor': 1e-4,
                                'fault.unbalance_onset': 0.05,
                                'fault.unbalance_growth_rate': 2.0}},
            {'t': 0.1, 'set': {'fault.rotor_bar_pulsation': 0.02,
                               'fault.rotor_bar_onset': 0.1}},
            {'t': 0.15, 'set': {'fault.looseness_location': 'rb2',
                                'fault.looseness_onset': 0.15}}]})
    runner = ScenarioRunner(scenario, RATE)
    model = SpindleModel()
    commands = runner.initial_commands()
    state = model.initial_state(commands)
    speeds = []
    for _ in range(int(0.4 * RATE) // 256):
        model, commands, block = runner.advance(model, state, 256, commands)
        t = (state.sample_index - 1) / RATE
        speed = float(state.motor_speed)
        speeds.append(speed)
        labels = {lab['name']: lab for lab in
                  active_faults(model.config, t, speed)}
        expected = {name for name, start in (
            ('unbalance_motor', 0.05), ('broken_rotor_bar', 0.1),
            ('looseness', 0.15)) if t >= start}
        assert set(labels) == expected, t
        fp = state.faults
        f_motor = speed / (2.0 * math.pi)
        if 'unbalance_motor' in labels:
            lab = labels['unbalance_motor']
            # the kernel holds the last growth grid point's size: the
            # label (at the block's last sample) is 255 samples later
            assert fp[kernel.F_UNB1] == pytest.approx(
                1e-4 * (1.0 + 2.0 * (t - 255.0 / RATE - 0.05)), rel=1e-9)
            assert lab['severity'] == pytest.approx(
                1e-4 * (1.0 + 2.0 * (t - 0.05)), rel=1e-9)
            assert lab['characteristic_frequency_hz'] == pytest.approx(
                f_motor, rel=1e-12)
        if 'broken_rotor_bar' in labels:
            assert fp[kernel.F_BRB_AMP] == 0.02
            slip = 1.0 - speed / (2.0 * math.pi * 25.0)
            assert labels['broken_rotor_bar'][
                'characteristic_frequency_hz'] == pytest.approx(
                    2.0 * slip * 50.0, rel=1e-12)
        if 'looseness' in labels:
            assert fp[kernel.F_LOOSE_ON] == 1.0
            assert labels['looseness'][
                'characteristic_frequency_hz'] == pytest.approx(
                    0.5 * model.structure.ratio * f_motor, rel=1e-12)
    # the faults came on while the motor was still running up
    assert speeds[int(0.1 * RATE) // 256] < 0.9 * max(speeds)
