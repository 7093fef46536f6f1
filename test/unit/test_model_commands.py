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

"""Commands and runtime parameters change the run between blocks."""

import math

import numpy as np
import pytest

from spindle_sim_ros.model import Commands, SpindleConfig, SpindleModel

RPM = 60.0 / (2.0 * math.pi)


@pytest.fixture(scope='module')
def steady():
    """Return a model and a state that has run up (0.5 s)."""
    model = SpindleModel()
    state = model.initial_state()
    model.run(0.5, state=state)
    return model, state


def mean_of(model, state, seconds, commands, name):
    block = model.advance(state.copy(), int(seconds * model.rate), commands)
    tail = block[name][len(block) // 2:]
    return float(np.mean(tail))


def test_load_torque_lowers_speed_raises_mesh_force(steady):
    """A load torque step: the motor slips more and the mesh carries more."""
    model, state = steady
    base_speed = mean_of(model, state, 0.4, Commands(), 'motor_speed')
    base_force = mean_of(model, state, 0.4, Commands(), 'mesh_force')
    loaded = Commands(load_torque=5.0)
    speed = mean_of(model, state, 0.4, loaded, 'motor_speed')
    force = mean_of(model, state, 0.4, loaded, 'mesh_force')
    assert speed < base_speed - 1.0 / RPM
    # 5 N m on the spindle is rho x 5 = 2.3 N m at the pinion, 45 N along
    # the line of action (rb12 = 0.05 m), less what the pump sheds as the
    # speed drops: at least 80 % of it remains
    assert force - base_force > 0.8 * model.structure.ratio * 5.0 / 0.05
    torque = mean_of(model, state, 0.4, loaded, 'motor_torque')
    # steady state: the mesh carries the motor torque (Fig. 12)
    assert force == pytest.approx(torque / 0.05, rel=0.01)


def test_cutting_conditions_load_the_spindle(steady):
    """cutting.enabled with eq. 16-17 forces: slower, more mesh force."""
    model, state = steady
    cut = SpindleModel(model.config.replace(**{'cutting.enabled': True}))
    base = mean_of(model, state, 0.4, Commands(), 'mesh_force')
    loaded = mean_of(cut, state, 0.4, Commands(), 'mesh_force')
    # Ft = 800 N at the 10 mm tool radius: 8 N m on the spindle, 73 N
    # along the line of action, less what the slower pump sheds
    assert loaded - base > 0.8 * model.structure.ratio * 8.0 / 0.05
    assert mean_of(cut, state, 0.4, Commands(), 'motor_speed') < \
        mean_of(model, state, 0.4, Commands(), 'motor_speed')


def test_cutting_force_command_moves_the_wheel_bearing(steady):
    """cmd/cutting forces act on the driven rotor's bearing."""
    model, state = steady
    base = mean_of(model, state, 0.2, Commands(), 'rb2_x')
    pushed = mean_of(model, state, 0.2,
                     Commands(cutting_force_tangential=500.0), 'rb2_x')
    assert pushed != pytest.approx(base, rel=0.01)


def test_stop_coasts_down_and_start_runs_up_again(steady):
    """Motor off: the pump load brakes the train; on again: it runs up."""
    model, state = steady
    coast = state.copy()
    block = model.advance(coast, int(0.5 * model.rate),
                          Commands(motor_on=False))
    assert np.all(block['motor_torque'][1:] == 0.0)
    # rigid coast-down under the pump alone, J dW/dt = -rho^3 h1 W^2:
    # W(t) = W0 / (1 + W0 rho^3 h1 t / J)
    cfg = model.config
    w0 = state.x[1]  # rigid speed when the motor was switched off
    decay = w0 * model.structure.ratio ** 3 * cfg.load.pump_coefficient \
        / cfg.motor.equivalent_inertia
    expected = w0 / (1.0 + decay * (len(block) - 1) / model.rate)
    # the sample carries the torsional vibration too (about 1 %)
    assert block['motor_speed'][-1] == pytest.approx(expected, rel=0.02)
    again = model.advance(coast, int(0.6 * model.rate), Commands())
    assert np.mean(again['motor_speed'][-2560:]) * RPM == pytest.approx(
        1440.0, rel=0.01)


def test_supply_frequency_sets_the_speed(steady):
    """Eq. 20: at 40 Hz the synchronous speed is 1200 rpm."""
    model, state = steady
    slow = mean_of(model, state, 1.0, Commands(supply_frequency=40.0),
                   'motor_speed') * RPM
    assert 1000.0 < slow < 1200.0


def test_reset_is_a_new_initial_state():
    """Back to rest: a fresh state repeats the run from t = 0 exactly."""
    model = SpindleModel(SpindleConfig())
    first = model.advance(model.initial_state(), 500)
    again = model.advance(model.initial_state(), 500)
    np.testing.assert_array_equal(first.data, again.data)


@pytest.mark.parametrize('faulty', [False, True])
def test_warm_up_changes_no_model_and_no_state(faulty):
    # the node calls it at start: it must leave the run bit for bit as
    # it would be without it (a scratch state, both kernel variants)
    config = SpindleConfig().replace(**{'fault.gear_kind': 'crack',
                                        'fault.gear_severity': 0.3}) \
        if faulty else SpindleConfig()
    plain, warmed = SpindleModel(config), SpindleModel(config)
    a = plain.initial_state(Commands())
    b = warmed.initial_state(Commands())
    warmed.warm_up()
    for _ in range(3):
        np.testing.assert_array_equal(
            plain.advance(a, 512, Commands()).data,
            warmed.advance(b, 512, Commands()).data)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.sample_index == b.sample_index == 1536
