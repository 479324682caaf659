"""The paper's "similarity of forms" (Bowe & Mullarkey 2008, Eq. 20 vs Eq. 33) as a property of the code.

symbeam writes the moving-mass terms once (:mod:`symbeam.coupling`) and derives M, C, K, f
by AD for whatever basis it is given. This file checks, with the Hermite functions written
out here (independently of :mod:`symbeam.basis.fe`), that for the finite element basis the
derived matrices minus the structural ones are the paper's Eq. 33 element terms

    Mw U U^T (mass),  2 Mw c U U'^T (damping),  Mw c^2 U U''^T + Mw a U U'^T (stiffness),
    -Mw g U (force; -P U for a moving force),

with U at the wheel's local position in the element under it and zero on every other DOF;
and that the modal and finite element systems differ only in the structural stiffness:
both have M_s = integral m phi phi^T dx and the same wheel terms in their own phi, while
K_s is integral EI U'' U''^T dx for the elements and EI L diag(alpha^4) (from phi'''' =
alpha^4 phi) for the modes, the two being equal in value for the modes.

Tolerances: both sides are a few dozen operations on the same numbers, so they agree to a
few eps of the entry scale; 1e-12 of the largest entry leaves a wide margin, while a wrong
term (a missing factor 2, c instead of c^2, a wrong element) is an O(1) difference.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system
from symbeam.basis import BeamSymbols
from symbeam.basis.fe import FiniteElementBasis, Spring
from symbeam.basis.modal import ModalBasis

RELATIVE = 1e-12
BEAM = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")


def hermite(r, l):
    """U, U', U'' (x-derivatives) of an element of length l at r = s / l."""
    u = np.array([1 - 3 * r**2 + 2 * r**3, l * (r - 2 * r**2 + r**3), 3 * r**2 - 2 * r**3, l * (r**3 - r**2)])
    du = np.array([(-6 * r + 6 * r**2) / l, 1 - 4 * r + 3 * r**2, (6 * r - 6 * r**2) / l, 3 * r**2 - 2 * r])
    d2u = np.array([(-6 + 12 * r) / l**2, (-4 + 6 * r) / l, (6 - 12 * r) / l**2, (6 * r - 2) / l])
    return u, du, d2u


def axle(variant: str, load: float):
    return MovingForce(load) if variant == "force" else MovingMass(load, inertia=variant)


def random_state(rng, length):
    """Parameters (speed c0, acceleration a), a time t and the wheel's X(t) and c(t) on the beam."""
    c0, a = rng.uniform(1, 80), rng.uniform(-20, 20)
    x = rng.uniform(0.02, 0.98) * length
    t = 2 * x / (c0 + np.sqrt(c0**2 + 2 * a * x))  # X(t) = c0 t + a t^2 / 2 = x
    return c0, a, t, x, c0 + a * t


def wheel_terms(variant, load, g, c, a, u, du, d2u):
    """Eq. 33 terms (M, C, K, f) from the shape values at the wheel."""
    if variant == "force":
        zero = np.zeros((len(u), len(u)))
        return zero, zero, zero, -load * u
    m = load * np.outer(u, u)
    if variant == "local":
        zero = np.zeros_like(m)
        return m, zero, zero, -load * g * u
    return m, 2 * load * c * np.outer(u, du), load * (c**2 * np.outer(u, d2u) + a * np.outer(u, du)), -load * g * u


def structural(basis, system, p):
    sym = dict(zip(system.parameter_names, p))
    values = [sym[n] for n in ("length", "youngs_modulus", "second_moment", "mass_per_length", "damping_ratio")]
    s = ca.SX.sym("s", 5)
    beam = BeamSymbols(*ca.vertsplit(s))
    f = ca.Function("s", [s], [basis.mass(beam), basis.damping(beam), basis.stiffness(beam)])
    return [np.array(ca.densify(o)) for o in f(values)]


def coupling_part(system, basis, t, p):
    """Derived (M, C, K, f) minus the structural (M_s, C_s, K_s, 0)."""
    m, c, k, f = (np.array(ca.densify(o)) for o in system.matrices(t, p))
    ms, cs, ks = structural(basis, system, p)
    return m - ms, c - cs, k - ks, f.ravel()


def assert_close(got, want):
    scale = max(np.max(np.abs(want)), np.max(np.abs(got)), 1e-300)
    assert np.max(np.abs(got - want)) <= RELATIVE * scale


@pytest.mark.parametrize("variant", ["force", "local", "full"])
@pytest.mark.parametrize("seed", range(4))
def test_one_element_gives_the_papers_eq33(variant, seed):
    """One element on two end springs: all four DOFs free, so U is the whole element vector."""
    rng = np.random.default_rng(seed)
    length = rng.uniform(2, 20)
    beam = Beam(length, 2e11, 1e-4, 80.0)
    basis = FiniteElementBasis(beam, 1, supports=(), springs=[Spring(0.0, 1e7, 3e5), Spring(length, 2e7)])
    c0, a, t, x, c = random_state(rng, length)
    load, g = rng.uniform(100, 5000), 9.81
    system = build_system(beam, axle(variant, load), Motion(c0, max(a, 0.0)), basis=basis)
    p = system.parameters(speed=c0, acceleration=a)
    got = coupling_part(system, basis, t, p)
    want = wheel_terms(variant, load, g, c, a, *hermite(x / length, length))
    for gm, wm in zip(got, want):
        assert_close(gm, wm)


@pytest.mark.parametrize("seed", range(4))
def test_wheel_terms_sit_on_the_element_under_the_wheel_only(seed):
    rng = np.random.default_rng(10 + seed)
    basis = FiniteElementBasis(BEAM, 7)
    c0, a, t, x, c = random_state(rng, BEAM.length)
    system = build_system(BEAM, MovingMass(2629.0), Motion(c0, max(a, 0.0)), basis=basis)
    p = system.parameters(speed=c0, acceleration=a)
    got = coupling_part(system, basis, t, p)
    nodes = basis.node_coordinates()
    e = int(np.searchsorted(nodes, x, side="right") - 1)
    l = nodes[e + 1] - nodes[e]
    local = wheel_terms("full", 2629.0, 9.81, c, a, *hermite((x - nodes[e]) / l, l))
    # scatter into the global free DOFs of element e (the clamped node's DOFs are not in q)
    dofs = [basis.dof_index[e, 0], basis.dof_index[e, 1], basis.dof_index[e + 1, 0], basis.dof_index[e + 1, 1]]
    keep = [i for i, d in enumerate(dofs) if d >= 0]
    rows = [dofs[i] for i in keep]
    want = []
    for term in local:
        full = np.zeros((basis.n_dof,) * term.ndim)
        if term.ndim == 2:
            full[np.ix_(rows, rows)] = term[np.ix_(keep, keep)]
        else:
            full[rows] = term[keep]
        want.append(full)
    for gm, wm in zip(got, want):
        assert_close(gm, wm)


def _shape_values(basis, beam_values, x):
    s = ca.SX.sym("s", 5)
    xs = ca.SX.sym("x")
    u = basis.shapes(xs, BeamSymbols(*ca.vertsplit(s)))
    du = ca.jacobian(u, xs)
    f = ca.Function("u", [xs, s], [u, du, ca.jacobian(du, xs)])
    return [np.array(o).ravel() for o in f(x, beam_values)]


def _integral(basis, beam, integrand, panels):
    """integral_0^L integrand(x) dx by 6-point Gauss-Legendre on ``panels`` equal panels."""
    values = [beam.length, beam.youngs_modulus, beam.second_moment, beam.mass_per_length, 0.0]
    gx, gw = np.polynomial.legendre.leggauss(6)
    edges = np.linspace(0, beam.length, panels + 1)
    total = 0
    for a, b in zip(edges[:-1], edges[1:]):
        for xg, wg in zip(0.5 * (a + b) + 0.5 * (b - a) * gx, 0.5 * (b - a) * gw):
            total = total + wg * integrand(*_shape_values(basis, values, xg))
    return total


@pytest.mark.parametrize("name", ["modal", "fe"])
def test_modal_and_fe_systems_differ_only_in_the_structural_stiffness(name):
    basis = ModalBasis("fixed-free", 4) if name == "modal" else FiniteElementBasis(BEAM, 4)
    m, ei = BEAM.mass_per_length, BEAM.flexural_rigidity
    rng = np.random.default_rng(1)
    c0, a, t, x, c = random_state(rng, BEAM.length)
    system = build_system(BEAM, MovingMass(2629.0), Motion(c0, max(a, 0.0)), basis=basis)
    p = system.parameters(speed=c0, acceleration=a)
    # the wheel's terms: one expression of the basis's own phi, phi', phi'' for both
    values = [BEAM.length, BEAM.youngs_modulus, BEAM.second_moment, m, 0.0]
    for gm, wm in zip(coupling_part(system, basis, t, p), wheel_terms("full", 2629.0, 9.81, c, a,
                                                                       *_shape_values(basis, values, x))):
        assert_close(gm, wm)
    ms, _, ks = structural(basis, system, p)
    # mass: integral m phi phi^T dx for both (panels on the element nodes for the FE basis;
    # 6-point Gauss is exact for its degree-6 integrand, and accurate to ~1e-14 for 4 modes)
    mass = _integral(basis, BEAM, lambda u, du, d2u: m * np.outer(u, u), 4 if name == "fe" else 16)
    assert_close(ms, mass)
    stiffness = _integral(basis, BEAM, lambda u, du, d2u: ei * np.outer(d2u, d2u), 4 if name == "fe" else 16)
    if name == "fe":  # the element stiffness IS integral EI U'' U''^T
        assert_close(ks, stiffness)
    else:  # the modal stiffness is EI L diag(alpha^4): the same value, by phi'''' = alpha^4 phi
        alpha4 = (basis.betas / BEAM.length) ** 4
        assert_close(ks, np.diag(ei * BEAM.length * alpha4))
        assert np.max(np.abs(stiffness - ks)) <= 1e-9 * np.max(np.abs(ks))
