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
Calibration of what the paper leaves out.

The paper gives neither the bearing stiffness, the mesh stiffness, J11, the
equivalent inertia J of eq. 18, the pump coefficient h1 of eq. 21 nor the
damping. The defaults in :mod:`spindle_sim_ros.model.params` come from
the routines here (``python -m spindle_sim_ros.model.calibration`` prints
them):

- :func:`fit_eigenfrequencies`: J11, the Hertz constants and clearances of
  both bearings and the mesh stiffness (single/double ratio kept), fitted
  in log-frequency least squares to Table 3. A user with a modal test of
  a real spindle can fit the virtual one to it the same way.
- :func:`pump_coefficient_for_speed`: h1 so that eq. 19 and eq. 21 balance
  at the nominal speed (1440 rpm).
- :func:`inertia_for_run_up`: J so that the run-up lasts T_L. The rigid
  run-up obeys ``J dW/dt = G(W)`` with G independent of J, so its duration
  is proportional to J and one reference run fixes it.
"""

import math
from typing import Dict, Sequence

import numpy as np
import scipy.integrate
import scipy.optimize
import scipy.stats.qmc

from .drive import load_torque, motor_torque, synchronous_speed
from .params import SpindleConfig
from .structure import build_structure, eigenfrequencies

#: Table 3 of the paper, Hz (F1 = 0 is the rigid rotation).
TABLE3_HZ = (0.0, 730.5, 904.3, 1278.3, 1424.4, 1891.5, 2925.6, 3481.0)
#: Run-up duration T_L of Fig. 6, s.
PAPER_RUN_UP_S = 0.185
#: Nominal motor speed (Table 1), rpm.
PAPER_NOMINAL_RPM = 1440.0
#: Band around the steady speed that ends the run-up (T_L definition).
RUN_UP_BAND = 0.01

FIT_PARAMETERS = ('gear.j11', 'bearing.hertz_constant_rb1',
                  'bearing.hertz_constant_rb2', 'mesh.stiffness_single',
                  'bearing.clearance_rb1', 'bearing.clearance_rb2')


def _rigid_rhs(config: SpindleConfig):
    mp, lp, gp = config.motor, config.load, config.gear
    rho = gp.base_radius_pinion / gp.base_radius_wheel
    w_sync = synchronous_speed(mp.supply_frequency, mp.poles)
    tb = mp.breakdown_ratio * mp.rated_torque

    def torque(omega):
        cm = motor_torque(omega, w_sync, tb, mp.breakdown_slip, mp.a, mp.b)
        tl = load_torque(rho * omega, lp.pump_coefficient, lp.torque,
                         lp.reversal_speed)
        return cm - rho * tl
    return torque


def steady_speed(config: SpindleConfig) -> float:
    """Return the motor speed at which eq. 22 balances, rad/s."""
    torque = _rigid_rhs(config)
    mp = config.motor
    w_sync = synchronous_speed(mp.supply_frequency, mp.poles)
    return scipy.optimize.brentq(torque, 0.5 * w_sync, w_sync * (1 - 1e-12),
                                 xtol=1e-12)


def rigid_run_up(config: SpindleConfig, duration: float = 1.0,
                 n_points: int = 20001):
    """
    Integrate eq. 22 alone from rest (reference for the run-up).

    Returns
    -------
    (t, omega) : (ndarray, ndarray)
        Times, s, and motor speed, rad/s (DOP853, rtol 1e-10).

    """
    torque = _rigid_rhs(config)
    j = config.motor.equivalent_inertia
    t_eval = np.linspace(0.0, duration, n_points)
    sol = scipy.integrate.solve_ivp(lambda t, y: [torque(y[0]) / j],
                                    (0.0, duration), [0.0], method='DOP853',
                                    rtol=1e-10, atol=1e-10, t_eval=t_eval)
    return sol.t, sol.y[0]


def run_up_time(t: np.ndarray, speed: np.ndarray,
                band: float = RUN_UP_BAND) -> float:
    """
    Return T_L: when the speed enters, and stays in, +/- band of its end.

    Parameters
    ----------
    t, speed : ndarray
        A run from rest long enough to reach steady state.
    band : float
        Relative half-width of the steady band (0.01 = 1 %).

    """
    final = float(np.mean(speed[-max(1, len(speed) // 20):]))
    outside = np.nonzero(np.abs(speed - final) > band * abs(final))[0]
    if len(outside) == 0:
        return float(t[0])
    return float(t[min(outside[-1] + 1, len(t) - 1)])


def pump_coefficient_for_speed(config: SpindleConfig,
                               rpm: float = PAPER_NOMINAL_RPM) -> float:
    """Return h1 (eq. 21) that makes the motor settle at ``rpm``."""
    mp, gp = config.motor, config.gear
    rho = gp.base_radius_pinion / gp.base_radius_wheel
    omega = rpm * 2.0 * math.pi / 60.0
    cm = motor_torque(omega, synchronous_speed(mp.supply_frequency, mp.poles),
                      mp.breakdown_ratio * mp.rated_torque,
                      mp.breakdown_slip, mp.a, mp.b)
    return (cm / rho - config.load.torque) / (rho * omega) ** 2


def inertia_for_run_up(config: SpindleConfig,
                       run_up: float = PAPER_RUN_UP_S) -> float:
    """Return J (eq. 18) that makes the rigid run-up last ``run_up``."""
    t, w = rigid_run_up(config, duration=max(1.0, 8 * run_up))
    return config.motor.equivalent_inertia * run_up / run_up_time(t, w)


def _with_fit_vector(config, x):
    values = dict(zip(FIT_PARAMETERS, [math.exp(x[0]), math.exp(x[1]),
                                       math.exp(x[2]), math.exp(x[3]),
                                       x[4] * 1e-6, x[5] * 1e-6]))
    ratio = config.mesh.stiffness_double / config.mesh.stiffness_single
    values['mesh.stiffness_double'] = values['mesh.stiffness_single'] * ratio
    return config.replace(**values)


def fit_eigenfrequencies(config: SpindleConfig,
                         targets_hz: Sequence[float] = TABLE3_HZ,
                         starts: int = 5, screen: int = 512,
                         seed: int = 0, span: float = 10.0,
                         clearance_span: float = 3e-6) -> SpindleConfig:
    """
    Fit J11, bearing and mesh stiffness to target eigenfrequencies.

    The log-frequency residuals have many local minima (two modes close in
    frequency trade places between J11 and the mesh stiffness: from the
    wrong start of ``test_calibration`` one local search stops at a cost of
    2.9e-3 with F4 at 1230 Hz for 1265.7), and which one a search from a
    random point ends in depends on rounding (12 restarts spread over the
    whole bounds found the truth on an AVX-512 machine and missed it on a
    Zen 3 one; half of those starts were outside the model's valid range).
    So the search screens ``screen`` points of a scrambled Sobol sequence
    in a box around the start and polishes the start and the ``starts``
    best points with a bounded local least-squares search, stopping once
    every frequency is met within 1 ppm. From three different wrong starts
    2-3 of the 5 polishes found the exact fit (cost below 1e-20; 21-24 s a
    fit on a 2-core machine), and from the defaults the fit to Table 3
    gives the defaults again (to their 4 digits).

    Parameters
    ----------
    config : SpindleConfig
        Starting configuration; every parameter not in ``FIT_PARAMETERS``
        (and ``mesh.stiffness_double``, which keeps its ratio to
        ``mesh.stiffness_single``) is held.
    targets_hz : sequence of float
        Eight frequencies, Hz, the first the rigid mode (ignored).
    starts : int
        Screened points polished by the local search (besides the start).
    screen : int
        Points screened, rounded up to a power of two (Sobol balance).
    seed : int
        Seed of the Sobol sequence's scrambling.
    span : float
        Factor either way on J11, the Hertz constants and the mesh
        stiffness that bounds the screened box.
    clearance_span : float
        m, either way on each bearing clearance in the screened box.

    Returns
    -------
    SpindleConfig
        The configuration with the best fit found.

    """
    target = np.asarray(targets_hz[1:], float)

    def resid(x):
        try:
            f = eigenfrequencies(build_structure(_with_fit_vector(config,
                                                                  x)))[1:]
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            return np.full(len(target), 10.0)
        return np.log(np.maximum(f, 1e-9) / target)

    cur = config
    x_cur = np.array([math.log(cur.gear.j11),
                      math.log(cur.bearing.hertz_constant_rb1),
                      math.log(cur.bearing.hertz_constant_rb2),
                      math.log(cur.mesh.stiffness_single),
                      cur.bearing.clearance_rb1 * 1e6,
                      cur.bearing.clearance_rb2 * 1e6])
    lo = np.array([math.log(1e-6), math.log(1e8), math.log(1e8),
                   math.log(1e5), -20.0, -20.0])
    hi = np.array([math.log(1.0), math.log(1e13), math.log(1e13),
                   math.log(1e10), 40.0, 40.0])
    x_cur = np.clip(x_cur, lo, hi)
    half = np.array([math.log(span)] * 4 + [clearance_span * 1e6] * 2)
    box_lo, box_hi = np.maximum(x_cur - half, lo), np.minimum(x_cur + half,
                                                              hi)
    sobol = scipy.stats.qmc.Sobol(len(x_cur), scramble=True, seed=seed)
    points = scipy.stats.qmc.scale(
        sobol.random_base2(max(0, math.ceil(math.log2(max(screen, 1))))),
        box_lo, box_hi)
    costs = [float(np.sum(resid(p) ** 2)) for p in points]
    best = None
    for x0 in [x_cur] + [points[i] for i in np.argsort(costs)[:starts]]:
        res = scipy.optimize.least_squares(resid, x0, bounds=(lo, hi))
        if best is None or res.cost < best.cost:
            best = res
        if np.max(np.abs(best.fun)) < 1e-6:
            break
    return _with_fit_vector(config, best.x)


def calibrate(config: SpindleConfig = None, fit_modes: bool = True
              ) -> Dict[str, float]:
    """Return the calibrated values, ``{'component.field': value}``."""
    config = config or SpindleConfig()
    if fit_modes:
        config = fit_eigenfrequencies(config)
    config = config.replace(**{
        'load.pump_coefficient': pump_coefficient_for_speed(config)})
    config = config.replace(**{
        'motor.equivalent_inertia': inertia_for_run_up(config)})
    names = FIT_PARAMETERS + ('mesh.stiffness_double',
                              'load.pump_coefficient',
                              'motor.equivalent_inertia')
    flat = config.flat()
    return {name: flat[name] for name in names}


def main():  # pragma: no cover - a maintenance script
    """Print the calibrated defaults and the fit they give."""
    values = calibrate()
    for name, value in values.items():
        print(f'{name} = {value:.4g}')
    cfg = SpindleConfig().replace(**{k: float(f'{v:.4g}')
                                     for k, v in values.items()})
    f = eigenfrequencies(build_structure(cfg))
    for i, (got, want) in enumerate(zip(f, TABLE3_HZ)):
        err = '' if want == 0 else f'{100 * (got / want - 1):+.2f} %'
        print(f'F{i + 1}: {got:8.1f} Hz  (Table 3: {want:7.1f}) {err}')
    t, w = rigid_run_up(cfg)
    print(f'T_L = {run_up_time(t, w):.4f} s, steady '
          f'{steady_speed(cfg) * 60 / (2 * math.pi):.2f} rpm')


if __name__ == '__main__':  # pragma: no cover
    main()
