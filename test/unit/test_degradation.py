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
Degradation (issue 10.6): growth laws, time to failure, run to failure.

The laws are checked against their differential equations integrated
with scipy (an independent computation), the kernel against the laws
through the gear crack's stiffness loss, which is the severity times the
tooth pair's stiffness.
"""

import math
import os

import numpy as np
import pytest
import scipy.integrate

from spindle_sim_ros.model import growth, SpindleConfig, SpindleModel
from spindle_sim_ros.model.faults import active_faults, GROWTH_GRID
from spindle_sim_ros.model.scenario import load_scenario, ScenarioRunner

RATE = 25600.0
SCENARIO = os.path.join(os.path.dirname(__file__), '..', '..', 'config',
                        'scenarios', 'spall_to_failure.yaml')


def ode_size(a0, rate, law, n, times):
    """Integrate da/dt of a growth law (rtol 1e-10) at ``times``."""
    def rhs(_t, a):
        if law == 'linear':
            return [rate]
        if law == 'exponential':
            return [rate * a[0] / a0]
        return [rate * (a[0] / a0) ** n]
    sol = scipy.integrate.solve_ivp(rhs, (0.0, times[-1]), [a0],
                                    t_eval=times, rtol=1e-10, atol=1e-30)
    return sol.y[0]


@pytest.mark.parametrize('law, n', [('linear', 2.0), ('exponential', 2.0),
                                    ('paris', 2.0), ('paris', 3.5)])
def test_growth_laws_follow_their_equations(law, n):
    """Closed forms equal the integrated da/dt up to the threshold."""
    a0, rate, threshold = 2e-6, 1e-6, 1e-4
    total = growth.time_to_threshold(a0, rate, law, n, threshold)
    times = np.linspace(0.0, 0.999 * total, 200)
    expected = ode_size(a0, rate, law, n, times)
    got = np.array([growth.grown(a0, rate, t, law, n, threshold)
                    for t in times])
    # 1 % (issue 10); the integration's own error is 1e-9
    np.testing.assert_allclose(got, expected, rtol=0.01)
    assert np.max(np.abs(got / expected - 1.0)) < 1e-6  # measured
    # the threshold is reached at the time to failure, and held after it
    assert growth.grown(a0, rate, total, law, n, threshold) == \
        pytest.approx(threshold, rel=1e-9)
    assert growth.grown(a0, rate, 2.0 * total, law, n, threshold) == \
        threshold
    for tau in times[::20]:
        assert growth.time_to_failure(a0, rate, tau, law, n, threshold) == \
            pytest.approx(total - tau, rel=1e-9, abs=1e-9)


def test_no_growth_never_fails():
    """Without growth the time to failure is -1 (finite, published)."""
    assert growth.time_to_failure(1e-6, 0.0, 5.0, 'paris', 2.0, 1e-4) == -1
    assert growth.grown(1e-6, 0.0, 5.0, 'paris', 2.0, 1e-4) == 1e-6


@pytest.mark.parametrize('law', ['exponential', 'paris'])
def test_kernel_severity_follows_the_law(law):
    """Each engagement's stiffness loss is the law's severity x k_d / 2."""
    config = SpindleConfig().replace(**{
        'fault.gear_kind': 'crack', 'fault.gear_onset': 0.1,
        'fault.gear_severity': 0.1, 'fault.gear_growth_rate': 0.3,
        'fault.gear_growth_law': law, 'fault.gear_failure_threshold': 0.8})
    model = SpindleModel(config)
    loss = model.run(1.2)['gear_fault_stiffness_loss']
    starts = np.flatnonzero((loss[1:] > 0.0) & (loss[:-1] == 0.0)) + 1
    peaks = [a + int(np.argmax(loss[a:b]))
             for a, b in zip(starts[:-1], starts[1:])]
    # the kernel holds the severity of the last growth grid point
    grid = np.array([(i // GROWTH_GRID) * GROWTH_GRID / RATE for i in peaks])
    tau = grid - 0.1
    total = growth.time_to_threshold(0.1, 0.3, law, 2.0, 0.8)
    before = np.unique(tau[tau < total])
    sizes = dict(zip(before, ode_size(0.1, 0.3, law, 2.0, np.concatenate(
        [[0.0], before]))[1:]))
    # past the failure time the law holds the threshold (Paris' da/dt
    # would blow up at 0.33 s)
    expected = np.array([sizes.get(x, 0.8) for x in tau])
    got = loss[peaks] / (0.5 * config.mesh.stiffness_double)
    assert len(got) > 10 and got[-1] == pytest.approx(0.8, rel=1e-9)
    # 1 % (issue 10): the ODE's rtol 1e-10 near the threshold's kink
    np.testing.assert_allclose(got, expected, rtol=0.01)


def test_labels_count_down_to_failure():
    """time_to_failure + t stays the failure time; severity then holds."""
    config = SpindleConfig().replace(**{
        'fault.bearing_kind': 'outer', 'fault.bearing_onset': 10.0,
        'fault.bearing_depth': 5e-6, 'fault.bearing_growth_rate': 1e-7,
        'fault.bearing_growth_law': 'paris',
        'fault.bearing_failure_threshold': 1e-4})
    total = growth.time_to_threshold(5e-6, 1e-7, 'paris', 2.0, 1e-4)
    assert total == pytest.approx(5e-6 * (1.0 - 0.05) / 1e-7, rel=1e-12)
    for t in np.linspace(10.0, 10.0 + total, 7):
        (label,) = active_faults(config, t, 150.0)
        ttf = label['details']['time_to_failure']
        assert t + ttf == pytest.approx(10.0 + total, rel=1e-9)
        assert label['details']['failure_threshold'] == 1e-4
    (label,) = active_faults(config, 10.0 + 2.0 * total, 150.0)
    assert label['severity'] == 1e-4
    assert label['details']['time_to_failure'] == 0.0


def test_factor_faults_state_the_threshold_in_severity_units():
    """Unbalance: failure at factor x the onset unbalance, in kg m."""
    config = SpindleConfig().replace(**{
        'fault.unbalance_motor': 1e-4, 'fault.unbalance_growth_rate': 0.01,
        'fault.unbalance_growth_law': 'exponential',
        'fault.unbalance_failure_factor': 4.0})
    (label,) = active_faults(config, 50.0, 150.0)
    assert label['severity'] == pytest.approx(1e-4 * math.exp(0.5),
                                              rel=1e-12)
    assert label['details']['failure_threshold'] == pytest.approx(4e-4)
    assert label['details']['time_to_failure'] == pytest.approx(
        100.0 * math.log(4.0) - 50.0, rel=1e-12)


def test_run_to_failure_scenario():
    """The example fails within its hour; its first seconds run."""
    scenario = load_scenario(SCENARIO, SpindleConfig())
    assert scenario.duration == 3600.0
    runner = ScenarioRunner(scenario, RATE)
    model = SpindleModel()
    commands = runner.initial_commands()
    state = model.initial_state(commands)
    # past the onset at 60 s would take a minute of CPU: run to 2 s, then
    # apply every event to the configuration and read the labels
    for _ in range(20):
        model, commands, _ = runner.advance(model, state, 2560, commands)
    config = model.config
    for event in scenario.events:
        config = config.replace(**event.parameters)
    (label,) = active_faults(config, 3600.0, 150.0)
    assert label['details']['time_to_failure'] == 0.0
    assert label['severity'] == config.fault.bearing_failure_threshold
    (label,) = active_faults(config, 61.0, 150.0)
    failure = 61.0 + label['details']['time_to_failure']
    assert 1800.0 < failure < 3600.0
