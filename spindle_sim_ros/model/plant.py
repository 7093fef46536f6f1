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
Plant realism: random load, bearing slip and a broadband noise floor.

A real spindle is not perfectly periodic (Randall & Antoni, "Rolling
element bearing diagnostics - a tutorial", MSSP 25 (2011), sect. 2.1):

- the load torque fluctuates; the induction motor's speed follows it
  through the slope of its torque-slip curve (eq. 19), so the speed
  fluctuates too (slip-driven). Here: a random extra load torque, RMS
  ``plant.load_noise``, first-order low-pass (Lorentzian) spectrum
  ``S(f) = 2 sigma^2 tau / (1 + (2 pi f tau)^2)`` with ``tau = 1 / (2 pi
  f_c)``, held over :data:`HOLD` samples (20 ms at 25.6 kHz);
- the rolling elements slip: the cage turns 1-2 % slower than kinematics
  says and not steadily, so the impacts of a spall are not exactly
  periodic and the envelope lines smear. Here: cage speed ratio
  ``(1 - s(t))`` times the kinematic one, ``s = slip + slip_std n(t)``,
  n a unit first-order low-pass process (corner ``slip_corner``), with
  the cage angle kept continuous (``kernel.F_CAGE_PHASE``);
- other sources (flow, neighbouring machines) add a broadband floor:
  a white random force of density ``floor_force`` on every housing axis,
  whose response (the housing's accelerance by the bilinear transform
  at the DAQ rate, prewarped at the resonance, so the floor below it
  sits at the analytic level of a 6 % lower frequency; a compiled
  biquad, compared with scipy.signal.sosfilt by a test) is added to the
  housing accelerations. The housing path is linear and one way
  (:mod:`.housing`), so this superposition is exact.

The processes are first-order autoregressive sequences drawn in order
from Generators seeded by ``plant.seed``; their state lives in
:class:`PlantState` (part of :class:`~.simulator.SpindleState`), and
the load and slip change only on the absolute :data:`HOLD` grid, so a run
does not depend on how it is cut into blocks and can be replayed from a
copied state.
"""

import copy
from dataclasses import dataclass
import math
from typing import List, Optional, Tuple

import numpy as np

from . import kernel
from .housing import housing_parameters
from .params import SpindleConfig

try:
    import numba
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None

#: samples over which the load torque and the slip are held: the kernel's
#: commands and fault vector are constant over a call (20 ms at 25.6 kHz,
#: a fifth of the 10 Hz load corner's period; a multiple of
#: faults.GROWTH_GRID); each hold costs a kernel call
HOLD = 512


def floor_filter_py(sos, force, zi, out):
    """
    Filter the floor's force through the housings (one biquad per column).

    The second-order section ``sos[c // 2]`` (scipy layout ``b0 b1 b2 a0
    a1 a2``, a0 = 1) on column c of ``force - 1/2`` (uniform draws in
    [0, 1)), transposed direct form II as ``scipy.signal.sosfilt``, which
    a test compares it with; ``zi`` (4, 2) carries the state.
    """
    n = force.shape[0]
    for c in range(4):
        s = c // 2
        b0, b1, b2 = sos[s, 0], sos[s, 1], sos[s, 2]
        a1, a2 = sos[s, 4], sos[s, 5]
        z0, z1 = zi[c, 0], zi[c, 1]
        for k in range(n):
            x = force[k, c] - 0.5
            y = b0 * x + z0
            z0 = b1 * x - a1 * y + z1
            z1 = b2 * x - a2 * y
            out[k, c] = y
        zi[c, 0], zi[c, 1] = z0, z1


if numba is not None:
    floor_filter = numba.njit(cache=True, nogil=True)(floor_filter_py)
else:  # pragma: no cover
    floor_filter = floor_filter_py


@dataclass
class PlantState:
    """The plant processes' state: generators, AR values, filter state."""

    rng_load: np.random.Generator
    rng_slip: np.random.Generator
    rng_floor: np.random.Generator
    interval: int = -1
    load: float = 0.0
    slip: float = 0.0
    cage_ratio: Optional[float] = None
    cage_phase: float = 0.0
    floor_zi: Optional[np.ndarray] = None

    def copy(self) -> 'PlantState':
        """Return an independent duplicate, generators included."""
        return copy.deepcopy(self)


class PlantNoise:
    """
    The plant processes of one configuration.

    Parameters
    ----------
    config : SpindleConfig
        ``plant.*``, the housings and the DAQ rate.

    """

    def __init__(self, config: SpindleConfig):
        import scipy.signal
        self.config = config
        p = config.plant
        self.enabled = p.enabled
        rate = config.sensor.daq_rate_hz
        self.rate = rate
        hold_s = HOLD / rate
        self.a_load = math.exp(-2.0 * math.pi * p.load_noise_corner * hold_s)
        self.a_slip = math.exp(-2.0 * math.pi * p.slip_corner * hold_s)
        # one biquad per bearing (its x and y housings are alike), rows of
        # floor_sos (scipy's sos layout)
        self.floor_sos: Optional[np.ndarray] = None
        rows = []
        self.floor_std = p.floor_force * math.sqrt(0.5 * rate)
        if config.housing.enabled and p.floor_force > 0.0:
            h = housing_parameters(config)
            for i in (0, 2):
                m, c, k = h[1 + 4 * i:4 + 4 * i]
                w0 = math.sqrt(k / m)
                # accelerance s^2 / (m s^2 + c s + k), prewarped at w0
                warp = 2.0 * rate * math.tan(w0 / (2.0 * rate)) / w0
                b, a = scipy.signal.bilinear(
                    [1.0, 0.0, 0.0], [m, c * warp, k * warp ** 2], fs=rate)
                # the force's standard deviation in the numerator, and
                # the uniform draw u - 1/2 (u in [0, 1)) times 2 sqrt(3)
                rows.append(scipy.signal.tf2sos(
                    np.asarray(b) * self.floor_std * 2.0 * math.sqrt(3.0),
                    a)[0])
            self.floor_sos = np.array(rows)

    def initial_state(self) -> Optional[PlantState]:
        """Return the processes' state at t = 0 (None when disabled)."""
        if not self.enabled:
            return None
        seeds = np.random.SeedSequence(self.config.plant.seed).spawn(3)
        rngs = [np.random.default_rng(s) for s in seeds]
        st = PlantState(*rngs)
        # stationary start: the AR values drawn from their distribution
        st.load = float(st.rng_load.standard_normal())
        st.slip = float(st.rng_slip.standard_normal())
        st.interval = 0
        return st

    def breakpoints(self, start: int, stop: int) -> List[int]:
        """Return the HOLD grid points in (start, stop)."""
        if not self.enabled:
            return []
        k = start // HOLD + 1
        return list(range(k * HOLD, stop, HOLD))

    def apply(self, st: PlantState, index: int, cmd: np.ndarray,
              fp: np.ndarray, phi: float) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return the command and fault vectors for a segment from ``index``.

        Parameters
        ----------
        st : PlantState
            Updated in place (the AR values move on at a new interval).
        index : int
            First sample of the segment.
        cmd, fp : ndarray
            The commands and the fault vector without the plant.
        phi : float
            Rigid motor angle at ``index``, rad (for the cage phase).

        """
        p = self.config.plant
        interval = index // HOLD
        while st.interval < interval:
            st.load = self.a_load * st.load + math.sqrt(
                1.0 - self.a_load ** 2) * st.rng_load.standard_normal()
            st.slip = self.a_slip * st.slip + math.sqrt(
                1.0 - self.a_slip ** 2) * st.rng_slip.standard_normal()
            st.interval += 1
        cmd = cmd.copy()
        cmd[kernel.C_EXTRA_TORQUE] += p.load_noise * st.load
        fp = fp.copy()
        ratio = fp[kernel.F_CAGE] * (1.0 - p.slip - p.slip_std * st.slip)
        shaft = fp[kernel.F_SHAFT] * phi
        if st.cage_ratio is not None and ratio != st.cage_ratio:
            # the cage angle stays continuous where its speed changes
            st.cage_phase += (st.cage_ratio - ratio) * shaft
        st.cage_ratio = ratio
        fp[kernel.F_CAGE] = ratio
        fp[kernel.F_CAGE_PHASE] = st.cage_phase
        return cmd, fp

    def floor(self, st: PlantState, n: int) -> Optional[np.ndarray]:
        """Return the floor's housing accelerations, (n, 4), or None."""
        if self.floor_sos is None:
            return None
        # unit-variance white force, (n, 4) in sample order, so
        # consecutive blocks draw what one block would; uniform on
        # +/- sqrt(3), a third of a Gaussian draw's cost with the same
        # flat spectrum, and after the housing's resonance (a memory of
        # some 40 samples) the response is Gaussian to a good approximation
        force = st.rng_floor.random((n, 4), dtype=np.float32)
        if st.floor_zi is None:
            st.floor_zi = np.zeros((4, 2))
        out = np.empty((n, 4))
        floor_filter(self.floor_sos, force, st.floor_zi, out)
        return out
