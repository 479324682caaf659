"""The finite element basis against closed forms, the analytic modes and itself under refinement.

- Static deflections under a point load (simply supported mid-span P L^3 / 48 EI, cantilever
  tip P L^3 / 3 EI, a two-span continuous beam, spring supports, two segments): Hermite
  elements reproduce the exact Euler-Bernoulli solution at the nodes (its pieces between
  loads and supports are cubics), so these hold to rounding.
- Static convergence: with the load inside an element the nodal values stay exact and the
  deflection under the load is the Hermite interpolant of the exact one; its error is
  P h^3 / (192 EI) at the element's midpoint, order 3 in the element count.
- Natural frequencies converge to the analytic ones (:mod:`symbeam.basis.modal`) from above
  (Rayleigh-Ritz), with order 4 in the element count.
- Dynamics (the paper's fixed-free cantilever at 50.8 m/s, 500 Newmark steps): the free-end
  deflection history converges with order 4 under a moving force and order 2 under the full
  moving mass (whose c^2 U'' term carries the O(h^2) error of a second derivative); 40
  elements agree with 24 analytic modes within the bound those orders give.
- A wheel exactly on a node: results do not depend on floating-point noise in X(t).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import scipy.sparse.linalg

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.basis import BeamSymbols
from symbeam.basis.fe import FiniteElementBasis, Segment, Spring, Support, span_supports
from symbeam.basis.modal import ModalBasis

# The paper's cantilever (Akin & Mofid's beam) and wheel
CANTILEVER = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
WHEEL_MASS = 2629.0
SPEED = 50.8
LOAD = 25.79e3  # N, Fig. 5


def static_deflection(basis: FiniteElementBasis, beam: Beam, load_at: float, points, load: float = 1e4):
    """v(x) (m, upward) at ``points`` under a downward point load (N) at ``load_at`` (m)."""
    s = ca.SX.sym("s", 5)
    x = ca.SX.sym("x")
    shapes = ca.Function("u", [x, s], [basis.shapes(x, BeamSymbols(*ca.vertsplit(s)))])
    values = [beam.length, beam.youngs_modulus, beam.second_moment, beam.mass_per_length, 0.0]
    _, k = basis.numeric_matrices(beam)
    q = scipy.sparse.linalg.spsolve(k.tocsc(), -load * np.array(shapes(load_at, values)).ravel())
    return np.array([float(np.array(shapes(xp, values)).ravel() @ q) for xp in points])


# --------------------------------------------------------------------------------------
# Static closed forms (exact at nodes)
# --------------------------------------------------------------------------------------

EXACT = 1e-11  # relative: rounding in a sparse solve of a few hundred DOFs


def test_simply_supported_mid_span_and_cantilever_tip():
    beam = Beam(25.0, 2.87e9, 2.9, 2303.0, "pinned-pinned")
    p, ei, length = 1e4, beam.flexural_rigidity, beam.length
    for n in (2, 4, 10):
        v = static_deflection(FiniteElementBasis(beam, n), beam, length / 2, [length / 2], p)[0]
        assert v == pytest.approx(-p * length**3 / (48 * ei), rel=EXACT)
    ei, length = CANTILEVER.flexural_rigidity, CANTILEVER.length
    for n in (1, 3):
        v = static_deflection(FiniteElementBasis(CANTILEVER, n), CANTILEVER, length, [length], p)[0]
        assert v == pytest.approx(-p * length**3 / (3 * ei), rel=EXACT)


def test_nodal_deflections_are_exact_for_a_load_between_nodes():
    beam = Beam(25.0, 2.87e9, 2.9, 2303.0, "pinned-pinned")
    length, ei, p = beam.length, beam.flexural_rigidity, 1e4
    a = 0.3 * length
    b = length - a
    basis = FiniteElementBasis(beam, 4)
    nodes = basis.node_coordinates()[1:-1]
    v = static_deflection(basis, beam, a, nodes, p)

    def exact(x):  # simply supported, load P at a
        if x <= a:
            return -p * b * x * (length**2 - b**2 - x**2) / (6 * ei * length)
        return -p * a * (length - x) * (length**2 - a**2 - (length - x) ** 2) / (6 * ei * length)
    assert v == pytest.approx([exact(x) for x in nodes], rel=EXACT)


def test_two_span_continuous_beam():
    """Two equal spans l, load at mid-span of the first: M_B = -3 P l / 32, v = -23 P l^3 / (1536 EI)."""
    span = 20.0
    beam = Beam(2 * span, 3.5e10, 1.2, 8000.0)
    for n in (4, 12):
        basis = FiniteElementBasis(beam, n, supports=span_supports([span, span]))
        v = static_deflection(basis, beam, span / 2, [span / 2], 1e5)[0]
        assert v == pytest.approx(-23 * 1e5 * span**3 / (1536 * beam.flexural_rigidity), rel=EXACT)


def test_spring_supports_and_segments():
    beam = Beam(6.0, 2e11, 8e-5, 60.0, "fixed-free")
    length, ei, p = beam.length, beam.flexural_rigidity, 5e3
    k = 2.0 * 3 * ei / length**3
    # clamped at 0, translational spring at the loaded tip: the two stiffnesses add
    basis = FiniteElementBasis(beam, 3, springs=[Spring(length, k)])
    assert static_deflection(basis, beam, length, [length], p)[0] == pytest.approx(-p / (k + 3 * ei / length**3),
                                                                                  rel=EXACT)
    # pinned at 0 with a rotational spring k_r, free tip: cantilever plus rigid rotation
    kr = 4 * ei / length
    basis = FiniteElementBasis(beam, 2, supports=[Support(0.0, "pinned")], springs=[Spring(0.0, 0.0, kr)])
    want = -(p * length**3 / (3 * ei) + p * length**2 / kr)
    assert static_deflection(basis, beam, length, [length], p)[0] == pytest.approx(want, rel=EXACT)
    # cantilever of two segments (EI1 = 3 EI on [0, a]): tip deflection by the unit-load integral
    a = 2.5
    basis = FiniteElementBasis(beam, 5, segments=[Segment(0.0, a, 3.0, 1.0)])
    want = -(p / (3 * 3 * ei) * (length**3 - (length - a) ** 3) + p / (3 * ei) * (length - a) ** 3)
    assert static_deflection(basis, beam, length, [length], p)[0] == pytest.approx(want, rel=EXACT)


# --------------------------------------------------------------------------------------
# Observed orders
# --------------------------------------------------------------------------------------


def observed_orders(errors: dict[int, float]) -> list[float]:
    ns = sorted(errors)
    return [float(np.log(errors[a] / errors[b]) / np.log(b / a)) for a, b in zip(ns[:-1], ns[1:])]


def test_static_deflection_under_a_load_inside_an_element_converges_with_order_three():
    """Load at L/2 of the cantilever with 3, 9, 27, 81 elements: always at an element's midpoint."""
    length, ei, p = CANTILEVER.length, CANTILEVER.flexural_rigidity, 1e4
    a = length / 2
    exact = -p * a**3 / (3 * ei)  # cantilever, v(a) under P at a
    errors = {}
    for n in (3, 9, 27, 81):
        v = static_deflection(FiniteElementBasis(CANTILEVER, n), CANTILEVER, a, [a], p)[0]
        errors[n] = abs(v - exact)
        # the error is the Hermite interpolation error of P <x - a>^3_+ / (6 EI): P h^3 / (192 EI);
        # rounding in v (~1e-11 m here) is 1e-3 of it at 81 elements, 2e-5 at 27
        h = length / n
        assert errors[n] == pytest.approx(p * h**3 / (192 * ei), rel=1e-4 if n < 81 else 1e-2)
    assert observed_orders(errors) == pytest.approx([3.0, 3.0, 3.0], abs=0.01)


def test_frequencies_converge_from_above_with_order_four():
    analytic = ModalBasis("fixed-free", 3).natural_frequencies(CANTILEVER)
    errors = {n: FiniteElementBasis(CANTILEVER, n).natural_frequencies(count=3) / analytic - 1 for n in (8, 16, 32)}
    assert all(np.all(e > 0) for e in errors.values())  # consistent mass: an upper bound
    for mode in range(3):
        orders = observed_orders({n: e[mode] for n, e in errors.items()})
        # asymptotically 4 (eigenvalue error O(h^(2(p+1-m))), p = 3, m = 2); mode 3 with
        # 8 elements is still approaching it (3.94 observed)
        assert orders == pytest.approx([4.0, 4.0], abs=0.1)


def free_end_history(vehicle, basis) -> np.ndarray:
    system = build_system(CANTILEVER, vehicle, Motion(SPEED), basis=basis)
    return simulate(system, steps=500).deflection(CANTILEVER.length)


@pytest.fixture(scope="module")
def moving_force_histories():
    return {n: free_end_history(MovingForce(LOAD), FiniteElementBasis(CANTILEVER, n)) for n in (10, 20, 40, 80)}


@pytest.fixture(scope="module")
def moving_mass_histories():
    return {n: free_end_history(MovingMass(WHEEL_MASS), FiniteElementBasis(CANTILEVER, n)) for n in (5, 10, 20, 40)}


def test_moving_force_deflection_converges_with_order_four(moving_force_histories):
    h = moving_force_histories
    errors = {n: np.max(np.abs(h[n] - h[80])) for n in (10, 20, 40)}
    # observed 3.87 and 3.84 (the 80-element reference, 1/16 of the 40-element error,
    # lowers the last one); a moving force has no U'' term, so the O(h^4) of the modes shows
    assert observed_orders(errors) == pytest.approx([4.0, 4.0], abs=0.35)
    assert np.max(np.abs(h[80])) > 0.35  # Fig. 5a: the free end reaches about -0.4 m


def test_moving_mass_deflection_converges_with_order_two(moving_mass_histories):
    h = moving_mass_histories
    errors = {n: np.max(np.abs(h[n] - h[40])) for n in (5, 10, 20)}
    # the full model's c^2 Mw U U''^T term: U'' is O(h^2) accurate, and so is the response
    orders = observed_orders(errors)
    assert orders == pytest.approx([2.0, 2.0], abs=0.45)


def test_forty_elements_agree_with_twenty_four_modes_on_the_full_moving_mass(moving_mass_histories):
    modal = {k: free_end_history(MovingMass(WHEEL_MASS), ModalBasis("fixed-free", k)) for k in (24, 48)}
    fe40 = moving_mass_histories[40]
    # Each side's error from its own observed convergence: the FE error is order 2 in the
    # element count, so e40 ~ |fe20 - fe40| / 3 (observed 5.8e-6 m); the 24-mode error is
    # about |modal24 - modal48| (observed 6.5e-6 m; 12 -> 24 modes gains a factor 5.4, so
    # the 48-mode error is a fifth of it). Both run the same 500 Newmark steps, so the
    # time discretisation is common to the two and largely cancels. Margin 1.5.
    e_fe = np.max(np.abs(moving_mass_histories[20] - fe40)) / 3
    e_modal = np.max(np.abs(modal[24] - modal[48]))
    difference = np.max(np.abs(fe40 - modal[24]))  # observed 8.2e-6 m of a 0.058 m peak
    assert difference <= 1.5 * (e_fe + e_modal)
    assert difference <= 3e-4 * np.max(np.abs(modal[24]))
    # and the two converge to one answer: 48 modes are closer to 40 elements (observed 2.1e-6 m)
    assert np.max(np.abs(fe40 - modal[48])) < 0.5 * difference


# --------------------------------------------------------------------------------------
# Wheel on a node
# --------------------------------------------------------------------------------------


def test_wheel_on_nodes_is_insensitive_to_rounding_in_its_position():
    """10 elements, 500 steps: every 50th step puts the wheel on a node, up to rounding.

    Perturbing L by a few eps moves those positions by ~1e-15 m to either side of the node;
    the element is chosen with a tolerance, so the response moves by rounding only. (Without
    the tolerance the contact force jumps by ~1 N and the deflection by ~2e-7 m.)
    """
    basis = FiniteElementBasis(CANTILEVER, 10)
    system = build_system(CANTILEVER, MovingMass(WHEEL_MASS), Motion(SPEED), basis=basis)
    reference = simulate(system)
    for eps in (1e-15, -2e-15, 1e-14):
        run = simulate(system, params=system.parameters(length=CANTILEVER.length * (1 + eps)))
        assert np.max(np.abs(run.deflection(CANTILEVER.length) - reference.deflection(CANTILEVER.length))) < 1e-12
        assert np.max(np.abs(run.contact_force() - reference.contact_force())) < 1e-9 * WHEEL_MASS * 9.81
