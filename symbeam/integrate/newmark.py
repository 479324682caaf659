"""Newmark-beta time integration as a CasADi step Function rolled with ``mapaccum``.

With step h and the matrices evaluated at t_{n+1}, the predictors

    d~ = d_n + h v_n + h^2 (1/2 - beta) a_n,      v~ = v_n + h (1 - gamma) a_n

turn the equations at t_{n+1} into a linear system for a_{n+1}:

    (M + gamma h C + beta h^2 K) a_{n+1} = -R(t_{n+1}, d~, v~, 0),

then d_{n+1} = d~ + beta h^2 a_{n+1}, v_{n+1} = v~ + gamma h a_{n+1}. The initial
acceleration solves M(0) a_0 = -R(0, d_0, v_0, 0). Defaults beta = 1/4, gamma = 1/2
(average acceleration: unconditionally stable, second order, no numerical damping).

The effective matrix is the structural part S = M_s + gamma h C_s + beta h^2 K_s
(diagonal for modes) plus one rank-1 term u_k w_k^T per axle, with
w_k = dF_k/dq'' + gamma h dF_k/dq' + beta h^2 dF_k/dq. ``solve="structured"`` (default)
uses the Woodbury identity on it, so each step costs O(n k + k^3) on top of applying S^-1;
``solve="dense"`` assembles the matrix and solves it by LU (a check, and a benchmark).

The whole traversal is one MX Function of the parameter vector p, so it can be mapped
over parameters, differentiated and code-generated.
"""

from __future__ import annotations

import casadi as ca

from ..errors import InputError
from ..system import System

__all__ = ["newmark_function", "SOLVES"]

SOLVES = ("structured", "dense")


def _check(steps, after_exit_steps, beta, gamma, solve):
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise InputError("solver.steps", steps, "an integer >= 1")
    if isinstance(after_exit_steps, bool) or not isinstance(after_exit_steps, int) or after_exit_steps < 0:
        raise InputError("after_exit_steps", after_exit_steps, "an integer >= 0")
    if not 0 < gamma <= 1:
        raise InputError("solver.gamma", gamma, "0 < gamma <= 1 (1/2 for second order)")
    if not 0 < beta <= 0.5:
        raise InputError("solver.beta", beta, "0 < beta <= 1/2 (1/4 for average acceleration)")
    if solve not in SOLVES:
        raise InputError("solver.solve", solve, "one of " + ", ".join(SOLVES))


def _acceleration(system: System, t, d, v, h_coefs, p, solve: str):
    """Solve (M + c_c C + c_k K) a = -R(t, d, v, 0) for a, with (c_c, c_k) = h_coefs."""
    c_c, c_k = h_coefs
    n = system.n_dof
    r0 = system.residual_function(t, d, v, ca.SX.zeros(n), p)
    if solve == "dense":
        m, c, k, _ = system.matrices(t, p)
        return ca.solve(m + c_c * c + c_k * k, -r0)
    beam = _beam_symbols(system, p)
    u, f_m, f_c, f_k = system.axle_matrices(t, p)
    w = f_m + c_c * f_c + c_k * f_k  # (axles x n)
    y = system.basis.solve_structural(1, c_c, c_k, beam, -r0)
    if system.n_axles == 1 and system.axles[0].has_inertia:
        z = system.basis.solve_structural(1, c_c, c_k, beam, u)
        return y - z * ((w @ y) / (1 + w @ z))
    if not any(a.has_inertia for a in system.axles):
        return y  # moving forces only: w = 0
    z = system.basis.solve_structural(1, c_c, c_k, beam, u)
    small = ca.SX.eye(system.n_axles) + w @ z
    return y - z @ ca.solve(small, w @ y)


def _beam_symbols(system: System, p):
    from ..basis import BeamSymbols
    sym = dict(zip(system.parameter_names, ca.vertsplit(p)))
    return BeamSymbols(sym["length"], sym["youngs_modulus"], sym["second_moment"], sym["mass_per_length"],
                       sym["damping_ratio"])


def step_function(system: System, beta: float = 0.25, gamma: float = 0.5, solve: str = "structured") -> ca.Function:
    """One Newmark step: (z_n = [d; v; a], t_{n+1}, h, p) -> z_{n+1}."""
    n = system.n_dof
    z = ca.SX.sym("z", 3 * n)
    t1, h = ca.SX.sym("t1"), ca.SX.sym("h")
    p = ca.SX.sym("p", system.p.shape[0])
    d, v, a = z[:n], z[n:2 * n], z[2 * n:]
    d_pred = d + h * v + h**2 * (0.5 - beta) * a
    v_pred = v + h * (1 - gamma) * a
    a1 = _acceleration(system, t1, d_pred, v_pred, (gamma * h, beta * h**2), p, solve)
    z1 = ca.vertcat(d_pred + beta * h**2 * a1, v_pred + gamma * h * a1, a1)
    return ca.Function("newmark_step", [z, t1, h, p], [z1], ["z", "t1", "h", "p"], ["z1"])


def newmark_function(system: System, steps: int = 500, *, after_exit_steps: int = 0, beta: float = 0.25,
                     gamma: float = 0.5, solve: str = "structured") -> ca.Function:
    """The traversal as one Function: p -> (time, q, qd, qdd), each with ``steps + after_exit_steps + 1`` columns.

    ``steps`` equal steps cover [0, T] (T: the last axle leaves); ``after_exit_steps``
    more, of the same length, follow in free vibration. Zero initial displacement and
    velocity; the initial acceleration comes from the equations at t = 0.
    """
    _check(steps, after_exit_steps, beta, gamma, solve)
    key = ("newmark", steps, after_exit_steps, float(beta), float(gamma), solve)
    if key in system._functions:
        return system._functions[key]
    n = system.n_dof
    step = step_function(system, beta, gamma, solve)
    p_sym = ca.SX.sym("p", system.p.shape[0])
    zero = ca.SX.zeros(n)
    a0 = _acceleration(system, 0, zero, zero, (0, 0), p_sym, solve)
    init = ca.Function("newmark_init", [p_sym], [a0, system.exit_time(p_sym) / steps], ["p"], ["a0", "h"])
    p = ca.MX.sym("p", system.p.shape[0])
    a0, h = init(p)
    total = steps + after_exit_steps
    z0 = ca.vertcat(ca.MX.zeros(2 * n), a0)
    ks = ca.DM(list(range(1, total + 1))).T
    z = step.mapaccum("newmark_steps", total)(z0, h * ks, h, p)
    zs = ca.horzcat(z0, z)
    times = ca.horzcat(0, h * ks)
    f = ca.Function("newmark", [p], [times, zs[:n, :], zs[n:2 * n, :], zs[2 * n:, :]], ["p"],
                    ["time", "q", "qd", "qdd"])
    system._functions[key] = f
    return f
