"""Modal basis against finite elements on random problems.

Modal vs FE. Both are Galerkin approximations of the same beam, on the same Newmark
grid. Each converges at least at first order in its refinement (measured: modes ~3,
Hermite elements ~4), so the finer run's error is at most its difference from the coarser
one, and |v_FE(2n) - v_modal(2N)| <= |v_FE(n) - v_FE(2n)| + |v_modal(N) - v_modal(2N)|.
Undamped (the FE basis damps with Rayleigh, the modal basis with one ratio per mode:
they differ by design), moving forces. Not for moving masses: at practical step counts
their convergence in modes (or elements) is not monotone yet (the added mass couples the
high modes, which the step does not resolve), so the refinement difference does not
bound the error; a found case: free-fixed, Mw = m L / 2, alpha = 0.5, 100 steps, where
FE and modes differ by 1.12 times the bound. tests/unit/test_fe.py compares FE and modes on
the moving mass at converged settings.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from property_helpers import FEW, beams, log_uniform, speed_of

from symbeam import Motion, MovingForce, build_system, simulate

fe = pytest.importorskip("symbeam.basis.fe", reason="symbeam/basis/fe.py not present")


@given(beam=beams(), alpha=st.floats(0.1, 1.0), x_over_l=st.floats(0.15, 0.85), steps=st.integers(100, 300),
       force=log_uniform(1e2, 1e6))
@FEW
def test_modal_and_finite_elements_agree_within_their_refinement(beam, alpha, x_over_l, steps, force):
    axle = MovingForce(force)
    motion = Motion(speed_of(beam, alpha))
    x = x_over_l * beam.length
    elements = [simulate(build_system(beam, axle, motion, basis=fe.FiniteElementBasis(beam, n)), steps=steps)
                .deflection(x) for n in (8, 16)]
    modal = [simulate(build_system(beam, axle, motion, modes=n), steps=steps).deflection(x) for n in (8, 16)]
    scale = np.abs(modal[1]).max()
    bound = np.abs(elements[0] - elements[1]).max() + np.abs(modal[0] - modal[1]).max() + 1e-9 * scale
    assert np.abs(elements[1] - modal[1]).max() <= bound
    assert bound < 0.05 * scale  # tight enough to catch a 5 % discrepancy (near a clamp v is small)
