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
The ``dataset`` command on a Dask distributed cluster.

A ``distributed.LocalCluster`` of two worker processes listens on
127.0.0.1 only (no dashboard). One test builds through its scheduler
address, as ``dataset --scheduler`` does; one kills a worker (SIGKILL)
while it runs a task: the scheduler reruns that task elsewhere, and the
dataset completes with every run exactly once in the manifest and the
same bytes as a build in this process.
"""

import os
import signal
import subprocess
import sys

import pytest
from spindle_sim_ros.dataset.build import build
from spindle_sim_ros.dataset.manifest import read_manifest
from spindle_sim_ros.dataset.sweep import expand
from test_dataset import data_hashes
import yaml

distributed = pytest.importorskip('distributed')

SWEEP = {
    'duration': 0.5,
    'fixed': {'accel.rb1_noise_density': 1e-3},
    'grid': {'motor.supply_frequency': [45.0, 50.0],
             'fault': {'healthy': {},
                       'crack': {'fault.gear_kind': 'crack'},
                       'outer': {'fault.bearing_kind': 'outer'},
                       'inner': {'fault.bearing_kind': 'inner'}}},
    'outputs': ['parquet'],
}


@pytest.fixture(scope='module')
def cluster():
    """Two single-threaded worker processes on 127.0.0.1."""
    with distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True,
            host='127.0.0.1', scheduler_port=0, dashboard_address=None,
            silence_logs=40) as c:
        with distributed.Client(c) as client:
            # loopback only: the scheduler and every worker
            addresses = [c.scheduler_address] + \
                list(client.scheduler_info()['workers'])
            assert all(a.startswith('tcp://127.0.0.1:') for a in addresses)
            yield c


def test_cli_builds_on_the_scheduler_address(cluster, tmp_path):
    sweep = tmp_path / 'sweep.yaml'
    doc = dict(SWEEP, duration=0.25,
               grid={'fault': SWEEP['grid']['fault']})
    sweep.write_text(yaml.safe_dump(doc))
    res = subprocess.run(
        [sys.executable, '-m', 'spindle_sim_ros.cli.dataset', str(sweep),
         '--out', str(tmp_path / 'ds'), '--scheduler',
         cluster.scheduler_address],
        capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert '4 runs (4 run now, 0 already done, 0 failed)' in res.stdout
    rows = read_manifest(str(tmp_path / 'ds'))
    assert [r['status'] for r in rows] == ['ok'] * 4


def test_a_worker_killed_mid_run_loses_no_run(cluster, tmp_path):
    runs = expand(SWEEP)
    killed = []
    with distributed.Client(cluster) as client:
        def on_record(rec):
            if killed:
                return
            # a worker that is running a task at this moment
            busy = [w for w, keys in client.processing().items() if keys]
            if not busy:
                return
            pids = client.run(os.getpid, workers=[busy[0]])
            pid = pids[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed.append((busy[0], pid))

        summary = build(runs, str(tmp_path / 'dask'), scheduler=client,
                        progress=False, on_record=on_record)
    assert killed, 'no worker was busy when a run finished'
    assert (summary['runs'], summary['ran'], summary['failed']) == (8, 8, 0)
    rows = read_manifest(str(tmp_path / 'dask'))
    ids = [r['run_id'] for r in rows]
    assert sorted(ids) == sorted(r.run_id for r in runs)
    assert len(set(ids)) == len(ids) == 8
    assert all(r['status'] == 'ok' for r in rows)
    # the rerun of the killed task wrote what a single process writes
    build(runs, str(tmp_path / 'local'), workers=1, progress=False)
    assert data_hashes(str(tmp_path / 'dask')) == \
        data_hashes(str(tmp_path / 'local'))
