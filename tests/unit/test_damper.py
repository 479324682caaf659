"""symbeam.damper: a tuned mass damper as an extra coordinate of an existing system."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.damper import DAMPER_PARAMETERS, add_damper
from symbeam.errors import InputError

BEAM = Beam(25.0, 2.87e9, 2.9, 2303.0, damping_ratio=0.01)


def test_two_degree_of_freedom_frequencies():
    """One mode + damper at mid-span: the classical 2-DOF eigenproblem.

    Modes normalised to integral phi^2 = L: phi_1(L/2) = sqrt(2), modal mass m L, so
    M = diag(m L, m_d), K = [[m L w1^2 + 2 k_d, -sqrt(2) k_d], [-sqrt(2) k_d, k_d]].
    """
    system = build_system(BEAM, MovingForce(1e5), Motion(50.0), modes=1)
    w1 = system.natural_frequencies()[0]
    md, wd = 0.01 * BEAM.mass, 0.98 * w1
    damped = add_damper(system, mass=md, frequency=wd, damping_ratio=0.0, position=12.5)
    m, _, k, _ = (np.asarray(a) for a in damped.matrices(10.0, damped.defaults))  # t = 10 s: wheel gone
    kd, ml = md * wd**2, BEAM.mass
    m_ref = np.diag([ml, md])
    k_ref = np.array([[ml * w1**2 + 2 * kd, -math.sqrt(2) * kd], [-math.sqrt(2) * kd, kd]])
    assert np.allclose(m, m_ref, rtol=1e-12)
    assert np.allclose(k, k_ref, rtol=1e-12)
    got = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True))
    want = np.sqrt(scipy.linalg.eigh(k_ref, m_ref, eigvals_only=True))
    assert np.allclose(got, want, rtol=1e-12)
    assert got[0] < min(w1, wd) and got[1] > max(w1, wd)  # the classical split around both frequencies


def test_vanishing_damper_leaves_the_response_unchanged():
    system = build_system(BEAM, MovingMass(5000.0), Motion(50.0), modes=3)
    w1 = system.natural_frequencies()[0]
    damped = add_damper(system, mass=1e-6, frequency=w1, damping_ratio=0.05, position=12.5)
    bare = simulate(system, steps=200).deflection(12.5)
    with_damper = simulate(damped, steps=200, solve="dense").deflection(12.5)
    # a 1 mg damper (1e-10 of the beam's mass) changes the mid-span history by O(1e-10)
    assert np.max(np.abs(with_damper - bare)) <= 1e-8 * np.max(np.abs(bare))


def test_damper_parameters_and_structured_solve():
    system = build_system(BEAM, MovingForce(1e5), Motion(50.0), modes=2)
    one = add_damper(system, mass=100.0, frequency=30.0, damping_ratio=0.1, position=10.0)
    two = add_damper(one, mass=50.0, frequency=60.0, damping_ratio=0.1, position=5.0)
    assert one.parameter_names[-4:] == DAMPER_PARAMETERS
    assert two.parameter_names[-4:] == tuple(n + "_2" for n in DAMPER_PARAMETERS)
    assert two.n_dof == system.n_dof + 2 and system.n_dof == 2  # the original is left unchanged
    assert two.parameters(damper_mass_2=70.0)[-4] == 70.0
    with pytest.raises(InputError, match="dense"):
        simulate(one, steps=20, solve="structured")
    # the default solve ("auto") picks the dense one for a system with a damper
    assert np.array_equal(simulate(one, steps=20).q, simulate(one, steps=20, solve="dense").q)


@pytest.mark.parametrize("kwargs", [dict(mass=0.0), dict(frequency=-1.0), dict(damping_ratio=-0.1),
                                    dict(position=30.0), dict(position=math.nan)])
def test_bad_damper_input(kwargs):
    system = build_system(BEAM, MovingForce(1e5), Motion(50.0), modes=1)
    args = dict(mass=100.0, frequency=30.0, damping_ratio=0.1, position=12.5) | kwargs
    with pytest.raises(InputError):
        add_damper(system, **args)
