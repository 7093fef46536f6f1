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
``plot`` in bounded memory (issue 12.13) and on damaged input (12.8).

The bounds are shrunk here (HEAD_SAMPLES, OVERVIEW_POINTS) so a 2 s run is
"long"; bench/bench_plot.py measures the peak memory at real lengths.
"""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
RATE = 25600.0


def _env():
    env = dict(os.environ)
    env['PYTHONPATH'] = REPO + os.pathsep + env.get('PYTHONPATH', '')
    return env


@pytest.fixture(scope='module')
def run2s(tmp_path_factory):
    """Return a 2 s bag and the same run's npz."""
    base = tmp_path_factory.mktemp('plotstream')
    bag, npz = str(base / 'bag'), str(base / 'run.npz')
    subprocess.run([sys.executable, '-m', 'spindle_sim_ros.cli.batch',
                    '--duration', '2', '--out', bag, '--npz', npz,
                    '--progress', 'off'], check=True, env=_env(),
                   capture_output=True)
    return bag, npz


@pytest.fixture
def small(monkeypatch):
    from spindle_sim_ros.cli import plot
    monkeypatch.setattr(plot, 'HEAD_SAMPLES', 8192)
    monkeypatch.setattr(plot, 'OVERVIEW_POINTS', 1000)
    monkeypatch.setattr(plot, 'NPZ_SLICE', 3000)
    return plot


@pytest.mark.parametrize('which', ['bag', 'npz'])
def test_held_samples_are_bounded(run2s, small, which):
    """The head, and block means of the whole run: nothing else is kept."""
    path = run2s[0] if which == 'bag' else run2s[1]
    result = small.load_result(path)
    full = np.load(run2s[1])
    n = len(full['t'])
    assert n == 2 * RATE and result.samples == n
    for name in small.REQUIRED:
        assert len(result[name]) == small.HEAD_SAMPLES
        # the bag's truth channels are float32 and its t is stamp +
        # offset: equal to the npz within rel 1e-6 of each signal's scale
        scale = 1e-6 * float(np.max(np.abs(full[name])))
        np.testing.assert_allclose(result[name],
                                   full[name][:small.HEAD_SAMPLES],
                                   rtol=1e-6, atol=scale)
        overview = result.overview[name]
        assert len(overview) <= small.OVERVIEW_POINTS + 1
        # block means of `factor` samples, the last one partial
        f = result.factor
        whole = n // f * f
        np.testing.assert_allclose(
            overview[:whole // f],
            full[name][:whole].reshape(-1, f).mean(axis=1),
            rtol=1e-6, atol=scale)
    # the overview spans the whole run
    assert result.overview['t'][-1] == pytest.approx(2.0, abs=result.factor
                                                     / RATE)


def test_short_runs_are_read_whole(run2s):
    """Within HEAD_SAMPLES the result is the run itself (as before)."""
    from spindle_sim_ros.cli import plot
    result = plot.load_result(run2s[0])
    assert result.factor == 1 and result.overview is result
    assert len(result['t']) == 2 * RATE


def test_plot_of_a_long_run(run2s, small, tmp_path, capsys):
    """Past the head the figures still come, the overview to the end."""
    import json
    outdir = str(tmp_path / 'figs')
    assert small.main([run2s[0], '--outdir', outdir, '--json']) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary['figures']) == set(small.FIGURES)
    for name in small.FIGURES:
        assert os.path.getsize(os.path.join(outdir, f'{name}.png')) > 10000
    # the windows come from the head (0.32 s): T_L of the run-up
    assert summary['t_l_s'] == pytest.approx(0.185, rel=0.1)


def _plot(*args):
    return subprocess.run([sys.executable, '-m', 'spindle_sim_ros.cli.plot',
                           *args], capture_output=True, text=True,
                          env=_env(), timeout=300)


def _one_line(res):
    assert res.returncode == 1, res.stderr[-3000:]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: '), res.stderr
    assert 'Traceback' not in res.stderr


def test_truncated_bag(run2s, tmp_path):
    bag = tmp_path / 'cut'
    shutil.copytree(run2s[0], bag)
    mcap = next(bag.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    res = _plot(str(bag), '--outdir', str(tmp_path / 'f'))
    _one_line(res)


def test_bag_without_its_mcap(run2s, tmp_path):
    bag = tmp_path / 'nomcap'
    shutil.copytree(run2s[0], bag)
    next(bag.glob('*.mcap')).unlink()
    res = _plot(str(bag), '--outdir', str(tmp_path / 'f'))
    _one_line(res)


def test_truncated_npz(run2s, tmp_path):
    path = tmp_path / 'cut.npz'
    data = open(run2s[1], 'rb').read()
    path.write_bytes(data[:len(data) // 3])
    res = _plot(str(path), '--outdir', str(tmp_path / 'f'))
    _one_line(res)
