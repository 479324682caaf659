"""Time integrators, all behind :func:`simulate`.

- ``"newmark"``: Newmark-beta rolled with ``mapaccum`` (:mod:`symbeam.integrate.newmark`);
  differentiable and code-generable.
- ``"idas"``, ``"cvodes"``: SUNDIALS through CasADi (:mod:`symbeam.integrate.sundials`),
  adaptive and error-controlled: the tight-tolerance cross-check.

Each returns a :class:`~symbeam.response.Response` on the same time grid: ``steps`` equal
steps over the traversal [0, T] and, if asked, free vibration after it.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError, SolverError
from ..response import Response
from ..system import System
from .newmark import newmark_function

__all__ = ["simulate", "METHODS", "after_exit_steps", "check_newmark_stability", "highest_frequency"]

METHODS = ("newmark", "idas", "cvodes")


def after_exit_steps(system: System, steps: int, p=None) -> int:
    """Number of steps (of the traversal's length) that cover ``system.motion.after_exit`` seconds."""
    after = system.motion.after_exit
    if after <= 0:
        return 0
    p = system.defaults if p is None else p
    h = float(system.exit_time(p)) / steps
    count = after / h if math.isfinite(h) and h > 0 else math.nan
    if not math.isfinite(count):
        raise SolverError("simulate", f"time step h = T / steps = {h!r} s, from the exit time T of the parameters "
                          "(length, speed, acceleration), is not a finite number > 0")
    return int(math.ceil(count - 1e-9))


def highest_frequency(system: System, p) -> tuple[float, str]:
    """(omega_max in rad/s, "=" or "<="): the highest natural frequency of ``system`` at the parameters p.

    The beam's: exact for the analytic modes and for meshes of at most
    :data:`symbeam.cases.EXACT_FREQUENCY_DOFS` DOFs, else the element bound of
    :func:`symbeam.cases.finite_element_frequency_bound` ("<="); a linear sprung wheel's
    sqrt(k / Mw) if higher. Other bases (modes of a mesh, a damper): their nominal highest
    frequency scaled by sqrt(E I / m) / L^2 at p against the nominal beam.
    """
    from ..basis.fe import FiniteElementBasis
    from ..basis.modal import ModalBasis
    from ..beam import Beam
    from ..cases import EXACT_FREQUENCY_DOFS, finite_element_frequency_bound
    from ..vehicles import SprungWheel
    values = dict(zip(system.parameter_names, (float(v) for v in p)))
    length, rigidity = values["length"], values["youngs_modulus"] * values["second_moment"]
    mass = values["mass_per_length"]
    nominal = system.beam
    scale = math.sqrt(rigidity / mass / (nominal.flexural_rigidity / nominal.mass_per_length)) * (
        nominal.length / length) ** 2
    basis, relation = system.basis, "="
    if isinstance(basis, ModalBasis):
        alpha = float(basis.betas[-1]) / length
        omega = alpha * alpha * math.sqrt(rigidity / mass)
    elif isinstance(basis, FiniteElementBasis) and basis.n_dof <= EXACT_FREQUENCY_DOFS:
        beam = Beam(length, values["youngs_modulus"], values["second_moment"], mass, nominal.supports,
                    damping_ratio=values["damping_ratio"])
        omega = float(np.max(basis.natural_frequencies(beam)))
    elif isinstance(basis, FiniteElementBasis):
        omega, relation = finite_element_frequency_bound(basis) * scale, "<="
    else:
        omega = float(np.max(system.natural_frequencies())) * scale
    for k, axle in enumerate(system.axles):
        if isinstance(axle, SprungWheel) and axle.contact_law == "linear":
            suffix = "" if k == 0 else f"_{k + 1}"
            omega = max(omega, math.sqrt(values["contact_stiffness" + suffix] / values["mass" + suffix]))
    return omega, relation


def check_newmark_stability(system: System, steps: int, beta: float, gamma: float, p) -> None:
    """Refuse (InputError) Newmark parameters for which the scheme would not be stable at these steps.

    gamma < 1/2 amplifies every mode; 2 beta < gamma (e.g. beta = 1/6, linear acceleration) is
    stable only for h omega_max <= Omega_crit (:func:`symbeam.cases.newmark_stability_limit`),
    h = T / steps; such a scheme with a Hertzian contact (no fixed omega_max) is refused. The
    defaults (beta = 1/4, gamma = 1/2) are unconditionally stable: nothing is computed.
    """
    from ..cases import require_stable_newmark
    from ..vehicles import SprungWheel
    if isinstance(beta, bool) or not isinstance(beta, (int, float)) or not 0 < beta <= 0.5:
        raise InputError("solver.beta", beta, "0 < beta <= 1/2 (1/4 for average acceleration)")
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float)) or not 0.5 <= gamma <= 1:
        raise InputError("solver.gamma", gamma, "1/2 <= gamma <= 1 (gamma < 1/2 amplifies every mode: unstable)")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise InputError("solver.steps", steps, "an integer >= 1")
    values = dict(zip(system.parameter_names, (float(v) for v in p)))
    hertz = any(isinstance(a, SprungWheel) and a.contact_law == "hertz" for a in system.axles)
    require_stable_newmark(steps, beta, gamma, values["damping_ratio"], float(system.exit_time(p)),
                           lambda: highest_frequency(system, p), hertz=hertz)


def simulate(system: System, *, method: str = "newmark", steps: int = 500, params=None,
             beta: float = 0.25, gamma: float = 0.5, rtol: float = 1e-8, atol: float = 1e-12,
             solve: str = "auto") -> Response:
    """Integrate ``system`` over the traversal (and free vibration, if the motion asks).

    Parameters
    ----------
    method
        ``"newmark"``, ``"idas"`` or ``"cvodes"``.
    steps
        Equal steps over [0, T]; the response has ``steps + 1`` samples there.
    params
        Numeric parameter vector (default: the case's, ``system.parameters()``).
    beta, gamma
        Newmark parameters (average acceleration by default).
    rtol, atol
        Tolerances of IDAS and CVODES (relative, absolute in the units of q).
    solve
        Newmark's linear solve: ``"structured"`` (Woodbury on the rank-1 wheel terms),
        ``"dense"``, or ``"auto"`` (:func:`~symbeam.integrate.newmark.default_solve`).
    """
    if method not in METHODS:
        raise InputError("solver.method", method, "one of " + ", ".join(METHODS))
    p = system.defaults if params is None else np.asarray(params, dtype=float).ravel()
    if p.shape != system.defaults.shape:
        raise InputError("params", f"{p.size} values", f"{system.defaults.size} values, in the order of "
                         "system.parameter_names: " + ", ".join(system.parameter_names))
    exit_time = float(system.exit_time(p))
    if not (math.isfinite(exit_time) and exit_time > 0):
        raise SolverError("simulate", f"exit time T = {exit_time!r} s from the parameters (length, speed, "
                          "acceleration) is not a finite number > 0")
    n_after = after_exit_steps(system, steps, p) if isinstance(steps, int) and steps >= 1 else 0
    if method == "newmark":
        check_newmark_stability(system, steps, beta, gamma, p)
        f = newmark_function(system, steps, after_exit_steps=n_after, beta=beta, gamma=gamma, solve=solve)
        t, q, qd, qdd = (np.asarray(o) for o in f(p))
        return Response(system, p, t.ravel(), q, qd, qdd, steps, method)
    from .sundials import integrate_sundials
    return integrate_sundials(system, method=method, steps=steps, after_exit_steps=n_after, params=p,
                              rtol=rtol, atol=atol)
