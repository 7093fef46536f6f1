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
Steady-state model runs shared by the fault tests, computed once each.

The fault signature tests compare a faulty run with a healthy one at the
same operating point; the runs are deterministic, so one run per
(configuration, duration, run-up) serves every test that asks for it.
"""

from spindle_sim_ros.model import SpindleConfig, SpindleModel

_RUNS = {}


def steady(values, duration=1.0, run_up=0.3):
    """
    Return ``(model, signals)`` of ``duration`` s after a run-up.

    Parameters
    ----------
    values : dict
        Configuration overrides, ``SpindleConfig().replace(**values)``.
    duration : float
        Recorded time after the run-up, s.
    run_up : float
        Time run from rest first and discarded, s.

    """
    key = (tuple(sorted(values.items())), duration, run_up)
    if key not in _RUNS:
        model = SpindleModel(SpindleConfig().replace(**values))
        state = model.initial_state()
        model.run(run_up, state=state)
        _RUNS[key] = model, model.run(duration, state=state)
    return _RUNS[key]
