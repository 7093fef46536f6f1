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
The model's equations as a first-order ODE for ``scipy.integrate.solve_ivp``.

An independent route to the same solution as the Newmark kernel: written
from the structure matrices with numpy, integrated by an adaptive
Runge-Kutta method. Tests compare against it and ``bench/bench_model.py``
times it.
"""

import numpy as np
import scipy.integrate

from . import kernel
from .drive import load_torque, mesh_stiffness, motor_torque
from .simulator import Commands


def reference_rhs(model, commands=Commands()):
    """
    Return f(t, y) with y = [phi, Omega, u (8), u' (8)].

    Parameters
    ----------
    model : SpindleModel
        Configuration and matrices.
    commands : Commands
        Held constant.

    """
    st, c = model.structure, model.config
    cmd = model.command_vector(commands)
    p = model.params
    m, k0, g, r = st.mass, st.k0, st.mesh_vector, st.rigid_mode
    rho, beta = st.ratio, model.damping_beta
    share = m * r / st.rigid_inertia
    on = cmd[kernel.C_MOTOR_ON] > 0.5

    def rhs(_t, y):
        phi, omega, u, v = y[0], y[1], y[2:10], y[10:18]
        cm = motor_torque(omega, cmd[kernel.C_OMEGA_SYNC], p[kernel.P_TB],
                          c.motor.breakdown_slip, c.motor.a,
                          c.motor.b) if on else 0.0
        tl = load_torque(rho * omega, c.load.pump_coefficient,
                         cmd[kernel.C_EXTRA_TORQUE], c.load.reversal_speed)
        force = np.zeros(8)
        force[0], force[5], force[6], force[7] = \
            cm, cmd[kernel.C_FORCE_X], cmd[kernel.C_FORCE_Y], tl
        force -= share * (r @ force)
        ke = mesh_stiffness(phi, c.gear.z1, c.mesh.stiffness_single,
                            c.mesh.stiffness_double, c.gear.contact_ratio,
                            c.mesh.transition_fraction)
        stiff = k0 + ke * np.outer(g, g)
        acc = (force - stiff @ (u + beta * v)) / m
        alpha = (cm - rho * tl) / c.motor.equivalent_inertia
        return np.concatenate(([omega, alpha], v, acc))
    return rhs


def reference_run(model, duration, commands=Commands(), rtol=1e-10):
    """
    Integrate from rest with DOP853 and return signals at the sample times.

    Returns
    -------
    dict
        ``t``, ``motor_speed`` (rad/s), ``rb1_x``, ``rb1_y``, ``rb2_x``,
        ``rb2_y`` (m) and ``mesh_deflection`` (m).

    """
    n = int(round(duration * model.rate))
    t_eval = np.arange(n) / model.rate
    sol = scipy.integrate.solve_ivp(reference_rhs(model, commands),
                                    (0.0, t_eval[-1]), np.zeros(18),
                                    method='DOP853', rtol=rtol, atol=1e-16,
                                    t_eval=t_eval)
    if not sol.success:
        raise RuntimeError(f'solve_ivp failed: {sol.message}')
    y = sol.y
    return {'t': t_eval, 'motor_speed': y[1] + y[10], 'rb1_x': y[3],
            'rb1_y': y[4], 'rb2_x': y[7], 'rb2_y': y[8],
            'mesh_deflection': model.structure.mesh_vector @ y[2:10]}
