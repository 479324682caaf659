"""Bases: how the beam's deflection is written in generalised coordinates q.

    v(x, t) = phi(x)^T q(t)

A basis provides, as CasADi expressions of the beam's symbolic properties:

- ``shapes(x, beam)``: the column phi(x) (n x 1), differentiable in x by CasADi's AD;
- ``mass(beam)``, ``damping(beam)``, ``stiffness(beam)``: the structural matrices;
- ``solve_structural(c_m, c_c, c_k, beam, rhs)``: (c_m M + c_c C + c_k K)^-1 rhs,
  exploiting the basis's structure (diagonal for modes, banded for elements).

The wheels never see anything else of the basis: the moving-mass terms are written once,
in :mod:`symbeam.coupling`, for every basis.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

__all__ = ["Basis", "BeamSymbols"]


@dataclass(frozen=True)
class BeamSymbols:
    """The beam's properties as CasADi SX scalars (inputs of every built Function)."""

    length: ca.SX
    youngs_modulus: ca.SX
    second_moment: ca.SX
    mass_per_length: ca.SX
    damping_ratio: ca.SX

    @property
    def flexural_rigidity(self) -> ca.SX:
        return self.youngs_modulus * self.second_moment


class Basis:
    """Interface every basis implements (see the module docstring)."""

    #: number of generalised coordinates
    n_dof: int
    #: "diagonal" when mass, damping and stiffness are all diagonal, "banded" for elements, else "general"
    structure: str = "general"
    #: True if phi(x) = psi(x / L) with psi independent of every parameter, so that the shapes at
    #: fixed fractions of the span can be tabulated (:mod:`symbeam.integrate.tabulated`)
    scale_free_shapes: bool = False

    def shapes(self, x: ca.SX, beam: BeamSymbols) -> ca.SX:  # pragma: no cover - interface
        raise NotImplementedError

    def mass(self, beam: BeamSymbols) -> ca.SX:  # pragma: no cover - interface
        raise NotImplementedError

    def damping(self, beam: BeamSymbols) -> ca.SX:  # pragma: no cover - interface
        raise NotImplementedError

    def stiffness(self, beam: BeamSymbols) -> ca.SX:  # pragma: no cover - interface
        raise NotImplementedError

    def natural_frequencies(self, beam, count: int | None = None):  # pragma: no cover - interface
        """omega_n (rad/s) for a numeric :class:`~symbeam.beam.Beam`: all, or the lowest ``count``."""
        raise NotImplementedError

    def flexural_rigidity_at(self, x, beam: BeamSymbols):
        """EI at x (N m^2); uniform by default (a basis with segments overrides it)."""
        return beam.flexural_rigidity

    def solve_structural(self, c_m, c_c, c_k, beam: BeamSymbols, rhs: ca.SX) -> ca.SX:
        """(c_m M + c_c C + c_k K)^-1 rhs; the default is a dense solve."""
        a = c_m * self.mass(beam) + c_c * self.damping(beam) + c_k * self.stiffness(beam)
        return ca.solve(a, rhs)
