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
Every source file starts with the project's Apache-2.0 copyright header.

This substitutes for ``ament_copyright``, which has no ROS 2 Jazzy wheel on
PyPI (``ros-jazzy-ament-copyright``: no matching distribution), so it cannot
be installed without a ROS installation. Like ``ament_copyright`` it looks
at the first comment block of each file (after a ``#!`` line, if any) and
requires a copyright notice and the Apache-2.0 license text; here the exact
header of ``spindle_sim_ros/model/params.py`` is required, with any year.

Checked: ``*.py`` under ``spindle_sim_ros/``, ``test/``, ``bench/``,
``scripts/``, ``launch/`` and ``setup.py``, and the shell scripts in
``scripts/``.
"""

import os
import re

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
DIRS = ['spindle_sim_ros', 'test', 'bench', 'scripts', 'launch']

COPYRIGHT = re.compile(r'# Copyright \d{4}(-\d{4})? spindle_sim_ros '
                       r'contributors$')
LICENSE = """\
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
""".splitlines()


def _is_shell_script(path):
    if path.endswith('.sh'):
        return True
    try:
        with open(path, 'rb') as f:
            first = f.readline()
    except OSError:
        return False
    return first.startswith(b'#!') and b'sh' in first.split(b'/')[-1]


def source_files():
    """
    List the files that must carry the header.

    Returns
    -------
    list of str
        Paths relative to the repository root, sorted.

    """
    found = ['setup.py']
    for top in DIRS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(ROOT, top)):
            dirnames[:] = [d for d in dirnames if d[0] not in '._']
            for name in filenames:
                path = os.path.join(dirpath, name)
                if name.endswith('.py') or (
                        top == 'scripts' and _is_shell_script(path)):
                    found.append(os.path.relpath(path, ROOT))
    return sorted(found)


def header_problem(path):
    """
    Say what is wrong with a file's header.

    Parameters
    ----------
    path : str
        File to check.

    Returns
    -------
    str or None
        None when the header is right, else a short reason.

    """
    with open(path, encoding='utf-8') as f:
        lines = f.read().splitlines()
    if lines and lines[0].startswith('#!'):
        lines = lines[1:]
    if not lines or not COPYRIGHT.match(lines[0]):
        return 'no "# Copyright <year> spindle_sim_ros contributors" line'
    if lines[1:1 + len(LICENSE)] != LICENSE:
        return 'Apache-2.0 license text missing or altered'
    return None


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    files = source_files()
    assert 'setup.py' in files and len(files) > 5
    problems = [f'{rel}: {header_problem(os.path.join(ROOT, rel))}'
                for rel in files
                if header_problem(os.path.join(ROOT, rel))]
    assert not problems, '\n'.join(problems)
