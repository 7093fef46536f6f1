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
Motor, load and cutting laws: paper eq. 16-22.

Plain functions of scalars, written so that numba compiles them unchanged
(:mod:`spindle_sim_ros.model.kernel` calls them once per integration step,
compiled with its ``FASTMATH`` flags: a NaN stays a NaN) and
numpy-vectorised callers can use them too.
"""

import math


def synchronous_speed(supply_frequency, poles):
    """
    Return the synchronous speed of an induction motor.

    Parameters
    ----------
    supply_frequency : float
        Supply frequency f, Hz.
    poles : int
        Number of poles p.

    Returns
    -------
    float
        Omega_s = 2 pi f / (p / 2), rad/s (eq. 20).

    """
    return 2.0 * math.pi * supply_frequency / (0.5 * poles)


def motor_torque(omega, omega_sync, t_breakdown, s_breakdown, a, b):
    """
    Return the induction motor torque of eq. 19.

    ``Cm = Tb / (1 + (sb - s)^2 (a/s - b s^2))`` with the slip
    ``s = 1 - Omega/Omega_s`` (eq. 20). Multiplying numerator and
    denominator by ``s`` removes the removable singularity at synchronous
    speed: ``Cm = Tb s / (s + (sb - s)^2 (a - b s^3))``. The slip is
    clamped to [-1, 1]: the law is a fit to the motoring range and its
    denominator can vanish for a rotor driven backwards.

    Parameters
    ----------
    omega : float
        Motor speed Omega, rad/s.
    omega_sync : float
        Synchronous speed Omega_s, rad/s (> 0).
    t_breakdown : float
        Breakdown torque Tb, N m.
    s_breakdown, a, b : float
        Slip at breakdown and the motor constants of eq. 19.

    Returns
    -------
    float
        Motor torque Cm, N m (negative above synchronous speed).

    """
    s = 1.0 - omega / omega_sync
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    den = s + (s_breakdown - s) ** 2 * (a - b * s ** 3)
    return t_breakdown * s / den


def load_torque(spindle_speed, pump_coefficient, extra_torque,
                reversal_speed):
    """
    Return the torque that the driven side opposes to the spindle's rotation.

    Parameters
    ----------
    spindle_speed : float
        Spindle speed in its forward direction, rad/s.
    pump_coefficient : float
        h1 of eq. 21, N m s^2/rad^2: pump torque h1 W|W|, which keeps the
        sign of the speed so it always opposes the rotation.
    extra_torque : float
        Commanded and cutting torque, N m, applied as
        ``extra * tanh(W / reversal_speed)`` so that it brakes a turning
        spindle but cannot turn one at rest backwards.
    reversal_speed : float
        Speed scale of that fade-out, rad/s.

    Returns
    -------
    float
        Load torque on the spindle, N m (positive opposes forward rotation).

    """
    return (pump_coefficient * spindle_speed * abs(spindle_speed)
            + extra_torque * math.tanh(spindle_speed / reversal_speed))


def cutting_forces(chip_thickness, width, kt, kn):
    """
    Return the tangential and normal cutting forces of eq. 16-17.

    Parameters
    ----------
    chip_thickness : float
        Instantaneous chip thickness h, m (>= 0).
    width : float
        Width of cut w, m (>= 0).
    kt, kn : float
        Specific forces Kt and KN, N, at h = 0.2 mm and w = 2 mm.

    Returns
    -------
    (float, float)
        F_tg = Kt (h/2e-4)^0.49 (w/2e-3) and F_N = KN (h/2e-4)^0.83
        (w/2e-3), N.

    """
    if chip_thickness <= 0.0 or width <= 0.0:
        return 0.0, 0.0
    hr = chip_thickness / 2e-4
    wr = width / 2e-3
    return kt * hr ** 0.49 * wr, kn * hr ** 0.83 * wr


def mesh_stiffness(pinion_angle, z1, k_single, k_double, contact_ratio,
                   transition):
    """
    Return the mesh stiffness k_e at a pinion angle (eq. 1-2, Fig. 8).

    One mesh period is one tooth pitch of the pinion, 2 pi / Z1 of its
    angle, so the period in time is T_e = 60 / (N1 Z1) (eq. 2) and shrinks
    as the motor speeds up. Two pairs are in contact during the fraction
    ``contact_ratio - 1`` of each period, one pair for the rest. The two
    levels are joined by raised-cosine ramps over ``transition`` of a
    period, which keeps the mean at ``k_single + (contact_ratio - 1)
    (k_double - k_single)`` exactly.

    Parameters
    ----------
    pinion_angle : float
        Pinion angular position, rad.
    z1 : int
        Pinion teeth.
    k_single, k_double : float
        Stiffness with one and two pairs in contact, N/m.
    contact_ratio : float
        Contact ratio, in (1, 2).
    transition : float
        Ramp width as a fraction of the mesh period.

    Returns
    -------
    float
        k_e, N/m.

    """
    x = z1 * pinion_angle / (2.0 * math.pi)
    x -= math.floor(x)
    half = 0.5 * (contact_ratio - 1.0)
    y = x - half
    if y > 0.5:
        y -= 1.0
    y = abs(y)
    lo = half - 0.5 * transition
    if y <= lo:
        d = 1.0
    elif y >= half + 0.5 * transition:
        d = 0.0
    else:
        d = 0.5 * (1.0 + math.cos(math.pi * (y - lo) / transition))
    return k_single + (k_double - k_single) * d
