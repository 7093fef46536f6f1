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
Live: sim + monitor + score over real DDS (doc/monitor.md).

Each run starts the ``sim`` node with a fault (or none) and the
``monitor`` node, each in its own process; this test subscribes to
``fault_labels`` and ``detections`` as a client, and scores the
detections against the labels with :func:`spindle_sim_ros.dataset.score`.
"""

import time

import pytest
import rclpy
from spindle_sim_ros import interface
from spindle_sim_ros.dataset.score import score
from spindle_sim_ros.detections import normalise, statuses_to_dicts
from spindle_sim_ros.harness.process import NodeProcess, ros_environment
from spindle_sim_ros.node import qos

#: simulated seconds per run: the faults start at 1.2 s, the monitor
#: needs a 1 s window and two hops of confirmation after that
SIM_SECONDS = 3.6
#: sensor noise as in config/sweeps/monitor.yaml
NOISE = ['-p', 'accel.rb1_noise_density:=1.0e-3',
         '-p', 'accel.rb2_noise_density:=1.0e-3']
RUNS = {
    'healthy': [],
    'outer': ['-p', 'fault.bearing_kind:=outer',
              '-p', 'fault.bearing_depth:=5.0e-6',
              '-p', 'fault.bearing_onset:=1.2'],
    'inner': ['-p', 'fault.bearing_kind:=inner',
              '-p', 'fault.bearing_depth:=5.0e-6',
              '-p', 'fault.bearing_onset:=1.2'],
    'crack': ['-p', 'fault.gear_kind:=crack', '-p', 'fault.gear_tooth:=3',
              '-p', 'fault.gear_severity:=0.3',
              '-p', 'fault.gear_onset:=1.2'],
}


def _stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _label(values):
    out = {}
    for key, text in values.items():
        try:
            out[key] = text if key in ('kind', 'location',
                                       'severity_units') else float(text)
        except ValueError:
            out[key] = text
    return out


def _live_run(name, ros_args, tmp_path):
    env = ros_environment()
    sim = NodeProcess(NOISE + ros_args, env,
                      log=str(tmp_path / f'sim_{name}.log'))
    mon = NodeProcess([], env, module='spindle_sim_ros.monitor.node',
                      log=str(tmp_path / f'monitor_{name}.log'))
    node = rclpy.create_node(f'monitor_client_{name}')
    labels, dets, last = [], [], [0.0]
    rows = {r.name: r for r in interface.TOPICS + interface.MONITOR_TOPICS}
    for topic, sink in (('fault_labels', labels), ('detections', dets)):
        row = rows[topic]
        node.create_subscription(
            interface.message_class(row.type), topic, sink.append,
            qos(row, 100 if topic == 'detections' else 1))
    js = rows['joint_states']
    node.create_subscription(interface.message_class(js.type), js.name,
                             lambda m: last.__setitem__(0, _stamp(m)),
                             qos(js, 10))
    try:
        deadline = time.monotonic() + 120.0
        while last[0] < SIM_SECONDS and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        # what the monitor sent for the last blocks is still on its way
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        mon.stop()
        sim.stop()
        node.destroy_node()
    assert last[0] >= SIM_SECONDS, f'{name}: sim reached {last[0]} s only'
    timeline = []
    for msg in labels:
        labs = []
        for values in statuses_to_dicts(msg):
            lab = _label({k: v for k, v in values.items() if k != '_name'})
            lab['name'] = values['_name'].split('/', 1)[-1]
            labs.append(lab)
        # labels hold from the start of the block they were evaluated in
        timeline.append({'t': _stamp(msg), 'labels': labs,
                         'block_start': max(0.0, _stamp(msg) - 0.04)})
    found = []
    for msg in dets:
        for values in statuses_to_dicts(msg):
            values['run_id'] = name
            found.append(normalise(values, f'{name}: detections'))
    return {'run_id': name, 'timeline': timeline, 'end': last[0]}, found


@pytest.fixture
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


def test_sim_monitor_score_live(ros, tmp_path):
    runs, found = [], []
    for name, ros_args in RUNS.items():
        run, dets = _live_run(name, ros_args, tmp_path)
        runs.append(run)
        found.extend(dets)
    report = score(runs, found)
    print('live score:', {k: report['overall'][k] for k in (
        'faults', 'tp', 'fn', 'fp', 'detections', 'recall', 'precision')},
        'delays', {f['run_id']: f['delay_s'] for f in report['faults']},
        'false', [(d['run_id'], d['kind'], d['location'], round(d['time'], 2))
                  for d in report['false_detections']])
    overall = report['overall']
    assert overall['faults'] == 3
    # the bar: recall >= 0.9 (here: every one of the three faults)
    assert overall['recall'] >= 0.9
    # false alarms <= 5 % of the detections
    assert overall['fp'] <= 0.05 * overall['detections']
    assert not [d for d in found if d['run_id'] == 'healthy']
