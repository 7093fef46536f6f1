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
Physics core of spindle_sim_ros: numpy/scipy only, no ROS.

The public entry points are :class:`SpindleConfig` (parameters),
:class:`SpindleModel` (configuration and matrices), :class:`SpindleState`
(what changes during a run), :class:`Commands` and :class:`Block`.
"""

from .params import ParameterError, SpindleConfig
from .simulator import Block, Commands, NumericalError, SIGNALS, \
    SpindleModel, SpindleState

__all__ = ['Block', 'Commands', 'NumericalError', 'ParameterError',
           'SIGNALS', 'SpindleConfig', 'SpindleModel', 'SpindleState']
