"""Independent checks of Fig. 7's contact-loss times (paper: F < 0 from 0.085 s to 0.099 s).

symbeam gives 0.0809-0.0981 s (6 modes, 500 steps) and 0.0820-0.0975 s converged. This
script asks whether a plausible difference in the paper's method moves the first F < 0
interval to 0.085 s, with two plain NumPy Newmark loops (average acceleration, 500 steps)
written without symbeam's derivation or integrator:

1. the modal form of the paper's Eq. 20 typed in (modes from symbeam.basis.modal), with the
   time-varying matrices at t_{n+1} (as symbeam) or at t_n;
2. the finite element form of Eq. 33: Hermite cubic elements, consistent mass.

Loop 2 is also the independent check of symbeam's finite element model (FiniteElementBasis
through the one coupling, as ``symbeam reproduce bowe2008`` runs it): with 10 elements the two
F / (Mw g) histories agree to 3e-12 (tests/regression/test_bowe2008.py asserts 1e-9).

Fixed-free cantilever of Akin & Mofid, Mw = 2629 kg, full model, 50.8 m/s. Run:

    python studies/bowe2008/check_contact_loss.py
"""

from __future__ import annotations

import numpy as np

from symbeam.basis.modal import characteristic_roots, mode_values
from symbeam.response import negative_intervals

LENGTH, EI, MASS_PER_LENGTH = 7.62, 2.07e11 * 4.58e-5, 46.0  # m, N m^2, kg/m
WHEEL, GRAVITY, SPEED = 2629.0, 9.81, 50.8  # kg, m/s^2, m/s


def newmark(matrices, n_dof: int, steps: int, *, at_start: bool = False):
    """Average-acceleration Newmark; ``matrices(t)`` -> (M, C, K, f, contact_row(d, v, a) -> F/(Mw g))."""
    h = LENGTH / SPEED / steps
    d, v = np.zeros(n_dof), np.zeros(n_dof)
    m, _, _, f, _ = matrices(0.0)
    a = np.linalg.solve(m, f)
    times, ratio = [0.0], [1.0]
    for k in range(steps):
        t1 = (k + 1) * h
        m, c, kk, f, contact = matrices(k * h if at_start else t1)
        d_pred, v_pred = d + h * v + h * h / 4 * a, v + h / 2 * a
        a = np.linalg.solve(m + h / 2 * c + h * h / 4 * kk, f - c @ v_pred - kk @ d_pred)
        d, v = d_pred + h * h / 4 * a, v_pred + h / 2 * a
        if at_start:  # the contact force at t_{n+1} with the shapes there
            contact = matrices(t1)[4]
        times.append(t1)
        ratio.append(contact(d, v, a))
    return np.array(times), np.array(ratio)


def modal(n_modes: int = 6):
    alpha = characteristic_roots("fixed-free", n_modes) / LENGTH

    def matrices(t):
        xi = min(SPEED * t / LENGTH, 1.0)
        phi = mode_values("fixed-free", n_modes, xi, 0)
        dphi = mode_values("fixed-free", n_modes, xi, 1) / LENGTH
        ddphi = mode_values("fixed-free", n_modes, xi, 2) / LENGTH**2
        m = MASS_PER_LENGTH * LENGTH * np.eye(n_modes) + WHEEL * np.outer(phi, phi)
        c = 2 * WHEEL * SPEED * np.outer(phi, dphi)
        k = EI * LENGTH * np.diag(alpha**4) + WHEEL * SPEED**2 * np.outer(phi, ddphi)

        def contact(d, v, a):
            return 1 + (phi @ a + 2 * SPEED * dphi @ v + SPEED**2 * ddphi @ d) / GRAVITY
        return m, c, k, -WHEEL * GRAVITY * phi, contact
    return matrices, n_modes


def finite_elements(n_elements: int = 10):
    le = LENGTH / n_elements
    n_nodes_dof = 2 * (n_elements + 1)
    me = MASS_PER_LENGTH * le / 420 * np.array([
        [156, 22 * le, 54, -13 * le], [22 * le, 4 * le**2, 13 * le, -3 * le**2],
        [54, 13 * le, 156, -22 * le], [-13 * le, -3 * le**2, -22 * le, 4 * le**2]])
    ke = EI / le**3 * np.array([
        [12, 6 * le, -12, 6 * le], [6 * le, 4 * le**2, -6 * le, 2 * le**2],
        [-12, -6 * le, 12, -6 * le], [6 * le, 2 * le**2, -6 * le, 4 * le**2]])
    m_s, k_s = np.zeros((n_nodes_dof, n_nodes_dof)), np.zeros((n_nodes_dof, n_nodes_dof))
    for e in range(n_elements):
        block = slice(2 * e, 2 * e + 4)
        m_s[block, block] += me
        k_s[block, block] += ke
    free = np.arange(2, n_nodes_dof)  # clamped at x = 0: v1 = theta1 = 0
    m_s, k_s = m_s[np.ix_(free, free)], k_s[np.ix_(free, free)]

    def shapes(x):
        e = min(int(x / le), n_elements - 1)
        xi = (x - e * le) / le
        rows = [
            [1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, le * (xi**3 - xi**2)],
            [(-6 * xi + 6 * xi**2) / le, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / le, 3 * xi**2 - 2 * xi],
            [(-6 + 12 * xi) / le**2, (-4 + 6 * xi) / le, (6 - 12 * xi) / le**2, (6 * xi - 2) / le]]
        out = np.zeros((3, n_nodes_dof))
        out[:, 2 * e:2 * e + 4] = rows
        return out[:, free]

    def matrices(t):
        u, du, ddu = shapes(min(SPEED * t, LENGTH))
        m = m_s + WHEEL * np.outer(u, u)
        c = 2 * WHEEL * SPEED * np.outer(u, du)
        k = k_s + WHEEL * SPEED**2 * np.outer(u, ddu)

        def contact(d, v, a):
            return 1 + (u @ a + 2 * SPEED * du @ v + SPEED**2 * ddu @ d) / GRAVITY
        return m, c, k, -WHEEL * GRAVITY * u, contact
    return matrices, len(free)


def main() -> None:
    print("first F < 0 intervals, fixed-free, full model, 50.8 m/s, 500 Newmark steps (paper: 0.085-0.099 s)")
    for label, (matrices, n), at_start in (
            ("modal, 6 modes, matrices at t_(n+1)", modal(6), False),
            ("modal, 6 modes, matrices at t_n", modal(6), True),
            ("modal, 24 modes, matrices at t_(n+1)", modal(24), False),
            ("finite elements, 10 elements", finite_elements(10), False),
            ("finite elements, 40 elements", finite_elements(40), False)):
        t, ratio = newmark(matrices, n, 500, at_start=at_start)
        intervals = negative_intervals(t, ratio)
        print(f"  {label:40s} " + ", ".join(f"{a:.4f}-{b:.4f} s" for a, b in intervals))


if __name__ == "__main__":
    main()
