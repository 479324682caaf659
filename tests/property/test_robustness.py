"""Numerical robustness: non-finite numbers never come out silently; 100 modes; determinism.

- A NaN or Inf forced into the parameter vector (``System.parameters``, bypassing the
  constructors' validation) makes :func:`symbeam.simulate` raise SolverError naming the
  quantity and the time: "non-finite generalised coordinate <q|qd|qdd> at t = <t> s" for
  the parameters inside the step (t a sample of the grid, the first one affected), or
  "exit time T = <T> s ... is not a finite number > 0" for those that set the time grid
  (length, speed, acceleration), before any step.
- 100 modes on every support pair with the full moving-mass model run and stay finite
  (deflection, bending moment, wheel acceleration, contact force), and the free-vibration energy identity of
  average-acceleration Newmark still holds (see test_energy.py).
- Determinism: the same case built twice gives bit-identical histories (and, in
  tests/unit/test_cli.py, byte-identical files from two processes).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from property_helpers import energy_balance

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.beam import SUPPORTS
from symbeam.cases import parse_case
from symbeam.errors import SolverError

BEAM = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "pinned-pinned", damping_ratio=0.02)
STEPS = 20
IN_THE_STEP = ["youngs_modulus", "second_moment", "mass_per_length", "damping_ratio", "gravity", "mass"]
EXIT_TIME = ["length", "speed", "acceleration"]


@pytest.fixture(scope="module")
def system():
    return build_system(BEAM, MovingMass(2629.0, "full"), Motion(50.8, after_exit=0.01), modes=4)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("name", IN_THE_STEP)
def test_non_finite_parameter_in_the_step(system, name, value):
    with pytest.raises(SolverError) as info:
        simulate(system, steps=STEPS, params=system.parameters(**{name: value}))
    message = str(info.value)
    match = re.fullmatch(r"newmark: non-finite generalised coordinate (q|qd|qdd) at t = (\S+) s", message)
    assert match, message
    h = 7.62 / 50.8 / STEPS
    t = float(match.group(2))
    assert abs(t / h - round(t / h)) < 1e-4 and t <= 2 * h  # a grid time, at the first or second step


@pytest.mark.parametrize("after_exit", [0.0, 0.01])
@pytest.mark.parametrize(("name", "value"), [("length", math.nan), ("length", math.inf), ("length", 0.0),
                                             ("speed", math.nan), ("speed", math.inf), ("speed", 0.0),
                                             ("acceleration", math.nan), ("acceleration", math.inf),
                                             ("acceleration", -math.inf)])
def test_non_finite_exit_time(name, value, after_exit):
    system = build_system(BEAM, MovingForce(25790.0), Motion(50.8, after_exit=after_exit), modes=3)
    with pytest.raises(SolverError) as info:
        simulate(system, steps=STEPS, params=system.parameters(**{name: value}))
    assert re.fullmatch(r"simulate: exit time T = \S+ s from the parameters \(length, speed, acceleration\) "
                        r"is not a finite number > 0", str(info.value)), str(info.value)


@pytest.mark.parametrize("supports", SUPPORTS)
def test_100_modes_stay_finite(supports):
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, supports)
    response = simulate(build_system(beam, MovingMass(2629.0, "full"), Motion(50.8, after_exit=0.01), modes=100),
                        steps=STEPS)
    for x in (0.0, 1.0, 3.81, 6.0, 7.62):
        assert np.isfinite(response.deflection(x)).all() and np.isfinite(response.bending_moment(x)).all()
    assert np.isfinite(response.contact_force()).all() and np.isfinite(response.wheel_acceleration()).all()
    energy, residual = energy_balance(response, beam, 100)
    assert energy[0] > 0 and np.abs(residual).max() < 1e-11


CASE = {
    "beam": {"length": 7.62, "youngs_modulus": 2.07e11, "second_moment": 4.58e-5, "mass_per_length": 46.0,
             "supports": "fixed-pinned", "damping_ratio": 0.03},
    "vehicle": {"type": "moving_mass", "mass": 2629.0, "inertia": "full"},
    "motion": {"speed": 30.0, "acceleration": -20.0, "after_exit": 0.05},
    "model": {"modes": 8},
    "solver": {"steps": 80},
    "output": {"points": [1.0, 3.81, 7.0]},
}


def test_same_case_twice_is_bit_identical():
    one, two = parse_case(CASE).run(), parse_case(CASE).run()  # two separately built systems
    for name in ("time", "q", "qd", "qdd"):
        assert np.array_equal(getattr(one, name), getattr(two, name))
    assert np.array_equal(one.contact_force(), two.contact_force())
    again = simulate(one.system, steps=80)  # the same built system, run again
    assert np.array_equal(again.q, one.q)
