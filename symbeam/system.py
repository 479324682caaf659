"""The symbolic system: equations of motion with every physical quantity a CasADi input.

    M(t, p) q'' + C(t, p) q' + K(t, p) q = f(t, p)

is derived from the coupling's residual (:mod:`symbeam.coupling`) by differentiation:
M = dR/dq'', C = dR/dq', K = dR/dq, f = -R(q = q' = q'' = 0). The parameter vector p
holds the beam's properties, gravity, the motion and each axle's force or mass, so one
built system serves a single run, a sweep, a gradient and generated C code.

:func:`hand_written_matrices` is the paper's Eq. 20 typed in independently; tests
check that the derived matrices equal it.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import motion as motion_mod
from .basis import Basis, BeamSymbols
from .basis.modal import ModalBasis
from .beam import Beam
from .coupling import AxleTerms, axle_terms
from .errors import InputError
from .motion import Motion
from .validation import check_positive
from .vehicles import Axle, MovingForce, as_axles

__all__ = ["System", "build_system", "hand_written_matrices", "GRAVITY"]

GRAVITY = 9.81  #: m/s^2, unless a case sets ``gravity``

_BEAM_NAMES = ("length", "youngs_modulus", "second_moment", "mass_per_length", "damping_ratio")


def _axle_parameter(k: int, axle: Axle) -> str:
    base = "force" if isinstance(axle, MovingForce) else "mass"
    return base if k == 0 else f"{base}_{k + 1}"


@dataclass
class System:
    """A built system. Attributes are CasADi symbols, expressions and Functions.

    Use :meth:`parameters` to get the numeric parameter vector (the case's values, with
    overrides by name) and pass it to the Functions or to an integrator.
    """

    beam: Beam
    basis: Basis
    axles: tuple
    motion: Motion
    gravity: float
    parameter_names: tuple[str, ...]
    defaults: np.ndarray
    t: ca.SX
    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    p: ca.SX
    beam_symbols: BeamSymbols
    residual: ca.SX
    terms: list[AxleTerms]
    travel: float  #: distance the leading axle covers until the last one leaves (m)
    _functions: dict = field(default_factory=dict, repr=False)

    @property
    def n_dof(self) -> int:
        return self.q.shape[0]

    @property
    def n_axles(self) -> int:
        return len(self.axles)

    def parameters(self, **overrides: float) -> np.ndarray:
        """Numeric parameter vector: the case's values, with any overridden by name."""
        values = self.defaults.copy()
        for name, value in overrides.items():
            if name not in self.parameter_names:
                raise InputError(f"parameter {name!r}", value, "one of " + ", ".join(self.parameter_names))
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise InputError(f"parameter {name!r}", value, "a real number (SI units)")
            values[self.parameter_names.index(name)] = float(value)
        return values

    def symbol(self, name: str) -> ca.SX:
        """The SX symbol of the parameter ``name``."""
        return self.p[self.parameter_names.index(name)]

    def exit_time_expr(self) -> ca.SX:
        """T(p): time at which the last axle leaves the beam (s)."""
        distance = self.beam_symbols.length + max(a.offset for a in self.axles)
        return motion_mod.exit_time(distance, self.symbol("speed"), self.symbol("acceleration"))

    # -- Functions, built once and cached -----------------------------------------------
    def _cached(self, key, build):
        if key not in self._functions:
            self._functions[key] = build()
        return self._functions[key]

    @property
    def matrices(self) -> ca.Function:
        """(t, p) -> (M, C, K, f) with M q'' + C q' + K q = f."""
        def build():
            r = self.residual
            m = ca.jacobian(r, self.qdd)
            c = ca.jacobian(r, self.qd)
            k = ca.jacobian(r, self.q)
            zero = ca.DM.zeros(self.n_dof)
            f = -ca.substitute(r, ca.vertcat(self.q, self.qd, self.qdd), ca.vertcat(zero, zero, zero))
            return ca.Function("matrices", [self.t, self.p], [m, c, k, f], ["t", "p"], ["M", "C", "K", "f"])
        return self._cached("matrices", build)

    @property
    def residual_function(self) -> ca.Function:
        """(t, q, qd, qdd, p) -> R."""
        return self._cached("residual", lambda: ca.Function(
            "residual", [self.t, self.q, self.qd, self.qdd, self.p], [self.residual],
            ["t", "q", "qd", "qdd", "p"], ["R"]))

    @property
    def axle_matrices(self) -> ca.Function:
        """(t, p) -> (U, F_m, F_c, F_k): u_k as columns of U and the rows dF_k/dq'', dF_k/dq', dF_k/dq."""
        def build():
            u = ca.horzcat(*[tm.shapes for tm in self.terms])
            force = ca.vertcat(*[tm.contact_force for tm in self.terms])
            return ca.Function("axle_matrices", [self.t, self.p],
                               [u, ca.jacobian(force, self.qdd), ca.jacobian(force, self.qd),
                                ca.jacobian(force, self.q)], ["t", "p"], ["U", "Fm", "Fc", "Fk"])
        return self._cached("axle_matrices", build)

    @property
    def axle_outputs(self) -> ca.Function:
        """(t, q, qd, qdd, p) -> (position, on_beam, acceleration, contact_force), one row per axle."""
        def build():
            cols = [ca.vertcat(*[getattr(tm, name) for tm in self.terms])
                    for name in ("position", "on_beam", "acceleration", "contact_force")]
            return ca.Function("axle_outputs", [self.t, self.q, self.qd, self.qdd, self.p], cols,
                               ["t", "q", "qd", "qdd", "p"], ["position", "on_beam", "acceleration", "contact_force"])
        return self._cached("axle_outputs", build)

    @property
    def field(self) -> ca.Function:
        """(x, q, p) -> (deflection v (m), bending moment EI v'' (N m)) at one point x."""
        def build():
            x = ca.SX.sym("x")
            phi = self.basis.shapes(x, self.beam_symbols)
            d2 = ca.jacobian(ca.jacobian(phi, x), x)
            v = ca.dot(phi, self.q)
            moment = self.basis.flexural_rigidity_at(x, self.beam_symbols) * ca.dot(d2, self.q)
            return ca.Function("field", [x, self.q, self.p], [v, moment], ["x", "q", "p"],
                               ["deflection", "bending_moment"])
        return self._cached("field", build)

    @property
    def exit_time(self) -> ca.Function:
        """p -> T (s)."""
        return self._cached("exit_time", lambda: ca.Function("exit_time", [self.p], [self.exit_time_expr()],
                                                             ["p"], ["T"]))

    def natural_frequencies(self) -> np.ndarray:
        """omega_n (rad/s) of the basis for the case's beam."""
        return self.basis.natural_frequencies(self.beam)


def build_system(beam: Beam, vehicle, motion: Motion, *, basis: Basis | None = None, modes: int = 6,
                 gravity: float = GRAVITY) -> System:
    """Build the symbolic system for ``vehicle`` (an axle or a list of axles) on ``beam``.

    Parameters
    ----------
    beam
        The beam (SI units).
    vehicle
        A :class:`~symbeam.vehicles.MovingForce`, a :class:`~symbeam.vehicles.MovingMass`,
        or a sequence of them.
    motion
        Entry speed, acceleration and free vibration after exit.
    basis
        The basis; by default ``ModalBasis(beam.supports, modes)``.
    gravity
        g (m/s^2), > 0.
    """
    axles = as_axles(vehicle)
    gravity = check_positive("gravity", gravity, "m/s^2")
    travel = beam.length + max(a.offset for a in axles)
    motion.check_exits(travel)
    if basis is None:
        basis = ModalBasis(beam.supports, modes)
    names = list(_BEAM_NAMES) + ["gravity", "speed", "acceleration"]
    values = [getattr(beam, n) for n in _BEAM_NAMES] + [gravity, motion.speed, motion.acceleration]
    for k, axle in enumerate(axles):
        names.append(_axle_parameter(k, axle))
        values.append(axle.force if isinstance(axle, MovingForce) else axle.mass)
    p = ca.SX.sym("p", len(names))
    sym = dict(zip(names, ca.vertsplit(p)))
    beam_sym = BeamSymbols(*(sym[n] for n in _BEAM_NAMES))
    n = basis.n_dof
    t, q, qd, qdd = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    lead = motion_mod.position(t, sym["speed"], sym["acceleration"])
    terms = [axle_terms(basis, beam_sym, axle, t=t, q=q, qd=qd, qdd=qdd, position=lead - axle.offset,
                        load=sym[_axle_parameter(k, axle)], gravity=sym["gravity"])
             for k, axle in enumerate(axles)]
    residual = basis.mass(beam_sym) @ qdd + basis.damping(beam_sym) @ qd + basis.stiffness(beam_sym) @ q
    for tm in terms:
        residual += tm.shapes * tm.contact_force
    return System(beam=beam, basis=basis, axles=axles, motion=motion, gravity=gravity, parameter_names=tuple(names),
                  defaults=np.array(values, dtype=float), t=t, q=q, qd=qd, qdd=qdd, p=p, beam_symbols=beam_sym,
                  residual=residual, terms=terms, travel=travel)


def hand_written_matrices(system: System) -> ca.Function:
    """The paper's Eq. 20 typed in, independently of the AD derivation: (t, p) -> (M, C, K, f).

    For each axle on the beam, with phi, phi', phi'' at X_k(t) from closed-form
    derivatives of the modal basis, c = c0 + a t and a the acceleration:
    M = m L I + Mw phi phi^T, C = 2 zeta m L diag(omega) + 2 Mw c phi phi'^T,
    K = EI L diag(alpha^4) + Mw c^2 phi phi''^T + Mw a phi phi'^T, f = -Mw g phi
    (local model: M only; moving force: f = -P phi).
    """
    basis = system.basis
    if not isinstance(basis, ModalBasis):
        raise TypeError("hand_written_matrices is the modal form (Eq. 20); use a ModalBasis")
    sym = dict(zip(system.parameter_names, ca.vertsplit(system.p)))
    length, ei, mass, zeta = sym["length"], sym["youngs_modulus"] * sym["second_moment"], sym["mass_per_length"], \
        sym["damping_ratio"]
    t = system.t
    n = basis.n_dof
    betas = ca.DM(basis.betas)
    alpha = betas / length
    omega = betas**2 / length**2 * ca.sqrt(ei / mass)
    m_mat = mass * length * ca.DM.eye(n)
    c_mat = ca.diag(2 * zeta * mass * length * omega)
    k_mat = ca.diag(ei * length * alpha**4)
    f_vec = ca.SX.zeros(n)
    speed = motion_mod.velocity(t, sym["speed"], sym["acceleration"])
    accel = sym["acceleration"]
    a_c, b_c, c_c, d_c = (ca.DM(basis.coefficients[:, j]) for j in range(4))
    for k, axle in enumerate(system.axles):
        x = motion_mod.position(t, sym["speed"], accel) - axle.offset
        on = ca.logic_and(x >= -1e-9 * length, x <= length * (1 + 1e-9))
        z = alpha * x  # beta xi
        cz, sz, e0, e1 = ca.cos(z), ca.sin(z), ca.exp(-z), ca.exp(z - betas)
        phi = a_c * cz + b_c * sz + c_c * e0 + d_c * e1
        dphi = alpha * (-a_c * sz + b_c * cz - c_c * e0 + d_c * e1)
        ddphi = alpha**2 * (-a_c * cz - b_c * sz + c_c * e0 + d_c * e1)
        load = sym[_axle_parameter(k, axle)]
        if isinstance(axle, MovingForce):
            f_vec -= on * load * phi
            continue
        f_vec -= on * load * sym["gravity"] * phi
        m_mat += on * load * (phi @ phi.T)
        if axle.inertia == "full":
            c_mat += on * 2 * load * speed * (phi @ dphi.T)
            k_mat += on * load * (speed**2 * (phi @ ddphi.T) + accel * (phi @ dphi.T))
    return ca.Function("eq20", [t, system.p], [m_mat, c_mat, k_mat, f_vec], ["t", "p"], ["M", "C", "K", "f"])
