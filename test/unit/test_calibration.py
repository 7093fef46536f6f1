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

"""The calibration routines reproduce the defaults they produced."""

import math

import pytest

from spindle_sim_ros.model import SpindleConfig
from spindle_sim_ros.model.calibration import fit_eigenfrequencies, \
    inertia_for_run_up, pump_coefficient_for_speed, rigid_run_up, \
    run_up_time, steady_speed
from spindle_sim_ros.model.structure import build_structure, eigenfrequencies


def test_pump_coefficient_gives_1440_rpm():
    """h1 of the defaults settles the motor at 1440 rpm (Table 1)."""
    cfg = SpindleConfig()
    # defaults are the calibrated values rounded to 4 digits
    assert pump_coefficient_for_speed(cfg) == pytest.approx(
        cfg.load.pump_coefficient, rel=1e-3)
    assert steady_speed(cfg) * 60 / (2 * math.pi) == pytest.approx(1440.0,
                                                                   rel=1e-3)


def test_inertia_gives_run_up_time():
    """J of the defaults makes the rigid run-up last T_L = 0.185 s."""
    cfg = SpindleConfig()
    assert inertia_for_run_up(cfg) == pytest.approx(
        cfg.motor.equivalent_inertia, rel=1e-3)
    t, w = rigid_run_up(cfg)
    assert run_up_time(t, w) == pytest.approx(0.185, rel=1e-3)


def test_fit_recovers_modal_targets_from_a_wrong_start():
    """A spindle calibrated to a modal test: the fit finds the frequencies."""
    truth = SpindleConfig()
    targets = eigenfrequencies(build_structure(truth))
    wrong = truth.replace(**{'gear.j11': 1.4e-3,
                             'bearing.hertz_constant_rb1': 3e10,
                             'mesh.stiffness_single': 8e6,
                             'mesh.stiffness_double': 8e6 * 2.59})
    fitted = fit_eigenfrequencies(wrong, targets)
    got = eigenfrequencies(build_structure(fitted))
    for want, have in zip(targets[1:], got[1:]):
        # six parameters, seven targets that the truth meets exactly
        assert have == pytest.approx(want, rel=0.005)
