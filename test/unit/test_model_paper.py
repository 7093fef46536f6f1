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
The paper's published results, reproduced by the default configuration.

Each test cites the table or figure of ``shared/reference/spindle_paper.txt``
(Vibration response simulation of a machine tool spindle system in
non-stationary regime) it checks.
"""

import math

import numpy as np
import pytest
import scipy.ndimage
import scipy.signal

from spindle_sim_ros.model import SpindleConfig, SpindleModel
from spindle_sim_ros.model.calibration import PAPER_NOMINAL_RPM, \
    PAPER_RUN_UP_S, run_up_time, TABLE3_HZ
from spindle_sim_ros.model.structure import eigenfrequencies

FS = 25600.0
RPM = 60.0 / (2.0 * math.pi)


@pytest.fixture(scope='module')
def model():
    return SpindleModel(SpindleConfig())


@pytest.fixture(scope='module')
def paper_run(model):
    """Run the paper's scenario: motor energised at t = 0 from rest, pump load."""
    return model.run(1.0)


def smoothed_rpm(run):
    # 5 ms moving average: the speed of Fig. 6 is the rotation, without
    # the torsional vibration at the mesh frequency riding on it
    return scipy.ndimage.uniform_filter1d(run['motor_speed'] * RPM, 128)


@pytest.mark.parametrize('index', range(1, 8))
def test_table3_eigenfrequencies(model, index):
    """Table 3: F2-F7 within 5 %, F8 within 12 % (doc/model.md)."""
    f = eigenfrequencies(model.structure)
    tolerance = 0.12 if index == 7 else 0.05
    assert f[index] == pytest.approx(TABLE3_HZ[index], rel=tolerance)


def test_table3_rigid_mode_is_zero(model):
    """Table 3: F1 = 0, the rigid rotation of the drive train."""
    f = eigenfrequencies(model.structure)
    # round-off of an eigenvalue of ~1e8 rad^2/s^2 scale: below 0.01 Hz
    assert f[0] == pytest.approx(0.0, abs=0.01)
    assert f[1] > 100.0


def test_fig6_run_up_time(paper_run):
    """Fig. 6: transient regime [0, T_L], T_L = 0.185 s (+/- 10 %)."""
    t_l = run_up_time(paper_run['t'], smoothed_rpm(paper_run))
    assert t_l == pytest.approx(PAPER_RUN_UP_S, rel=0.10)


def test_fig6_steady_speed(paper_run):
    """Fig. 6 / Table 1: then the nominal speed 1440 rpm (+/- 1 %)."""
    steady = paper_run['t'] > 0.5
    mean_rpm = float(np.mean(paper_run['motor_speed'][steady])) * RPM
    assert mean_rpm == pytest.approx(PAPER_NOMINAL_RPM, rel=0.01)


def test_fig6_speed_rises_from_rest(paper_run):
    """Fig. 6: the speed rises from rest, monotonically once smoothed."""
    rpm = smoothed_rpm(paper_run)
    assert paper_run['motor_speed'][0] == 0.0
    rising = rpm[paper_run['t'] < 0.15]
    # smoothed speed never falls by more than 1 rpm during the run-up
    assert np.min(np.diff(rising[::64])) > -1.0


def mesh_periods(run, t_from, t_to):
    """Return the durations between successive mesh stiffness rises, s."""
    t, k = run['t'], run['mesh_stiffness']
    mid = 0.5 * (k.min() + k.max())
    sel = (t >= t_from) & (t < t_to)
    ts, ks = t[sel], k[sel]
    up = np.nonzero((ks[:-1] < mid) & (ks[1:] >= mid))[0]
    # interpolate the crossing times to beat the 39 us sample grid
    cross = ts[up] + (mid - ks[up]) / (ks[up + 1] - ks[up]) / FS
    return np.diff(cross)


def test_fig8_mesh_period_shrinks_during_run_up(paper_run):
    """Fig. 8 / eq. 2: T_e = 60/(N1 Z1) shrinks while the motor speeds up."""
    early = mesh_periods(paper_run, 0.03, 0.05)
    late = mesh_periods(paper_run, 0.12, 0.14)
    assert np.mean(early) > 1.5 * np.mean(late)
    # within the run-up each period is shorter than the one 10 before it
    transient = mesh_periods(paper_run, 0.02, 0.15)
    assert np.all(transient[10:] < transient[:-10])


def test_fig8_mesh_period_constant_in_steady_state(paper_run):
    """Fig. 8 / eq. 2: constant T_e = 60/(1440 x 20) s in steady state."""
    steady = mesh_periods(paper_run, 0.5, 1.0)
    # crossing times are interpolated linearly across the raised-cosine
    # ramp (about 2.7 samples wide), which jitters them by about 1 us;
    # the run-up changes the period by 1 % within a few periods
    assert np.std(steady) / np.mean(steady) < 1e-3
    assert np.mean(steady) == pytest.approx(60.0 / (1440.0 * 20), rel=0.01)


def periodicity_error(x, lag):
    """Relative RMS difference between x and x shifted by ``lag`` samples."""
    x = x - np.mean(x)
    return float(np.sqrt(np.mean((x[lag:] - x[:-lag]) ** 2) / np.mean(x ** 2)))


# three mesh periods at 480 Hz are exactly 160 samples at 25.6 kHz
THREE_MESH_PERIODS = 160


def test_fig9_rb1_displacement_larger_in_transient(paper_run):
    """Fig. 9(a-b): RB1 displacement has higher amplitudes in [0, T_L]."""
    t, y = paper_run['t'], paper_run['rb1_y']
    transient = y[t < PAPER_RUN_UP_S]
    steady = y[t > 0.5]
    assert np.ptp(transient) > 3.0 * np.ptp(steady)


def test_fig9_rb1_displacement_periodic_in_steady_state(paper_run):
    """Fig. 9(c): periodic with the mesh period after T_L, not before."""
    t, y = paper_run['t'], paper_run['rb1_y']
    steady = periodicity_error(y[t > 0.5], THREE_MESH_PERIODS)
    transient = periodicity_error(y[(t > 0.02) & (t < 0.15)],
                                  THREE_MESH_PERIODS)
    assert steady < 0.05
    assert transient > 0.5


@pytest.mark.parametrize('signal', ['transmission_error', 'mesh_force'])
def test_fig11_12_periodic_in_steady_state(paper_run, signal):
    """Fig. 11-12: transmission error and mesh force periodic when steady."""
    t = paper_run['t']
    assert periodicity_error(paper_run[signal][t > 0.5],
                             THREE_MESH_PERIODS) < 0.05


def test_fig12_mean_mesh_force_carries_the_torque(paper_run, model):
    """Fig. 12: the mean mesh force transmits the motor torque, Cm / rb12."""
    t = paper_run['t']
    steady = t > 0.5
    torque = np.mean(paper_run['motor_torque'][steady])
    rb1 = model.config.gear.base_radius_pinion
    # the elastic forcing removes only the rigid share, which vanishes in
    # steady state; the mean over 0.5 s of whole mesh periods is exact to
    # the residual speed ripple, well below 1 %
    assert np.mean(paper_run['mesh_force'][steady]) == pytest.approx(
        torque / rb1, rel=0.01)


def test_fig10_steady_spectrum_mesh_harmonics(paper_run):
    """Fig. 10: steady spectrum of RB1 peaks at F_g1 = 480 Hz and harmonics."""
    t, y = paper_run['t'], paper_run['rb1_y']
    x = y[t >= 1.0 - 0.5] - np.mean(y[t >= 0.5])
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    f = np.fft.rfftfreq(len(x), 1.0 / FS)
    peaks, _ = scipy.signal.find_peaks(spec)
    top = peaks[np.argsort(spec[peaks])[::-1][:4]]
    # 2 Hz bins over 0.5 s: every top peak sits on a multiple of 480 Hz
    for freq in f[top]:
        harmonic = round(freq / 480.0)
        assert harmonic >= 1
        assert freq == pytest.approx(480.0 * harmonic, abs=2.0)
    # and the fundamental's bin is among them
    assert np.min(np.abs(f[top] - 480.0)) <= 2.0


@pytest.mark.parametrize('mode', [1, 4])
def test_fig10_eigenfrequencies_f2_f5_visible(paper_run, model, mode):
    """Fig. 10: F2 and F5 show in the RB1 spectrum of the run (transient)."""
    f_mode = eigenfrequencies(model.structure)[mode]
    t, y = paper_run['t'], paper_run['rb1_y']
    x = y[t < 0.2]
    f, p = scipy.signal.welch(x - x.mean(), FS, nperseg=2048)
    band = np.abs(f - f_mode) < 0.04 * f_mode
    floor = (np.abs(f - f_mode) < 0.3 * f_mode) & ~band
    # the peak of a mode excited by the sweeping mesh harmonics sits a few
    # percent off the mean-stiffness eigenfrequency (parametric stiffness,
    # 12.5 Hz bins); it stands well above the spectrum around it
    assert np.max(p[band]) > 2.5 * np.median(p[floor])


def test_outputs_finite_and_named(paper_run):
    """Every signal of doc/recording.md (Signals) is present and finite."""
    for name in ('t', 'motor_speed', 'spindle_speed', 'motor_angle',
                 'spindle_angle', 'motor_torque', 'load_torque',
                 'mesh_stiffness', 'mesh_force', 'transmission_error',
                 'rb1_x', 'rb1_y', 'rb2_x', 'rb2_y', 'rb1_ax', 'rb1_ay',
                 'rb2_ax', 'rb2_ay'):
        assert np.all(np.isfinite(paper_run[name])), name
        assert len(paper_run[name]) == 25600
