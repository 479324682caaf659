"""Olsson's two-mass vehicle: its matrices written by hand, its limits, IDAS, and Fig. 12 of Bowe & Mullarkey.

Hand-written form (modal basis, phi, phi', phi'' at X(t), c = c0 + a t, s = 1 for the
body in static equilibrium at entry, 0 for the spring unstretched), in q = [r; z]:

    M = [[m L I + Mw phi phi^T, 0], [0, Mv]]
    C = [[2 Mw c phi phi'^T + c1 phi phi^T, -c1 phi], [-c1 phi^T, c1]]
    K = [[Mw phi (c^2 phi'' + a phi')^T + k1 phi phi^T + c1 c phi phi'^T, -k1 phi],
         [-k1 phi^T - c1 c phi'^T, k1]] (+ the beam's EI L diag(alpha^4))
    f = [-(Mw + s Mv) g phi; -(1 - s) Mv g]
"""

from __future__ import annotations

import numpy as np
import pytest

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.basis.modal import characteristic_roots, mode_values
from symbeam.reproduce.olsson import critical_speed, daf_curve, olsson_system, olsson_vehicle
from symbeam.vehicles import TwoMassVehicle

BEAM = Beam(25.0, 2.87e9, 2.9, 2303.0)
N = 6


@pytest.mark.parametrize("initial", ["static", "zero"])
def test_matrices_equal_the_hand_written_form(initial):
    vehicle = TwoMassVehicle(5757.5, 23030.0, 2.3e6, 5.8e4, initial=initial)
    speed, accel = 60.0, 3.0
    system = build_system(BEAM, vehicle, Motion(speed, accel), modes=N)
    p = system.defaults
    beta = characteristic_roots("pinned-pinned", N)
    alpha = beta / BEAM.length
    mw, mv, k1, c1, g, s = 5757.5, 23030.0, 2.3e6, 5.8e4, 9.81, float(initial == "static")
    for t in (0.05, 0.2, 0.31):
        x, c = speed * t + accel * t**2 / 2, speed + accel * t
        xi = x / BEAM.length
        phi, d1, d2 = (mode_values("pinned-pinned", N, xi, k) / BEAM.length**k for k in range(3))
        m_ref = np.zeros((N + 1, N + 1))
        c_ref, k_ref = m_ref.copy(), m_ref.copy()
        m_ref[:N, :N] = BEAM.mass * np.eye(N) + mw * np.outer(phi, phi)
        m_ref[N, N] = mv
        c_ref[:N, :N] = 2 * mw * c * np.outer(phi, d1) + c1 * np.outer(phi, phi)
        c_ref[:N, N], c_ref[N, :N], c_ref[N, N] = -c1 * phi, -c1 * phi, c1
        k_ref[:N, :N] = (np.diag(BEAM.flexural_rigidity * BEAM.length * alpha**4)
                         + mw * np.outer(phi, c**2 * d2 + accel * d1) + k1 * np.outer(phi, phi)
                         + c1 * c * np.outer(phi, d1))
        k_ref[:N, N], k_ref[N, :N], k_ref[N, N] = -k1 * phi, -k1 * phi - c1 * c * d1, k1
        f_ref = np.concatenate([-(mw + s * mv) * g * phi, [-(1 - s) * mv * g]])
        got = [np.asarray(a, dtype=float) for a in system.matrices(t, p)]
        for mine, ref in zip(got, (m_ref, c_ref, k_ref, f_ref[:, None])):
            # a few dozen operations on entries up to ~1e11 (K): 1e-12 of the largest entry
            assert np.abs(mine - ref).max() <= 1e-12 * np.abs(ref).max()


def test_soft_suspension_is_a_wheel_plus_a_constant_force():
    """k1, c1 -> 0 with the body in equilibrium: F_s = Mv g + k1 (Y - z) -> Mv g, a moving force.

    With k1 = 1e-6 N/m the suspension's dynamic force is ~k1 * 1 cm = 1e-8 N against
    forces of 2e5 N: the responses agree to ~1e-13, asserted 1e-10.
    """
    mw, mv = 5757.5, 23030.0
    motion = Motion(80.0)
    soft = simulate(build_system(BEAM, TwoMassVehicle(mw, mv, 1e-6, 0.0), motion), steps=300)
    pair = simulate(build_system(BEAM, [MovingMass(mw), MovingForce(mv * 9.81)], motion), steps=300)
    a, b = soft.deflection(12.5), pair.deflection(12.5)
    assert np.abs(a - b).max() <= 1e-10 * np.abs(b).max()
    assert np.abs(soft.contact_force(0) - pair.contact_force(0) - mv * 9.81).max() <= 1e-10 * mv * 9.81


def test_newmark_agrees_with_idas():
    """Newmark (average acceleration, second order) at 4000 steps against IDAS (rtol 1e-10).

    Measured: 2.4e-5, 6.1e-6, 1.5e-6 of the peak at 1000, 2000, 4000 steps (second order);
    1e-5 asserted at 4000.
    """
    system = olsson_system("zero")
    system_p = system.parameters(speed=0.3 * critical_speed())
    idas = simulate(system, method="idas", steps=100, params=system_p, rtol=1e-10, atol=1e-14)
    newmark = simulate(system, steps=4000, params=system_p)
    a, b = newmark.deflection(12.5)[::40], idas.deflection(12.5)
    assert np.abs(a - b).max() <= 1e-5 * np.abs(b).max()
    body_a, body_b = newmark.vehicle_displacement(0)[::40], idas.vehicle_displacement(0)
    assert np.abs(body_a - body_b).max() <= 1e-5 * np.abs(body_b).max()


RATIOS = np.array([0.05, 0.2, 0.4, 0.6, 0.76, 0.9, 1.0])


def test_figure_12_modes_and_elements_agree_and_stay_in_the_paper_range():
    """Fig. 12: the DAF of 6 modes and of 10 elements agree (the paper: both match Olsson).

    Measured differences are below 7e-4 (the 6-mode static deflection is 0.07 % short,
    10 elements exact at mid-span); 2e-3 asserted. With the body in static equilibrium at
    entry the curve lies in the paper's range, 1.0 to 1.7 (measured 1.030 at 0.05 and a
    peak of 1.665 near alpha = 0.76); with the spring unstretched at entry it does not (the
    body drops onto its spring: DAF 1.71 at alpha = 0.21 and 0.62 at alpha = 1).
    """
    static_modal = daf_curve(olsson_system("static"), RATIOS)
    static_fe = daf_curve(olsson_system("static", elements=10), RATIOS)
    assert np.abs(static_modal - static_fe).max() < 2e-3
    assert 1.0 < static_modal.min() and static_modal.max() < 1.7
    assert static_modal.argmax() == list(RATIOS).index(0.76)
    zero = daf_curve(olsson_system("zero"), RATIOS)
    assert zero[-1] < 0.7 and zero[1] > 1.7  # the two readings of "zero initial conditions" differ a lot


def test_crawling_vehicle_gives_the_static_deflection():
    """At 1 % of c_cr (2.4 m/s) the static-equilibrium vehicle loads the beam quasi-statically.

    The dynamic part is O(alpha) of the static deflection (the beam's free vibration
    started by the entry), and the 6-mode static deflection is 0.07 % short of
    P L^3 / 48 EI: measured DAF 0.9997; within 0.5 % asserted.
    """
    daf = daf_curve(olsson_system("static"), [0.01], steps=2000)
    assert abs(daf[0] - 1) < 0.005


def test_vehicle_parameters_from_the_ratios():
    v = olsson_vehicle()
    omega1 = np.pi**2 / 25.0**2 * np.sqrt(2.87e9 * 2.9 / 2303.0)
    assert np.isclose((v.wheel_mass + v.body_mass) / (2303.0 * 25.0), 0.5, rtol=1e-15)
    assert np.isclose(v.wheel_mass / v.body_mass, 0.25, rtol=1e-15)
    assert np.isclose(omega1 / np.sqrt(v.suspension_stiffness / v.body_mass), 3.0, rtol=1e-14)
    assert np.isclose(v.suspension_damping / (2 * np.sqrt(v.suspension_stiffness * v.body_mass)), 0.125, rtol=1e-14)
    assert np.isclose(critical_speed(), 2 * 25.0 * omega1 / (2 * np.pi), rtol=1e-15)
