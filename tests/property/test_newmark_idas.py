"""Newmark against IDAS on random problems.

Newmark vs IDAS. Average-acceleration Newmark is second order in h, so with N and 2N
steps Richardson's estimate of the finer run's error is |v_N - v_2N| / 3. IDAS at rtol
1e-10 (atol 1e-12 P L^3 / EI) is the reference (it restarts at the exit). Asserted:
|v_2N - v_IDAS| <= 2 |v_N - v_2N| / 3 + 1e-7 max|v| (a factor 2 on the estimate, as the
asymptotic regime is only approached; N is chosen so that h omega_max <= 0.25, where the
observed ratio is 1.00-1.05), over the traversal and over free vibration after it (for a
free right end too, since Newmark restarts the free vibration from a(T+), see below).

Free vibration after a wheel leaves a *free* end (fixed-free): at t = T the load (and the
wheel's mass) vanish at a point where phi(L) != 0, so the acceleration jumps; Newmark
restarts the free vibration from the off-beam acceleration a(T+) (carrying a(T-) made it
first order: observed 1.09 and 1.04 before the restart).
``test_free_vibration_after_a_free_end_exit`` checks that the observed order is 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from property_helpers import FEW, beams, speed_of

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.basis.modal import characteristic_roots

sundials = pytest.importorskip("symbeam.integrate.sundials", reason="symbeam/integrate/sundials.py not present")


def omega_max(beam: Beam, modes: int) -> float:
    beta = characteristic_roots(beam.supports, modes)[-1]
    return beta**2 / beam.length**2 * math.sqrt(beam.flexural_rigidity / beam.mass_per_length)


def vehicle(kind: str, beam: Beam, ratio: float):
    return MovingForce(ratio * beam.mass * 9.81) if kind == "force" else MovingMass(ratio * beam.mass, kind)


@given(beam=beams(damping=True), kind=st.sampled_from(["force", "local", "full"]), ratio=st.floats(0.05, 1.0),
       alpha=st.floats(0.1, 1.0), braking=st.floats(-0.3, 0.3), modes=st.integers(2, 5),
       x_over_l=st.floats(0.05, 0.95))
@FEW
def test_newmark_agrees_with_idas_within_its_richardson_estimate(beam, kind, ratio, alpha, braking, modes,
                                                                 x_over_l):
    speed = speed_of(beam, alpha)
    motion = Motion(speed, braking * speed**2 / beam.length)
    exit_time = motion.exit_time(beam.length)
    steps = max(20, math.ceil(omega_max(beam, modes) * exit_time / 0.25))
    after = (steps // 2 - 0.25) * exit_time / steps  # steps // 2 free steps of the coarse grid
    system = build_system(beam, vehicle(kind, beam, ratio), Motion(speed, motion.acceleration, after), modes=modes)
    coarse, fine = simulate(system, steps=steps), simulate(system, steps=2 * steps)
    load = ratio * beam.mass * 9.81
    atol = 1e-12 * load * beam.length**3 / beam.flexural_rigidity  # 1e-12 of the static deflection scale (m)
    reference = simulate(system, method="idas", steps=steps, rtol=1e-10, atol=atol)
    x = x_over_l * beam.length
    n = coarse.n_samples
    v_coarse, v_fine, v_ref = coarse.deflection(x), fine.deflection(x)[::2][:n], reference.deflection(x)
    assert len(v_fine) == len(v_ref) == n
    scale = np.abs(v_ref).max()
    estimate = np.abs(v_coarse - v_fine).max() / 3
    assert np.abs(v_fine - v_ref).max() <= 2 * estimate + 1e-7 * scale
    assert estimate < 0.05 * scale  # resolved: the comparison means something (near a clamp v is small)


@pytest.mark.parametrize("kind", ["force", "local"])
def test_free_vibration_after_a_free_end_exit(kind):
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
    system = build_system(beam, vehicle(kind, beam, 7.5), Motion(50.8, after_exit=0.15), modes=4)
    # 400 and 800 steps: at 200 steps the 4th mode has omega h = 0.7, not yet asymptotic
    reference = simulate(system, method="idas", steps=1600, rtol=1e-11, atol=1e-16).deflection(7.62)
    errors = []
    for steps in (400, 800):
        v = simulate(system, steps=steps).deflection(7.62)
        errors.append(np.abs(v[steps + 1:] - reference[::1600 // steps][steps + 1:len(v)]).max())
    order = math.log2(errors[0] / errors[1])
    assert order > 1.8, f"observed order {order:.2f} in free vibration (errors {errors[0]:.3g}, {errors[1]:.3g} m)"


@pytest.mark.xfail(strict=True, reason="Newmark restarts only at the final exit T: an axle leaving a free end "
                                       "before T (a two-axle vehicle on a cantilever) leaves the rest first order")
def test_free_vibration_after_an_intermediate_free_end_exit():
    """Two forces 3.81 m apart on the cantilever: the lead leaves the free end at 2/3 of the traversal.

    Measured: order 1.10 and 1.06 after that exit (errors 5.3 and 2.5 mm at 300 and 600
    steps, against 2.6e-5 and 8.6e-6 m before it), against IDAS, which restarts there.
    """
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
    system = build_system(beam, [MovingForce(25790.0), MovingForce(25790.0, offset=3.81)], Motion(50.8), modes=4)
    reference = simulate(system, method="idas", steps=1200, rtol=1e-11, atol=1e-16).deflection(7.62)
    errors = []
    for steps in (300, 600):
        v = simulate(system, steps=steps).deflection(7.62)
        after = 2 * steps // 3 + 1  # the samples after the lead's exit
        errors.append(np.abs(v[after:] - reference[::1200 // steps][after:]).max())
    order = math.log2(errors[0] / errors[1])
    assert order > 1.8, f"observed order {order:.2f} after the lead axle's exit"

