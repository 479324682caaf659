"""Wheels meet the beam: the moving-mass terms, derived once for every basis.

For axle k at X_k(t), with the basis's shapes phi(x) (see :mod:`symbeam.basis`), the
wheel follows the beam, Y_k(t) = phi(X_k(t))^T q(t). Its acceleration is obtained by
CasADi's forward AD as the total time derivative along the motion, applied twice:

    dY/dt   = dY/dt|_q + dY/dq q'
    d2Y/dt2 = d(dY/dt)/dt|_(q,q') + d(dY/dt)/dq q' + d(dY/dt)/dq' q''
            = phi^T q'' + 2 c phi'^T q' + (c^2 phi'' + a phi')^T q    (the "full" model)

so the convective terms are never typed in. The "local" model keeps phi^T q'' only.
The force of the beam on the wheel (upward positive) is F_k = Mw (g + d2Y/dt2) for a
moving mass and F_k = P for a moving force; the beam carries -F_k at X_k, whose
generalised force is -phi(X_k) F_k. The equations of motion are the residual

    R(t, q, q', q'') = M_s q'' + C_s q' + K_s q + sum_k u_k(t) F_k(t, q, q', q'') = 0,

with u_k = phi(X_k) while the axle is on the beam (0 <= X_k <= L) and 0 otherwise.
Each F_k is affine in (q, q', q''), so each axle adds one rank-1 term u_k w_k^T to the
mass, damping and stiffness matrices: the structure the Newmark solver exploits.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .basis import Basis, BeamSymbols
from .vehicles import MovingForce, MovingMass

__all__ = ["AxleTerms", "axle_terms", "ON_BEAM_TOLERANCE"]

#: relative tolerance on "the axle is on the beam" (so that X(T) = L, up to rounding, is on)
ON_BEAM_TOLERANCE = 1e-9


@dataclass
class AxleTerms:
    """Symbolic quantities of one axle (all CasADi SX)."""

    position: ca.SX  #: X_k(t) (m)
    on_beam: ca.SX  #: 1 while 0 <= X_k <= L, else 0
    shapes: ca.SX  #: u_k = on_beam * phi(X_k) (n x 1)
    acceleration: ca.SX  #: d2Y/dt2 of the model (m/s^2); the full one for a moving force
    contact_force: ca.SX  #: F_k, force of the beam on the wheel, upward positive (N)


def axle_terms(basis: Basis, beam: BeamSymbols, axle: MovingForce | MovingMass, *, t: ca.SX, q: ca.SX,
               qd: ca.SX, qdd: ca.SX, position: ca.SX, load: ca.SX, gravity: ca.SX) -> AxleTerms:
    """Build the axle's terms.

    ``position`` is X_k(t) as an expression of the symbol ``t``; ``load`` is the axle's
    force P (moving force) or mass Mw (moving mass) symbol.
    """
    length = beam.length
    tol = ON_BEAM_TOLERANCE * length
    on = ca.logic_and(position >= -tol, position <= length + tol)
    # Off the beam the shapes are evaluated at mid-span (then multiplied by 0), so that
    # exponentials of far-away positions never overflow; if_else keeps the derivative of
    # the branch taken, so the convective terms are exact up to the ends.
    x_eval = ca.if_else(on, position, 0.5 * length)
    phi = basis.shapes(x_eval, beam)
    y = ca.dot(phi, q)
    ydot = ca.jtimes(y, ca.vertcat(t, q), ca.vertcat(1, qd))
    full = ca.jtimes(ydot, ca.vertcat(t, q, qd), ca.vertcat(1, qd, qdd))
    if isinstance(axle, MovingForce):
        accel, force = full, load
    elif axle.inertia == "full":
        accel, force = full, load * (gravity + full)
    else:
        accel = ca.dot(phi, qdd)
        force = load * (gravity + accel)
    # off the beam the wheel rolls on rigid ground: no acceleration, F = its weight
    accel = ca.if_else(on, accel, 0)
    return AxleTerms(position=position, on_beam=on, shapes=on * phi, acceleration=accel, contact_force=force)
