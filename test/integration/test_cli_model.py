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

"""The ``modal`` and ``batch`` tools, run as a user runs them (subprocess)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from spindle_sim_ros.model import SIGNALS
from spindle_sim_ros.model.calibration import TABLE3_HZ

REPO = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))


def run_tool(module, *args):
    env = dict(os.environ)
    env['PYTHONPATH'] = REPO + os.pathsep + env.get('PYTHONPATH', '')
    return subprocess.run([sys.executable, '-m', f'spindle_sim_ros.cli.{module}',
                           *args], capture_output=True, text=True, env=env,
                          timeout=300)


def test_modal_json_matches_table3():
    """``modal --json`` prints the eight eigenfrequencies."""
    res = run_tool('modal', '--json')
    assert res.returncode == 0, res.stderr
    freqs = json.loads(res.stdout)['eigenfrequencies_hz']
    assert len(freqs) == 8
    assert freqs[2] == pytest.approx(TABLE3_HZ[2], rel=0.05)


def test_modal_set_changes_result():
    """``--set`` feeds the same parameter names as the node."""
    base = json.loads(run_tool('modal', '--json').stdout)
    stiff = json.loads(run_tool('modal', '--json', '--set',
                                'shaft.kt1=1e6').stdout)
    assert stiff['eigenfrequencies_hz'] != base['eigenfrequencies_hz']


def test_modal_rejects_bad_set_in_one_line():
    res = run_tool('modal', '--set', 'gear.z1=-3')
    assert res.returncode == 2
    assert res.stderr.strip().count('\n') == 0
    assert 'gear.z1' in res.stderr


def test_batch_npz_paper_scenario(tmp_path):
    """``batch --duration --npz`` writes every signal of the paper run."""
    out = tmp_path / 'run.npz'
    res = run_tool('batch', '--duration', '0.5', '--npz', str(out), '--json')
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary['samples'] == 12800
    data = np.load(out)
    assert set(data.files) == set(SIGNALS)
    for name in SIGNALS:
        assert data[name].shape == (12800,) and np.all(np.isfinite(data[name]))
    # the paper's scenario: from rest at t = 0 to about 1440 rpm
    assert data['motor_speed'][0] == 0.0
    assert np.mean(data['motor_speed'][-2560:]) * 60 / (2 * np.pi) == \
        pytest.approx(1440.0, rel=0.01)
    np.testing.assert_array_equal(data['t'], np.arange(12800) / 25600.0)


def test_batch_shorter_than_one_sample_writes_empty_signals(tmp_path):
    # issue 13.1: 0 samples raised IndexError (17 columns for 19 channels)
    out = tmp_path / 'run.npz'
    res = run_tool('batch', '--duration', '1e-5', '--npz', str(out),
                   '--json')
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)['samples'] == 0
    data = np.load(out)
    assert set(data.files) == set(SIGNALS)
    assert all(data[name].shape == (0,) for name in SIGNALS)


def test_batch_params_file(tmp_path):
    """``--params`` reads the node's YAML format."""
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    motor:\n'
                    '      supply_frequency: 40.0\n')
    res = run_tool('batch', '--duration', '0.6', '--params', str(path),
                   '--json')
    assert res.returncode == 0, res.stderr
    # 40 Hz, 4 poles: synchronous 1200 rpm, so the motor settles below it
    assert json.loads(res.stdout)['final_motor_rpm'] < 1200.0


def test_batch_bad_duration():
    res = run_tool('batch', '--duration', 'nan')
    assert res.returncode == 2 and 'duration' in res.stderr
