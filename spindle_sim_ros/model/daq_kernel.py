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
Compiled kernels of the sensor stage and the DAQ, once per block.

An accelerometer's readings (:meth:`.sensors.Accelerometer.process`
without a vibration chain), the tachometer's pulse and the Imu stream's
anti-alias decimation (:meth:`.daq.Decimator.process`) were a dozen numpy
operations each, with their temporaries: about a fifth of the node's block
cost, which on the 2-core test machine doubles when the block starts after
the node's 36 ms sleep (doc/pacing.md, "Morning"). Here each is one loop
over the block. So are the condition indicators
(:meth:`spindle_sim_ros.indicators.IndicatorStream.process`: a dozen
reductions and ``scipy.signal.sosfilt``, 0.24-0.34 ms a default block on
the Zen 3 test machine, 0.05 ms here) and the plausibility peaks of
:func:`.plausibility.check_block` (0.13 -> 0.05 ms with its Python).

Each kernel is written once as plain Python (``*_py``, the reference twin)
and compiled by :func:`.kernel.jit_clone` (cache, nogil, the model's
fast-math flags: NaN and Inf propagate; none for the last two); without numba the callers keep
their numpy paths, which the tests compare with both.
"""

import math

import numpy as np

from . import kernel
from .kernel import jit_clone

try:
    import numba
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None

__all__ = ['COMPILED', 'block_indicators', 'block_indicators_py',
           'block_peaks', 'block_peaks_py', 'fir_decimate',
           'fir_decimate_py', 'sense', 'sense_py', 'tacho', 'tacho_py',
           'warm_up']


def sense_py(data, cx, cy, gain, bias, noise, std, limit, out, col):
    """
    Write one accelerometer's readings of a block (no vibration chain).

    ``reading = clip(G [a_x, a_y] + bias + std noise, -limit, limit)``,
    in the order the numpy path adds them.

    Parameters
    ----------
    data : ndarray, shape (n, channels)
        The block's model signals (``Block.data``).
    cx, cy : int
        Columns of the housing's x and y accelerations, m/s^2.
    gain : ndarray, shape (2, 2)
        Sensor axes in bearing coordinates times the sensitivity.
    bias, std, limit : float
        Bias (m/s^2), noise standard deviation (m/s^2) and range (m/s^2).
    noise : ndarray, shape (n, 2) or (0, 2)
        Standard normal draws; none (no noise term) when empty.
    out : ndarray, shape (n, >= col + 2)
        Readings, m/s^2: columns ``col`` and ``col + 1`` are written.
    col : int
        First column of this sensor in ``out``.

    """
    noisy = noise.shape[0] > 0
    for i in range(data.shape[0]):
        x = data[i, cx]
        y = data[i, cy]
        for a in range(2):
            v = (gain[a, 0] * x + gain[a, 1] * y) + bias
            if noisy:
                v = v + noise[i, a] * std
            # a NaN stays NaN (np.clip's answer): it fails both tests
            if v > limit:
                v = limit
            elif v < -limit:
                v = -limit
            out[i, col + a] = v


def tacho_py(data, col, sign, width, out):
    """
    Write a once-per-revolution pulse: 1.0 while the angle is in the mark.

    ``out[i] = 1.0 if (sign data[i, col]) mod 2 pi < width else 0.0``
    (:meth:`.sensors.Tachometer.process`; ``mod`` as numpy's, with the
    sign of the divisor).

    Parameters
    ----------
    data : ndarray, shape (n, channels)
        The block's model signals.
    col : int
        Column of the shaft angle, rad.
    sign : float
        1.0, or -1.0 for an angle that runs negative (the spindle's).
    width : float
        Angular width of the mark, rad.
    out : ndarray, shape (n,)
        The pulse, filled in place.

    """
    turn = 2.0 * math.pi
    for i in range(data.shape[0]):
        out[i] = 1.0 if (sign * data[i, col]) % turn < width else 0.0


def fir_decimate_py(buf, taps, first, factor, out):
    """
    Write the decimated FIR outputs of a channel-major window buffer.

    ``out[j, c] = sum_k taps[k] buf[c, first + j factor + k]``, the
    convolution sum of :class:`.daq.Decimator` (``taps`` reversed).

    Parameters
    ----------
    buf : ndarray, shape (channels, m)
        History and block, channels first (each window is contiguous).
    taps : ndarray, shape (length,)
        The reversed filter taps.
    first, factor : int
        Start of the first window in ``buf`` and the decimation factor.
    out : ndarray, shape (count, channels)
        The outputs, filled in place.

    """
    length = taps.shape[0]
    for j in range(out.shape[0]):
        start = first + j * factor
        for c in range(buf.shape[0]):
            # a slice: its unit stride lets LLVM vectorise the sum (9.6
            # against 52 us per default block indexed as buf[c, start + k])
            window = buf[c, start:start + length]
            acc = 0.0
            for k in range(length):
                acc += taps[k] * window[k]
            out[j, c] = acc


def _finite_or_zero(x):
    # a non-finite indicator (from non-finite input) is reported as 0
    return x if math.isfinite(x) else 0.0


def block_indicators_py(a, sos, zi, min_variance, out):
    """
    Write a block's condition indicators per channel; False if ``zi`` broke.

    The formulas of :func:`spindle_sim_ros.indicators.block_statistics`
    and ``IndicatorStream``'s velocity, which a test compares this with:
    per channel, ``d = a - mean(a)``, ``var = mean(d**2)``, ``m4 =
    mean(d**4)``; ``out[0]`` RMS ``sqrt(var)`` (m/s^2), ``out[1]`` peak
    ``max |d|`` (m/s^2), ``out[2]`` crest factor ``peak / rms`` and
    ``out[3]`` kurtosis ``m4 / var**2`` (both 0 where ``var <=
    min_variance``), ``out[4]`` the RMS of the velocity ``v`` (m/s): the
    channel through the second-order sections ``sos`` from the state
    ``zi``, transposed direct form II as ``scipy.signal.sosfilt``
    (``a0 = 1``); ``zi`` is left at the state after the block. A
    non-finite result is written as 0 (the numpy path's
    ``nan_to_num``).

    Parameters
    ----------
    a : ndarray, shape (n, channels), n > 0
        Accelerations, m/s^2, any float dtype and strides (the
        ``vibration`` cloud's float32 columns, read in place).
    sos : ndarray, shape (sections, 6)
        ``b0 b1 b2 a0 a1 a2`` per section, ``a0 = 1``.
    zi : ndarray, shape (sections, channels, 2)
        Filter state (scipy's layout for channels first), updated.
    min_variance : float
        Variance below which a block is constant, (m/s^2)^2.
    out : ndarray, shape (5, channels)
        The indicators, filled in place.

    Returns
    -------
    bool
        Whether the filter state is finite after the block (else the
        caller restarts it from rest).

    """
    n = a.shape[0]
    channels = a.shape[1]
    sections = sos.shape[0]
    # local accumulators and state: stores into them cannot alias the
    # arguments, so the compiled loop keeps its values at hand
    z = zi.copy()
    mean = np.zeros(channels)
    m2 = np.zeros(channels)
    m4 = np.zeros(channels)
    top = np.zeros(channels)
    power = np.zeros(channels)
    bad = np.zeros(channels, np.bool_)
    for i in range(n):
        for c in range(channels):
            mean[c] += a[i, c]
    for c in range(channels):
        mean[c] /= n
    # channels inner: their filter chains are independent, so the CPU
    # overlaps them
    for i in range(n):
        for c in range(channels):
            x = float(a[i, c])
            d = x - mean[c]
            sq = d * d
            m2[c] += sq
            m4[c] += sq * sq
            if sq > top[c]:
                top[c] = sq
            elif sq != sq:
                bad[c] = True
            for s in range(sections):
                y = sos[s, 0] * x + z[s, c, 0]
                z[s, c, 0] = sos[s, 1] * x - sos[s, 4] * y + z[s, c, 1]
                z[s, c, 1] = sos[s, 2] * x - sos[s, 5] * y
                x = y
            power[c] += x * x
    finite = True
    for s in range(sections):
        for c in range(channels):
            for k in range(2):
                zi[s, c, k] = z[s, c, k]
                if not math.isfinite(z[s, c, k]):
                    finite = False
    for c in range(channels):
        var = m2[c] / n
        peak = math.nan if bad[c] else math.sqrt(top[c])
        live = var > min_variance
        out[0, c] = _finite_or_zero(math.sqrt(var))
        out[1, c] = _finite_or_zero(peak)
        out[2, c] = _finite_or_zero(peak / math.sqrt(var)) if live else 0.0
        out[3, c] = _finite_or_zero(m4[c] / n / (var * var)) if live \
            else 0.0
        out[4, c] = _finite_or_zero(math.sqrt(power[c] / n))
    return finite


def block_peaks_py(data, cols, stiffness, out):
    """
    Write the largest value of each plausibility quantity of a block.

    :func:`.plausibility.check_block`'s peaks, in its order: ``|motor
    speed|``, ``|mesh force|``, ``|transmission error|`` and, per
    bearing ``b``, ``hypot(k[0,0] x + k[0,1] y, k[1,0] x + k[1,1] y)``
    (N); NaN when any value is NaN (numpy's ``max``). A test compares it
    with the numpy path.

    Parameters
    ----------
    data : ndarray, shape (n, channels), n > 0
        The block's model signals (``Block.data``).
    cols : ndarray of int, shape (7,)
        Columns of motor speed, mesh force, transmission error, rb1 x,
        rb1 y, rb2 x, rb2 y.
    stiffness : ndarray, shape (2, 2, 2)
        ``[k_ij]`` of RB1 and RB2, N/m.
    out : ndarray, shape (5,)
        The peaks, filled in place.

    """
    for q in range(5):
        top = 0.0
        bad = False
        for i in range(data.shape[0]):
            if q < 3:
                v = abs(data[i, cols[q]])
            else:
                k = stiffness[q - 3]
                x = data[i, cols[2 * q - 3]]
                y = data[i, cols[2 * q - 2]]
                v = math.hypot(k[0, 0] * x + k[0, 1] * y,
                               k[1, 0] * x + k[1, 1] * y)
            if v > top:
                top = v
            elif v != v:
                bad = True
        out[q] = math.nan if bad else top


def warm_up() -> None:
    """
    Load (or compile) the kernels a live node calls after its pace starts.

    numba loads a kernel at its first call for each argument type (from
    its cache in ~0.1-0.5 s, compiling on a cold one): the indicators and
    the plausibility peaks run first after the node anchors its pace at
    the first block (1-2 s of stream behind at once), so it calls this at
    start, with the types it passes (the float32 cloud columns, a view).
    """
    rows = np.zeros((2, 24), np.uint8)
    accel = rows[:, 4:20].view(np.float32)   # like messages.vibration_accel
    sos = np.zeros((1, 6))
    sos[0, 3] = 1.0
    block_indicators(accel, sos, np.zeros((1, 4, 2)), 0.0,
                     np.empty((5, 4)))
    block_peaks(np.zeros((2, kernel.N_CHANNELS)), np.zeros(7, np.int64),
                np.zeros((2, 2, 2)), np.empty(5))


if numba is not None:
    _space = dict(globals())
    sense = jit_clone(sense_py, _space)
    fir_decimate = jit_clone(fir_decimate_py, _space)
    tacho = jit_clone(tacho_py, _space)
    _space['_finite_or_zero'] = jit_clone(_finite_or_zero, _space,
                                          inline='always')
    # no fast-math flags: no fused multiply-adds, so the velocity filter
    # is scipy's loop to rounding (1e-12 apart with them) and the peaks
    # the numpy path's to the last bit (check_block compares them with
    # limits); neither loop vectorises anyway
    block_indicators = jit_clone(block_indicators_py, _space, fastmath=())
    block_peaks = jit_clone(block_peaks_py, _space, fastmath=())
    COMPILED = True
else:  # pragma: no cover - numba is a declared dependency
    sense, fir_decimate, tacho = sense_py, fir_decimate_py, tacho_py
    block_indicators = block_indicators_py
    block_peaks = block_peaks_py
    COMPILED = False
