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
Overload: the ``sim`` node while busy loops load every core (issue 6).

Phases, each node in its own process, a checker in this one taking every
message (:class:`streamcheck.StreamChecker`):

1. a few seconds at real time (the reference);
2. ``--load-seconds`` of busy-loop processes (``--processes``, default two
   per core; each ends by itself after that time) while the node runs at a
   lower priority (``--nice``, default 19): the node falls behind and must
   say so in ``diagnostics`` (level WARN, the lag in ``lag_s``);
3. the load ends: the node must catch up (lag back to 0) within
   ``--catch-up-bound`` seconds;
4. resynchronisation: ``max_lag`` (60 s or more in phase 2) is lowered to
   ``--max-lag`` and the load runs again (at most 10 s): once the node is
   further behind than that it reports ERROR, abandons the backlog (the
   pace restarts from the current sample) and marks the first sample after
   it in ``truth`` (field ``resync``).

Throughout, every sample of ``vibration``, ``truth`` and both Imu streams
must arrive exactly once and in order (a resynchronisation drops nothing:
it changes the pace, not the samples) and every value must be finite.

Usage::

    python bench/overload.py             # table
    python bench/overload.py --json

DDS stays on loopback in a domain of its own. The load is bounded: every
busy process exits after ``--load-seconds`` even if this script is killed.
"""

import argparse
import json
import os
import signal
import sys
import time

try:
    import streamcheck
except ImportError:  # imported as bench.overload (from the tests)
    from bench import streamcheck


def _lag(values):
    """Return the lag behind the wall clock in a diagnostics status, s."""
    lag = streamcheck.diag_float(values, 'lag_s')
    if lag != lag:  # nan: a node without lag_s
        lag = streamcheck.diag_float(values, 'max_lateness_ms', 0.0) / 1e3
    return lag


def run(load_seconds=20.0, processes=None, nice=10, catch_up_bound=30.0,
        max_lag=None, resync_load_seconds=None, env=None, exe=None,
        ros_args=(), log=None, progress=None, topics=None, namespace='',
        extra_env=None):
    """
    Overload one node and return the figures.

    Parameters
    ----------
    load_seconds : float
        Duration of the busy loops of phase 2, s.
    processes : int, optional
        Busy-loop processes (default two per core).
    nice : int
        Niceness of the node process (0: same priority as the load).
    catch_up_bound : float
        Longest wait for the catch-up after the load, s.
    max_lag : float, optional
        When given, phase 4 sets the node's ``max_lag`` to it and loads the
        machine again.
    resync_load_seconds : float, optional
        Duration of the busy loops of phase 4, s (default
        ``load_seconds``).
    env, exe, ros_args, log
        As for :func:`soak.run`.
    progress : callable, optional
        Called with one-line texts as the phases go.
    topics : sequence of str, optional
        Topics the checker takes (default all).
    namespace : str
        Namespace of the node ('' for the root).
    extra_env : dict, optional
        Environment added for the node only.

    Returns
    -------
    dict
        JSON-ready figures (see :func:`print_table`).

    """
    processes = processes or 2 * (os.cpu_count() or 1)
    say = progress or (lambda text: None)
    env = env or streamcheck.ros_environment()
    streamcheck.pin_this_process(env)
    args = ['-p', 'status_period:=0.0', *ros_args]
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    node = streamcheck.NodeProcess(args, env, exe=exe, log=log,
                                   extra_env=extra_env)
    if nice:
        os.setpriority(os.PRIO_PROCESS, node.pid, nice)
    checker = None
    load = None
    res = {'load_seconds': load_seconds, 'processes': processes,
           'node_nice': nice}
    try:
        checker = streamcheck.StreamChecker(
            namespace, topics=topics or streamcheck.DATA_TOPICS)
        if not checker.wait_for_data(60.0):
            raise RuntimeError('no data from the node within 60 s')
        checker.spin(4.0)
        first = len(checker.diagnostics)

        # phase 2: load
        say(f'loading {processes} busy processes for {load_seconds:g} s')
        t_load = time.monotonic()
        sim_before = checker.sim_time()
        load = streamcheck.BusyLoad(processes, load_seconds)
        checker.spin(load_seconds + 0.5, until=lambda: not load.running())
        load.stop()
        t_end = time.monotonic()
        sim_during = checker.sim_time() - sim_before
        during = checker.diagnostics[first:]
        res['sim_seconds_during_load'] = round(sim_during, 2)
        res['achieved_rtf_during_load'] = round(
            sim_during / (t_end - t_load), 3)
        res['levels_during_load'] = sorted({d[1] for d in during})
        res['max_lag_reported_s'] = round(max(
            (_lag(d[3]) for d in during), default=0.0), 3)
        res['warn_messages'] = sorted({d[2] for d in during
                                       if d[1] == 'WARN'})[:3]
        say(f'load over: simulated {sim_during:.1f} s in '
            f'{t_end - t_load:.1f} s, lag up to '
            f'{res["max_lag_reported_s"]:.1f} s')

        # phase 3: catch up
        start = len(checker.diagnostics)

        def caught_up():
            new = checker.diagnostics[start:]
            return any(d[1] == 'OK' and _lag(d[3]) < 0.1 for d in new)
        ok = checker.spin(catch_up_bound, until=caught_up)
        res['caught_up'] = ok
        res['catch_up_seconds'] = round(time.monotonic() - t_end, 2) \
            if ok else None
        levels = [d[1] for d in checker.diagnostics[start:]]
        res['error_before_catch_up'] = 'ERROR' in levels
        say(f'caught up: {ok} after {res["catch_up_seconds"]} s')

        # phase 4: resynchronisation beyond max_lag
        if max_lag is not None:
            res.update(_resync(checker, node, max_lag,
                               resync_load_seconds or load_seconds,
                               processes, say))
        checker.spin(1.0)
        code, stop_s = node.stop(signal.SIGINT)
        res['exit_code'], res['stop_seconds'] = code, round(stop_s, 3)
        summary = checker.summary()
    finally:
        if load is not None:
            load.stop()
        if node.alive():
            node.stop(signal.SIGKILL)
        if checker is not None:
            checker.close()
    streams = summary['streams']
    res['samples_checked'] = streams.get('vibration', {}).get('samples', 0)
    res['samples_missing'] = sum(s['missing'] for s in streams.values())
    res['samples_repeated'] = sum(s['repeated'] for s in streams.values())
    res['nonfinite_values'] = sum(summary['nonfinite'].values())
    res['events'] = {k: s['events'] for k, s in streams.items()
                     if s['events']} or None
    res['overruns'] = streamcheck.diag_float(
        checker.last_diagnostics(), 'overruns')
    res['resync_markers'] = summary['resync_markers']
    return res


def _resync(checker, node, max_lag, seconds, processes, say):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    client = checker.client_node.create_client(
        SetParameters, f'{checker.ns}/spindle_sim/set_parameters')
    checker.spin(10.0, until=client.service_is_ready)
    req = SetParameters.Request(parameters=[Parameter(
        name='max_lag', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=max_lag))])
    future = client.call_async(req)
    checker.spin(10.0, until=future.done)
    out = {'max_lag_s': max_lag,
           'max_lag_set': bool(future.done() and
                               future.result().results[0].successful)}
    start = len(checker.diagnostics)
    markers = len(checker.resync_markers)
    say(f'max_lag {max_lag:g} s; loading again for {seconds:g} s')
    load = streamcheck.BusyLoad(processes, seconds)
    try:
        checker.spin(seconds + 0.5, until=lambda: not load.running())
    finally:
        load.stop()

    def resynced():
        new = checker.diagnostics[start:]
        return len(checker.resync_markers) > markers and \
            any(d[1] == 'ERROR' for d in new) and \
            any(d[1] == 'OK' for d in new[-1:])
    checker.spin(30.0, until=resynced)
    new = checker.diagnostics[start:]
    errors = [d for d in new if d[1] == 'ERROR']
    out['resync_error_reported'] = bool(errors)
    out['resync_message'] = errors[0][2] if errors else None
    out['resyncs'] = streamcheck.diag_float(checker.last_diagnostics(),
                                            'resyncs')
    out['resync_marker_samples'] = checker.resync_markers[markers:]
    out['ok_after_resync'] = bool(new) and new[-1][1] == 'OK'
    say(f'resync: ERROR {out["resync_error_reported"]}, markers '
        f'{out["resync_marker_samples"]}')
    return out


def print_table(res, out=sys.stdout):
    """Print the figures as a two-column table."""
    rows = [
        ('load', f'{res["processes"]} busy processes for '
                 f'{res["load_seconds"]:g} s (node nice '
                 f'{res["node_nice"]})'),
        ('achieved real-time factor under load',
         f'{res["achieved_rtf_during_load"]:.3f}'),
        ('diagnostics levels under load',
         ', '.join(res['levels_during_load'])),
        ('largest lag reported', f'{res["max_lag_reported_s"]:.2f} s'),
        ('caught up after the load',
         f'{res["caught_up"]} ({res["catch_up_seconds"]} s)'),
    ]
    if 'max_lag_s' in res:
        rows += [
            ('resynchronisation at max_lag',
             f'{res["max_lag_s"]:g} s: ERROR '
             f'{res["resync_error_reported"]}, markers in truth at samples '
             f'{res["resync_marker_samples"]}'),
            ('OK again after it', f'{res["ok_after_resync"]}'),
        ]
    rows += [
        ('vibration samples checked', f'{res["samples_checked"]}'),
        ('samples missing / repeated',
         f'{res["samples_missing"]} / {res["samples_repeated"]}'),
        ('non-finite values', f'{res["nonfinite_values"]}'),
        ('overruns counted', f'{res["overruns"]:g}'),
        ('exit code, time to exit on SIGINT',
         f'{res["exit_code"]}, {res["stop_seconds"]:.2f} s'),
    ]
    streamcheck.print_rows(rows, out)


def main(argv=None):
    """Run the overload benchmark and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--load-seconds', type=float, default=30.0)
    parser.add_argument('--processes', type=int,
                        help='busy-loop processes (default 2 per core)')
    parser.add_argument('--nice', type=int, default=19,
                        help='niceness of the node (default 19)')
    parser.add_argument('--catch-up-bound', type=float, default=60.0)
    parser.add_argument('--max-lag', type=float, default=3.0,
                        help='max_lag of the resynchronisation phase; a '
                        'negative value skips it')
    parser.add_argument('--exe', help='node executable (default: python -m '
                        'spindle_sim_ros.node from this tree)')
    parser.add_argument('--json', action='store_true', help='print JSON')
    args = parser.parse_args(argv)
    # phase 2 must catch up, not resynchronise: max_lag above any lag the
    # load can cause
    res = run(args.load_seconds, args.processes, args.nice,
              args.catch_up_bound,
              None if args.max_lag < 0 else args.max_lag,
              resync_load_seconds=min(args.load_seconds, 10.0),
              exe=args.exe,
              ros_args=['-p', f'max_lag:={max(60.0, 2 * args.load_seconds)}'],
              progress=lambda t: print(t, file=sys.stderr, flush=True))
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print_table(res)
    ok = res['samples_missing'] == 0 and res['samples_repeated'] == 0 and \
        res['nonfinite_values'] == 0 and res['caught_up']
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
