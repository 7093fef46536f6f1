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
Growth laws of a fault's size, and the time left until it fails.

Every law starts at the size ``a0`` at the onset and grows at the rate
``r`` there (the ``fault.<name>_growth_rate`` parameter, in the size's
units per second), so the three laws share their parameters and differ in
shape; tau is the time since the onset:

* ``linear``:       a = a0 + r tau
* ``exponential``:  a = a0 exp(r tau / a0)            (da/dt = r a / a0)
* ``paris``:        da/dt = r (a / a0)^n, n > 1, so
  a = a0 (1 - (n - 1) r tau / a0)^(-1 / (n - 1)): Paris' law da/dN = C
  dK^m with dK proportional to sqrt(a) at a constant load cycle rate is
  this with n = m / 2; it reaches any size in a finite time.

The size stops at the failure threshold (the fault has failed). The time
to failure is the time left until the size reaches it, -1 when it never
will (no growth); exponential and Paris growth need ``a0 > 0``.
"""

import math

#: the growth laws (``fault.<name>_growth_law``)
LAWS = ('linear', 'exponential', 'paris')


def grown(a0: float, rate: float, tau: float, law: str, exponent: float,
          threshold: float) -> float:
    """
    Return the size tau seconds after the onset (tau >= 0).

    Parameters
    ----------
    a0 : float
        Size at the onset (severity units).
    rate : float
        Growth rate at the onset, severity units per second (>= 0).
    tau : float
        Time since the onset, s.
    law : str
        One of :data:`LAWS`.
    exponent : float
        n of the Paris law (> 1).
    threshold : float
        Failure threshold: the size never exceeds it (nor drops below
        ``a0`` when ``a0`` is above it).

    """
    if rate <= 0.0 or tau <= 0.0 or a0 >= threshold:
        return a0
    if law == 'linear':
        a = a0 + rate * tau
    elif a0 <= 0.0:
        return a0
    elif law == 'exponential':
        x = rate * tau / a0
        a = threshold if x > math.log(threshold / a0) else a0 * math.exp(x)
    else:
        base = 1.0 - (exponent - 1.0) * rate * tau / a0
        if base <= (threshold / a0) ** (1.0 - exponent):
            return threshold
        a = a0 * base ** (-1.0 / (exponent - 1.0))
    return min(a, threshold)


def time_to_threshold(a0: float, rate: float, law: str, exponent: float,
                      threshold: float) -> float:
    """Return the time from the onset until the size reaches ``threshold``."""
    if a0 >= threshold:
        return 0.0
    if rate <= 0.0 or (law != 'linear' and a0 <= 0.0):
        return math.inf
    if law == 'linear':
        return (threshold - a0) / rate
    if law == 'exponential':
        return a0 / rate * math.log(threshold / a0)
    return a0 * (1.0 - (threshold / a0) ** (1.0 - exponent)) / (
        (exponent - 1.0) * rate)


def time_to_failure(a0: float, rate: float, tau: float, law: str,
                    exponent: float, threshold: float) -> float:
    """Return the remaining useful life at tau after the onset, s (-1: never)."""
    total = time_to_threshold(a0, rate, law, exponent, threshold)
    if math.isinf(total):
        return -1.0
    return max(0.0, total - tau)
