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
The 8-DOF structure: mass, stiffness and mesh vectors (eq. 1, 3, 11-14).

Degrees of freedom (eq. 3)::

    q = [th11, x1, y1, th12, th21, x2, y2, th22]

The printed eq. 13-14 are garbled, so ``K`` is built from the potential
energy instead: shaft torsion ``kt1 (th11 - th12)^2 / 2`` and
``kt2 (th21 - th22)^2 / 2``, the bearings ``u_i^T [k_ij] u_i / 2``, and the
rank-one mesh term ``k_e(t) lambda^2 / 2`` with the mesh deflection of eq. 1,
``lambda = g . q``. Hence ``K(t) = K0 + k_e(t) g g^T``.

Eq. 1 makes ``lambda`` vanish for a rigid rotation only if the wheel turns
by ``-th12 rb12 / rb21``: the rigid-body mode (F1 = 0 in Table 3) is
``r = [1, 0, 0, 1, -rho, 0, 0, -rho]`` with ``rho = rb12 / rb21``, so the
wheel and tool angles run negative.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .bearing import linearised_stiffness
from .params import ParameterError, SpindleConfig

DOF_NAMES = ('th11', 'x1', 'y1', 'th12', 'th21', 'x2', 'y2', 'th22')
TH11, X1, Y1, TH12, TH21, X2, Y2, TH22 = range(8)


@dataclass(frozen=True)
class Structure:
    """
    Matrices of the 8-DOF model for one configuration.

    Attributes
    ----------
    mass : ndarray, shape (8,)
        Diagonal of M (eq. 12): kg m^2 for angles, kg for translations.
    k0 : ndarray, shape (8, 8)
        Bearing and shaft stiffness, N/m, N/rad, N m/rad.
    mesh_vector : ndarray, shape (8,)
        g with lambda = g . q (eq. 1).
    rigid_mode : ndarray, shape (8,)
        r, the rigid rotation per radian of motor angle.
    ratio : float
        rho = rb12 / rb21, spindle speed over motor speed.
    bearing_rb1, bearing_rb2 : ndarray, shape (2, 2)
        Linearised bearing stiffness [k_ij] (eq. 9-10), N/m.
    mean_mesh_stiffness : float
        Mean of k_e(t) over a mesh period, N/m.

    """

    mass: np.ndarray
    k0: np.ndarray
    mesh_vector: np.ndarray
    rigid_mode: np.ndarray
    ratio: float
    bearing_rb1: np.ndarray
    bearing_rb2: np.ndarray
    mean_mesh_stiffness: float

    @property
    def rigid_inertia(self) -> float:
        """Return r^T M r, the 8-DOF inertia seen from the motor, kg m^2."""
        return float(self.rigid_mode @ (self.mass * self.rigid_mode))

    def stiffness(self, mesh_stiffness: float) -> np.ndarray:
        """Return K = K0 + k_e g g^T for a mesh stiffness k_e, N/m."""
        g = self.mesh_vector
        return self.k0 + mesh_stiffness * np.outer(g, g)

    def mean_stiffness(self) -> np.ndarray:
        """Return K at the mean mesh stiffness (the Table 3 system)."""
        return self.stiffness(self.mean_mesh_stiffness)


def build_structure(config: SpindleConfig) -> Structure:
    """Return the :class:`Structure` of a configuration."""
    gp, bp, sh, mp = config.gear, config.bearing, config.shaft, config.mesh
    alpha = np.deg2rad(gp.pressure_angle)
    rb1, rb2 = gp.base_radius_pinion, gp.base_radius_wheel
    mass = np.array([gp.j11, gp.m1, gp.m1, gp.j12, gp.j21, gp.m2, gp.m2,
                     gp.j22])
    g = np.array([0.0, np.sin(alpha), np.cos(alpha), rb1, rb2,
                  -np.sin(alpha), -np.cos(alpha), 0.0])
    # the mesh pushes the pinion against the line of action and the wheel
    # along it; each bearing carries that static load (eq. 9-10)
    loa = np.array([np.sin(alpha), np.cos(alpha)])
    contact = np.deg2rad(bp.contact_angle)
    k_rb = []
    for name, sign in (('rb1', -1.0), ('rb2', 1.0)):
        clearance = getattr(bp, f'clearance_{name}')
        try:
            k_rb.append(linearised_stiffness(
                sign * bp.static_load * loa, bp.n_balls,
                getattr(bp, f'hertz_constant_{name}'), clearance, contact))
        except RuntimeError:  # the static deflection's Newton iteration
            raise ParameterError(
                f'bearing.clearance_{name}', clearance, 'the bearing cannot '
                'be linearised (eq. 9-10): its static deflection at '
                f'bearing.static_load = {bp.static_load:g} N does not '
                'converge; lower the clearance or raise the static load'
            ) from None
    k_rb1, k_rb2 = k_rb
    k0 = np.zeros((8, 8))
    k0[X1:Y1 + 1, X1:Y1 + 1] = k_rb1
    k0[X2:Y2 + 1, X2:Y2 + 1] = k_rb2
    for (i, j), kt in (((TH11, TH12), sh.kt1), ((TH21, TH22), sh.kt2)):
        k0[i, i] += kt
        k0[j, j] += kt
        k0[i, j] -= kt
        k0[j, i] -= kt
    rho = rb1 / rb2
    r = np.array([1.0, 0.0, 0.0, 1.0, -rho, 0.0, 0.0, -rho])
    mean_k = mp.stiffness_single + (gp.contact_ratio - 1.0) * (
        mp.stiffness_double - mp.stiffness_single)
    return Structure(mass=mass, k0=k0, mesh_vector=g, rigid_mode=r,
                     ratio=rho, bearing_rb1=k_rb1, bearing_rb2=k_rb2,
                     mean_mesh_stiffness=mean_k)


def eigenfrequencies(structure: Structure) -> np.ndarray:
    """
    Return the eigenfrequencies of the mean-stiffness system (Table 3).

    Returns
    -------
    ndarray, shape (8,)
        Frequencies in Hz, ascending; the first is the rigid rotation (0;
        reported as 0 when round-off makes its eigenvalue slightly
        negative).

    """
    lam = scipy.linalg.eigh(structure.mean_stiffness(),
                            np.diag(structure.mass), eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)


def modes(structure: Structure):
    """Return ``(frequencies_hz, mode_shapes)`` of the mean system."""
    lam, vec = scipy.linalg.eigh(structure.mean_stiffness(),
                                 np.diag(structure.mass))
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi), vec
