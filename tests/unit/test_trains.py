"""Trains (symbeam.trains): the HSLM-A geometry of EN 1991-2 Annex E, axle tables, case files, linearity.

The geometry is checked against the dimensions of Table E.1 (typed in again here from the
issue, independently of the module's table) and of Figure E.1: a power car at 0, 3, 14,
17 m, 3.525 m to the end coach, bogies of spacing d, articulated bogies D apart, the whole
symmetric. A train of moving forces must equal the sum of its axles run one at a time
(the equations are linear in the loads, and each axle enters and leaves on its own).
"""

from __future__ import annotations

import numpy as np
import pytest

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.cases import parse_case
from symbeam.errors import InputError
from symbeam.trains import HSLM_A, TRAIN_NAMES, axle_group, axles_from_table, hslm, hslm_offsets

#: Table E.1 as listed in the issue: N, D (m), d (m), P (kN)
TABLE_E1 = {
    "HSLM-A1": (18, 18, 2.0, 170), "HSLM-A2": (17, 19, 3.5, 200), "HSLM-A3": (16, 20, 2.0, 180),
    "HSLM-A4": (15, 21, 3.0, 190), "HSLM-A5": (14, 22, 2.0, 170), "HSLM-A6": (13, 23, 2.0, 180),
    "HSLM-A7": (13, 24, 2.0, 190), "HSLM-A8": (12, 25, 2.5, 190), "HSLM-A9": (11, 26, 2.0, 210),
    "HSLM-A10": (11, 27, 2.0, 210),
}
# Offsets are sums of a few decimal lengths: exact to rounding of numbers below 400 m.
EXACT = 1e-12


def test_table_e1():
    assert TRAIN_NAMES == tuple(TABLE_E1)
    for name, (n, big, d, p) in TABLE_E1.items():
        train = HSLM_A[name]
        assert (train.intermediate_coaches, train.coach_length, train.bogie_axle_spacing, train.axle_force) \
            == (n, big, d, 1e3 * p)


@pytest.mark.parametrize("name", TRAIN_NAMES)
def test_layout(name):
    n, big, d, _ = TABLE_E1[name]
    x = hslm_offsets(name)
    assert x.size == 2 * n + 14  # 4 + 2 power-car and end-coach axles each end, N + 1 articulated bogies
    assert x[0] == 0.0 and np.all(np.diff(x) > 0)
    assert abs(x[-1] - ((n + 2) * big + 37.525)) < EXACT  # 2 (17 + 3.525 / 2) + (N + 2) D
    assert np.allclose(x[-1] - x[::-1], x, rtol=0, atol=EXACT)  # symmetric front to back
    gaps = np.diff(x)
    assert np.allclose(gaps[:5], [3.0, 11.0, 3.0, 3.525, d], rtol=0, atol=EXACT)  # power car, end coach bogie
    # end coach's second axle to the first articulated axle: D - 3 d / 2 - 3.525 / 2 (Figure E.1)
    assert abs(gaps[5] - (big - 1.5 * d - 3.525 / 2)) < EXACT
    articulated = x[6:-6].reshape(-1, 2)
    assert articulated.shape[0] == n + 1
    assert np.allclose(articulated[:, 1] - articulated[:, 0], d, rtol=0, atol=EXACT)
    assert np.allclose(np.diff(articulated.mean(axis=1)), big, rtol=0, atol=EXACT)
    # centre of the first articulated bogie: D + 3.525 / 2 behind the power car's last axle
    assert abs(articulated[0].mean() - (17.0 + 3.525 / 2 + big)) < EXACT
    assert HSLM_A[name].n_axles == x.size and HSLM_A[name].length == x[-1]


def test_loads():
    forces = hslm("HSLM-A9")
    assert all(isinstance(a, MovingForce) and a.force == 210e3 for a in forces)
    assert [a.offset for a in forces] == list(hslm_offsets("HSLM-A9"))
    masses = hslm("HSLM-A2", "masses", inertia="local", gravity=10.0)
    assert all(isinstance(a, MovingMass) and a.mass == 20e3 and a.inertia == "local" for a in masses)
    assert len(masses) == 48


@pytest.mark.parametrize(("call", "field"), [
    (lambda: hslm("HSLM-A11"), "vehicle.name"),
    (lambda: hslm("HSLM-A1", "mass"), "vehicle.as"),
    (lambda: hslm("HSLM-A1", "masses", gravity=0.0), "gravity"),
    (lambda: hslm("HSLM-A1", "masses", inertia="convective"), "vehicle.inertia"),
    (lambda: axle_group([0.0, 2.0], forces=[1.0]), "axles"),
    (lambda: axle_group([0.0], forces=[1.0], masses=[1.0]), "axles"),
    (lambda: axle_group([1.0, 2.0], forces=[1.0, 1.0]), "axles[0].offset"),
    (lambda: axles_from_table([{"offset": 0.0, "force": 1.0}, {"offset": -2.0, "mass": 1.0}]),
     "vehicle.axles[1].offset"),
    (lambda: axles_from_table([{"offset": 0.0, "force": 1.0, "inertia": "full"}]), "vehicle.axles[0].inertia"),
    (lambda: axles_from_table([{"offset": 0.0, "force": 0.0}]), "vehicle.axles[0].force"),
    (lambda: axles_from_table([{"offset": 0.0, "mass": 1.0, "inertia": 3}]), "vehicle.axles[0].inertia"),
    (lambda: axles_from_table([{"offset": 0.0, "weight": 1.0}]), "vehicle.axles[0].weight"),
    (lambda: axles_from_table([{"offset": 0.0, "force": 10**400}]), "vehicle.axles[0].force"),
    (lambda: axles_from_table([{"offset": 0.0, "mass": 1e308}], gravity=9.81), "vehicle.axles[0].mass"),
    (lambda: axles_from_table([]), "vehicle.axles"),
    (lambda: axles_from_table({"offset": 0.0, "force": 1.0}), "vehicle.axles"),
    (lambda: axles_from_table(["axle"]), "vehicle.axles[0]"),
])
def test_bad_input(call, field):
    with pytest.raises(InputError) as info:
        call()
    assert info.value.field == field


BEAM = {"length": 25.0, "youngs_modulus": 3.5e10, "second_moment": 1.0, "mass_per_length": 15000.0,
        "supports": "pinned-pinned", "damping_ratio": 0.01}


def case(vehicle: dict, **extra):
    return parse_case({"beam": BEAM, "vehicle": vehicle, "motion": {"speed": 80.0}, **extra})


def test_case_files():
    assert case({"type": "train", "name": "HSLM-A1"}).vehicle == hslm("HSLM-A1")
    assert case({"type": "train", "name": "HSLM-A3", "as": "masses", "inertia": "local"}, gravity=9.8).vehicle \
        == hslm("HSLM-A3", "masses", inertia="local", gravity=9.8)
    table = case({"type": "train", "axles": [{"offset": 0.0, "force": 1e5}, {"offset": 2.5, "mass": 1e4},
                                             {"offset": 9.0, "mass": 2e4, "inertia": "local"}]}).vehicle
    assert table == (MovingForce(1e5), MovingMass(1e4, "full", 2.5), MovingMass(2e4, "local", 9.0))


@pytest.mark.parametrize(("vehicle", "field", "text"), [
    ({"type": "train"}, "vehicle.name", "exactly one of vehicle.name"),
    ({"type": "train", "name": "HSLM-A1", "axles": [{"offset": 0.0, "force": 1.0}]}, "vehicle.name", "exactly one"),
    ({"type": "train", "name": "hslm-a4"}, "vehicle.name", "did you mean 'HSLM-A4'?"),
    ({"type": "train", "name": "A10"}, "vehicle.name", "did you mean 'HSLM-A10'?"),
    ({"type": "train", "name": "HSLM-A1", "inertia": "full"}, "vehicle.inertia", "no inertia for a train of forces"),
    ({"type": "train", "name": "HSLM-A1", "as": "wheels"}, "vehicle.as", "one of forces, masses"),
    ({"type": "train", "name": "HSLM-A1", "mass": 1.0}, "vehicle.mass", "no mass for a train"),
    ({"type": "train", "axles": [{"offset": 0.0, "force": 1.0}], "as": "forces"}, "vehicle.as", "no as with a table"),
    ({"type": "train", "axles": [{"offset": 0.0, "mass": 1.0}], "inertia": "full"}, "vehicle.inertia", "per axle"),
    ({"type": "train", "axles": [{"offset": 0.5, "force": 1.0}]}, "vehicle.axles[0].offset", "leading axle"),
    ({"type": "train", "axles": [{"offset": 0.0}]}, "vehicle.axles[0].force", "exactly one of force"),
    ({"type": "moving_mass", "mass": 1.0, "name": "HSLM-A1"}, "vehicle.name", 'type = "train"'),
    ({"type": "moving_force", "force": 1.0, "axles": []}, "vehicle.axles", 'type = "train"'),
])
def test_case_file_errors(vehicle, field, text):
    with pytest.raises(InputError) as info:
        case(vehicle)
    assert info.value.field == field and text in str(info.value)


def test_train_of_forces_is_the_sum_of_its_axles():
    """HSLM-A9 (36 forces) against 36 runs of one force each, all on the same time grid.

    Each single run is its own system: the axle at its offset plus a zero force at the
    train's last offset, so that the traversal time T = (L + d_max) / c and the grid
    are the train's. The equations are linear in the loads, so the sum must equal the
    train's response to rounding: 36 terms of relative rounding ~1e-16 each, 1e-10 leaves
    a wide margin and still catches any cross-talk between axles or a wrong entry time.
    """
    beam = Beam(25.0, 3.5e10, 1.0, 15000.0, "pinned-pinned", 0.01)
    motion, steps, modes = Motion(90.0), 300, 3
    train = hslm("HSLM-A9")
    last = train[-1].offset
    full = simulate(build_system(beam, train, motion, modes=modes), steps=steps)
    total = np.zeros_like(full.q)
    for axle in train:
        single = build_system(beam, [axle, MovingForce(1.0, offset=last)], motion, modes=modes)
        total += simulate(single, steps=steps, params=single.parameters(force_2=0.0)).q
    assert np.array_equal(full.time, simulate(single, steps=steps).time)
    scale = np.abs(full.q).max()
    assert scale > 0
    assert np.abs(total - full.q).max() <= 1e-10 * scale
