"""Validation of Beam, Motion, MovingForce, MovingMass, and the exit time of the motion.

Every bad field must raise :class:`symbeam.errors.InputError` naming the field (as a user
writes it) and what is allowed, before any computation. The exit time is checked against
the closed forms T = d / c (a = 0) and the root of a T^2 / 2 + c T - d = 0 (a != 0).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system
from symbeam.beam import SUPPORTS
from symbeam.errors import InputError
from symbeam.motion import exit_time, position, velocity
from symbeam.vehicles import as_axles

GOOD_BEAM = dict(length=7.62, youngs_modulus=2.07e11, second_moment=4.58e-5, mass_per_length=46.0)
NOT_POSITIVE = [0, 0.0, -1.0, math.nan, math.inf, -math.inf, True, "1", None, [1.0]]
NOT_FINITE = [math.nan, math.inf, -math.inf, True, "1", None]


def raises_naming(call, field: str, *allowed: str) -> InputError:
    """Assert ``call()`` raises InputError for ``field`` with every ``allowed`` text in its message."""
    with pytest.raises(InputError) as info:
        call()
    error = info.value
    assert error.field == field
    message = str(error)
    assert message.startswith(field + ":"), message
    for text in allowed:
        assert text in message, (text, message)
    return error


# --------------------------------------------------------------------------------------
# Beam
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "unit"), [("length", "(m)"), ("youngs_modulus", "(Pa)"),
                                            ("second_moment", "(m^4)"), ("mass_per_length", "(kg/m)")])
@pytest.mark.parametrize("value", NOT_POSITIVE)
def test_beam_positive_fields(name, unit, value):
    error = raises_naming(lambda: Beam(**{**GOOD_BEAM, name: value}), f"beam.{name}", "> 0", unit)
    assert error.value is value


@pytest.mark.parametrize("value", ["pinned", "fixed_free", "Fixed-Free", "clamped-free", "", None, 3])
def test_beam_supports(value):
    raises_naming(lambda: Beam(**GOOD_BEAM, supports=value), "beam.supports", *SUPPORTS)


@pytest.mark.parametrize("value", [-0.01, 1.0, 1.5, math.nan, math.inf, True, "0.1", None])
def test_beam_damping_ratio(value):
    raises_naming(lambda: Beam(**GOOD_BEAM, damping_ratio=value), "beam.damping_ratio", "0 <= damping_ratio < 1")


@pytest.mark.parametrize("supports", SUPPORTS)
def test_beam_accepts_good_values(supports):
    beam = Beam(length=25, youngs_modulus=2.87e9, second_moment=2.9, mass_per_length=2303, supports=supports,
                damping_ratio=0.999)
    assert isinstance(beam.length, float) and beam.length == 25.0
    assert beam.flexural_rigidity == 2.87e9 * 2.9
    assert beam.mass == 2303.0 * 25.0
    assert Beam(**GOOD_BEAM, damping_ratio=0).damping_ratio == 0.0


# --------------------------------------------------------------------------------------
# Motion
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("value", NOT_POSITIVE)
def test_motion_speed(value):
    raises_naming(lambda: Motion(value), "motion.speed", "> 0", "(m/s)")


@pytest.mark.parametrize("value", NOT_FINITE)
def test_motion_acceleration(value):
    raises_naming(lambda: Motion(10.0, value), "motion.acceleration", "finite", "(m/s^2)")


@pytest.mark.parametrize("value", [-1e-9, -1.0, math.nan, math.inf, True, "1", None])
def test_motion_after_exit(value):
    raises_naming(lambda: Motion(10.0, 0.0, value), "motion.after_exit", ">= 0", "(s)")


def test_motion_accepts_good_values():
    m = Motion(1, -3, 0)
    assert (m.speed, m.acceleration, m.after_exit) == (1.0, -3.0, 0.0)
    assert all(isinstance(v, float) for v in (m.speed, m.acceleration, m.after_exit))


# --------------------------------------------------------------------------------------
# Exit time
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("speed", [0.1, 1.0, 27.78, 50.8, 100.0])
@pytest.mark.parametrize("distance", [1.0, 7.62, 25.0, 200.0])
def test_exit_time_constant_speed(speed, distance):
    # T = d / c; the code's 2d / (c + sqrt(c^2)) rounds to it within an ulp or two
    assert Motion(speed).exit_time(distance) == pytest.approx(distance / speed, rel=4 * np.finfo(float).eps)


def test_exit_time_accelerating_or_braking():
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(300):
        c, d = rng.uniform(1.0, 100.0), rng.uniform(1.0, 100.0)
        lowest = max(-5.0, -0.99 * c**2 / (2 * d))
        a = rng.uniform(lowest, 5.0)
        if abs(a) < 0.5:
            continue
        t = Motion(c, a).exit_time(d)
        # textbook root of a T^2 / 2 + c T - d = 0; its cancellation costs eps c / |a T| ~ eps c^2 / |a d|,
        # below 2.2e-16 * 1e4 / 0.5 = 4.4e-12 here
        reference = (-c + math.sqrt(c**2 + 2 * a * d)) / a
        worst = max(worst, abs(t - reference) / reference)
        # and the motion reaches d at T with the speed the kinematics give
        assert position(t, c, a) == pytest.approx(d, rel=1e-13)
        assert velocity(t, c, a) == pytest.approx(math.sqrt(c**2 + 2 * a * d), rel=1e-12)
    assert worst < 1e-11  # measured 1.5e-13 (seeded)


def test_exit_time_small_acceleration_is_stable():
    # a -> 0: T = d/c - a d^2 / (2 c^3) + O(a^2); the textbook root would lose every digit here
    c, d, a = 50.8, 7.62, 1e-12
    series = d / c - a * d**2 / (2 * c**3)
    assert Motion(c, a).exit_time(d) == pytest.approx(series, rel=1e-15)


def test_exit_time_symbolic_equals_numeric():
    d, c, a = ca.SX.sym("d"), ca.SX.sym("c"), ca.SX.sym("a")
    f = ca.Function("T", [d, c, a], [exit_time(d, c, a)])
    for args in [(7.62, 50.8, 0.0), (25.0, 10.0, -1.5), (25.0, 3.0, 4.0)]:
        assert float(f(*args)) == pytest.approx(Motion(args[1], args[2]).exit_time(args[0]), rel=1e-15)
        assert exit_time(*args) == pytest.approx(Motion(args[1], args[2]).exit_time(args[0]), rel=1e-15)


@pytest.mark.parametrize(("speed", "acceleration", "distance"), [(10.0, -5.0, 10.001), (10.0, -5.0, 10.0),
                                                                   (1.0, -0.1, 7.62), (50.8, -5.0, 300.0)])
def test_braking_that_stops_on_the_beam_raises(speed, acceleration, distance):
    motion = Motion(speed, acceleration)
    stop = speed**2 / (-2 * acceleration)  # stopping distance (m)
    error = raises_naming(lambda: motion.exit_time(distance), "motion.acceleration",
                          "so that the vehicle leaves the beam")
    # the message says the smallest acceleration that still leaves, and where it stops
    assert f"{-speed**2 / (2 * distance):.6g}" in str(error)
    assert f"{stop:.6g} m" in str(error)


def test_braking_that_just_leaves_is_accepted():
    # stops 1 mm beyond the end: leaves at T with c(T) = sqrt(c^2 + 2 a d) > 0
    motion = Motion(10.0, -5.0)
    t = motion.exit_time(9.999)
    assert t == pytest.approx((10.0 - math.sqrt(100.0 - 10.0 * 9.999)) / 5.0, rel=1e-9)


def test_build_system_rejects_a_vehicle_whose_last_axle_stops_on_the_beam():
    beam = Beam(**GOOD_BEAM, supports="fixed-free")
    # stops after 10 m: the lead axle leaves (7.62 m) but the one 3 m behind it would need 10.62 m
    motion = Motion(10.0, -5.0)
    build_system(beam, MovingMass(100.0), motion, modes=2)  # one axle: leaves
    raises_naming(lambda: build_system(beam, [MovingMass(100.0), MovingMass(100.0, offset=3.0)], motion, modes=2),
                  "motion.acceleration", "leaves the beam")


# --------------------------------------------------------------------------------------
# Vehicles
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("value", NOT_POSITIVE)
def test_moving_force_force(value):
    raises_naming(lambda: MovingForce(value), "vehicle.force", "> 0", "(N)")


@pytest.mark.parametrize("value", NOT_POSITIVE)
def test_moving_mass_mass(value):
    raises_naming(lambda: MovingMass(value), "vehicle.mass", "> 0", "(kg)")


@pytest.mark.parametrize("value", ["global", "Full", "convective", "", None, 1])
def test_moving_mass_inertia(value):
    raises_naming(lambda: MovingMass(100.0, inertia=value), "vehicle.inertia", "local", "full")


@pytest.mark.parametrize("make", [lambda o: MovingForce(1e4, offset=o), lambda o: MovingMass(100.0, offset=o)])
@pytest.mark.parametrize("value", [-1e-9, -1.0, math.nan, math.inf, True, "0", None])
def test_offset(make, value):
    raises_naming(lambda: make(value), "vehicle.offset", ">= 0", "(m)")


def test_vehicles_accept_good_values():
    f = MovingForce(25790, offset=0)
    m = MovingMass(2629, "local", 3)
    assert (f.force, f.offset, m.mass, m.inertia, m.offset) == (25790.0, 0.0, 2629.0, "local", 3.0)
    assert MovingMass(1.0).inertia == "full"  # the paper's model is the default
    assert not f.has_inertia and m.has_inertia


def test_as_axles():
    f, m = MovingForce(1.0), MovingMass(1.0)
    assert as_axles(f) == (f,)
    assert as_axles([f, m]) == (f, m)
    raises_naming(lambda: as_axles([]), "vehicle", "at least one axle")
    raises_naming(lambda: as_axles([f, 3.0]), "vehicle[1]", "MovingForce", "MovingMass")
