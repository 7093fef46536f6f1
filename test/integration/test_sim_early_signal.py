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
A signal before ROS is up ends ``sim`` in one line (issue 12.8).

The signal is sent while the process loads the node's libraries (numpy's
C extension appears in /proc/<pid>/maps): importing rclpy, numpy, scipy
and numba takes seconds, and a SIGINT then used to end in a traceback.
"""

import os
import signal
import subprocess
import sys
import time

from conftest import installed_env
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))


def _loading(pid):
    """Return whether the process has mapped numpy's C extension yet."""
    try:
        with open(f'/proc/{pid}/maps') as f:
            return '_multiarray_umath' in f.read()
    except OSError:
        return False


def _interrupt_while_loading(cmd, env, sig):
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not _loading(proc.pid):
            time.sleep(0.001)
        assert proc.poll() is None
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, err


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_while_loading_is_one_line(sig):
    env = dict(os.environ)
    env['PYTHONPATH'] = REPO + os.pathsep + env.get('PYTHONPATH', '')
    code, err = _interrupt_while_loading(
        [sys.executable, '-m', 'spindle_sim_ros.cli.sim'], env, sig)
    assert 'Traceback' not in err, err[-3000:]
    assert code == 128 + sig, err[-3000:]
    lines = err.strip().splitlines()
    assert len(lines) == 1 and 'before start' in lines[0], err


def test_installed_sim_executable(colcon_install):
    """The ``sim`` that ros2 run starts is this entry point."""
    exe = os.path.join(colcon_install, 'spindle_sim_ros', 'lib',
                       'spindle_sim_ros', 'sim')
    code, err = _interrupt_while_loading([exe], installed_env(
        colcon_install), signal.SIGINT)
    assert 'Traceback' not in err, err[-3000:]
    assert code == 130 and 'before start' in err, err[-3000:]
