"""The rigid contact as a DAE (contact forces algebraic, index 1, IDAS) against the Newmark coupling.

Two formulations of the same model: the coupling substitutes the wheel's acceleration
d2Y/dt2 (derived by AD) into F = Mw (g + d2Y/dt2); the DAE (:mod:`symbeam.contact`) keeps the
wheel's height and the contact force as unknowns and enforces the contact at acceleration
level. IDAS runs at rtol 1e-10, so the differences are Newmark's error, second order in h.
"""

from __future__ import annotations

import numpy as np
import pytest

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.basis.fe import FiniteElementBasis
from symbeam.contact import integrate_rigid_contact
from symbeam.errors import InputError
from symbeam.vehicles import SprungWheel, TwoMassVehicle

CANTILEVER = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
OLSSON = Beam(25.0, 2.87e9, 2.9, 2303.0, damping_ratio=0.02)


def errors(system, dae, points, newmark_steps, forces):
    """Relative differences of the deflections at ``points`` and of the contact forces, on the DAE's grid."""
    r = simulate(system, steps=newmark_steps)
    k = newmark_steps // dae.response.steps
    v = max(np.abs(r.deflection(x)[::k] - dae.response.deflection(x)).max() / np.abs(dae.response.deflection(x)).max()
            for x in points)
    f = np.array([r.contact_force(j)[::k] for j in forces])
    return v, np.abs(f - dae.contact_force).max() / np.abs(dae.contact_force).max()


def test_paper_cantilever_full_model():
    """Fig. 6b (fixed-free, 2629 kg, 50.8 m/s): Newmark converges to the DAE at second order.

    Measured: tip deflection 1.3e-5 and 8.3e-7, contact force 9.4e-4 and 5.8e-5 at 2000 and
    8000 Newmark steps (ratios 16: second order). Asserted: 2e-6 and 2e-4 at 8000 steps,
    ratios above 12. The wheel stays on the constraint: drift below 1e-11 m.
    """
    system = build_system(CANTILEVER, MovingMass(2629.0), Motion(50.8))
    dae = integrate_rigid_contact(system, 500)
    coarse = errors(system, dae, [7.62], 2000, [0])
    fine = errors(system, dae, [7.62], 8000, [0])
    assert fine[0] < 2e-6 and fine[1] < 2e-4
    assert coarse[0] / fine[0] > 12 and coarse[1] / fine[1] > 12
    assert dae.drift.max() < 1e-11
    # the contact force of the DAE is its algebraic variable; the Response recomputes
    # Mw (g + d2Y/dt2) from the DAE's q, q', q'': the same to IDAS's algebraic accuracy
    assert np.abs(dae.response.contact_force(0) - dae.contact_force[0]).max() < 1e-5 * 2629.0 * 9.81


@pytest.mark.parametrize("elements", [None, 4])
def test_several_axles_with_entries_on_modes_and_elements(elements):
    """Two masses and a force entering one after the other (restarts), damping, acceleration.

    Measured at 6400 Newmark steps: deflection 1.8e-6 (modes) and 7.2e-7 (elements),
    contact forces 2.1e-4 and 4.9e-5; asserted 5e-6 and 5e-4. The entering wheels take
    the surface's velocity at entry (the beam's slope at the support times c): drift < 1e-11 m.
    """
    basis = FiniteElementBasis(OLSSON, elements) if elements else None
    axles = [MovingMass(20000.0), MovingForce(1e5, offset=4.0), MovingMass(15000.0, offset=8.0)]
    system = build_system(OLSSON, axles, Motion(40.0, 2.0), basis=basis)
    dae = integrate_rigid_contact(system, 400)
    deflection, force = errors(system, dae, [6.25, 12.5], 6400, [0, 2])
    assert deflection < 5e-6 and force < 5e-4
    assert dae.drift.max() < 1e-11


@pytest.mark.parametrize("vehicle", [MovingMass(100.0, "local"), SprungWheel(100.0, stiffness=1e8),
                                     TwoMassVehicle(1.0, 1.0, 1.0), MovingForce(1e3)])
def test_what_the_dae_refuses(vehicle):
    with pytest.raises(InputError):
        integrate_rigid_contact(build_system(OLSSON, vehicle, Motion(20.0)), 10)
