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
The two-command workflow: README Quick start, scripts and CI agree.

The scripts themselves are exercised by running this suite through
``./scripts/test`` (which is what ``.ci/run`` does); these tests pin what
the README promises about them.
"""

import os
import re
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))


def _read(rel):
    with open(os.path.join(ROOT, rel), encoding='utf-8') as f:
        return f.read()


def quick_start_commands():
    """
    Return the lines of the first code block under ``## Quick start``.

    Returns
    -------
    list of str
        The block's lines, without the fences.

    """
    text = _read('README.md')
    section = text.split('\n## Quick start\n', 1)[1]
    match = re.search(r'^```[^\n]*\n(.*?)^```', section, re.M | re.S)
    return match.group(1).splitlines()


def test_readme_quick_start_holds_exactly_run_and_test():
    assert quick_start_commands() == ['./scripts/run', './scripts/test']


def test_ci_runs_the_readme_test_command():
    lines = [line.strip() for line in _read('.ci/run').splitlines()]
    assert lines[0] == '#!/usr/bin/env bash'
    assert 'set -euo pipefail' in lines
    commands = [line for line in lines if line and not line.startswith('#')]
    assert commands[-1] == quick_start_commands()[1]


@pytest.mark.parametrize('rel', ['scripts/run', 'scripts/test', '.ci/run',
                                 'scripts/gen_config.py'])
def test_scripts_are_executable(rel):
    assert os.access(os.path.join(ROOT, rel), os.X_OK), rel


def test_this_run_is_pinned_to_loopback_and_a_domain():
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 0 <= int(os.environ['ROS_DOMAIN_ID']) <= 101
    assert 'ROS_STATIC_PEERS' not in os.environ


@pytest.mark.skipif(
    not os.path.isfile(os.path.join(ROOT, '.venv', '.requirements.stamp')),
    reason='.venv was not made by scripts/ (sourcing would install it)')
@pytest.mark.parametrize('preset', [None, '0', '7'])
def test_scripts_environment(preset):
    env = {k: v for k, v in os.environ.items()
           if k not in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    env['ROS_STATIC_PEERS'] = '192.0.2.1'
    if preset is not None:
        env['ROS_DOMAIN_ID'] = preset
    script = ('source scripts/_common.sh && _spindle_private_domain && '
              'echo "$ROS_DOMAIN_ID" '
              '"$ROS_AUTOMATIC_DISCOVERY_RANGE" "${ROS_STATIC_PEERS-unset}" '
              '"$SPINDLE_PYTHON"')
    out = subprocess.run(['bash', '-c', script], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=600,
                         check=True).stdout.split()
    domain, discovery, peers, python = out
    if preset in (None, '0'):  # never ROS's default domain
        assert 1 <= int(domain) <= 100
    else:
        assert domain == preset
    assert discovery == 'LOCALHOST'
    assert peers == 'unset'
    assert python == os.path.join(ROOT, '.venv', 'bin', 'python')
