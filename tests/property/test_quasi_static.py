"""Quasi-static limit: a slow moving force follows the static influence line.

As c -> 0 the deflection at x0 under a force P at X(t) = c t tends to the static
deflection -P G(x0, X) with the closed-form Green's functions (EI v'''' = P delta(x - X)):

- pinned-pinned, with a = X, b = L - X: G = b x (L^2 - b^2 - x^2) / (6 EI L) for x <= a,
  and by Maxwell's reciprocity G(x, a) = G(a, x) for x >= a;
- fixed-free (clamped at x = 0): G = x^2 (3 a - x) / (6 EI) for x <= a, a^2 (3 x - a) / (6 EI) for x >= a.

The tolerance is the size of the dynamic part at that speed plus the modal truncation,
both bounded rather than fitted:

- Dynamics. Mode n obeys q'' + w^2 q = F(t) / (m L) with F(t) = -P phi_n(c t), F(0) = 0.
  Integrating Duhamel's integral by parts twice, the exact solution differs from the
  quasi-static F / (m L w^2) by at most (|F'(0)| + int_0^t |F''| ds) / (m L w^3)
  = P c (|phi_n'(0)| + int_0^L |phi_n''| dx) / (m L w_n^3), i.e. O(c / (L w_1)) relative.
  Average-acceleration Newmark conserves the amplitude of that oscillating part (it may
  shift its phase), so its own deviation is at most twice the bound; its error on the
  slowly varying part is O((pi / steps)^2 / 12) relative (< 1e-5 here, 300-500 steps).
- Truncation. The static modal series omits sum_{n>N} P phi_n(x0) phi_n(X) / (EI L alpha_n^4):
  at most 2 P L^3 / (EI pi^4) sum_{n>N} n^-4 for pinned-pinned (|phi_n| <= sqrt 2,
  beta_n = n pi) and 4 P L^3 / (EI pi^4) sum_{k>=N} k^-4 for the cantilever (|phi_n| <= 2,
  beta_n >= (n - 1) pi).

So |v - v_static| <= 2 dyn + trunc + 1e-5 max|v_static|. At c / (L w_1) <= 2e-4 and
12-20 modes the bound is below 1 % of the peak static deflection (asserted), so a 1 %
error in the force, the stiffness or the influence line would fail the test; observed
errors are about 15 % of the bound for pinned-pinned (close to the first mode's
pi c / (L w_1), the known leading term) and 1-2 % for the cantilever (its modes start with
zero slope, so the transient the bound allows for is barely excited).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from property_helpers import FEW, beams, first_frequency, log_uniform

from symbeam import Motion, MovingForce, build_system, simulate
from symbeam.basis.modal import characteristic_roots, mode_values


def green(supports: str, x: float, a: np.ndarray, length: float, ei: float) -> np.ndarray:
    """Static deflection at x per unit downward force at a (m/N), downward positive."""
    a = np.asarray(a, dtype=float)
    if supports == "pinned-pinned":
        def left(x, a):  # x <= a
            b = length - a
            return b * x * (length**2 - b**2 - x**2) / (6 * ei * length)
        return np.where(x <= a, left(x, a), left(a, x))
    if supports == "fixed-free":
        return np.where(x <= a, x**2 * (3 * a - x), a**2 * (3 * x - a)) / (6 * ei)
    raise ValueError(supports)


def dynamic_bound(beam, modes: int, x0: float, force: float, speed: float) -> float:
    """Bound on |v_exact(x0, t) - v_quasi-static(x0, t)| of the N-mode model (m)."""
    length = beam.length
    xi = np.linspace(0.0, 1.0, 4001)
    d2 = mode_values(beam.supports, modes, xi, derivative=2) / length**2  # (points, modes)
    # trapezoidal rule on |phi''| (piecewise smooth): 1 % margin for its error on 4000 panels
    integral = 1.01 * length * np.sum(0.5 * (np.abs(d2[1:]) + np.abs(d2[:-1])) * np.diff(xi)[:, None], axis=0)
    d1_left = np.abs(mode_values(beam.supports, modes, np.array([0.0]), derivative=1)[0]) / length
    phi_x0 = np.abs(mode_values(beam.supports, modes, np.array([x0 / length]))[0])
    betas = characteristic_roots(beam.supports, modes)
    omega = betas**2 / length**2 * math.sqrt(beam.flexural_rigidity / beam.mass_per_length)
    per_mode = force * speed * (d1_left + integral) / (beam.mass * omega**3)
    return float(np.sum(phi_x0 * per_mode))


def truncation_bound(beam, modes: int, force: float) -> float:
    """Bound on the static modal series' tail beyond ``modes`` (m)."""
    if beam.supports == "pinned-pinned":  # phi_n = sqrt(2) sin(n pi x / L), beta_n = n pi
        peak, k = 2.0, np.arange(modes + 1, modes + 100001, dtype=float)
    else:  # cantilever: |phi_n| <= 2 (the free-end value), beta_n >= (n - 1) pi
        peak, k = 4.0, np.arange(modes, modes + 100000, dtype=float)
    tail = np.sum(k**-4.0) + 1 / (3 * (k[-1] - 1) ** 3)  # the rest by the integral
    return peak * force * beam.length**3 / (beam.flexural_rigidity * math.pi**4) * tail


@given(beam=beams(supports=("pinned-pinned", "fixed-free")), slowness=log_uniform(2e-5, 2e-4),
       x_over_l=st.floats(0.1, 0.9), force=log_uniform(1e2, 1e6), modes=st.integers(12, 20),
       steps=st.integers(300, 500))
@FEW
def test_slow_force_follows_the_static_influence_line(beam, slowness, x_over_l, force, modes, steps):
    length = beam.length
    speed = slowness * length * first_frequency(beam)  # c / (L w_1) = slowness
    x0 = x_over_l * length
    response = simulate(build_system(beam, MovingForce(force), Motion(speed), modes=modes), steps=steps)
    v = response.deflection(x0)
    static = -force * green(beam.supports, x0, response.wheel_position(), length, beam.flexural_rigidity)
    scale = np.abs(static).max()
    bound = 2 * dynamic_bound(beam, modes, x0, force, speed) + truncation_bound(beam, modes, force) + 1e-5 * scale
    error = np.abs(v - static).max()
    assert error <= bound, (error / bound, error / scale)
    assert bound < 0.01 * scale  # tight enough that a 1 % error would fail
