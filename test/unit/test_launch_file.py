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
The launch file compiles and starts the right executable.

``launch_ros`` is not on PyPI, so the file cannot be run here; it is
compiled and its text checked instead.
"""

import os
import py_compile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
LAUNCH = os.path.join(ROOT, 'launch', 'spindle.launch.py')


def test_launch_file_compiles(tmp_path):
    py_compile.compile(LAUNCH, cfile=str(tmp_path / 'launch.pyc'),
                       doraise=True)


def test_launch_file_names_package_executable_and_parameters():
    with open(LAUNCH, encoding='utf-8') as f:
        text = f.read()
    for needle in ("package='spindle_sim_ros'", "executable='sim'",
                   "name='spindle_sim'", "'config', 'spindle.yaml'",
                   "get_package_share_directory('spindle_sim_ros')",
                   "DeclareLaunchArgument(\n            'namespace'",
                   "namespace=LaunchConfiguration('namespace')",
                   'def generate_launch_description('):
        assert needle in text, needle
