"""Checks of the analytic modal basis (symbeam.basis.modal), written independently of it.

Everything the module computes is checked against something this file builds on its own:

- the roots beta_n against the classical characteristic equations, refined here by Brent's
  method on their bounded forms (cos b + 1/cosh b = 0 for clamped-free, cos b - 1/cosh b = 0
  for clamped-clamped, sin b - cos b tanh b = 0, i.e. tan b = tanh b, for clamped-pinned,
  sin b = 0 for pinned-pinned), and against Table 1 of Bowe & Mullarkey (2008);
- the shapes against orthonormality (integral phi_i phi_j dx / L = delta_ij, by a composite
  Gauss-Legendre rule defined here), their end conditions, the textbook cosh/sinh cantilever
  form, and mirror symmetry;
- frequencies against closed forms, the CasADi shapes against the numeric ones, and bad
  inputs against InputError.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from symbeam.basis import BeamSymbols
from symbeam.basis.modal import MAX_MODES, ModalBasis, characteristic_roots, mode_values
from symbeam.beam import SUPPORTS, Beam
from symbeam.errors import InputError

EPS = np.finfo(float).eps

# --------------------------------------------------------------------------------------
# Independent references
# --------------------------------------------------------------------------------------


def _clamped_free(b):
    """cos b cosh b + 1 = 0, divided by cosh b (bounded, no overflow)."""
    return np.cos(b) + 1.0 / np.cosh(b)


def _clamped_clamped(b):
    """cos b cosh b - 1 = 0, divided by cosh b."""
    return np.cos(b) - 1.0 / np.cosh(b)


def _clamped_pinned(b):
    """tan b = tanh b, multiplied by cos b (no poles)."""
    return np.sin(b) - np.cos(b) * np.tanh(b)


def _pinned_pinned(b):
    return np.sin(b)


# (equation, bracket of the n-th root): each bracket lies inside a half period of the
# dominant trigonometric term, where the equation changes sign exactly once.
_EQUATIONS = {
    "fixed-free": (_clamped_free, lambda n: ((n - 0.5) * np.pi - np.pi / 4, (n - 0.5) * np.pi + np.pi / 4)),
    "fixed-fixed": (_clamped_clamped, lambda n: ((n + 0.5) * np.pi - np.pi / 4, (n + 0.5) * np.pi + np.pi / 4)),
    "fixed-pinned": (_clamped_pinned, lambda n: (n * np.pi, n * np.pi + np.pi / 2)),
    "pinned-pinned": (_pinned_pinned, lambda n: (n * np.pi - np.pi / 4, n * np.pi + np.pi / 4)),
}
_EQUATIONS["free-fixed"] = _EQUATIONS["fixed-free"]  # the same beam seen from the other end
_EQUATIONS["pinned-fixed"] = _EQUATIONS["fixed-pinned"]

_END_CONDITIONS = {"fixed": (0, 1), "pinned": (0, 2), "free": (2, 3)}  # derivative orders that vanish


def classical_roots(supports: str, n_modes: int) -> np.ndarray:
    """The first roots of the classical characteristic equation, by Brent's method."""
    equation, bracket = _EQUATIONS[supports]
    roots = []
    for n in range(1, n_modes + 1):
        lo, hi = bracket(n)
        assert np.sign(equation(lo)) != np.sign(equation(hi)), (supports, n)
        roots.append(brentq(equation, lo, hi, xtol=1e-300, rtol=4 * EPS, maxiter=500))
    return np.array(roots)


def gauss_legendre(n_panels: int, order: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, 1.0, n_panels + 1)
    half = 0.5 * np.diff(edges)
    nodes = (edges[:-1, None] + half[:, None] * (1.0 + x[None, :])).ravel()
    weights = (half[:, None] * w[None, :]).ravel()
    return nodes, weights


# 400 panels of 20 points: for 100 modes (beta < 320) a panel spans beta_i + beta_j < 640
# radians / 400 = 1.6 rad of the product phi_i phi_j, and the boundary layers exp(-beta xi)
# fall by e^0.8 per panel; the 20-point rule's error there is below 1e-30.
QUAD_NODES, QUAD_WEIGHTS = gauss_legendre(400)


def textbook_cantilever(beta, xi, dtype=float) -> np.ndarray:
    """phi = cosh - cos - s (sinh - sin), s = (cosh b + cos b) / (sinh b + sin b) (Appendix A).

    With this s the mode satisfies integral_0^1 phi^2 dxi = 1 and phi(1) = +-2 exactly, so it
    needs no normalisation. Its rounding error is about eps * cosh(beta) (cancellation).
    """
    beta = dtype(beta)
    z = beta * np.asarray(xi, dtype=dtype)
    s = (np.cosh(beta) + np.cos(beta)) / (np.sinh(beta) + np.sin(beta))
    return np.cosh(z) - np.cos(z) - s * (np.sinh(z) - np.sin(z))


# Bowe & Mullarkey (2008), Table 1 (10 decimals), and the cantilever case of Section 5.
TABLE_1 = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349, 14.1371683910, 17.2787595321])
CANTILEVER = dict(length=7.62, youngs_modulus=2.07e11, second_moment=4.58e-5, mass_per_length=46.0)

# --------------------------------------------------------------------------------------
# Roots
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("supports", SUPPORTS)
def test_roots_match_classical_equation(supports):
    reference = classical_roots(supports, 50)
    roots = characteristic_roots(supports, 50)
    # Both are Brent-polished to a few ulp of beta (< 160): 1e-12 relative leaves a margin
    # of ~4000 ulp; measured 2.2e-16.
    assert np.max(np.abs(roots - reference) / reference) < 1e-12
    # and the classical equation holds at symbeam's roots to rounding (|f'| ~ 1 at a root).
    equation, _ = _EQUATIONS[supports]
    assert np.max(np.abs(equation(roots))) < 1e-13


def test_roots_match_table_1():
    # Table 1 prints 10 decimals: agreement to half a unit of the last digit.
    assert np.max(np.abs(characteristic_roots("fixed-free", 6) - TABLE_1)) < 5e-11
    assert np.max(np.abs(classical_roots("fixed-free", 6) - TABLE_1)) < 5e-11


def test_paper_first_root_1_875190_is_a_misprint():
    misprint, true = 1.875190, classical_roots("fixed-free", 1)[0]

    def residual(b):
        return abs(np.cos(b) * np.cosh(b) + 1.0)

    # The table's 10-digit value satisfies cos b cosh b + 1 = 0 to 5e-11 (rounding of the
    # 11th digit times |f'| ~ 4); the printed 1.875190 only to 3.6e-4: it is not the root
    # to 4e-4, and it is 4.6e-5 (relative) away from it, far more than its 7 digits allow.
    assert residual(TABLE_1[0]) < 1e-10
    assert 3e-4 < residual(misprint) < 4e-4
    assert abs(misprint - true) / true > 4e-5
    assert abs(1.875104 - true) < 5e-7  # the correct 7 digits


def test_roots_high_modes_approach_asymptote():
    # beta_n -> (n - 1/2) pi for the cantilever, with an error ~ 2 exp(-beta) (below eps by n = 12).
    n = np.arange(1, 51)
    roots = characteristic_roots("fixed-free", 50)
    assert np.all(np.abs(roots[12:] - (n[12:] - 0.5) * np.pi) < 1e-13 * roots[12:])
    gaps = np.diff(roots)
    assert np.all((gaps > 2.8) & (gaps < 3.2))  # no root missed or repeated (first gap 2.82)


# --------------------------------------------------------------------------------------
# Mode shapes
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_modes", [50, 100])
@pytest.mark.parametrize("supports", SUPPORTS)
def test_orthonormality(supports, n_modes):
    phi = mode_values(supports, n_modes, QUAD_NODES)
    assert np.all(np.isfinite(phi))
    gram = (phi * QUAD_WEIGHTS[:, None]).T @ phi  # integral_0^1 phi_i phi_j dxi = (1/L) integral dx
    # Measured 8e-15 (50 modes), 1.3e-14 (100): rounding of the sum over 8000 nodes.
    assert np.max(np.abs(gram - np.eye(n_modes))) < 1e-9


@pytest.mark.parametrize("supports", SUPPORTS)
def test_shapes_finite_everywhere(supports):
    xi = np.linspace(0.0, 1.0, 4001)
    betas = characteristic_roots(supports, 100)
    for k in range(4):
        values = mode_values(supports, 100, xi, derivative=k) / betas**k
        assert np.all(np.isfinite(values))
        # normalised (RMS 1) modes: every scaled derivative is O(1); sqrt(2)-2 is the usual peak
        assert np.max(np.abs(values)) < 3.0


@pytest.mark.parametrize("supports", SUPPORTS)
def test_end_conditions(supports):
    n_modes = 100
    betas = characteristic_roots(supports, n_modes)
    left, right = supports.split("-")
    for end, xi in ((left, 0.0), (right, 1.0)):
        for k in _END_CONDITIONS[end]:
            # d^k phi / dxi^k / beta^k = (d^k phi / dx^k) L^k / beta^k: the mode's own scale
            value = mode_values(supports, n_modes, np.array([xi]), derivative=k)[0] / betas**k
            # measured < 4e-14 for every end, order and mode
            assert np.max(np.abs(value)) < 1e-10, (end, k)
    # and the conditions that do not vanish are O(1), so the test above is not vacuous
    for end, xi in ((left, 0.0), (right, 1.0)):
        for k in sorted(set(range(4)) - set(_END_CONDITIONS[end])):
            value = mode_values(supports, n_modes, np.array([xi]), derivative=k)[0] / betas**k
            assert np.min(np.abs(value)) > 0.5, (end, k)


@pytest.mark.parametrize("supports", SUPPORTS)
def test_mode_satisfies_beam_equation(supports):
    # phi'''' = beta^4 phi (in xi): the fourth derivative of the shape equals the shape
    xi = np.linspace(0.0, 1.0, 501)
    betas = characteristic_roots(supports, 50)
    d4 = mode_values(supports, 50, xi, derivative=4) / betas**4
    assert np.max(np.abs(d4 - mode_values(supports, 50, xi))) < 1e-12


def test_stable_form_equals_textbook_cantilever_low_modes():
    betas = characteristic_roots("fixed-free", 6)
    phi = mode_values("fixed-free", 6, QUAD_NODES)
    ld_eps = float(np.finfo(np.longdouble).eps)
    for n in range(6):
        # In extended precision the textbook form is good to ~eps_ld cosh(beta_n) (1.7e-12 at
        # n = 6 on x86-64); where long double is plain double the bound says so itself.
        ref = textbook_cantilever(betas[n], QUAD_NODES, np.longdouble).astype(float)
        ref *= np.sign(ref[-1])  # symbeam makes the largest value (the free end) positive
        assert np.max(np.abs(phi[:, n] - ref)) < 1e-10 + 10 * ld_eps * np.cosh(betas[n]), n
        # The textbook form in double differs by its own rounding only, eps cosh(beta_n):
        # 3e-9 at n = 6 (measured), which is why the comparison above is in long double.
        ref64 = textbook_cantilever(betas[n], QUAD_NODES)
        ref64 *= np.sign(ref64[-1])
        assert np.max(np.abs(phi[:, n] - ref64)) < 1e-14 + 4 * EPS * np.cosh(betas[n]), n


def test_textbook_cantilever_fails_by_mode_20_stable_form_does_not():
    n_modes = 20
    betas = characteristic_roots("fixed-free", n_modes)
    stable = mode_values("fixed-free", n_modes, QUAD_NODES)
    with np.errstate(all="ignore"):
        textbook = np.stack([textbook_cantilever(b, QUAD_NODES) for b in betas], axis=1)
    norms = (textbook**2 * QUAD_WEIGHTS[:, None]).sum(axis=0)  # should be 1
    # Textbook: exact to 1e-14 for mode 1, every digit gone by mode 12 (eps cosh(36) ~ 0.5),
    # mode 20's norm off by 20 % (measured -0.2) and its free end 0 instead of +-2.
    assert abs(norms[0] - 1) < 1e-14
    assert abs(norms[19] - 1) > 0.05
    assert np.max(np.abs(np.abs(textbook[:, 19]) - np.abs(stable[:, 19]))) > 1.0
    # Stable form: still orthonormal and still +-2 at the free end (the cantilever identity).
    gram = (stable * QUAD_WEIGHTS[:, None]).T @ stable
    assert np.max(np.abs(gram - np.eye(n_modes))) < 1e-9
    tip = mode_values("fixed-free", n_modes, np.array([1.0]))[0]
    assert np.max(np.abs(np.abs(tip) - 2.0)) < 1e-12


@pytest.mark.parametrize(("mirrored", "original"), [("free-fixed", "fixed-free"), ("pinned-fixed", "fixed-pinned")])
def test_mirror_symmetry(mirrored, original):
    n_modes = 100
    np.testing.assert_allclose(characteristic_roots(mirrored, n_modes), characteristic_roots(original, n_modes),
                               rtol=1e-14, atol=0)
    xi = np.linspace(0.0, 1.0, 1001)
    a = mode_values(mirrored, n_modes, xi)
    b = mode_values(original, n_modes, 1.0 - xi)
    sign = np.sign(np.sum(a * b, axis=0))  # +-1: the sign convention may pick either
    # measured 7e-14 (x -> L - x only reorders the same rounding)
    assert np.max(np.abs(a - sign * b)) < 1e-11
    # the first derivative changes sign under the mirror
    betas = characteristic_roots(original, n_modes)
    da = mode_values(mirrored, n_modes, xi, derivative=1) / betas
    db = mode_values(original, n_modes, 1.0 - xi, derivative=1) / betas
    assert np.max(np.abs(da + sign * db)) < 1e-11


@pytest.mark.parametrize("supports", SUPPORTS)
def test_largest_value_positive(supports):
    # the documented sign convention (any fixed convention makes results reproducible)
    xi = np.linspace(0.0, 1.0, 2001)
    phi = mode_values(supports, 30, xi)
    peak = phi[np.argmax(np.abs(phi), axis=0), np.arange(30)]
    assert np.all(peak > 0)


# --------------------------------------------------------------------------------------
# Frequencies
# --------------------------------------------------------------------------------------


def test_cantilever_first_frequency_27_49():
    beam = Beam(**CANTILEVER, supports="fixed-free")
    omega = ModalBasis("fixed-free", 6).natural_frequencies(beam)
    # the paper quotes 27.49 rad/s (4 digits): within half a unit of the last digit
    assert abs(omega[0] - 27.49) < 0.005
    beta = classical_roots("fixed-free", 6)
    ei, m, length = CANTILEVER["youngs_modulus"] * CANTILEVER["second_moment"], 46.0, 7.62
    np.testing.assert_allclose(omega, beta**2 / length**2 * np.sqrt(ei / m), rtol=1e-14)


def test_pinned_pinned_frequencies_closed_form():
    beam = Beam(length=25.0, youngs_modulus=2.87e9, second_moment=2.9, mass_per_length=2303.0)
    omega = ModalBasis("pinned-pinned", 50).natural_frequencies(beam)
    n = np.arange(1, 51)
    exact = (n * np.pi / 25.0) ** 2 * np.sqrt(2.87e9 * 2.9 / 2303.0)
    # the root n pi is found to an ulp, squared: a few eps
    assert np.max(np.abs(omega - exact) / exact) < 1e-14


def test_pinned_pinned_shape_is_root_2_sine():
    xi = np.linspace(0.0, 1.0, 501)
    n = np.arange(1, 51)
    exact = np.sqrt(2.0) * np.sin(np.pi * n[None, :] * xi[:, None])
    phi = mode_values("pinned-pinned", 50, xi)
    sign = np.sign(np.sum(phi * exact, axis=0))
    assert np.max(np.abs(phi - sign * exact)) < 1e-12


# --------------------------------------------------------------------------------------
# CasADi expressions
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("supports", SUPPORTS)
def test_casadi_shapes_and_derivatives_equal_mode_values(supports):
    n_modes = 50
    basis = ModalBasis(supports, n_modes)
    x = ca.SX.sym("x")
    symbols = [ca.SX.sym(name) for name in ("L", "E", "I", "m", "zeta")]
    expressions = [basis.shapes(x, BeamSymbols(*symbols))]
    for _ in range(3):
        expressions.append(ca.jacobian(expressions[-1], x))
    f = ca.Function("shapes", [x, symbols[0]], expressions)
    length = 7.62
    xs = np.linspace(0.0, length, 301)
    values = f.map(xs.size)(xs, length)
    for k in range(4):
        ad = np.asarray(values[k]).T
        reference = mode_values(supports, n_modes, xs / length, derivative=k) / length**k
        scale = (basis.betas / length) ** k  # size of the k-th x-derivative of a unit mode
        # measured < 8e-15
        assert np.max(np.abs(ad - reference) / scale) < 1e-10, k


# --------------------------------------------------------------------------------------
# Bad inputs
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("call", [ModalBasis, characteristic_roots])
def test_unknown_support_raises(call):
    with pytest.raises(InputError) as info:
        call("clamped-free", 6)
    assert info.value.field == "beam.supports"
    assert "beam.supports" in str(info.value) and "fixed-free" in str(info.value)


@pytest.mark.parametrize("modes", [0, -1, MAX_MODES + 1, 2.5, 7.5, "6", None])
def test_bad_number_of_modes_raises(modes):
    with pytest.raises(InputError) as info:
        ModalBasis("fixed-free", modes)
    assert info.value.field == "model.modes"
    assert "model.modes" in str(info.value) and f"1 to {MAX_MODES}" in str(info.value)


@pytest.mark.parametrize(("valid", "invalid"), [(6, 6.0), (1, True)])
def test_float_or_bool_modes_rejected_even_after_cache_warm(valid, invalid):
    ModalBasis("fixed-free", valid)  # warm the cache, as any earlier run in the process would
    with pytest.raises(InputError) as info:
        ModalBasis("fixed-free", invalid)
    assert info.value.field == "model.modes"


def test_max_modes_accepted():
    assert ModalBasis("pinned-pinned", MAX_MODES).n_dof == MAX_MODES
