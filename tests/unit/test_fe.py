"""Checks of the Hermite finite element basis (symbeam.basis.fe) and of the modes computed from it
(symbeam.basis.fe_modal), against references built in this file:

- element matrices against the textbook closed forms m l/420 [...] and EI/l^3 [...];
- assembly against the beam's total mass (rigid translation), the rigid-body null space of
  the beam stiffness, and the band structure;
- the global shape functions against Hermite cubics written out here, their continuity at
  nodes, the deterministic choice of element on a node and its insensitivity to noise;
- the banded solve against a dense NumPy solve; Rayleigh damping against its definition;
- bad layouts against InputError;
- the modes from the FE eigenproblem against the analytic modes (frequencies, shapes,
  normalisation integral phi^2 dx = L).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symbeam.basis import BeamSymbols
from symbeam.basis.fe import (
    NODE_TOLERANCE,
    FiniteElementBasis,
    Segment,
    Spring,
    Support,
    closed_form_element_matrices,
    element_matrices,
    span_supports,
)
from symbeam.basis.fe_modal import FiniteElementModalBasis
from symbeam.basis.modal import ModalBasis, mode_values
from symbeam.beam import Beam
from symbeam.errors import InputError

EPS = np.finfo(float).eps
CANTILEVER = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")


def _hermite(r, l):
    """Hermite cubics and their first two s-derivatives at r = s / l, written out independently."""
    u = np.array([1 - 3 * r**2 + 2 * r**3, l * (r - 2 * r**2 + r**3), 3 * r**2 - 2 * r**3, l * (r**3 - r**2)])
    du = np.array([(-6 * r + 6 * r**2) / l, 1 - 4 * r + 3 * r**2, (6 * r - 6 * r**2) / l, 3 * r**2 - 2 * r])
    d2u = np.array([(-6 + 12 * r) / l**2, (-4 + 6 * r) / l, (6 - 12 * r) / l**2, (6 * r - 2) / l])
    return u, du, d2u


def _beam_values(beam: Beam) -> list[float]:
    return [beam.length, beam.youngs_modulus, beam.second_moment, beam.mass_per_length, beam.damping_ratio]


def _symbols():
    p = ca.SX.sym("p", 5)
    return p, BeamSymbols(*ca.vertsplit(p))


def _shape_function(basis):
    """x, beam values -> (U, U', U'') as NumPy arrays."""
    p, beam = _symbols()
    x = ca.SX.sym("x")
    u = basis.shapes(x, beam)
    du = ca.jacobian(u, x)
    f = ca.Function("u", [x, p], [u, du, ca.jacobian(du, x)])

    def evaluate(xv, beam_numeric):
        return tuple(np.array(o).ravel() for o in f(xv, _beam_values(beam_numeric)))
    return evaluate


def _matrices(basis, beam: Beam):
    p, sym = _symbols()
    f = ca.Function("mck", [p], [basis.mass(sym), basis.damping(sym), basis.stiffness(sym)])
    return tuple(np.array(ca.densify(o)) for o in f(_beam_values(beam)))


# --------------------------------------------------------------------------------------
# Element
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_element_matrices_equal_closed_forms(seed):
    rng = np.random.default_rng(seed)
    l, m, ei = rng.uniform(0.01, 10), rng.uniform(1, 1e4), rng.uniform(1e3, 1e9)
    m_e, k_e = (np.array(a) for a in element_matrices(l, m, ei))
    m_ref, k_ref = closed_form_element_matrices(l, m, ei)
    # Gauss quadrature (4 points) is exact for these polynomials: only rounding remains,
    # a few eps of the largest entry
    assert np.max(np.abs(m_e - m_ref)) <= 16 * EPS * np.max(np.abs(m_ref))
    assert np.max(np.abs(k_e - k_ref)) <= 16 * EPS * np.max(np.abs(k_ref))
    assert np.array_equal(m_e, m_e.T) or np.max(np.abs(m_e - m_e.T)) <= 4 * EPS * np.max(np.abs(m_ref))


def test_element_matrices_are_symbolic_in_length_mass_and_rigidity():
    l, m, ei = ca.SX.sym("l"), ca.SX.sym("m"), ca.SX.sym("ei")
    m_e, k_e = element_matrices(l, m, ei)
    f = ca.Function("e", [l, m, ei], [m_e, k_e])
    for values in ((0.3, 2.0, 5.0), (4.0, 700.0, 3e7)):
        m_ref, k_ref = closed_form_element_matrices(*values)
        m_e, k_e = (np.array(o) for o in f(*values))
        assert np.max(np.abs(m_e - m_ref)) <= 16 * EPS * np.max(np.abs(m_ref))
        assert np.max(np.abs(k_e - k_ref)) <= 16 * EPS * np.max(np.abs(k_ref))


# --------------------------------------------------------------------------------------
# Assembly
# --------------------------------------------------------------------------------------


def _floating_beam(n=7):
    """A beam on two end springs, with segments: every DOF free, no rigid constraint."""
    beam = Beam(12.0, 3e10, 0.2, 900.0)
    return beam, FiniteElementBasis(beam, n, supports=(), springs=[Spring(0.0, 1e6), Spring(12.0, 2e6, 5e5)],
                                    segments=[Segment(2.0, 5.0, 3.0, 2.0), Segment(9.0, 12.0, 0.5, 1.5)])


def test_assembled_mass_gives_total_mass_and_stiffness_annihilates_rigid_motions():
    beam, basis = _floating_beam()
    assert basis.n_dof == 2 * (basis.n_elements + 1)
    m, _, k = _matrices(basis, beam)
    nodes = basis.node_coordinates()
    translation = np.zeros(basis.n_dof)
    translation[0::2] = 1.0
    rotation = np.zeros(basis.n_dof)  # v = x - L/2, theta = 1
    rotation[0::2] = nodes - beam.length / 2
    rotation[1::2] = 1.0
    total = beam.mass_per_length * (12.0 + 3.0 * (2.0 - 1.0) + 3.0 * (1.5 - 1.0))
    assert translation @ m @ translation == pytest.approx(total, rel=1e-13)
    # the beam's own stiffness has no strain energy in a rigid motion: only the springs react
    springs = np.zeros(basis.n_dof)
    springs[0], springs[-2], springs[-1] = 1e6, 2e6, 5e5
    for rigid in (translation, rotation):
        assert np.allclose(k @ rigid, springs * rigid, rtol=0, atol=1e-9 * np.max(np.abs(k)))
    assert np.allclose(m, m.T, rtol=0, atol=1e-12 * np.max(m)) and np.allclose(k, k.T, rtol=0,
                                                                                 atol=1e-12 * np.max(k))


def test_assembly_sums_the_closed_form_element_matrices():
    beam, basis = _floating_beam()
    m, _, k = _matrices(basis, beam)
    nodes = basis.node_coordinates()
    m_want, k_want = np.zeros_like(m), np.zeros_like(k)
    for e in range(basis.n_elements):
        me, ke = closed_form_element_matrices(nodes[e + 1] - nodes[e], beam.mass_per_length * basis.mass_factors[e],
                                              beam.flexural_rigidity * basis.rigidity_factors[e])
        m_want[2 * e:2 * e + 4, 2 * e:2 * e + 4] += me
        k_want[2 * e:2 * e + 4, 2 * e:2 * e + 4] += ke
    k_want[0, 0] += 1e6
    k_want[-2, -2] += 2e6
    k_want[-1, -1] += 5e5
    assert len(set(np.round(np.diff(nodes), 9))) > 1  # elements of several lengths
    assert np.max(np.abs(m - m_want)) <= 1e-13 * np.max(np.abs(m_want))
    assert np.max(np.abs(k - k_want)) <= 1e-13 * np.max(np.abs(k_want))


def test_matrices_are_banded_and_supports_remove_dofs():
    basis = FiniteElementBasis(CANTILEVER, 12)
    assert basis.n_dof == 2 * 12  # the clamped node's two DOFs removed
    assert basis.bandwidth == 3
    rows, cols = np.nonzero(_matrices(basis, CANTILEVER)[2])
    assert np.max(np.abs(rows - cols)) == 3
    two_span = FiniteElementBasis(Beam(40.0, 3e10, 2.0, 1e4), 8, supports=span_supports([20.0, 20.0]))
    assert two_span.n_dof == 2 * 9 - 3  # three pinned supports remove three deflections


def test_mesh_puts_supports_springs_and_segment_ends_on_nodes():
    beam = Beam(30.0, 3e10, 2.0, 1e4)
    basis = FiniteElementBasis(beam, 17, supports=[(0.0, "pinned"), (11.0, "pinned"), (30.0, "fixed")],
                               springs=[(23.5, 1e7, 0.0)], segments=[(4.0, 7.25, 2.0, 1.0)])
    nodes = basis.node_coordinates()
    assert len(nodes) == 18
    for x in (0.0, 4.0, 7.25, 11.0, 23.5, 30.0):
        assert np.min(np.abs(nodes - x)) <= 1e-12 * beam.length
    assert np.all(np.diff(nodes) > 0)
    # elements go where the intervals are long: none is more than 2.5 times another here
    widths = np.diff(nodes)
    assert widths.max() / widths.min() < 2.5


def test_two_equal_spans_get_a_uniform_mesh():
    basis = FiniteElementBasis(Beam(40.0, 3e10, 2.0, 1e4), 20, supports=span_supports([20.0, 20.0]))
    assert len(set(basis.element_lengths.tolist())) == 1


# --------------------------------------------------------------------------------------
# Shape functions
# --------------------------------------------------------------------------------------


def test_shapes_are_hermite_cubics_of_the_element_under_x():
    beam = Beam(9.0, 2e11, 1e-4, 50.0, "pinned-pinned")
    basis = FiniteElementBasis(beam, 6, segments=[(0.0, 2.0, 2.0, 1.0)])  # elements of 1 m and 1.75 m
    assert len(set(np.round(basis.element_lengths * beam.length, 12))) == 2
    shapes = _shape_function(basis)
    nodes = basis.node_coordinates()
    rng = np.random.default_rng(3)
    for x in rng.uniform(0, beam.length, 20):
        e = int(np.searchsorted(nodes, x, side="right") - 1)
        l = nodes[e + 1] - nodes[e]
        ref = _hermite((x - nodes[e]) / l, l)
        full = [np.zeros(2 * len(nodes)) for _ in range(3)]
        for k in range(3):
            full[k][2 * e:2 * e + 4] = ref[k]
        free = (basis.dof_index.ravel() >= 0)
        for got, want in zip(shapes(x, beam), full):
            assert np.allclose(got, want[free], rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(want))))


def test_shapes_are_continuous_with_slope_at_nodes_and_pick_the_right_element_there():
    basis = FiniteElementBasis(CANTILEVER, 5)
    shapes = _shape_function(basis)
    nodes = basis.node_coordinates()
    l = nodes[1] - nodes[0]
    for i in range(1, 5):
        below, at, above = (shapes(nodes[i] + d, CANTILEVER) for d in (-1e-6 * l, 0.0, 1e-6 * l))
        for k in (0, 1):  # U and U' continuous: a 1e-6 l step changes them by O(1e-6)
            assert np.allclose(below[k], above[k], rtol=0, atol=1e-5 * np.max(np.abs(at[k])))
        # U'' jumps; on the node it is the element on the right's
        assert np.max(np.abs(below[2] - above[2])) > 1 / l**2
        assert np.allclose(at[2], above[2], rtol=0, atol=1e-4 / l**2)
    # the end of the beam belongs to the last element
    u, _, d2u = shapes(CANTILEVER.length, CANTILEVER)
    assert u[-2] == pytest.approx(1.0, abs=1e-14) and np.allclose(d2u[-4:], _hermite(1.0, l)[2][[0, 1, 2, 3]])


@pytest.mark.parametrize("noise", [-1e-14, 1e-14, -3e-12, 2e-12])
def test_wheel_on_a_node_does_not_depend_on_floating_point_noise(noise):
    basis = FiniteElementBasis(CANTILEVER, 10)
    shapes = _shape_function(basis)
    for x in basis.node_coordinates()[1:-1]:
        exact = shapes(x, CANTILEVER)
        noisy = shapes(x + noise * CANTILEVER.length, CANTILEVER)
        # same element: U, U', U'' move by the noise times the next derivative (~ 100 |noise|
        # here, l = 0.76 m), far from the O(10 m^-2) jump of U'' between elements
        for a, b in zip(exact, noisy):
            assert np.allclose(a, b, rtol=0, atol=1e3 * abs(noise) * max(1.0, np.max(np.abs(a))))
    assert NODE_TOLERANCE * CANTILEVER.length > 3e-12 * CANTILEVER.length


def test_shapes_follow_the_symbolic_length():
    """One basis, another length in the parameters: the mesh scales with L."""
    basis = FiniteElementBasis(CANTILEVER, 4)
    shapes = _shape_function(basis)
    longer = Beam(2 * CANTILEVER.length, 2.07e11, 4.58e-5, 46.0, "fixed-free")
    x = 0.37 * CANTILEVER.length
    u1, du1, d2u1 = shapes(x, CANTILEVER)
    u2, du2, d2u2 = shapes(2 * x, longer)
    scale = np.where(basis.dof_kind == 1, 2.0, 1.0)  # rotation shapes carry a length
    assert np.allclose(u2, u1 * scale, rtol=1e-13, atol=1e-15)
    assert np.allclose(d2u2, d2u1 * scale / 4, rtol=1e-12, atol=1e-15)


# --------------------------------------------------------------------------------------
# Solve, damping
# --------------------------------------------------------------------------------------


def test_banded_solve_equals_a_dense_solve():
    beam = Beam(40.0, 3e10, 2.0, 1e4, damping_ratio=0.03)
    basis = FiniteElementBasis(beam, 30, supports=span_supports([15.0, 25.0], ends=("fixed", "pinned")),
                               springs=[(7.0, 1e8, 0.0)], rayleigh=(0.1, 1e-4))
    p, sym = _symbols()
    c = ca.SX.sym("c", 3)
    rhs = ca.SX.sym("r", basis.n_dof, 2)
    f = ca.Function("s", [p, c, rhs], [basis.solve_structural(c[0], c[1], c[2], sym, rhs)])
    m, cm, k = _matrices(basis, beam)
    rng = np.random.default_rng(0)
    for coefs in ((1.0, 0.0, 0.0), (1.0, 1e-3, 2.5e-7), (0.3, 2.0, 1e-2)):
        r = rng.normal(size=(basis.n_dof, 2))
        got = np.array(f(_beam_values(beam), coefs, r))
        want = np.linalg.solve(coefs[0] * m + coefs[1] * cm + coefs[2] * k, r)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))


def test_rayleigh_damping_meets_the_damping_ratio_at_the_reference_frequencies():
    beam = Beam(25.0, 2.87e9, 2.9, 2303.0, "pinned-pinned", damping_ratio=0.02)
    basis = FiniteElementBasis(beam, 24)
    m, c, k = _matrices(basis, beam)
    import scipy.linalg
    w2, vec = scipy.linalg.eigh(k, m)
    omega = np.sqrt(w2)
    ratio = np.einsum("in,ij,jn->n", vec, c, vec) / (2 * omega)
    # defaults: the first two natural frequencies; Rayleigh damping is exact there
    assert basis.damping_frequencies == pytest.approx(tuple(omega[:2]), rel=1e-8)
    assert ratio[:2] == pytest.approx([0.02, 0.02], rel=1e-8)
    # between them it is smaller, above them it grows with omega
    a, b = 2 * 0.02 * omega[0] * omega[1] / (omega[0] + omega[1]), 2 * 0.02 / (omega[0] + omega[1])
    assert ratio[5] == pytest.approx((a / omega[5] + b * omega[5]) / 2, rel=1e-8)
    # explicit coefficients add alpha M + beta K
    extra = FiniteElementBasis(beam, 24, rayleigh=(0.5, 1e-3), damping_frequencies=(10.0, 40.0))
    _, c2, _ = _matrices(extra, beam)
    a2, b2 = 2 * 0.02 * 10 * 40 / 50 + 0.5, 2 * 0.02 / 50 + 1e-3
    assert np.allclose(c2, a2 * m + b2 * k, rtol=1e-12, atol=1e-12 * np.max(np.abs(c2)))


# --------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------

_BEAM = Beam(20.0, 3e10, 1.0, 5e3)


@pytest.mark.parametrize("kwargs, field", [
    (dict(supports=[(0.0, "pinned"), (0.0, "fixed")]), "beam.supports"),
    (dict(supports=[(0.0, "pinned"), (20.5, "pinned")]), "beam.supports.position"),
    (dict(supports=[(-1.0, "pinned"), (20.0, "pinned")]), "beam.supports.position"),
    (dict(supports=[(0.0, "hinge"), (20.0, "pinned")]), "beam.supports.kind"),
    (dict(segments=[(5.0, 5.0, 2.0, 1.0)]), "beam.segments"),
    (dict(segments=[(2.0, 8.0, 2.0, 1.0), (7.0, 9.0, 1.0, 1.0)]), "beam.segments"),
    (dict(segments=[(15.0, 21.0, 2.0, 1.0)]), "beam.segments"),
    (dict(segments=[(1.0, 3.0, 0.0, 1.0)]), "beam.segments.flexural_rigidity_factor"),
    (dict(springs=[(5.0, -1.0, 0.0)]), "beam.springs.translational"),
    (dict(springs=[(5.0, 0.0, 0.0)]), "beam.springs"),
    (dict(springs=[(0.0, 1e6, 0.0)]), "beam.springs"),  # on the pinned support's deflection
    (dict(rayleigh=(-0.1, 0.0)), "beam.rayleigh"),
    (dict(damping_frequencies=(0.0, 3.0)), "beam.damping_frequencies"),
])
def test_bad_layouts_raise_input_error(kwargs, field):
    with pytest.raises(InputError) as info:
        FiniteElementBasis(_BEAM, 10, **kwargs)
    assert info.value.field == field


@pytest.mark.parametrize("supports", [
    [(10.0, "pinned")],  # one pin: the beam rotates about it
    [],  # nothing at all
    [(0.0, "guided"), (20.0, "guided")],  # both ends guided: free translation
])
def test_mechanisms_are_detected_before_any_matrix(supports):
    with pytest.raises(InputError, match="mechanism"):
        FiniteElementBasis(_BEAM, 4, supports=supports)


def test_springs_can_restrain_what_supports_leave_free():
    # a pin and a rotational spring at one point, or two translational springs: stable
    for supports, springs in (([(5.0, "pinned")], [(5.0, 0.0, 1e6)]), ([], [(0.0, 1e6, 0.0), (20.0, 1e6, 0.0)])):
        basis = FiniteElementBasis(_BEAM, 4, supports=supports, springs=springs)
        assert np.min(np.linalg.eigvalsh(_matrices(basis, _BEAM)[2])) > 0
    with pytest.raises(InputError, match="mechanism"):  # one spring alone does not
        FiniteElementBasis(_BEAM, 4, supports=[], springs=[(3.0, 1e6, 0.0)])


def test_bad_element_counts_and_spans():
    with pytest.raises(InputError):
        FiniteElementBasis(_BEAM, 0)
    with pytest.raises(InputError):
        FiniteElementBasis(_BEAM, 2.5)
    with pytest.raises(InputError, match="one element per interval"):
        FiniteElementBasis(_BEAM, 2, supports=span_supports([5.0, 5.0, 10.0]))
    with pytest.raises(InputError):
        span_supports([10.0, 0.0])
    with pytest.raises(InputError):
        span_supports([10.0], interior="free")
    with pytest.raises(InputError):
        FiniteElementBasis(Beam(1.0, 1.0, 1.0, 1.0, "fixed-fixed"), 1)  # no free DOF left
    assert span_supports([3.0, 4.0], ends=("fixed", "free")) == (Support(0.0, "fixed"), Support(3.0, "pinned"))


# --------------------------------------------------------------------------------------
# Modes from the finite element eigenproblem
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("supports", ["fixed-free", "pinned-pinned", "fixed-fixed", "fixed-pinned", "free-fixed"])
def test_fe_modes_agree_with_the_analytic_modes(supports):
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, supports)
    modes = FiniteElementModalBasis(FiniteElementBasis(beam, 120), 6)
    analytic = ModalBasis(supports, 6).natural_frequencies(beam)
    # Hermite elements: omega error ~ (beta_n h / L)^4; mode 6 with 120 elements ~ 5e-7
    assert np.max(np.abs(modes.natural_frequencies() / analytic - 1)) < 1e-6
    assert modes.structure == "diagonal"
    # shapes: same normalisation (integral phi^2 dx = L), so equal up to the sign (which for
    # (anti)symmetric modes hangs on a tie between the largest and the smallest value)
    shapes = _shape_function(modes)
    xi = np.linspace(0, 1, 41)
    fe = np.array([shapes(x * beam.length, beam)[0] for x in xi])
    analytic = mode_values(supports, 6, xi)
    fe = fe * np.sign(np.sum(fe * analytic, axis=0))
    assert np.max(np.abs(fe - analytic)) < 1e-5
    # the FE modes' own convention: largest nodal deflection positive
    deflections = modes.vectors[modes.elements.dof_kind == 0]
    assert np.all(deflections[np.argmax(np.abs(deflections), axis=0), range(6)] > 0)


def test_fe_modes_are_normalised_to_the_modal_convention_with_segments():
    beam = Beam(10.0, 1e9, 1.0, 100.0, "pinned-pinned")
    modes = FiniteElementModalBasis(FiniteElementBasis(beam, 40, segments=[(0.0, 4.0, 3.0, 2.0)]), 4)
    shapes = _shape_function(modes)
    x, w = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(0, 10, 41)
    total = np.zeros((4, 4))
    for a, b in zip(edges[:-1], edges[1:]):
        for xg, wg in zip(0.5 * (a + b) + 0.5 * (b - a) * x, 0.5 * (b - a) * w):
            phi = shapes(xg, beam)[0]
            total += wg * (2.0 if xg < 4 else 1.0) * beam.mass_per_length * np.outer(phi, phi)
    # integral m(x) phi_i phi_j dx = m L delta_ij (quadrature exact for the cubics)
    assert np.allclose(total, beam.mass * np.eye(4), rtol=0, atol=1e-10 * beam.mass)


def test_fe_modes_scale_with_the_beam_symbols_and_are_general_with_springs():
    modes = FiniteElementModalBasis(FiniteElementBasis(CANTILEVER, 30), 3)
    stiffer = Beam(7.62, 4 * 2.07e11, 4.58e-5, 46.0, "fixed-free")
    assert np.allclose(modes.natural_frequencies(stiffer), 2 * modes.natural_frequencies(), rtol=1e-12)
    p, sym = _symbols()
    k = ca.Function("k", [p], [modes.stiffness(sym)])(_beam_values(stiffer))
    assert np.allclose(np.sqrt(np.diag(np.array(k)) / CANTILEVER.mass), 2 * modes.nominal_frequencies, rtol=1e-10)
    sprung = FiniteElementModalBasis(FiniteElementBasis(_BEAM, 20, springs=[(10.0, 1e7, 0.0)]), 3)
    assert sprung.structure == "general"
    k = np.array(ca.Function("k", [p], [sprung.stiffness(sym)])(_beam_values(_BEAM)))
    # at the nominal beam the projection is diagonal: omega_n^2 m L
    assert np.allclose(k, np.diag(sprung.nominal_frequencies**2 * _BEAM.mass), rtol=0, atol=1e-9 * np.max(k))
    with pytest.raises(InputError):
        FiniteElementModalBasis(FiniteElementBasis(_BEAM, 2), 10)


def test_segments_from_absolute_properties_and_numpy_scalars():
    segment = Segment.from_properties(2.0, 6.0, _BEAM, youngs_modulus=6e10, mass_per_length=1e4)
    assert segment.flexural_rigidity_factor == pytest.approx(2.0, rel=1e-15)
    assert segment.mass_factor == pytest.approx(2.0, rel=1e-15)
    with pytest.raises(InputError):
        Segment.from_properties(2.0, 6.0, _BEAM, second_moment=-1.0)
    basis = FiniteElementBasis(_BEAM, np.int64(6), supports=[(np.float64(0.0), "pinned"), (20.0, "pinned")])
    assert basis.n_elements == 6 and isinstance(basis.n_elements, int)


def test_structured_newmark_equals_the_dense_solve_with_several_axles():
    """Woodbury on the banded LDL^T against CasADi's dense solve: same equations, rounding apart."""
    from symbeam import Motion, MovingForce, MovingMass, build_system, simulate
    beam = Beam(40.0, 3.5e10, 0.6, 12000.0, damping_ratio=0.02)
    basis = FiniteElementBasis(beam, 10, supports=span_supports([20.0, 20.0]), springs=[(30.0, 0.0, 1e9)])
    axles = [MovingMass(5000.0), MovingMass(5000.0, inertia="local", offset=3.0), MovingForce(1e5, offset=6.0)]
    system = build_system(beam, axles, Motion(30.0, 1.0, after_exit=0.2), basis=basis)
    structured, dense = simulate(system, steps=100), simulate(system, steps=100, solve="dense")
    assert np.max(np.abs(structured.q - dense.q)) <= 1e-9 * np.max(np.abs(dense.q))
    assert np.max(np.abs(dense.q)) > 1e-4  # the axles did load the beam (about 1 mm)


def test_bending_moment_uses_the_segment_rigidity():
    """Cantilever, tip force P, a segment with 3x EI: the moment is statics, P (L - x), whatever
    the stiffness (Hermite elements are exact for this cubic deflection), so EI(x) v'' must use
    the segment's EI. With the uniform EI the moment inside the segment would be off by 3x."""
    import casadi as ca

    from symbeam import Beam, Motion, MovingForce, build_system
    from symbeam.basis.fe import FiniteElementBasis

    beam = Beam(8.0, 2.0e11, 1.0e-4, 50.0, "fixed-free")
    fe = FiniteElementBasis(beam, 8, segments=[(2.0, 4.0, 3.0, 1.0)])
    force = 1.0e4
    system = build_system(beam, MovingForce(force), Motion(10.0), basis=fe)
    p = system.parameters()
    t_tip = float(system.exit_time(p))
    _, _, k, f = system.matrices(t_tip, p)  # the force at the free end
    q = np.linalg.solve(np.array(ca.densify(k)), np.array(f).ravel())
    for x in (1.0, 2.5, 3.5, 6.0):
        _, moment = system.field(x, q, p)
        # sign: v'' < 0 under a downward tip force (hogging), so EI v'' = -P (L - x)
        assert float(moment) == pytest.approx(-force * (8.0 - x), rel=1e-9)


def test_fe_modal_basis_is_deterministic_on_large_meshes():
    """Above 300 DOFs the eigenproblem goes to ARPACK, whose default start vector is random:
    two builds must still give bit-identical modes (a fixed start vector)."""
    from symbeam import Beam
    from symbeam.basis.fe import FiniteElementBasis
    from symbeam.basis.fe_modal import FiniteElementModalBasis

    beam = Beam(40.0, 3.0e10, 1.0, 5000.0, "pinned-pinned")
    fe = FiniteElementBasis(beam, 160)
    assert fe.n_dof > 300
    one, two = FiniteElementModalBasis(fe, 8), FiniteElementModalBasis(fe, 8)
    assert np.array_equal(one.nominal_frequencies, two.nominal_frequencies)
    assert np.array_equal(one.vectors, two.vectors)
