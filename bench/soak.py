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
Soak: the ``sim`` node at its defaults for a long run (issue 6).

One node (``python -m spindle_sim_ros.node``, or ``--exe`` for an installed
``sim``) runs at real time with its default parameters while a checker in
this process (:class:`streamcheck.StreamChecker`) takes every message of
every topic and checks:

- every ``vibration`` and ``truth`` sample present exactly once, in order
  (stamps contiguous), and every ``accel/<sensor>`` sample on its grid;
- no non-finite number on any topic (point clouds, Imu, joint states,
  mesh force, diagnostics and fault label key-values);
- resident memory of the node (``VmRSS`` of ``/proc/<pid>/status``,
  sampled every few seconds) flat after the warm-up: the growth from the
  end of the warm-up to the end, in MB, and the slope of a line fitted
  through the samples after the warm-up, in MB/h;
- overruns (late blocks) as the node counts them in ``diagnostics``.

Usage::

    python bench/soak.py                 # 30 minutes, table
    python bench/soak.py --minutes 5 --json

DDS stays on loopback in a domain of its own (``ROS_DOMAIN_ID``, default
derived from the pid). The test suite runs a 2-minute version
(``test/test_reliability.py``).
"""

import argparse
import json
import signal
import sys
import time

import numpy as np

try:
    import streamcheck
except ImportError:  # imported as bench.soak (from the tests)
    from bench import streamcheck


def run(seconds, warmup=60.0, env=None, exe=None, ros_args=(),
        rss_period=5.0, progress=None, log=None):
    """
    Soak one node and return the figures.

    Parameters
    ----------
    seconds : float
        Wall time of the run after the first data arrived, s.
    warmup : float
        Seconds at the start excluded from the memory growth (numba
        compilation, DDS buffers, allocator pools).
    env : dict, optional
        Environment of the node (default :func:`streamcheck.ros_environment`).
    exe : str, optional
        Executable (default ``python -m spindle_sim_ros.node``).
    ros_args : sequence of str
        Extra node arguments (``-p name:=value`` ...).
    rss_period : float
        Seconds between memory samples.
    progress : callable, optional
        Called with a one-line text after every memory sample.
    log : str, optional
        File for the node's output.

    Returns
    -------
    dict
        JSON-ready figures (see :func:`print_table`).

    """
    env = env or streamcheck.ros_environment()
    streamcheck.pin_this_process(env)
    node = streamcheck.NodeProcess(['-p', 'status_period:=0.0', *ros_args],
                                   env, exe=exe, log=log)
    checker = None
    try:
        checker = streamcheck.StreamChecker()
        if not checker.wait_for_data(60.0):
            raise RuntimeError('no data from the node within 60 s')
        start = time.monotonic()
        rss = [(0.0, node.rss_mb())]
        diag_at_warmup = None
        while time.monotonic() - start < seconds:
            checker.spin(min(rss_period, seconds -
                             (time.monotonic() - start)))
            if not node.alive():
                raise RuntimeError('the node exited during the soak')
            t = time.monotonic() - start
            rss.append((t, node.rss_mb()))
            if diag_at_warmup is None and t >= warmup:
                diag_at_warmup = checker.last_diagnostics()
            if progress is not None:
                d = checker.last_diagnostics() or {}
                progress(f'{t:7.0f} s: sim {checker.sim_time():8.1f} s, '
                         f'RSS {rss[-1][1]:7.1f} MB, overruns '
                         f'{d.get("overruns", "?")}, lost {checker.lost()}')
        wall = time.monotonic() - start
        # a last look at the queues before stopping the node
        checker.spin(1.0)
        code, stop_s = node.stop(signal.SIGINT)
        summary = checker.summary()
        last = checker.last_diagnostics()
    finally:
        if node.alive():
            node.stop(signal.SIGKILL)
        if checker is not None:
            checker.close()
    return figures(summary, rss, warmup, wall, last, diag_at_warmup, code,
                   stop_s)


def figures(summary, rss, warmup, wall, last, diag_at_warmup, code, stop_s):
    """Return the soak's figures from the checker summary and RSS samples."""
    t = np.array([r[0] for r in rss])
    mb = np.array([r[1] for r in rss])
    after = t >= warmup
    if after.sum() >= 2:
        base = float(mb[after][0])
        growth = float(mb[-1] - base)
        slope = float(np.polyfit(t[after] / 3600.0, mb[after], 1)[0])
        peak = float(mb[after].max() - base)
    else:
        growth = slope = peak = float('nan')
    streams = summary['streams']
    vib = streams.get('vibration', {})
    overruns = streamcheck.diag_float(last, 'overruns')
    overruns_warm = overruns - streamcheck.diag_float(diag_at_warmup,
                                                      'overruns', 0.0)
    return {
        'wall_seconds': round(wall, 1),
        'sim_seconds': round(vib.get('samples', 0) / 25600.0, 2),
        'vibration_samples_checked': vib.get('samples', 0),
        'samples_missing': sum(s['missing'] for s in streams.values()),
        'samples_repeated': sum(s['repeated'] for s in streams.values()),
        'messages': summary['messages'],
        'values_checked': summary['values_checked'],
        'nonfinite_values': sum(summary['nonfinite'].values()),
        'rss_start_mb': round(float(mb[0]), 1),
        'rss_after_warmup_mb': round(float(mb[after][0]), 1)
        if after.any() else None,
        'rss_end_mb': round(float(mb[-1]), 1),
        'rss_growth_after_warmup_mb': round(growth, 2),
        'rss_peak_above_warmup_mb': round(peak, 2),
        'rss_slope_mb_per_hour': round(slope, 2),
        'warmup_seconds': warmup,
        'overruns': int(overruns) if np.isfinite(overruns) else None,
        'overruns_after_warmup': int(overruns_warm)
        if np.isfinite(overruns_warm) else None,
        'achieved_real_time_factor': streamcheck.diag_float(
            last, 'achieved_real_time_factor'),
        'diagnostics_levels': summary['diagnostics_levels'],
        'events': {k: s['events'] for k, s in streams.items()
                   if s['events']} or None,
        'nonfinite_events': summary['nonfinite_events'] or None,
        'exit_code': code,
        'stop_seconds': round(stop_s, 3),
    }


def print_table(res, out=sys.stdout):
    """Print the figures as a two-column table."""
    rows = [
        ('wall time soaked', f'{res["wall_seconds"]:.0f} s'),
        ('simulated time', f'{res["sim_seconds"]:.1f} s'),
        ('vibration samples checked', f'{res["vibration_samples_checked"]}'),
        ('samples missing / repeated (all streams)',
         f'{res["samples_missing"]} / {res["samples_repeated"]}'),
        ('messages checked', f'{sum(res["messages"].values())}'),
        ('values checked finite', f'{res["values_checked"]}'),
        ('non-finite values', f'{res["nonfinite_values"]}'),
        ('RSS start / after warm-up / end',
         f'{res["rss_start_mb"]} / {res["rss_after_warmup_mb"]} / '
         f'{res["rss_end_mb"]} MB'),
        (f'RSS growth after {res["warmup_seconds"]:g} s warm-up',
         f'{res["rss_growth_after_warmup_mb"]:+.2f} MB'),
        ('RSS trend after warm-up',
         f'{res["rss_slope_mb_per_hour"]:+.2f} MB/h'),
        ('overruns (after warm-up)',
         f'{res["overruns"]} ({res["overruns_after_warmup"]})'),
        ('achieved real-time factor',
         f'{res["achieved_real_time_factor"]:.3f}'),
        ('diagnostics levels', ', '.join(
            f'{k} {v}' for k, v in sorted(res['diagnostics_levels'].items()))),
        ('exit code, time to exit on SIGINT',
         f'{res["exit_code"]}, {res["stop_seconds"]:.2f} s'),
    ]
    streamcheck.print_rows(rows, out)


def main(argv=None):
    """Run the soak and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--minutes', type=float, default=30.0,
                        help='wall time of the soak (default 30)')
    parser.add_argument('--warmup', type=float, default=60.0,
                        help='seconds excluded from the memory growth')
    parser.add_argument('--exe', help='node executable (default: python -m '
                        'spindle_sim_ros.node from this tree)')
    parser.add_argument('--json', action='store_true', help='print JSON')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress lines on stderr')
    args = parser.parse_args(argv)

    def progress(text):
        if not args.quiet:
            print(text, file=sys.stderr, flush=True)

    res = run(args.minutes * 60.0, warmup=args.warmup, exe=args.exe,
              progress=progress)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print_table(res)
    ok = res['samples_missing'] == 0 and res['samples_repeated'] == 0 and \
        res['nonfinite_values'] == 0 and res['exit_code'] == 0
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
