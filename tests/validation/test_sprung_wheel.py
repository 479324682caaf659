"""The sprung wheel: the stiff-spring limit is the unsprung full model; Fig. 6/7 separation and landing times.

The paper's cantilever (Akin & Mofid's beam, fixed-free), Mw = 2629 kg at 50.8 m/s.
"""

from __future__ import annotations

import numpy as np
import pytest

from symbeam import Beam, Motion, MovingMass, build_system, simulate
from symbeam.vehicles import SprungWheel

BEAM = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
MOTION = Motion(50.8)
MASS = 2629.0


def relative(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_stiffening_spring_converges_to_the_unsprung_full_model():
    """No separation, linear spring k: the tip deflection tends to the rigid-contact model's as 1/k.

    Both at 2000 steps, so that the comparison is of the models, not of the time steps.
    Measured errors (relative to the peak): 1.1e-3, 1.2e-4, 1.2e-5 at k = 1e9, 1e10, 1e11 N/m
    (static compression Mw g / k = 26, 2.6, 0.26 um): first order in 1/k.
    """
    rigid = simulate(build_system(BEAM, MovingMass(MASS), MOTION), steps=2000).deflection(7.62)
    errors = []
    for k in (1e9, 1e10, 1e11):
        wheel = SprungWheel(MASS, stiffness=k, separation=False)
        errors.append(relative(simulate(build_system(BEAM, wheel, MOTION), steps=2000).deflection(7.62), rigid))
    orders = np.log10(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 2e-5
    assert np.all((orders > 0.9) & (orders < 1.1))


def test_hertz_without_separation_follows_the_rigid_model():
    """A very stiff Hertzian spring (C_H = 1e12 N/m^1.5) that may pull: the paper's Fig. 6b check.

    Its stiffness at the static compression (8.7 um), 1.5 C_H delta_0^(1/2) = 4.4e9 N/m, puts it
    between the linear springs above: measured 5.1e-4 of the peak tip deflection at 2000
    steps; 1e-3 asserted.
    """
    rigid = simulate(build_system(BEAM, MovingMass(MASS), MOTION), steps=2000)
    wheel = SprungWheel(MASS, "hertz", hertz_coefficient=1e12, separation=False)
    sprung = simulate(build_system(BEAM, wheel, MOTION), steps=2000)
    assert relative(sprung.deflection(7.62), rigid.deflection(7.62)) < 1e-3


@pytest.mark.parametrize("steps", [4000, 8000])
def test_separation_and_landing_times(steps):
    """Fig. 7: the wheel (Hertz, C_H = 1e11 N/m^1.5) leaves the beam and lands again.

    Converged values (32000 steps): loss 0.081413 s, landing 0.112468 s; the differences
    between 4000, 8000, 16000 and 32000 steps fall by 4 per halving (second order): at
    4000 steps the loss is 1.8e-5 s late and the landing 1e-8 s off. Asserted: 5e-5 s and
    1e-6 s. The paper reads 0.085 s and 0.114 s off its figure; our loss coincides with
    the rigid model's contact force turning negative (0.0810 s, 0.4 ms earlier: the
    spring's compression must first unload), which is itself 4 ms before the paper's.
    """
    wheel = SprungWheel(MASS, "hertz", hertz_coefficient=1e11, separation=True)
    loss, landing = simulate(build_system(BEAM, wheel, MOTION), steps=steps).contact_loss(0)[0]
    assert abs(loss - 0.081413) < 5e-5
    assert abs(landing - 0.112468) < 1e-6
    rigid = simulate(build_system(BEAM, MovingMass(MASS), MOTION), steps=steps).contact_loss(0)[0]
    assert 0 < loss - rigid[0] < 1e-3
    assert abs(landing - 0.114) < 2e-3  # the paper's landing, read off its figure


def test_newmark_newton_agrees_with_idas_and_cvodes_through_the_flight():
    """The separating Hertzian wheel by adaptive, error-controlled SUNDIALS (rtol 1e-10) against Newmark.

    IDAS (the residual as an index-1 DAE) and CVODES (q'' solved in the right-hand side)
    integrate the non-smooth law with their own step control, sampled every 0.15 ms.
    Measured against Newmark at 8000 steps, up to the landing: 1.3e-6 of the peak tip
    deflection; the loss 6.7e-6 s apart (Newmark at 8000 steps is 4e-6 s late, see above;
    the linear interpolation of the compression between the 0.15 ms samples ~2e-6 s), the
    landing 1e-7 s. Asserted: 5e-6, 1e-5 s, 1e-6 s. After the landing the chatter amplifies
    every difference (3.7e-4).
    """
    wheel = SprungWheel(MASS, "hertz", hertz_coefficient=1e11, separation=True)
    system = build_system(BEAM, wheel, MOTION)
    newmark = simulate(system, steps=8000)
    loss, landing = newmark.contact_loss(0)[0]
    for method in ("idas", "cvodes"):
        r = simulate(system, method=method, steps=1000, rtol=1e-10, atol=1e-14)
        before = r.time < landing
        a, b = newmark.deflection(7.62)[::8], r.deflection(7.62)
        assert np.abs(a - b)[before].max() < 5e-6 * np.abs(b).max()
        first = r.contact_loss(0)[0]
        assert abs(first[0] - loss) < 1e-5 and abs(first[1] - landing) < 1e-6
