"""What crosses the beam: axles, each a moving force or a moving unsprung mass.

A vehicle is a tuple of axles. Axle k runs at X_k(t) = X(t) - offset_k, where X(t) is the
position of the leading axle (:mod:`symbeam.motion`) and offset_k >= 0 its distance
behind it (m).

- :class:`MovingForce`: a constant downward force P (N); the wheel's inertia is ignored.
- :class:`MovingMass`: an unsprung wheel of mass Mw (kg), always in contact, Y = v(X, t).
  ``inertia="local"`` keeps only v_tt in its acceleration (Akin & Mofid 1989);
  ``inertia="full"`` adds the convective terms 2 c v_xt + c^2 v_xx + a v_x
  (Bowe & Mullarkey 2008). The contact force on the wheel is F = Mw (g + d2Y/dt2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError
from .validation import check_positive, is_real

__all__ = ["MovingForce", "MovingMass", "INERTIA", "Axle", "as_axles"]

INERTIA = ("local", "full")


def _check_offset(field: str, value: object) -> float:
    if not is_real(value) or not math.isfinite(value) or value < 0:
        raise InputError(field, value, "a finite number >= 0 (m), the distance behind the leading axle")
    return float(value)


@dataclass(frozen=True)
class MovingForce:
    """A constant downward force of magnitude ``force`` (N) at distance ``offset`` (m) behind the lead."""

    force: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", check_positive("vehicle.force", self.force, "N"))
        object.__setattr__(self, "offset", _check_offset("vehicle.offset", self.offset))

    has_inertia = False


@dataclass(frozen=True)
class MovingMass:
    """An unsprung wheel of mass ``mass`` (kg), in permanent contact with the beam.

    ``inertia`` is ``"full"`` (local + convective acceleration) or ``"local"`` (v_tt only).
    """

    mass: float
    inertia: str = "full"
    offset: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", check_positive("vehicle.mass", self.mass, "kg"))
        if self.inertia not in INERTIA:
            raise InputError("vehicle.inertia", self.inertia, "one of " + ", ".join(INERTIA))
        object.__setattr__(self, "offset", _check_offset("vehicle.offset", self.offset))

    has_inertia = True


Axle = MovingForce | MovingMass


def as_axles(vehicle) -> tuple[Axle, ...]:
    """A single axle or a sequence of axles, as a non-empty tuple."""
    if isinstance(vehicle, (MovingForce, MovingMass)):
        axles = (vehicle,)
    else:
        try:
            axles = tuple(vehicle)
        except TypeError:
            raise InputError("vehicle", vehicle, "a MovingForce, a MovingMass or a sequence of them") from None
    if not axles:
        raise InputError("vehicle", vehicle, "at least one axle")
    for k, axle in enumerate(axles):
        if not isinstance(axle, (MovingForce, MovingMass)):
            raise InputError(f"vehicle[{k}]", axle, "a MovingForce or a MovingMass")
    return axles
