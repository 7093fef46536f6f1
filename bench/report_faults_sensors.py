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
Figures of the fault and sensor models (what doc/faults_and_sensors.md quotes).

The same analyses as ``test/unit/test_faults.py`` and ``test/unit/test_sensors.py``
(which assert bounds on them), here to print the measured values:

- spall envelope peaks: 1 s of steady state after a 0.3 s run-up, RB1
  acceleration band-passed around F7/F8 (2.5-4.5 kHz), Hilbert envelope,
  Hann spectrum; relative distance of the peak from BPFO (outer race) and
  BPFI (inner race), and the healthy envelope at those lines relative to
  the faulty peak;
- pinion tooth crack and pit: the upper first-harmonic sideband
  (mesh + f_pinion) of the RB1 displacement relative to the mesh line for
  severities 0.1, 0.3, 0.6, and the healthy level there;
- accelerometer noise: Welch PSD of 8 s of noise (density 2e-3
  m/s^2/sqrt(Hz)) at the DAQ rate (and at a quarter of it where a sensor
  may run slower), relative error of the density;
- model speed with faults: simulated seconds per wall second of
  ``SpindleModel.run`` (one core, median of ``--repeat``), healthy, gear
  crack, outer race spall, both (the crack growing).

Usage::

    python bench/report_faults_sensors.py            # table
    python bench/report_faults_sensors.py --json
"""

import argparse
import json
import math
import os
import statistics
import sys
import time

import numpy as np
import scipy.signal

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..'))

from spindle_sim_ros.model import Block, SpindleConfig, SpindleModel  # noqa
from spindle_sim_ros.model import kernel  # noqa: E402
from spindle_sim_ros.model.faults import active_faults  # noqa: E402
from spindle_sim_ros.model.params import all_fields  # noqa: E402
from spindle_sim_ros.model.sensors import SensorArray  # noqa: E402

RUN_UP = 0.3  # s before the analysed window (the run-up lasts 0.185 s)


def steady(duration=1.0, **values):
    """Return (model, signals) of ``duration`` s after the run-up."""
    model = SpindleModel(SpindleConfig().replace(**values))
    state = model.initial_state()
    model.run(RUN_UP, state=state)
    return model, model.run(duration, state=state)


def spectrum(x, rate):
    """Return (frequencies, Hann-windowed amplitude spectrum)."""
    x = np.asarray(x) - np.mean(x)
    win = np.hanning(len(x))
    return (np.fft.rfftfreq(len(x), 1.0 / rate),
            2.0 * np.abs(np.fft.rfft(x * win)) / win.sum())


def line(freq, amp, f0, halfwidth=1.5):
    """Return the largest amplitude within f0 +/- halfwidth Hz."""
    return float(amp[np.abs(freq - f0) <= halfwidth].max())


def envelope_spectrum(accel, rate, band=(2500.0, 4500.0)):
    """Return the envelope spectrum of the band around F7/F8."""
    sos = scipy.signal.butter(4, band, 'bandpass', fs=rate, output='sos')
    env = np.abs(scipy.signal.hilbert(scipy.signal.sosfiltfilt(sos, accel)))
    return spectrum(env, rate)


def spalls(rate):
    """Return the envelope figures of RB1 outer and inner race spalls."""
    _, healthy = steady()
    out = {}
    for kind, key in (('outer', 'bpfo'), ('inner', 'bpfi')):
        model, sig = steady(**{'fault.bearing_kind': kind})
        label = active_faults(model.config, RUN_UP + 1.0,
                              np.mean(sig['motor_speed']))[0]
        f0 = label['characteristic_frequency_hz']
        freq, env = envelope_spectrum(sig['rb1_ay'], rate)
        sel = (freq >= f0 - 10.0) & (freq <= f0 + 10.0)
        k = int(np.argmax(env[sel]))
        f_peak, a_peak = freq[sel][k], env[sel][k]
        freq_h, env_h = envelope_spectrum(healthy['rb1_ay'], rate)
        out[kind] = {f'{key}_hz': round(f0, 2),
                     'peak_hz': round(float(f_peak), 2),
                     'peak_error': round(abs(f_peak / f0 - 1.0), 5),
                     'healthy_at_line_over_peak': float(
                         f'{line(freq_h, env_h, f0, 2.0) / a_peak:.3g}')}
    return out


def tooth_faults(rate, severities=(0.1, 0.3, 0.6)):
    """Return the sideband levels of pinion tooth cracks and pits."""
    _, healthy = steady()
    f_shaft = np.mean(healthy['motor_speed']) / (2.0 * math.pi)
    f_mesh = SpindleConfig().gear.z1 * f_shaft
    freq, amp = spectrum(healthy['rb1_y'], rate)
    mesh = line(freq, amp, f_mesh)
    out = {'mesh_hz': round(f_mesh, 2), 'sideband_hz': round(
        f_mesh + f_shaft, 2), 'healthy_sideband_over_mesh': float(
        f'{line(freq, amp, f_mesh + f_shaft) / mesh:.3g}')}
    for kind in ('crack', 'pit'):
        levels = []
        for severity in severities:
            _, sig = steady(**{'fault.gear_kind': kind,
                               'fault.gear_severity': severity})
            freq, amp = spectrum(sig['rb1_y'], rate)
            levels.append(round(line(freq, amp, f_mesh + f_shaft) / mesh, 4))
        out[kind] = dict(zip((f'{s:g}' for s in severities), levels))
    return out


def noise_density(daq_rate, density=2e-3, seconds=8):
    """Return the relative error of the measured noise density per rate."""
    out = {}
    # a lower per-sensor rate where the sensor model has one
    rates = (daq_rate, daq_rate / 4) if 'accel.rb1_rate_hz' in all_fields() \
        else (daq_rate,)
    for rate in rates:
        values = {'accel.rb1_noise_density': density}
        if rate != daq_rate:
            values['accel.rb1_rate_hz'] = rate
        sensors = SensorArray(SpindleConfig().replace(**values))
        n = int(daq_rate)
        readings = np.concatenate([sensors.process(Block(
            k * n, daq_rate, np.zeros((n, kernel.N_CHANNELS))),
            ('rb1',))['rb1'][1] for k in range(seconds)])
        freq, psd = scipy.signal.welch(readings, fs=rate, nperseg=1024,
                                       axis=0)
        band = (freq > 0.02 * rate) & (freq < 0.45 * rate)
        level = np.sqrt(np.mean(psd[band], axis=0))
        out[f'{rate:g}'] = round(float(np.max(np.abs(level / density - 1))),
                                 5)
    return out


def speed(duration, repeat):
    """Return the median real-time factor of the model per fault case."""
    cases = {
        'healthy': {},
        'gear_crack': {'fault.gear_kind': 'crack'},
        'outer_spall': {'fault.bearing_kind': 'outer'},
        'both_growing': {'fault.gear_kind': 'crack',
                         'fault.gear_growth_rate': 0.01,
                         'fault.bearing_kind': 'outer'},
    }
    out = {}
    for name, values in cases.items():
        model = SpindleModel(SpindleConfig().replace(**values))
        model.run(0.05)  # compile and warm the caches
        rates = []
        for _ in range(repeat):
            start = time.process_time()
            model.run(duration)
            rates.append(duration / (time.process_time() - start))
        out[name] = {'median': round(statistics.median(rates), 1),
                     'min': round(min(rates), 1), 'max': round(max(rates), 1)}
    return out


def main(argv=None):
    """Compute the figures and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=2.0,
                        help='simulated seconds per speed run (default 2)')
    parser.add_argument('--repeat', type=int, default=5)
    parser.add_argument('--json', action='store_true', help='print JSON')
    args = parser.parse_args(argv)
    rate = SpindleConfig().sensor.daq_rate_hz
    res = {'spall_envelope': spalls(rate), 'tooth_sidebands':
           tooth_faults(rate), 'noise_density_error': noise_density(rate),
           'model_speed_rtf': speed(args.duration, args.repeat)}
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    for kind, r in res['spall_envelope'].items():
        key = next(k for k in r if k.endswith('_hz') and k != 'peak_hz')
        print(f'{kind} race spall (RB1): envelope peak {r["peak_hz"]} Hz, '
              f'{100 * r["peak_error"]:.2f} % from {key[:-3].upper()} '
              f'{r[key]} Hz; healthy at that line '
              f'{100 * r["healthy_at_line_over_peak"]:.2g} % of the peak')
    t = res['tooth_sidebands']
    for kind in ('crack', 'pit'):
        levels = ', '.join(f'{100 * v:.1f} % (severity {s})'
                           for s, v in t[kind].items())
        print(f'pinion tooth {kind}: sideband at {t["sideband_hz"]} Hz '
              f'relative to the mesh line: {levels}')
    print(f'healthy at that sideband: {t["healthy_sideband_over_mesh"]:.2g}'
          ' of the mesh line')
    for r, err in res['noise_density_error'].items():
        print(f'noise density at {float(r):g} Hz: {100 * err:.2f} % off')
    for name, r in res['model_speed_rtf'].items():
        print(f'model speed, {name}: {r["median"]}x real time '
              f'({r["min"]}-{r["max"]}, one core)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
