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
The dataset manifest: one row per run, as Parquet and CSV.

The rows are the runs' records (:func:`.runner.execute`, each also in
``runs/<run_id>/run.json``), so the manifest can always be rebuilt from
the run directories. Column order: the run's identity (``run_id``,
``status``, ``index``, ``seed``, ``config_hash``, ``duration_s``,
``scenario``), the swept values (``swept.<axis>``), the faults
(``faults``, ``fault.<name>.*``), the operating condition, the output
paths (``path.<format>``, relative to the dataset directory), then the
rest (``samples``, ``wall_seconds``, ``error``, ``labels``: the label
timeline as JSON).
"""

import csv
import json
import os
from typing import Any, Dict, List, Sequence

PARQUET = 'manifest.parquet'
CSV = 'manifest.csv'
#: leading columns, in this order
FIRST = ('run_id', 'status', 'index', 'seed', 'config_hash', 'duration_s',
         'scenario')
CONDITION = ('motor_speed_rpm', 'spindle_speed_rpm', 'mesh_frequency_hz',
             'supply_frequency_hz', 'load_torque_nm', 'cutting')
LAST = ('samples', 'wall_seconds', 'cpu_seconds', 'error', 'labels')
#: record fields that stay in run.json only
PRIVATE = ('traceback',)


def columns(records: Sequence[Dict[str, Any]]) -> List[str]:
    """Return the manifest's columns for these records, in order."""
    keys = []
    for rec in records:
        for key in rec:
            if key not in keys and key not in PRIVATE:
                keys.append(key)

    def group(key):
        if key in FIRST:
            return (0, FIRST.index(key), '')
        if key.startswith('swept.'):
            return (1, 0, '')  # in sweep order (stable sort)
        if key == 'faults':
            return (2, 0, '')
        if key.startswith('fault.'):
            return (2, 1, key)
        if key in CONDITION:
            return (3, CONDITION.index(key), '')
        if key.startswith('path.'):
            return (4, 0, key)
        if key in LAST:
            return (6, LAST.index(key), '')
        return (5, 0, key)
    return sorted(keys, key=group)


def _column_values(values: List[Any]) -> List[Any]:
    # one type per column: numbers mixed with text become text, ints mixed
    # with floats become floats
    present = [v for v in values if v is not None]
    if any(isinstance(v, str) for v in present) and \
            not all(isinstance(v, str) for v in present):
        return [None if v is None else str(v) for v in values]
    if any(isinstance(v, float) for v in present) and \
            all(isinstance(v, (int, float)) and not isinstance(v, bool)
                for v in present):
        return [None if v is None else float(v) for v in values]
    if any(isinstance(v, (dict, list)) for v in present):
        return [None if v is None else json.dumps(v, sort_keys=True)
                for v in values]
    return values


def write_manifest(root: str, records: Sequence[Dict[str, Any]]) -> None:
    """Write ``manifest.parquet`` and ``manifest.csv`` (rows by run id)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    records = sorted(records, key=lambda r: r['run_id'])
    cols = columns(records)
    table = pa.table({c: _column_values([r.get(c) for r in records])
                      for c in cols})
    _atomic(os.path.join(root, PARQUET),
            lambda p: pq.write_table(table, p, compression='zstd'))

    def write_csv(path):
        with open(path, 'w', newline='', encoding='utf-8') as f:
            w = csv.writer(f)
            w.writerow(cols)
            for rec in records:
                w.writerow(['' if rec.get(c) is None else _text(rec.get(c))
                            for c in cols])
    _atomic(os.path.join(root, CSV), write_csv)


def _text(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True)
    return str(value)


def _atomic(path, write):
    tmp = path + '.tmp'
    write(tmp)
    os.replace(tmp, path)


def read_manifest(root_or_file: str) -> List[Dict[str, Any]]:
    """Return the manifest's rows (from the Parquet file) as dicts."""
    import pyarrow.parquet as pq
    path = root_or_file
    if os.path.isdir(path):
        path = os.path.join(path, PARQUET)
    return pq.read_table(path).to_pylist()
