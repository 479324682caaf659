"""Mirror symmetry: a beam crossed left to right is the mirror image of its mirrored beam crossed right to left.

What holds exactly. Reflect the beam, x -> L - x: the supports swap ends (fixed-free <->
free-fixed, fixed-pinned <-> pinned-fixed; pinned-pinned and fixed-fixed map to
themselves), the mode shapes map to phi'_n(x) = +-phi_n(L - x) with the same beta_n, and
a wheel at X(t) maps to one at L - X(t) moving the other way with the same speed and
acceleration. The equations of motion of the two problems are the same equations
(q'_n = +-q_n), with the same initial rest state, so for all t

    v_S(x, t) = v_S'(L - x, t),    M_S(x, t) = M_S'(L - x, t),    F_S(t) = F_S'(t)

with S' the mirrored supports, for a moving force, a local-inertia or a full (convective)
moving mass, with damping, braking or accelerating, and in free vibration after exit. It
is *not* true that a symmetric beam crossed left to right gives v(x, t) = v(L - x, T - t):
the transient depends on the direction of time (the beam starts at rest). symbeam moves
vehicles left to right only; the right-to-left run is built here from the public coupling
(``property_helpers.right_to_left``), so the test also checks the AD-derived convective
terms with a negative velocity.

Tolerance 1e-10 relative to the largest value: both sides solve the same equations with
separately computed roots and coefficients of the mirrored modes (each to about 1e-14)
and round-off over <= 100 steps; observed differences are 1e-15 to 2e-14.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from property_helpers import MIRROR, SOME, beams, first_frequency, relative_error, right_to_left, speed_of

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate


@st.composite
def vehicles(draw, beam: Beam):
    kind = draw(st.sampled_from(["force", "local", "full"]))
    if kind == "force":
        return MovingForce(draw(st.floats(1e2, 1e6)))
    return MovingMass(draw(st.floats(0.05, 2.0)) * beam.mass, kind)


@given(data=st.data())
@SOME
def test_mirrored_beam_crossed_the_other_way(data):
    beam = data.draw(beams(damping=True), label="beam")
    vehicle = data.draw(vehicles(beam), label="vehicle")
    speed = speed_of(beam, data.draw(st.floats(0.05, 1.0), label="alpha"))
    # from braking to half the entry speed at exit (c^2 + 2 a L = c^2 / 4) to accelerating
    acceleration = data.draw(st.floats(-0.375, 0.5), label="a L / c^2") * speed**2 / beam.length
    period = 2 * np.pi / first_frequency(beam)
    motion = Motion(speed, acceleration, after_exit=data.draw(st.floats(0.0, 1.0), label="after / period") * period)
    modes = data.draw(st.integers(2, 10), label="modes")
    steps = data.draw(st.integers(10, 60), label="steps")
    mirrored_beam = Beam(beam.length, beam.youngs_modulus, beam.second_moment, beam.mass_per_length,
                         MIRROR[beam.supports], beam.damping_ratio)

    forward = simulate(build_system(beam, vehicle, motion, modes=modes), steps=steps)
    backward = simulate(right_to_left(build_system(mirrored_beam, vehicle, motion, modes=modes)), steps=steps)

    assert np.array_equal(forward.time, backward.time)
    xs = beam.length * np.array([0.0, data.draw(st.floats(0.0, 1.0), label="x / L"), 0.5, 1.0])
    v_f = np.array([forward.deflection(x) for x in xs])
    v_b = np.array([backward.deflection(beam.length - x) for x in xs])
    assert relative_error(v_f, v_b) < 1e-10
    m_f = np.array([forward.bending_moment(x) for x in xs])
    m_b = np.array([backward.bending_moment(beam.length - x) for x in xs])
    assert relative_error(m_f, m_b) < 1e-10
    assert relative_error(forward.contact_force(), backward.contact_force()) < 1e-10
    assert np.abs(v_f).max() > 0  # not vacuous
