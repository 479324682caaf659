"""Exact gradients through the whole Newmark sweep (AD through mapaccum) against central differences.

Measure: the log-sum-exp peak of the deflection history at two points,
P = mu log sum exp(+-V_jk / mu), smooth in every parameter; mu = 1e-6 m (1e-3 of the peak).
System: a moving unsprung mass (full convective terms) on Olsson's beam with 2 % modal
damping and a tuned mass damper, 3 modes, 100 steps plus 20 in free vibration, so one
test covers the beam, the vehicle, the motion and the damper's parameters.

Central differences with step h = r |p_i| have truncation error ~ P''' h^2 / 6 and
rounding error ~ eps |P| / h. Measured at r = 1e-3, 1e-4, 1e-5 the error falls by 100 per
decade (second order, the sign of a smooth function), down to 1e-8 - 1e-10 at r = 1e-5:
the AD gradient agrees to 1e-6 (relative) with a margin of 100.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from symbeam import Beam, Motion, MovingMass, build_system
from symbeam.damper import add_damper
from symbeam.optimise import response_model

PARAMETERS = ("youngs_modulus", "mass_per_length", "length", "damping_ratio", "speed", "mass", "damper_mass",
              "damper_frequency", "damper_damping_ratio", "damper_position")


@pytest.fixture(scope="module")
def setup():
    beam = Beam(25.0, 2.87e9, 2.9, 2303.0, damping_ratio=0.02)
    system = build_system(beam, MovingMass(10000.0), Motion(40.0), modes=3)
    system = add_damper(system, mass=500.0, frequency=29.0, damping_ratio=0.08, position=12.5)
    model = response_model(system, (6.25, 12.5), steps=100, after_exit_steps=20)
    f = model.smooth_peak(1e-6)
    p = system.parameters()
    value, gradient = (np.asarray(o).ravel() for o in f(p))
    return system, model, f, p, gradient


def _central(f, p, i, r):
    h = r * abs(p[i])
    up, down = p.copy(), p.copy()
    up[i] += h
    down[i] -= h
    return (float(f(up)[0]) - float(f(down)[0])) / (2 * h)


@pytest.mark.parametrize("name", PARAMETERS)
def test_gradient_matches_central_differences(setup, name):
    system, _, f, p, gradient = setup
    i = system.parameter_names.index(name)
    assert gradient[i] != 0
    err = {r: abs(_central(f, p, i, r) - gradient[i]) / abs(gradient[i]) for r in (1e-3, 1e-4, 1e-5)}
    assert err[1e-5] < 1e-6
    # second-order convergence of the differences towards the AD value (where truncation dominates)
    if err[1e-3] > 1e-7:
        order = math.log10(err[1e-3] / err[1e-4])
        assert 1.7 < order < 2.3


def test_forward_and_reverse_modes_agree(setup):
    """The same derivative by forward AD (one direction per parameter) and by the reverse sweep."""
    system, model, f, p, gradient = setup
    p_sym = ca.MX.sym("p", p.size)
    v = ca.vec(model.history(p_sym)[0])
    value = 1e-6 * ca.logsumexp(ca.vertcat(v, -v) / 1e-6)
    forward = ca.Function("fwd", [p_sym], [ca.jtimes(value, p_sym, ca.MX.eye(p.size), False)])
    dense = np.asarray(forward(p)).ravel()
    assert np.allclose(dense, gradient, rtol=1e-10, atol=1e-10 * np.abs(gradient).max())


def test_speed_derivative_of_every_sample_is_finite(setup):
    """Regression: a 1e-300 floor in X(t) once made every derivative w.r.t. speed NaN (inf * 0)."""
    system, model, _, p, _ = setup
    c = ca.MX.sym("c")
    i = system.parameter_names.index("speed")
    v = model.history(ca.vertcat(p[:i], c, p[i + 1:]))[0]
    d = ca.Function("d", [c], [ca.jtimes(v, c, ca.MX(1))])(p[i])
    assert np.all(np.isfinite(np.asarray(d)))
