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

"""Anti-alias filter and decimation of the Imu stream (no ROS needed)."""

import numpy as np
import pytest

from spindle_sim_ros.model.daq import Decimator

RATE, OUT = 25600.0, 1600.0


def tone(freq, n, phase=0.3):
    """Return a unit sine at ``freq`` Hz sampled at RATE, shape (n, 1)."""
    t = np.arange(n) / RATE
    return np.sin(2 * np.pi * freq * t + phase)[:, None]


def run_blocks(dec, x, sizes):
    """Feed ``x`` in blocks of the given sizes; return all outputs."""
    idx, ys, pos = [], [], 0
    for size in sizes:
        i, y = dec.process(x[pos:pos + size])
        idx.append(i)
        ys.append(y)
        pos += size
    assert pos == len(x)
    return np.concatenate(idx), np.concatenate(ys)


@pytest.mark.parametrize('freq', [800.0, 900.0, 1440.0, 3000.0, 9000.0])
def test_removes_content_above_new_nyquist(freq):
    dec = Decimator(RATE, OUT, 1)
    _, y = dec.process(tone(freq, 25600))
    settled = y[2 * dec.delay // dec.factor + 1:]  # past the start-up edge
    # 60 dB design attenuation from the output Nyquist (800 Hz) up:
    # a unit tone must come out below 1e-3 (plus a margin for the window)
    assert np.max(np.abs(settled)) < 1.2e-3


@pytest.mark.parametrize('freq', [10.0, 150.0, 480.0, 590.0])
def test_keeps_passband_with_zero_phase(freq):
    dec = Decimator(RATE, OUT, 1)
    x = tone(freq, 25600)
    idx, y = dec.process(x)
    settled = slice(2 * dec.delay // dec.factor + 1, None)
    # centred linear-phase filter: output j equals the input at sample
    # idx[j]; the Kaiser passband ripple is about 1e-3 at 60 dB
    np.testing.assert_allclose(y[settled, 0], x[idx[settled], 0], atol=2e-3)


def test_outputs_on_the_global_grid_without_loss():
    dec = Decimator(RATE, OUT, 2)
    n = 10000
    idx, y = run_blocks(dec, np.zeros((n, 2)), [1000] * 10)
    assert dec.factor == 16
    # every multiple of the factor whose window is complete, once each
    expected = np.arange(0, n - dec.delay, dec.factor)
    np.testing.assert_array_equal(idx, expected)
    assert y.shape == (len(expected), 2)


@pytest.mark.parametrize('sizes', [[1024] * 25, [1, 15, 16, 17, 1000, 3] +
                                   [3000] * 8 + [548],
                                   [7] * 3657 + [1]])
def test_blocks_of_any_size_give_the_same_stream(sizes):
    rng = np.random.default_rng(4)
    x = rng.standard_normal((sum(sizes), 3))
    ref_idx, ref_y = Decimator(RATE, OUT, 3).process(x)
    idx, y = run_blocks(Decimator(RATE, OUT, 3), x, sizes)
    # same decimation phase and same values whatever the block boundaries
    np.testing.assert_array_equal(idx, ref_idx)
    np.testing.assert_allclose(y, ref_y, rtol=0, atol=1e-12)


def test_reset_and_factor_one():
    dec = Decimator(RATE, RATE, 2)
    x = np.arange(10.0).reshape(5, 2)
    idx, y = dec.process(x)
    np.testing.assert_array_equal(idx, np.arange(5))
    np.testing.assert_array_equal(y, x)
    dec.reset()
    assert dec.n_in == 0
    with pytest.raises(ValueError):
        Decimator(RATE, 1700.0, 1)
