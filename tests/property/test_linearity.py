"""Linearity and superposition of the moving-force response, and linearity of a moving mass in g.

What holds exactly (in exact arithmetic) for the discretised problem:

- Moving force: M q'' + C q' + K q = -P phi(X(t)) with M, C, K independent of P, and
  Newmark's recursion is linear in the load, so q(k P) = k q(P) at every sample.
- Moving mass: M, C and K depend on the wheel's mass, not on g, and the load is
  -Mw g phi(X(t)); so q(k g) = k q(g), and the contact force F = Mw (g + d2Y/dt2) scales too.
- Two moving forces P1 (lead) and P2 (a distance d behind) give the sum of the two single
  runs. The grids must match: the pair's traversal ends when the trailing force leaves,
  T2 = (L + d) / c. With d = j L / 20 and 20 + j steps, the step T2 / (20 + j) = L / (20 c)
  is the single lead run's step with 20 steps, whose free vibration (``after_exit`` = d / c)
  then covers the same j extra steps; the trailing force alone (offset d) is a one-axle
  run over the same T2. The three systems are built separately, so this checks the
  multi-axle assembly (loads, offsets, on-beam switching), not only linearity. Not on a
  beam with a free right end: there the lead force leaving at T1 makes q'' jump, and
  Newmark restarts from a(T1+) in the single run (its exit) but not in the pair's run (an
  intermediate exit), so the two differ at O(h) (tests/property/test_newmark_idas.py).

Tolerances, relative to the largest value: 1e-11 for the scalings (round-off of a linear
recursion over <= 100 steps: observed ~1e-15); 1e-10 for superposition (the two grids'
steps agree to a few ulps, as L / (20 c) and T2 / (20 + j) round differently: observed ~1e-14).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from property_helpers import SOME, beams, log_uniform, relative_error, speed_of

from symbeam import Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.beam import SUPPORTS


def fields(response, xs):
    return np.array([response.deflection(x) for x in xs]), np.array([response.bending_moment(x) for x in xs])


@given(beam=beams(damping=True), alpha=st.floats(0.05, 1.5), force=log_uniform(1e2, 1e6),
       scale=log_uniform(1e-3, 1e3), braking=st.floats(-0.3, 0.3), xi=st.floats(0.0, 1.0),
       modes=st.integers(1, 8), steps=st.integers(10, 100))
@SOME
def test_moving_force_response_is_linear_in_the_force(beam, alpha, force, scale, braking, xi, modes, steps):
    speed = speed_of(beam, alpha)
    system = build_system(beam, MovingForce(force), Motion(speed, braking * speed**2 / beam.length), modes=modes)
    one = simulate(system, steps=steps, params=system.parameters(force=force))
    scaled = simulate(system, steps=steps, params=system.parameters(force=scale * force))
    xs = [xi * beam.length, beam.length / 3]
    for a, b in zip(fields(one, xs), fields(scaled, xs)):
        assert relative_error(scale * a, b) < 1e-11
    assert np.abs(one.q).max() > 0


@given(beam=beams(damping=True), alpha=st.floats(0.05, 1.5), ratio=st.floats(0.05, 3.0),
       inertia=st.sampled_from(["local", "full"]), scale=log_uniform(1e-2, 1e2), modes=st.integers(1, 8),
       steps=st.integers(10, 100))
@SOME
def test_moving_mass_response_is_linear_in_gravity(beam, alpha, ratio, inertia, scale, modes, steps):
    mass = ratio * beam.mass
    system = build_system(beam, MovingMass(mass, inertia), Motion(speed_of(beam, alpha)), modes=modes)
    one = simulate(system, steps=steps, params=system.parameters(gravity=9.81))
    scaled = simulate(system, steps=steps, params=system.parameters(gravity=9.81 * scale))
    assert relative_error(scale * one.q, scaled.q) < 1e-11
    assert relative_error(scale * one.contact_force(), scaled.contact_force()) < 1e-11
    # ... but not in the mass: the wheel's inertia changes the dynamics (a check that this is not vacuous)
    heavier = simulate(system, steps=steps, params=system.parameters(gravity=9.81, mass=2 * mass))
    assert relative_error(2 * one.q, heavier.q) > 1e-6


@given(beam=beams(supports=[s for s in SUPPORTS if not s.endswith("-free")], damping=True),
       alpha=st.floats(0.05, 1.5), lead=log_uniform(1e2, 1e6),
       trail=log_uniform(1e2, 1e6), j=st.integers(1, 20), modes=st.integers(1, 8), xi=st.floats(0.0, 1.0))
@SOME
def test_two_moving_forces_superpose(beam, alpha, lead, trail, j, modes, xi):
    speed, length = speed_of(beam, alpha), beam.length
    gap = j * length / 20
    pair = simulate(build_system(beam, [MovingForce(lead), MovingForce(trail, offset=gap)], Motion(speed),
                                 modes=modes), steps=20 + j)
    first = simulate(build_system(beam, MovingForce(lead), Motion(speed, after_exit=gap / speed), modes=modes),
                     steps=20)
    second = simulate(build_system(beam, MovingForce(trail, offset=gap), Motion(speed), modes=modes), steps=20 + j)

    assert first.n_samples == second.n_samples == pair.n_samples == 21 + j
    assert np.allclose(first.time, pair.time, rtol=1e-14, atol=0)
    assert np.array_equal(second.time, pair.time)
    xs = [xi * length, 0.5 * length]
    for a, b, c in zip(fields(first, xs), fields(second, xs), fields(pair, xs)):
        assert relative_error(a + b, c) < 1e-10
    assert np.allclose(pair.wheel_position(1), pair.wheel_position(0) - gap, rtol=0, atol=1e-12 * length)
