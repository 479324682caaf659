"""Modes computed from the finite element model: the modal method on any beam the elements describe.

The generalised eigenproblem of a :class:`~symbeam.basis.fe.FiniteElementBasis`,

    K v_n = omega_n^2 M v_n,

is solved numerically (SciPy) for the nominal beam, in the scaled DOFs (v, L theta) where
M = m L M^ and K = EI / L^3 K^ + S_t + S_r / L^2 (:meth:`FiniteElementBasis.scaled_matrices`).
Each eigenvector is normalised to the modal convention of :mod:`symbeam.basis.modal`,
v_n^T M v_n = m L (that is, integral m phi_n^2 dx = m L for a uniform beam), its largest
nodal deflection positive. The mode shapes are the finite element interpolation

    phi_n(x) = sum_j U^_j(x / L) v_nj       (U^: the Hermite functions in the scaled DOFs),

and the reduced matrices are the Galerkin projections V^T M V = m L I and
V^T K V = EI / L^3 V^T K^ V + V^T S_t V + V^T S_r V / L^2, CasADi expressions of the
beam's symbols. Without springs the eigenvectors do not depend on L, E, I or m (the
layout scales), so the projection is exactly diagonal, EI / L^3 diag(lambda^_n), and the
basis is exact for any values of the symbols, like the analytic one. With springs the
eigenvectors are those of the nominal beam: the projection stays a consistent Galerkin
model for other values of the symbols (then not diagonal, solved densely), but its modes
are the nominal ones (documented limit).

Damping is modal, as in :class:`~symbeam.basis.modal.ModalBasis`: 2 zeta m L omega_n in
mode n with omega_n^2 = (V^T K V)_nn / (m L), plus the finite element basis's explicit
Rayleigh terms alpha M + beta K projected.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..beam import Beam
from ..errors import InputError
from ..validation import check_integer
from . import Basis, BeamSymbols
from .fe import FiniteElementBasis, generalized_modes

__all__ = ["FiniteElementModalBasis"]

#: Off-diagonal terms of the projected stiffness below this fraction of its diagonal are rounding.
_DIAGONAL_TOLERANCE = 1e-9


class FiniteElementModalBasis(Basis):
    """The first ``n_modes`` modes of a finite element model, as a modal basis.

    Parameters
    ----------
    elements
        The finite element model (its layout: supports, springs, segments, mesh).
    n_modes
        Number of modes, 1 to ``elements.n_dof``.
    beam
        The numeric beam at which the eigenproblem is solved (default ``elements.beam``).
    """

    def __init__(self, elements: FiniteElementBasis, n_modes: int, beam: Beam | None = None):
        if not isinstance(elements, FiniteElementBasis):
            raise InputError("model.basis", elements, "a FiniteElementBasis")
        n_modes = check_integer("model.modes", n_modes, 1, elements.n_dof)
        beam = elements.beam if beam is None else beam
        if not isinstance(beam, Beam):
            raise InputError("beam", beam, "a symbeam.Beam")
        self.elements = elements
        self.beam = beam
        self.n_dof = n_modes
        m_hat, k_hat, s_t, s_r = elements.scaled_matrices()
        length, rigidity, mass = beam.length, beam.flexural_rigidity, beam.mass_per_length
        stiffness = rigidity / length**3 * k_hat + s_t + s_r / length**2
        omega, vec = generalized_modes(mass * length * m_hat, stiffness, n_modes)
        vec = vec * np.sqrt(mass * length)  # V^T M^ V = I
        deflections = vec[elements.dof_kind == 0]
        if deflections.shape[0]:
            biggest = np.argmax(np.abs(deflections), axis=0)
            vec = vec * np.sign(deflections[biggest, np.arange(n_modes)])
        self.vectors = vec  #: eigenvectors in the scaled DOFs (n_fe x n_modes), V^T M^ V = I
        self.nominal_frequencies = omega  #: omega_n (rad/s) of the nominal beam
        self._k_hat = vec.T @ (k_hat @ vec)
        self._s_t = vec.T @ (s_t @ vec)
        self._s_r = vec.T @ (s_r @ vec)
        has_springs = bool(elements.springs)
        off = self._k_hat - np.diag(np.diag(self._k_hat))
        if has_springs or np.max(np.abs(off), initial=0.0) > _DIAGONAL_TOLERANCE * np.max(np.diag(self._k_hat)):
            self.structure = "general"
        else:
            self.structure = "diagonal"
            self._k_hat = np.diag(np.diag(self._k_hat))

    def __repr__(self) -> str:
        return f"FiniteElementModalBasis({self.elements!r}, {self.n_dof} modes)"

    def shapes(self, x, beam: BeamSymbols) -> ca.SX:
        """phi(x) (n_modes x 1): the eigenvectors times the Hermite functions at x (m)."""
        return ca.DM(self.vectors.T) @ self.elements.shapes(x, beam, scaled=True)

    def flexural_rigidity_at(self, x, beam: BeamSymbols):
        """EI at x (N m^2), with the element model's segment factors."""
        return self.elements.flexural_rigidity_at(x, beam)

    def mass(self, beam: BeamSymbols) -> ca.SX:
        """m L I (kg)."""
        return ca.diag(ca.repmat(beam.mass_per_length * beam.length, self.n_dof, 1))

    def stiffness(self, beam: BeamSymbols) -> ca.SX:
        """V^T K V (N/m): EI / L^3 V^T K^ V + V^T S_t V + V^T S_r V / L^2."""
        out = beam.flexural_rigidity / beam.length**3 * ca.DM(self._k_hat)
        if self.structure == "general":
            out = out + ca.DM(self._s_t) + ca.DM(self._s_r) / beam.length**2
        return ca.sparsify(out) if self.structure == "diagonal" else out

    def _omega(self, beam: BeamSymbols) -> ca.SX:
        return ca.sqrt(ca.diag(self.stiffness(beam)) / (beam.mass_per_length * beam.length))

    def damping(self, beam: BeamSymbols) -> ca.SX:
        """2 zeta m L diag(omega_n) + alpha M + beta K (N s/m)."""
        alpha, beta = self.elements.rayleigh
        out = ca.diag(2 * beam.damping_ratio * beam.mass_per_length * beam.length * self._omega(beam))
        if alpha:
            out = out + alpha * self.mass(beam)
        if beta:
            out = out + beta * self.stiffness(beam)
        return out

    def solve_structural(self, c_m, c_c, c_k, beam: BeamSymbols, rhs: ca.SX) -> ca.SX:
        """Diagonal solve when the projected matrices are diagonal, else a dense (small) solve."""
        if self.structure == "general":
            return super().solve_structural(c_m, c_c, c_k, beam, rhs)
        diag = ca.diag(c_m * self.mass(beam) + c_c * self.damping(beam) + c_k * self.stiffness(beam))
        return rhs / ca.repmat(diag, 1, rhs.shape[1])

    def natural_frequencies(self, beam: Beam | None = None, count: int | None = None) -> np.ndarray:
        """omega_n (rad/s) of the reduced model for a numeric beam (default: the nominal one);
        all, or the lowest ``count``."""
        omega = self._natural_frequencies(self.beam if beam is None else beam)
        return omega if count is None else omega[:count]

    def _natural_frequencies(self, beam: Beam) -> np.ndarray:
        if beam is self.beam:
            return self.nominal_frequencies.copy()
        k = (beam.flexural_rigidity / beam.length**3 * self._k_hat + self._s_t + self._s_r / beam.length**2)
        return np.sqrt(np.sort(np.linalg.eigvalsh(k)) / (beam.mass_per_length * beam.length))
