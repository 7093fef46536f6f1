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

"""Scenario files: parsing, validation, exact event timing, the runner."""

import os

import numpy as np
import pytest

from spindle_sim_ros.model import Commands, SpindleConfig, SpindleModel
from spindle_sim_ros.model.scenario import event_sample, load_scenario, \
    parse_scenario, ScenarioError, ScenarioRunner

REPO = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
EXAMPLE = os.path.join(REPO, 'config', 'scenarios',
                       'runup_cut_coastdown.yaml')


def test_example_scenario_parses():
    """The shipped example: run-up, a cut, a load step, coast-down."""
    sc = load_scenario(EXAMPLE, SpindleConfig())
    actions = [e.action for e in sc.events]
    assert actions[0] == 'start' and actions[-1] == 'stop'
    assert {'cutting', 'load_torque', 'set'} <= set(actions)
    assert sc.duration > sc.end_time


@pytest.mark.parametrize('events, words', [
    ([{'t': 0, 'start': 1}], ['event 1', 'start', 'expected true']),
    ([{'t': 1, 'set': {'gear.z1': 30}}], ['event 1', 'gear.z1',
                                          'not a runtime parameter']),
    ([{'t': 1, 'set': {'cutting.width': 1.0}}], ['cutting.width',
                                                 'out of range']),
    ([{'t': 1, 'set': {'no.such': 1.0}}], ['no.such', 'unknown']),
    ([{'t': 1, 'load_torque': 2}, {'t': 0.5, 'stop': None}],
     ['event 2', 'time order']),
    ([{'t': 1, 'cutting': {'chip': 1e-4}}], ['event 1', "'chip'"]),
    ([{'t': -1, 'stop': None}], ['event 1', 't=-1']),
    ([{'t': 1, 'stop': None, 'start': None}], ['exactly one action']),
    ([{'stop': None}], ['event 1', 'missing its time']),
    ([{'t': 1, 'load_torque': float('nan')}], ['load_torque', 'finite']),
    ([{'t': 1, 'supply_frequency': 0.1}], ['supply_frequency', '[1, 400]']),
    ([{'t': 1, 'dance': True}], ['exactly one action', 'dance']),
])
def test_bad_events_give_one_line_errors(events, words):
    with pytest.raises(ScenarioError) as info:
        parse_scenario({'events': events}, 'bad.yaml')
    text = str(info.value)
    assert '\n' not in text and text.startswith('scenario bad.yaml: ')
    for word in words:
        assert word in text


def test_unreadable_file(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('events: [\n')
    with pytest.raises(ScenarioError, match='cannot read'):
        load_scenario(str(path))


def test_event_sample_is_exact():
    """First sample k with k / rate >= t, whatever the float product."""
    assert 0.07 * 100 > 7  # the float product would give sample 8
    assert event_sample(0.07, 100.0) == 7
    assert event_sample(0.3, 25600.0) == 7680
    assert event_sample(0.01, 1000.0) == 10
    assert event_sample(0.0, 25600.0) == 0
    assert event_sample(1e-9, 25600.0) == 1
    assert event_sample(1.0 / 25600.0, 25600.0) == 1


def test_in_force():
    sc = parse_scenario({'events': [
        {'t': 0.0, 'start': True},
        {'t': 0.01, 'cutting': {'chip_thickness': 1e-4, 'torque': 2.0}},
        {'t': 0.02, 'load_torque': 3.0},
        {'t': 0.03, 'cutting': False},
        {'t': 0.04, 'supply_frequency': 40.0}]})
    r = ScenarioRunner(sc, 1000.0)
    cmd, params = r.in_force(9)
    assert cmd.motor_on and cmd.cutting_torque == 0.0 and params == {}
    cmd, params = r.in_force(10)
    assert cmd.cutting_torque == 2.0
    assert params == {'cutting.chip_thickness': 1e-4, 'cutting.enabled': True}
    cmd, params = r.in_force(35)
    assert cmd.load_torque == 3.0 and cmd.cutting_torque == 0.0
    assert params['cutting.enabled'] is False
    assert r.in_force(40)[0].supply_frequency == 40.0
    assert ScenarioRunner(parse_scenario({'events': []}), 1e3) \
        .initial_commands() == Commands(motor_on=False)


def _play(runner, block, total):
    model = SpindleModel()
    commands = runner.initial
    state = model.initial_state(runner.initial_commands())
    out = []
    while state.sample_index < total:
        n = min(block, total - state.sample_index)
        model, commands, b = runner.advance(model, state, n, commands)
        assert b.start_index + len(b) == state.sample_index
        out.append(b.data)
    return np.concatenate(out), model, commands


def test_runner_is_independent_of_block_size():
    """
    The samples do not depend on how a run is cut into blocks.

    This is what lets batch (any block size) and the node (its
    block_size) give the same samples: events are applied at their own
    sample, not at a block boundary.
    """
    sc = parse_scenario({'events': [
        {'t': 0.0, 'start': True},
        {'t': 0.05, 'cutting': {'chip_thickness': 2e-4, 'width': 2e-3}},
        {'t': 0.0713, 'set': {'cutting.kt': 1000.0}},
        {'t': 0.09, 'load_torque': 4.0},
        {'t': 0.11, 'stop': True}]}, config=SpindleConfig())
    runner = ScenarioRunner(sc, 25600.0)
    total = 3500
    a, model_a, cmd_a = _play(runner, 1024, total)
    b, _, _ = _play(runner, 333, total)
    c, _, _ = _play(runner, total, total)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    assert model_a.config.cutting.kt == 1000.0 and not cmd_a.motor_on
    # the load step acts from its own sample on (2304), not a block edge
    k = event_sample(0.09, 25600.0)
    assert k == 2304
    load = a[:, 5]  # load_torque channel
    assert abs(load[k] - load[k - 1]) > 3.0
