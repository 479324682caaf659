"""Energy balance in free vibration after exit, with average-acceleration Newmark.

Once the last axle has left, the modal equations are M q'' + C q' + K q = 0 with the
constant diagonal M = m L I, K = EI L diag(alpha^4), C = 2 zeta m L diag(omega). Average
acceleration (beta = 1/4, gamma = 1/2) gives d_{n+1} - d_n = h (v_n + v_{n+1}) / 2 and
v_{n+1} - v_n = h (a_n + a_{n+1}) / 2, so for E = 1/2 v^T M v + 1/2 d^T K d exactly

    E_{n+1} - E_n = -(h / 4) (v_n + v_{n+1})^T C (v_n + v_{n+1})

(zero for the undamped beam: E is conserved to round-off). The identity needs both
accelerations from the free equations, so it holds from the first step *after* the one
ending at T (the acceleration at T still has the axle at X = L). Checked on random beams,
supports, moving forces and masses (local or full), with and without damping, including
100 modes.

Tolerance: 1e-11 E per step (round-off of one step, ~1e-16 times the condition of the
sums, accumulated over <= 150 free steps; observed <= 1e-14).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from property_helpers import SOME, beams, energy_balance, speed_of

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.beam import SUPPORTS


@given(beam=beams(damping=True), kind=st.sampled_from(["force", "local", "full"]), alpha=st.floats(0.05, 1.5),
       ratio=st.floats(0.05, 2.0), modes=st.integers(1, 12), steps=st.integers(10, 80),
       free_steps=st.integers(3, 150), undamped=st.booleans())
@SOME
def test_free_vibration_energy_balance(beam, kind, alpha, ratio, modes, steps, free_steps, undamped):
    if undamped:
        beam = Beam(beam.length, beam.youngs_modulus, beam.second_moment, beam.mass_per_length, beam.supports)
    vehicle = MovingForce(ratio * beam.mass * 9.81) if kind == "force" else MovingMass(ratio * beam.mass, kind)
    speed = speed_of(beam, alpha)
    step = beam.length / speed / steps
    motion = Motion(speed, after_exit=(free_steps - 0.5) * step)  # free_steps steps after T
    response = simulate(build_system(beam, vehicle, motion, modes=modes), steps=steps)
    energy, residual = energy_balance(response, beam, modes)
    assert len(energy) == free_steps and energy[0] > 0
    assert np.abs(residual).max() < 1e-11
    if undamped:
        assert np.abs(energy / energy[0] - 1).max() < 1e-11 * len(energy)
    else:
        assert np.all(np.diff(energy) <= 1e-12 * energy[0])


@pytest.mark.parametrize("supports", SUPPORTS)
def test_energy_balance_with_100_modes(supports):
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, supports)
    motion = Motion(50.8, after_exit=0.02)
    response = simulate(build_system(beam, MovingForce(25790.0), motion, modes=100), steps=20)
    energy, residual = energy_balance(response, beam, 100)
    assert np.isfinite(energy).all() and energy[0] > 0
    assert np.abs(residual).max() < 1e-11
