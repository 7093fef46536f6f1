#!/usr/bin/env python3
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
A subscriber that counts one spindle's vibration and Imu samples.

Takes ``<ns>/vibration`` (reliable, depth 10) and ``<ns>/accel/rb1``,
``<ns>/accel/rb2`` with ``qos_profile_sensor_data`` (best effort, depth
10, as REP 2003 tells consumers of sensor data to use), ignores the first
``warmup`` seconds after the first vibration block, counts ``window``
seconds and prints one JSON line:
per topic the messages received and the samples in their stamp range
(``lost`` = range - received distinct stamps)::

    python bench/stream_count.py NAMESPACE WARMUP WINDOW

Used by ``bench_node.py --fleet``.
"""

import json
import os
import struct
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..'))


def main(argv=None) -> int:
    """Count, print the JSON line."""
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import Imu, PointCloud2
    argv = sys.argv[1:] if argv is None else argv
    ns, warmup, window = argv[0], float(argv[1]), float(argv[2])
    rclpy.init()
    node = Node('stream_count')
    stamps = {'vibration': [], 'accel/rb1': [], 'accel/rb2': []}
    counting = [False]

    def taker(name):
        seen = stamps[name]

        def cb(raw):
            if counting[0]:
                sec, nanosec = struct.unpack_from('<iI', raw, 4)
                seen.append(sec * 1_000_000_000 + nanosec)
        return cb
    node.create_subscription(PointCloud2, f'{ns}/vibration',
                             taker('vibration'), QoSProfile(depth=10),
                             raw=True)
    for s in ('rb1', 'rb2'):
        node.create_subscription(Imu, f'{ns}/accel/{s}',
                                 taker(f'accel/{s}'),
                                 qos_profile_sensor_data, raw=True)
    first = [None]  # arrival of the first message: the node is up

    def mark(_raw):
        if first[0] is None:
            first[0] = time.monotonic()
    node.create_subscription(PointCloud2, f'{ns}/vibration', mark,
                             QoSProfile(depth=10), raw=True)
    give_up = time.monotonic() + 180.0
    while time.monotonic() < give_up:
        rclpy.spin_once(node, timeout_sec=0.01)
        if first[0] is None:
            continue
        now = time.monotonic()
        counting[0] = now >= first[0] + warmup
        if now >= first[0] + warmup + window:
            break
    from spindle_sim_ros.model import SpindleConfig
    from spindle_sim_ros.node_params import NodeParams
    sensor = SpindleConfig().sensor
    # stamp spacing at the defaults, ns
    imu = 1e9 / sensor.imu_rate_hz
    period = {'vibration': 1e9 * NodeParams().block_size /
              sensor.daq_rate_hz, 'accel/rb1': imu, 'accel/rb2': imu}
    out = {'ns': ns}
    for name, seen in stamps.items():
        if not seen:
            out[name] = {'received': 0, 'expected': None, 'lost': None}
            continue
        expected = round((max(seen) - min(seen)) / period[name]) + 1
        out[name] = {'received': len(seen), 'expected': expected,
                     'lost': expected - len(set(seen))}
    print(json.dumps(out), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
