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

"""The committed parameter file matches the code's defaults and loads."""

import importlib.util
import os

from spindle_sim_ros.model import SpindleConfig
from spindle_sim_ros.model.config_io import load_config, read_parameter_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, 'config', 'spindle.yaml')


def _gen_config():
    spec = importlib.util.spec_from_file_location(
        'gen_config', os.path.join(ROOT, 'scripts', 'gen_config.py'))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_committed_file_is_what_the_script_generates():
    with open(CONFIG, encoding='utf-8') as f:
        committed = f.read()
    assert committed == _gen_config().generate(), (
        'config/spindle.yaml is stale: run python scripts/gen_config.py')


def test_file_loads_as_the_default_model_config():
    extra = _gen_config().node_defaults()
    config = load_config(CONFIG, extra_names=extra.keys())
    assert config == SpindleConfig()


def test_node_parameters_in_file_equal_node_defaults():
    extra = _gen_config().node_defaults()
    values = read_parameter_file(CONFIG)
    assert {name: values[name] for name in extra} == extra
