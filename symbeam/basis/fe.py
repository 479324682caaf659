"""Hermite cubic Euler-Bernoulli finite elements, as a basis for the one coupling.

The deflection is v(x, t) = U(x)^T q(t), where q holds the free nodal DOFs (deflection
v_i in m and rotation theta_i = dv/dx in rad, node by node) and U(x) the global shape
functions. On element e of length l, local coordinate s in [0, l] and r = s / l,

    U1 = 1 - 3 r^2 + 2 r^3,   U2 = l (r - 2 r^2 + r^3),
    U3 = 3 r^2 - 2 r^3,       U4 = l (r^3 - r^2),

and the element matrices follow from the shape functions (CasADi AD for U'', Gauss
quadrature with 4 points, exact for these degree <= 6 polynomials):

    M_e = m_e integral U U^T ds = m_e l / 420 [[156, 22 l, 54, -13 l], ...]   (consistent mass)
    K_e = EI_e integral U'' U''^T ds = EI_e / l^3 [[12, 6 l, -12, 6 l], ...]

Assembly gives banded M and K (half-bandwidth 3); supports are constraints (the DOFs
they fix are removed), elastic supports add k_t to a deflection DOF and k_r to a
rotation DOF. The beam's length L, E, I and m stay CasADi symbols: the mesh is defined
in fractions of L (element length l_e = lambda_e L), segments scale the beam's EI and m
by constant factors, and one built system serves any sweep of them.

The wheel sees the basis only through :meth:`FiniteElementBasis.shapes`: the element
under x is selected by comparisons (0/1 indicators, whose derivative is zero), so CasADi's
AD through x yields U'(x) and U''(x) of that element. A wheel on a node (within
:data:`NODE_TOLERANCE` L of it) belongs to the element on its right (the last element
at x = L), so that floating-point noise in X(t) never switches element; U and U' are
continuous at nodes, U'' jumps there (Hermite elements are C1).

Damping: C = a M + b K (Rayleigh). The beam's damping ratio zeta (a symbol) is met at
two reference frequencies w1, w2 (rad/s, numbers: by default the first two natural
frequencies of the nominal model), a = 2 zeta w1 w2 / (w1 + w2), b = 2 zeta / (w1 + w2);
explicit coefficients ``rayleigh = (alpha, beta)`` add alpha M + beta K.

Limits: Euler-Bernoulli (no shear deformation, no rotary inertia), small deflections,
no internal hinges; supports, springs and segment ends lie on nodes (the mesh is
chosen so); springs and Rayleigh coefficients are numbers, not sweepable symbols.
SI units: m, Pa, m^4, kg/m, N/m, N m/rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..beam import Beam
from ..errors import InputError
from ..validation import check_integer, check_nonnegative, check_positive, check_real, is_real
from . import Basis, BeamSymbols

__all__ = ["FiniteElementBasis", "Support", "Spring", "Segment", "SUPPORT_KINDS", "NODE_TOLERANCE",
           "MAX_ELEMENTS", "generalized_modes", "hermite_functions", "element_matrices", "closed_form_element_matrices",
           "span_supports"]

#: What a support fixes: ``pinned`` v = 0, ``fixed`` v = theta = 0, ``guided`` theta = 0.
SUPPORT_KINDS = ("pinned", "fixed", "guided")
_FIXES = {"pinned": (0,), "fixed": (0, 1), "guided": (1,)}
#: Relative tolerance (times L) within which a position counts as on a node.
NODE_TOLERANCE = 1e-9
#: Nodes the layout places (supports, springs, segment ends) closer than this times the mean element
#: length L / elements, yet not on one another, are refused: the element between them would be so
#: much shorter than the rest that K (entries ~ 1 / l^3) and M lose positive definiteness to rounding.
MIN_INTERVAL = 1e-3
MAX_ELEMENTS = 20000
_GAUSS_POINTS = 4  # exact for polynomials of degree <= 7 (U U^T has degree 6)


# -- shape functions and element matrices -------------------------------------------------------

def hermite_functions(r, length):
    """[U1, U2, U3, U4] at local coordinate r = s / l in [0, 1] for an element of length l (m).

    Works on numbers, NumPy arrays and CasADi expressions.
    """
    r2 = r * r
    r3 = r2 * r
    return [1 - 3 * r2 + 2 * r3, length * (r - 2 * r2 + r3), 3 * r2 - 2 * r3, length * (r3 - r2)]


@lru_cache(maxsize=1)
def _element_function() -> ca.Function:
    length, mass, rigidity, s = (ca.SX.sym(n) for n in ("l", "m", "EI", "s"))
    u = ca.vertcat(*hermite_functions(s / length, length))
    d2u = ca.jacobian(ca.jacobian(u, s), s)
    points, weights = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    points, weights = 0.5 * (points + 1), 0.5 * weights  # on [0, 1]
    shape_at = ca.Function("u", [s, length], [u, d2u])
    m_e = ca.SX.zeros(4, 4)
    k_e = ca.SX.zeros(4, 4)
    for xg, wg in zip(points, weights):
        ug, d2ug = shape_at(xg * length, length)
        m_e += wg * length * (ug @ ug.T)
        k_e += wg * length * (d2ug @ d2ug.T)
    return ca.Function("hermite_element", [length, mass, rigidity], [mass * m_e, rigidity * k_e],
                       ["length", "mass_per_length", "flexural_rigidity"], ["M", "K"])


def element_matrices(length, mass_per_length, flexural_rigidity):
    """Consistent mass and stiffness matrices (4 x 4) of one element, from its shape functions.

    Parameters
    ----------
    length
        Element length l (m).
    mass_per_length
        m (kg/m).
    flexural_rigidity
        EI (N m^2).

    Returns
    -------
    (M_e, K_e): m integral U U^T ds and EI integral U'' U''^T ds, DOFs (v1, theta1, v2, theta2),
    CasADi expressions (or DM for numbers).
    """
    return tuple(_element_function()(length, mass_per_length, flexural_rigidity))


def closed_form_element_matrices(length: float, mass_per_length: float, flexural_rigidity: float):
    """The textbook closed forms (NumPy), for checks: m l/420 [...] and EI/l^3 [...]."""
    l, m, ei = length, mass_per_length, flexural_rigidity
    mass = m * l / 420 * np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l**2, 13 * l, -3 * l**2],
                                   [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])
    stiffness = ei / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l**2, -6 * l, 2 * l**2],
                                      [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l**2, -6 * l, 4 * l**2]])
    return mass, stiffness


@lru_cache(maxsize=1)
def _unit_element_matrices() -> tuple[np.ndarray, np.ndarray]:
    """M_e and K_e of an element with l = m = EI = 1; for length l, scale by D = diag(1, l, 1, l)."""
    m_e, k_e = element_matrices(1.0, 1.0, 1.0)
    return np.array(m_e), np.array(k_e)


def generalized_modes(mass, stiffness, count: int, *, vectors: bool = True):
    """Lowest ``count`` solutions of K v = omega^2 M v for sparse SPD M and K (SciPy).

    Solved in the inverse form M v = mu K v (mu = omega^-2, the largest first): dense LAPACK
    for small problems, sparse Lanczos (SciPy ``eigsh``, which factorises K) for a few modes
    of a large one. Returns omega (rad/s, ascending) and, if ``vectors``, V with V^T M V = I.
    """
    n = mass.shape[0]
    count = max(1, min(int(count), n))
    if n > 300 and count < n // 4:
        # a fixed start vector: ARPACK's default is random, which made the modes (and every
        # result of a FE-modal basis) differ from run to run at the 1e-9 level. Seeded noise,
        # not ones: a constant vector has no component along the antisymmetric modes.
        start = np.random.default_rng(0).standard_normal(n)
        mu, vec = scipy.sparse.linalg.eigsh(mass.tocsc(), k=count, M=stiffness.tocsc(), which="LA", v0=start)
    else:
        mu, vec = scipy.linalg.eigh(mass.toarray(), stiffness.toarray(), subset_by_index=[n - count, n - 1])
    order = np.argsort(mu)[::-1]
    mu, vec = mu[order], vec[:, order]
    if np.any(mu <= 0):  # pragma: no cover - M is positive definite for a valid layout
        raise InputError("beam", "mass matrix", "a positive definite mass matrix")
    omega = 1 / np.sqrt(mu)
    if not vectors:
        return omega
    vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, mass @ vec))
    return omega, vec


# -- the beam's layout -----------------------------------------------------------------------

@dataclass(frozen=True)
class Support:
    """A rigid support at ``position`` (m from the left end): ``kind`` one of :data:`SUPPORT_KINDS`."""

    position: float
    kind: str = "pinned"

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", check_real("beam.supports.position", self.position, "m"))
        if self.kind not in SUPPORT_KINDS:
            raise InputError("beam.supports.kind", self.kind, "one of " + ", ".join(SUPPORT_KINDS))


@dataclass(frozen=True)
class Spring:
    """An elastic support at ``position`` (m): ``translational`` k_t (N/m), ``rotational`` k_r (N m/rad)."""

    position: float
    translational: float = 0.0
    rotational: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", check_real("beam.springs.position", self.position, "m"))
        for name, unit in (("translational", "N/m"), ("rotational", "N m/rad")):
            object.__setattr__(self, name, check_nonnegative(f"beam.springs.{name}", getattr(self, name), unit))
        if self.translational == 0 and self.rotational == 0:
            raise InputError("beam.springs", (self.translational, self.rotational),
                             "a translational or rotational stiffness > 0")


@dataclass(frozen=True)
class Segment:
    """Piecewise-constant properties on [start, end] (m): EI and m of the beam times the factors (-)."""

    start: float
    end: float
    flexural_rigidity_factor: float = 1.0
    mass_factor: float = 1.0

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            object.__setattr__(self, name, check_real(f"beam.segments.{name}", getattr(self, name), "m"))
        if not self.end > self.start:
            raise InputError("beam.segments", (self.start, self.end), "start < end (a segment of positive length)")
        for name in ("flexural_rigidity_factor", "mass_factor"):
            object.__setattr__(self, name, check_positive(f"beam.segments.{name}", getattr(self, name), "-"))

    @classmethod
    def from_properties(cls, start: float, end: float, beam: Beam, *, youngs_modulus: float | None = None,
                        second_moment: float | None = None, mass_per_length: float | None = None) -> Segment:
        """A segment from absolute properties (Pa, m^4, kg/m; None keeps the beam's), as factors of ``beam``'s."""
        e = beam.youngs_modulus if youngs_modulus is None else check_positive(
            "beam.segments.youngs_modulus", youngs_modulus, "Pa")
        i = beam.second_moment if second_moment is None else check_positive(
            "beam.segments.second_moment", second_moment, "m^4")
        m = beam.mass_per_length if mass_per_length is None else check_positive(
            "beam.segments.mass_per_length", mass_per_length, "kg/m")
        return cls(start, end, e * i / beam.flexural_rigidity, m / beam.mass_per_length)


def span_supports(spans: Sequence[float], *, ends: tuple[str, str] = ("pinned", "pinned"),
                  interior: str = "pinned") -> tuple[Support, ...]:
    """Supports of a continuous beam over ``spans`` (m each): ``ends`` at x = 0 and x = sum(spans)
    (a kind, or ``"free"``), ``interior`` at the joints between spans."""
    spans = list(spans)
    if not spans:
        raise InputError("beam.spans", spans, "at least one span length > 0 (m)")
    for s in spans:
        if not is_real(s) or not math.isfinite(s) or s <= 0:
            raise InputError("beam.spans", spans, "span lengths > 0 (m)")
    if len(ends) != 2 or any(kind not in (*SUPPORT_KINDS, "free") for kind in ends):
        raise InputError("beam.supports.ends", ends, "two of " + ", ".join(SUPPORT_KINDS) + ", free")
    if interior not in SUPPORT_KINDS:
        raise InputError("beam.supports.interior", interior, "one of " + ", ".join(SUPPORT_KINDS))
    edges = np.concatenate([[0.0], np.cumsum(spans, dtype=float)])
    out = [Support(0.0, ends[0])] if ends[0] != "free" else []
    out += [Support(float(x), interior) for x in edges[1:-1]]
    if ends[1] != "free":
        out.append(Support(float(edges[-1]), ends[1]))
    return tuple(out)


def _end_supports(supports: str) -> tuple[Support, ...]:
    left, right = supports.split("-")
    out = []
    if left != "free":
        out.append(Support(0.0, left))
    if right != "free":
        out.append(Support(1.0, right))  # in fractions of L, rescaled by the caller
    return tuple(out)


def _allocate(intervals: np.ndarray, n_elements: int) -> np.ndarray:
    """Element counts per interval (>= 1 each, summing to n_elements), proportional to length."""
    share = intervals / intervals.sum() * n_elements
    counts = np.maximum(1, np.floor(share).astype(int))
    while counts.sum() > n_elements:  # too many: take from the intervals with the most elements per length
        i = int(np.argmax(np.where(counts > 1, counts / share, -np.inf)))
        counts[i] -= 1
    while counts.sum() < n_elements:  # largest remainder: the coarsest intervals first
        counts[int(np.argmax(intervals / counts))] += 1
    return counts


# -- the basis ---------------------------------------------------------------------------------

class FiniteElementBasis(Basis):
    """Hermite cubic elements on a beam with any supports, springs and piecewise properties.

    Parameters
    ----------
    beam
        The nominal beam (SI units). Its length places supports, springs and segments
        (all positions scale with the symbolic length); its ``supports`` string gives the
        end supports when ``supports`` is None. E, I, m and the damping ratio stay symbols.
    n_elements
        Number of elements, distributed over the intervals between supports, springs and
        segment ends in proportion to their lengths (uniform within each interval).
    supports
        Rigid supports, replacing ``beam.supports``: :class:`Support` objects or
        ``(position, kind)`` pairs, positions in m from the left end.
    springs
        Elastic supports: :class:`Spring` objects or ``(position, k_t, k_r)`` triples.
    segments
        :class:`Segment` objects or ``(start, end, EI factor, m factor)``: on [start, end]
        EI and m are the beam's times the factors; elsewhere the beam's own.
    rayleigh
        Explicit Rayleigh coefficients (alpha in 1/s, beta in s), adding alpha M + beta K.
    damping_frequencies
        The two reference frequencies (rad/s) at which the beam's damping ratio is met;
        by default the first two natural frequencies of the nominal model.

    Raises
    ------
    InputError
        Before any matrix is built: a support, spring or segment off the beam, two supports
        (or springs) at one point, overlapping segments, a spring on a fixed DOF, too few
        elements, or an unstable structure (a mechanism: supports and springs that leave a
        rigid-body motion v = a + b x free).
    """

    structure = "banded"

    def __init__(self, beam: Beam, n_elements: int, *, supports=None, springs=(), segments=(),
                 rayleigh: tuple[float, float] | None = None,
                 damping_frequencies: tuple[float, float] | None = None):
        if not isinstance(beam, Beam):
            raise InputError("beam", beam, "a symbeam.Beam")
        n_elements = check_integer("model.elements", n_elements, 1, MAX_ELEMENTS)
        self.beam = beam
        length = beam.length
        tol = NODE_TOLERANCE * length
        if supports is None:
            supports = tuple(Support(s.position * length, s.kind) for s in _end_supports(beam.supports))
        self.supports = tuple(sorted((s if isinstance(s, Support) else Support(*s) for s in supports),
                                     key=lambda s: s.position))
        self.springs = tuple(sorted((s if isinstance(s, Spring) else Spring(*s) for s in springs),
                                    key=lambda s: s.position))
        self.segments = tuple(sorted((s if isinstance(s, Segment) else Segment(*s) for s in segments),
                                     key=lambda s: s.start))
        on_beam = f"0 <= position <= L = {length:g} m"
        for field, items in (("beam.supports", self.supports), ("beam.springs", self.springs)):
            for item in items:
                if not -tol <= item.position <= length + tol:
                    raise InputError(f"{field}.position", item.position, on_beam)
            for a, b in zip(items[:-1], items[1:]):
                if b.position - a.position <= tol:
                    raise InputError(field, (a, b), "at most one per position (they overlap)")
        for seg in self.segments:
            if seg.start < -tol or seg.end > length + tol:
                raise InputError("beam.segments", (seg.start, seg.end), f"0 <= start < end <= L = {length:g} m")
        for a, b in zip(self.segments[:-1], self.segments[1:]):
            if b.start < a.end - tol:
                raise InputError("beam.segments", ((a.start, a.end), (b.start, b.end)), "segments that do not overlap")
        if rayleigh is not None:
            rayleigh = tuple(rayleigh)
            if len(rayleigh) != 2 or any(not is_real(v) or not math.isfinite(v) or v < 0 for v in rayleigh):
                raise InputError("beam.rayleigh", rayleigh, "(alpha >= 0 in 1/s, beta >= 0 in s)")
            rayleigh = (float(rayleigh[0]), float(rayleigh[1]))
        self.rayleigh = rayleigh or (0.0, 0.0)
        if damping_frequencies is not None:
            pair = tuple(damping_frequencies)
            if len(pair) != 2 or any(not is_real(v) or not math.isfinite(v) or v <= 0 for v in pair):
                raise InputError("beam.damping_frequencies", damping_frequencies, "two frequencies > 0 (rad/s)")
            damping_frequencies = (float(pair[0]), float(pair[1]))
        self._damping_frequencies = damping_frequencies
        self._check_mechanism()
        self._build_mesh(n_elements)
        self._assemble()
        self._factor_cache: tuple | None = None

    # -- layout --------------------------------------------------------------------------------
    def _check_mechanism(self) -> None:
        """Rigid-body motions v = a + b x must be restrained: rank 2 of the constraint rows."""
        rows = []
        for s in self.supports:
            if 0 in _FIXES[s.kind]:
                rows.append([1.0, s.position / self.beam.length])
            if 1 in _FIXES[s.kind]:
                rows.append([0.0, 1.0])
        for s in self.springs:
            if s.translational > 0:
                rows.append([1.0, s.position / self.beam.length])
            if s.rotational > 0:
                rows.append([0.0, 1.0])
        if len(rows) == 0 or np.linalg.matrix_rank(np.array(rows), tol=1e-9) < 2:
            raise InputError("beam.supports", [(s.position, s.kind) for s in self.supports],
                             "supports and springs that restrain the beam (at least two deflections, "
                             "or a deflection and a rotation)",
                             hint="unstable structure: a mechanism, its stiffness matrix would be singular")

    def _build_mesh(self, n_elements: int) -> None:
        length = self.beam.length
        named = [(0.0, 0.0, "beam end"), (length, 1.0, "beam end")]
        named += [(s.position, s.position / length, f"beam.supports[{k}]") for k, s in enumerate(self.supports)]
        named += [(s.position, s.position / length, f"beam.springs[{k}]") for k, s in enumerate(self.springs)]
        named += [(v, v / length, f"beam.segments[{k}].{end}") for k, seg in enumerate(self.segments)
                  for v, end in ((seg.start, "start"), (seg.end, "end"))]
        named = sorted((min(max(xi, 0.0), 1.0), x, name) for x, xi, name in named)
        breaks, sources = [named[0][0]], [(named[0][1], named[0][2])]
        shortest = MIN_INTERVAL / n_elements
        for xi, x, name in named[1:]:
            gap = xi - breaks[-1]
            if gap <= NODE_TOLERANCE:
                continue
            if gap < shortest:
                raise InputError(name, x, f"a position on a node of the layout (within {NODE_TOLERANCE:g} L) "
                                 f"or at least {shortest * length:.3g} m from it",
                                 hint=f"it is {gap * length:.3g} m from the {sources[-1][1]} at "
                                      f"{sources[-1][0]:.6g} m: an element that short, next to elements of "
                                      f"about {length / n_elements:.3g} m, makes the stiffness and mass matrices "
                                      "singular to rounding")
            breaks.append(xi)
            sources.append((x, name))
        breaks[-1] = 1.0
        breaks = np.array(breaks)
        intervals = np.diff(breaks)
        if n_elements < len(intervals):
            raise InputError("model.elements", n_elements,
                             f"an integer >= {len(intervals)} (one element per interval between supports, "
                             "springs and segment ends)")
        counts = _allocate(intervals, n_elements)
        lambdas, nodes = [], [0.0]
        for a, b, k in zip(breaks[:-1], breaks[1:], counts):
            lam = (b - a) / k  # identical within an interval, so that equal elements share expressions
            lambdas += [lam] * int(k)
            nodes += [a + lam * j for j in range(1, int(k))] + [b]
        self.n_elements = n_elements
        self.element_lengths = np.array(lambdas)  #: element lengths in fractions of L (-)
        self.node_positions = np.array(nodes)  #: node positions in fractions of L (-)
        mids = 0.5 * (self.node_positions[:-1] + self.node_positions[1:]) * length
        self.rigidity_factors = np.ones(n_elements)
        self.mass_factors = np.ones(n_elements)
        for seg in self.segments:
            inside = (mids > seg.start) & (mids < seg.end)
            self.rigidity_factors[inside] = seg.flexural_rigidity_factor
            self.mass_factors[inside] = seg.mass_factor

        def node_of(x: float) -> int:
            i = int(np.argmin(np.abs(self.node_positions - x / length)))
            assert abs(self.node_positions[i] - x / length) <= 10 * NODE_TOLERANCE
            return i

        n_nodes = n_elements + 1
        fixed = np.zeros((n_nodes, 2), dtype=bool)
        for s in self.supports:
            for d in _FIXES[s.kind]:
                fixed[node_of(s.position), d] = True
        self._springs_at = []  # (node, dof type, stiffness)
        for s in self.springs:
            i = node_of(s.position)
            for d, k in ((0, s.translational), (1, s.rotational)):
                if k > 0:
                    if fixed[i, d]:
                        raise InputError("beam.springs", (s.position, s.translational, s.rotational),
                                         "springs on DOFs that no support fixes",
                                         hint=f"the support at {s.position:g} m already fixes the "
                                              f"{('deflection', 'rotation')[d]}")
                    self._springs_at.append((i, d, k))
        self.dof_index = -np.ones((n_nodes, 2), dtype=int)  #: free DOF number of (node, v/theta), -1 if fixed
        free = ~fixed.ravel()
        self.dof_index.ravel()[free] = np.arange(int(free.sum()))
        self.n_dof = int(free.sum())
        if self.n_dof == 0:
            raise InputError("model.elements", n_elements, "a mesh with at least one free DOF")
        self.dof_kind = np.tile([0, 1], n_nodes)[free]  #: 0 for a deflection DOF, 1 for a rotation DOF

    def _assemble(self) -> None:
        """Coefficient tables: M_IJ = cM m L^(1+k), K_IJ = cK EI L^(k-3) + d, k = kind_I + kind_J."""
        m_hat, k_hat = _unit_element_matrices()
        kind = np.array([0, 1, 0, 1])
        power = kind[:, None] + kind[None, :]
        table: dict[tuple[int, int], list[float]] = {}
        for e in range(self.n_elements):
            lam = self.element_lengths[e]
            dofs = [self.dof_index[e, 0], self.dof_index[e, 1], self.dof_index[e + 1, 0], self.dof_index[e + 1, 1]]
            me = self.mass_factors[e] * m_hat * lam ** (1 + power)
            ke = self.rigidity_factors[e] * k_hat * lam ** (power - 3.0)
            for a in range(4):
                if dofs[a] < 0:
                    continue
                for b in range(4):
                    if dofs[b] < 0:
                        continue
                    entry = table.setdefault((int(dofs[a]), int(dofs[b])), [0.0, 0.0, 0.0])
                    entry[0] += me[a, b]
                    entry[1] += ke[a, b]
        for node, d, k in self._springs_at:
            i = int(self.dof_index[node, d])
            table[(i, i)][2] += k
        keys = sorted(table, key=lambda ij: (ij[1], ij[0]))  # column-major: CasADi's nonzero order
        self._rows = np.array([ij[0] for ij in keys])
        self._cols = np.array([ij[1] for ij in keys])
        values = np.array([table[ij] for ij in keys])
        self._c_mass, self._c_stiffness, self._c_spring = values[:, 0], values[:, 1], values[:, 2]
        self._power = self.dof_kind[self._rows] + self.dof_kind[self._cols]
        self.sparsity = ca.Sparsity.triplet(self.n_dof, self.n_dof, self._rows.tolist(), self._cols.tolist())
        self.bandwidth = int(np.max(np.abs(self._rows - self._cols)))  #: half-bandwidth of M and K

    def __repr__(self) -> str:
        return (f"FiniteElementBasis(L={self.beam.length:g} m, {self.n_elements} elements, {self.n_dof} DOFs, "
                f"supports={[(s.position, s.kind) for s in self.supports]})")

    # -- numbers -------------------------------------------------------------------------------
    def numeric_matrices(self, beam: Beam | None = None):
        """(M, K) as SciPy sparse matrices (CSC) for a numeric beam (default: the nominal one)."""
        beam = self.beam if beam is None else beam
        length, mass, rigidity = beam.length, beam.mass_per_length, beam.flexural_rigidity
        m = self._sparse(self._c_mass * mass * length ** (1.0 + self._power))
        k = self._sparse(self._c_stiffness * rigidity * length ** (self._power - 3.0) + self._c_spring)
        return m, k

    def scaled_matrices(self):
        """Parameter-free parts of the matrices in the scaled DOFs (v, L theta) (SciPy sparse, CSC).

        Returns (M^, K^, S_t, S_r) with, for any beam of this layout,
        M = m L M^ and K = EI / L^3 K^ + S_t + S_r / L^2 in the scaled DOFs:
        S_t holds the translational springs (N/m), S_r the rotational ones (N m/rad).
        """
        translational = np.where(self._power == 0, self._c_spring, 0.0)
        rotational = np.where(self._power == 2, self._c_spring, 0.0)
        return (self._sparse(self._c_mass), self._sparse(self._c_stiffness), self._sparse(translational),
                self._sparse(rotational))

    def _sparse(self, values):
        return scipy.sparse.csc_matrix((values, (self._rows, self._cols)), shape=(self.n_dof, self.n_dof))

    def natural_frequencies(self, beam: Beam | None = None, count: int | None = None) -> np.ndarray:
        """The lowest ``count`` (default all) natural frequencies omega_n (rad/s) of a numeric beam.

        Solved as M v = mu K v, omega = mu^-1/2 (the largest mu first): the lowest
        frequencies then carry a rounding error of order eps cond(K) rather than
        eps omega_max^2 / omega_n^2, which for fine meshes is the difference between
        1e-10 and 1e-5 in omega_1.
        """
        m, k = self.numeric_matrices(beam)
        return generalized_modes(m, k, self.n_dof if count is None else count, vectors=False)

    @property
    def damping_frequencies(self) -> tuple[float, float]:
        """Reference frequencies (rad/s) at which C meets the beam's damping ratio."""
        if self._damping_frequencies is None:
            omega = self.natural_frequencies(count=2)
            self._damping_frequencies = (float(omega[0]), float(omega[-1]))
        return self._damping_frequencies

    def _rayleigh(self, beam: BeamSymbols):
        w1, w2 = self.damping_frequencies
        alpha, beta = self.rayleigh
        zeta = beam.damping_ratio
        return 2 * zeta * w1 * w2 / (w1 + w2) + alpha, 2 * zeta / (w1 + w2) + beta

    # -- symbolic matrices ---------------------------------------------------------------------
    def _combination(self, mass_scale, stiffness_scale, spring_scale) -> ca.SX:
        """Sparse SX with entries cM mass_scale[k] + cK stiffness_scale[k] + d spring_scale.

        Equal coefficients give one shared expression (uniform meshes have a handful).
        """
        memo: dict = {}
        values = []
        for cm, ck, d, k in zip(self._c_mass, self._c_stiffness, self._c_spring, self._power):
            key = (cm, ck, d, int(k))
            if key not in memo:
                value = 0
                if mass_scale is not None:
                    value = value + cm * mass_scale[k]
                if stiffness_scale is not None:
                    value = value + ck * stiffness_scale[k]
                    if d != 0:
                        value = value + d * spring_scale
                memo[key] = value
            values.append(memo[key])
        return ca.SX(self.sparsity, ca.vertcat(*values))

    @staticmethod
    def _mass_scales(beam: BeamSymbols, factor=1):
        s = factor * beam.mass_per_length * beam.length
        return [s, s * beam.length, s * beam.length**2]

    @staticmethod
    def _stiffness_scales(beam: BeamSymbols, factor=1):
        s = factor * beam.flexural_rigidity / beam.length**3
        return [s, s * beam.length, s * beam.length**2]

    def mass(self, beam: BeamSymbols) -> ca.SX:
        """Assembled consistent mass matrix (kg, kg m, kg m^2 blocks), sparse banded SX."""
        return self._combination(self._mass_scales(beam), None, None)

    def stiffness(self, beam: BeamSymbols) -> ca.SX:
        """Assembled stiffness matrix with the springs (N/m, N, N m blocks), sparse banded SX."""
        return self._combination(None, self._stiffness_scales(beam), 1)

    def damping(self, beam: BeamSymbols) -> ca.SX:
        """Rayleigh damping a M + b K (see the module docstring), sparse banded SX."""
        a, b = self._rayleigh(beam)
        return self._combination(self._mass_scales(beam, a), self._stiffness_scales(beam, b), b)

    def structural_matrix(self, c_m, c_c, c_k, beam: BeamSymbols) -> ca.SX:
        """S = c_m M + c_c C + c_k K = (c_m + c_c a) M + (c_k + c_c b) K, sparse banded SX."""
        a, b = self._rayleigh(beam)
        mu, kappa = c_m + c_c * a, c_k + c_c * b
        return self._combination(self._mass_scales(beam, mu), self._stiffness_scales(beam, kappa), kappa)

    def solve_structural(self, c_m, c_c, c_k, beam: BeamSymbols, rhs: ca.SX) -> ca.SX:
        """S^-1 rhs by a sparse LDL^T of the banded S (symmetric positive definite, no fill
        outside the band in the natural order); the factor is shared by every call with the
        same (c_m, c_c, c_k, beam) objects, so one Newmark step factors S once."""
        cache = self._factor_cache
        if cache is not None and cache[0] is c_m and cache[1] is c_c and cache[2] is c_k and cache[3] is beam:
            factor = cache[4]
        else:
            factor = ca.ldl(self.structural_matrix(c_m, c_c, c_k, beam), False)
            self._factor_cache = (c_m, c_c, c_k, beam, factor)
        d, lt, perm = factor
        return ca.ldl_solve(rhs, d, lt, perm)

    # -- shapes ---------------------------------------------------------------------------------
    def element_at(self, x: float) -> int:
        """Index of the element that holds x (m, nominal length): the right one on a node."""
        xi = x / self.beam.length
        return int(np.clip(np.searchsorted(self.node_positions[1:-1] - NODE_TOLERANCE, xi, side="right"),
                           0, self.n_elements - 1))

    def _element_indicators(self, xi):
        """(steps, indicators) at xi = x / L: steps[j-1] = 1 iff the element index >= j,
        indicators[e] = 1 iff x is in element e (the right element on a node)."""
        steps = [xi >= float(p - NODE_TOLERANCE) for p in self.node_positions[1:-1]]
        indicators = [1 - steps[0]] if steps else [1]
        indicators += [steps[j] - steps[j + 1] for j in range(len(steps) - 1)]
        if steps:
            indicators.append(steps[-1])
        return steps, indicators

    def flexural_rigidity_at(self, x, beam: BeamSymbols) -> ca.SX:
        """EI at x (N m^2): the beam's times the segment factor of the element holding x."""
        if np.all(self.rigidity_factors == 1.0):
            return beam.flexural_rigidity
        _, indicators = self._element_indicators(x / beam.length)
        factor = sum(float(f) * ind for f, ind in zip(self.rigidity_factors, indicators))
        return beam.flexural_rigidity * factor

    def shapes(self, x, beam: BeamSymbols, *, scaled: bool = False) -> ca.SX:
        """U(x) (n_dof x 1): the global shape functions at x (m), a CasADi expression.

        The element holding x is picked by indicators: element e for
        x_e - tol <= x < x_(e+1) - tol, tol = NODE_TOLERANCE L (the right element on a node),
        the first element below x_1 - tol and the last above x_(n-1) - tol (so x slightly
        outside [0, L] extrapolates the end element). ``scaled=True`` gives the rotation
        entries divided by L (the scaled DOFs (v, L theta) of :mod:`symbeam.basis.fe_modal`).
        """
        xi = x / beam.length
        lam = self.element_lengths
        steps, indicators = self._element_indicators(xi)
        start = 0
        width = float(lam[0])
        for j, step in enumerate(steps, start=1):
            start = start + step * float(lam[j - 1])
            if lam[j] != lam[j - 1]:
                width = width + step * float(lam[j] - lam[j - 1])
        r = (xi - start) / width
        scale = width if scaled else width * beam.length
        h1, h2, h3, h4 = hermite_functions(r, scale)
        out = []
        n_nodes = self.n_elements + 1
        for node in range(n_nodes):
            left = indicators[node - 1] if node > 0 else None
            right = indicators[node] if node < self.n_elements else None
            for d, (from_left, from_right) in enumerate(((h3, h1), (h4, h2))):
                if self.dof_index[node, d] < 0:
                    continue
                value = 0
                if left is not None:
                    value = value + left * from_left
                if right is not None:
                    value = value + right * from_right
                out.append(value)
        return ca.vertcat(*out)

    def node_coordinates(self, length: float | None = None) -> np.ndarray:
        """Node positions (m) for a beam of ``length`` (default: the nominal one)."""
        return self.node_positions * (self.beam.length if length is None else length)
