"""Case files: TOML <-> a :class:`Case`, with every field validated where it enters.

Schema (SI units; optional fields show their default)::

    name = "fig6b"                 # optional, used in titles
    description = "..."            # optional
    gravity = 9.81                 # m/s^2, optional

    [beam]
    length = 7.62                  # m, > 0
    youngs_modulus = 2.07e11       # Pa, > 0
    second_moment = 4.58e-5        # m^4, > 0
    mass_per_length = 46.0         # kg/m, > 0
    supports = "fixed-free"        # pinned-pinned | fixed-free | free-fixed | fixed-fixed | fixed-pinned | pinned-fixed
    damping_ratio = 0.0            # modal, 0 <= zeta < 1

    [vehicle]
    type = "moving_mass"           # moving_mass | moving_force
    mass = 2629.0                  # kg (moving_mass; for moving_force: force = mass * gravity)
    force = 25790.0                # N  (moving_force only; give force or mass, not both)
    inertia = "full"               # full | local (moving_mass only)

    [motion]
    speed = 50.8                   # entry speed, m/s, > 0
    acceleration = 0.0             # m/s^2 (negative brakes; the vehicle must leave the beam)
    after_exit = 0.0               # s of free vibration after the last axle leaves, >= 0

    [model]
    basis = "modal"
    modes = 6                      # 1 .. 200

    [solver]
    method = "newmark"             # newmark | idas | cvodes
    steps = 500                    # equal steps over the traversal, >= 1
    beta = 0.25                    # Newmark
    gamma = 0.5                    # Newmark
    rtol = 1e-8                    # idas / cvodes
    atol = 1e-12                   # idas / cvodes, in the units of q (m)

    [output]
    points = [7.62]                # x of the output points, m, 0 <= x <= L (default: mid-span)

Unknown keys and sections are errors (with the nearest valid name suggested).
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .beam import SUPPORTS, Beam
from .errors import InputError
from .integrate import METHODS
from .motion import Motion
from .system import GRAVITY, System, build_system
from .vehicles import INERTIA, MovingForce, MovingMass

__all__ = ["Case", "SolverSettings", "load_case", "parse_case", "point_label", "SCHEMA"]

_MISSING = InputError.MISSING  # type: ignore[attr-defined]

#: allowed keys per section (top level: None)
SCHEMA: dict[str | None, tuple[str, ...]] = {
    None: ("name", "description", "gravity", "beam", "vehicle", "motion", "model", "solver", "output"),
    "beam": ("length", "youngs_modulus", "second_moment", "mass_per_length", "supports", "damping_ratio"),
    "vehicle": ("type", "mass", "force", "inertia"),
    "motion": ("speed", "acceleration", "after_exit"),
    "model": ("basis", "modes"),
    "solver": ("method", "steps", "beta", "gamma", "rtol", "atol"),
    "output": ("points",),
}
VEHICLE_TYPES = ("moving_mass", "moving_force")
BASES = ("modal",)


@dataclass(frozen=True)
class SolverSettings:
    """How to integrate: ``method``, ``steps`` over the traversal, Newmark beta/gamma, SUNDIALS tolerances."""

    method: str = "newmark"
    steps: int = 500
    beta: float = 0.25
    gamma: float = 0.5
    rtol: float = 1e-8
    atol: float = 1e-12


@dataclass
class Case:
    """A validated case: everything needed to build and run one simulation."""

    beam: Beam
    vehicle: tuple
    motion: Motion
    modes: int = 6
    basis: str = "modal"
    solver: SolverSettings = field(default_factory=SolverSettings)
    points: tuple[float, ...] = ()
    point_labels: tuple[str, ...] = ()
    gravity: float = GRAVITY
    name: str = "case"
    description: str = ""
    source: str | None = None

    def __post_init__(self) -> None:
        if not self.points:
            self.points = (self.beam.length / 2,)
        if not self.point_labels:
            self.point_labels = tuple(point_label(x) for x in self.points)

    def build_system(self) -> System:
        """The symbolic system of this case (see :func:`symbeam.system.build_system`)."""
        return build_system(self.beam, self.vehicle, self.motion, modes=self.modes, gravity=self.gravity)

    def run(self, system: System | None = None):
        """Build (unless given) and integrate; returns a :class:`~symbeam.response.Response`."""
        from .integrate import simulate
        system = system or self.build_system()
        s = self.solver
        return simulate(system, method=s.method, steps=s.steps, beta=s.beta, gamma=s.gamma, rtol=s.rtol, atol=s.atol)


def point_label(x: float) -> str:
    """x as written in a column name: ``7.62``, ``0``, ``3.81``."""
    if isinstance(x, int) or float(x).is_integer():
        return str(int(x))
    return repr(float(x))


# -- reading ------------------------------------------------------------------------------
def load_case(path: str | Path) -> Case:
    """Read and validate a TOML case file."""
    path = Path(path)
    if not path.is_file():
        raise InputError("case file", str(path), "an existing TOML file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError("case file", str(path), "valid TOML", hint=str(exc)) from None
    except UnicodeDecodeError as exc:
        raise InputError("case file", str(path), "a UTF-8 text file", hint=str(exc)) from None
    return parse_case(data, source=str(path))


def _check_keys(section: str | None, table: Any) -> dict:
    where = section or "case"
    if not isinstance(table, dict):
        raise InputError(where, table, "a table of keys ([" + where + "])")
    allowed = SCHEMA[section]
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            name = f"{section}.{key}" if section else key
            raise InputError(name, table[key], "one of the keys " + ", ".join(allowed),
                             hint=f"did you mean {close[0]!r}?" if close else "unknown key")
    return table


def _number(table: dict, section: str, key: str, default=_MISSING, *, unit: str, positive=False,
            nonnegative=False) -> float:
    name = f"{section}.{key}"
    value = table.get(key, default)
    if value is _MISSING:
        raise InputError(name, _MISSING, f"a number ({unit}); the key is required")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(name, value, f"a finite number ({unit})")
    if positive and value <= 0:
        raise InputError(name, value, f"a number > 0 ({unit})")
    if nonnegative and value < 0:
        raise InputError(name, value, f"a number >= 0 ({unit})")
    return float(value)


def _choice(table: dict, section: str, key: str, choices, default=_MISSING) -> str:
    name = f"{section}.{key}"
    value = table.get(key, default)
    if value is _MISSING:
        raise InputError(name, _MISSING, "one of " + ", ".join(choices) + "; the key is required")
    if value not in choices:
        close = difflib.get_close_matches(str(value), choices, n=1)
        hint = f"did you mean {close[0]!r}?" if close else None
        raise InputError(name, value, "one of " + ", ".join(choices), hint=hint)
    return value


def _integer(table: dict, section: str, key: str, default, *, low: int, high: int | None = None) -> int:
    name = f"{section}.{key}"
    value = table.get(key, default)
    allowed = f"an integer >= {low}" if high is None else f"an integer from {low} to {high}"
    if isinstance(value, bool) or not isinstance(value, int) or value < low or (high is not None and value > high):
        raise InputError(name, value, allowed)
    return value


def parse_case(data: dict, source: str | None = None) -> Case:
    """Validate a case given as a dict (the parsed TOML) and build a :class:`Case`."""
    from .basis.modal import MAX_MODES

    _check_keys(None, data)
    for section in ("beam", "vehicle", "motion", "model", "solver", "output"):
        if section in data:
            _check_keys(section, data[section])
    for section in ("beam", "vehicle", "motion"):
        if section not in data:
            raise InputError(f"[{section}]", _MISSING, f"a [{section}] section with keys " + ", ".join(SCHEMA[section]))
    gravity = _number(data, "case", "gravity", GRAVITY, unit="m/s^2", positive=True) if "gravity" in data else GRAVITY
    name = data.get("name", Path(source).stem if source else "case")
    if not isinstance(name, str):
        raise InputError("name", name, "a string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise InputError("description", description, "a string")

    b = _check_keys("beam", data["beam"])
    beam = Beam(
        length=_number(b, "beam", "length", unit="m", positive=True),
        youngs_modulus=_number(b, "beam", "youngs_modulus", unit="Pa", positive=True),
        second_moment=_number(b, "beam", "second_moment", unit="m^4", positive=True),
        mass_per_length=_number(b, "beam", "mass_per_length", unit="kg/m", positive=True),
        supports=_choice(b, "beam", "supports", SUPPORTS),
        damping_ratio=_number(b, "beam", "damping_ratio", 0.0, unit="-", nonnegative=True),
    )

    v = _check_keys("vehicle", data["vehicle"])
    kind = _choice(v, "vehicle", "type", VEHICLE_TYPES)
    if kind == "moving_mass":
        if "force" in v:
            raise InputError("vehicle.force", v["force"], "no force for a moving_mass (give its mass, kg)")
        axle = MovingMass(_number(v, "vehicle", "mass", unit="kg", positive=True),
                          _choice(v, "vehicle", "inertia", INERTIA, "full"))
    else:
        if "inertia" in v:
            raise InputError("vehicle.inertia", v["inertia"], "no inertia for a moving_force (it has none)")
        if ("force" in v) == ("mass" in v):
            raise InputError("vehicle.force", v.get("force", _MISSING),
                             "exactly one of vehicle.force (N) or vehicle.mass (kg, force = mass * gravity)")
        force = _number(v, "vehicle", "force", unit="N", positive=True) if "force" in v else \
            _number(v, "vehicle", "mass", unit="kg", positive=True) * gravity
        axle = MovingForce(force)

    m = _check_keys("motion", data["motion"])
    motion = Motion(speed=_number(m, "motion", "speed", unit="m/s", positive=True),
                    acceleration=_number(m, "motion", "acceleration", 0.0, unit="m/s^2"),
                    after_exit=_number(m, "motion", "after_exit", 0.0, unit="s", nonnegative=True))
    motion.check_exits(beam.length)

    mo = _check_keys("model", data.get("model", {}))
    basis = _choice(mo, "model", "basis", BASES, "modal")
    modes = _integer(mo, "model", "modes", 6, low=1, high=MAX_MODES)

    s = _check_keys("solver", data.get("solver", {}))
    solver = SolverSettings(
        method=_choice(s, "solver", "method", METHODS, "newmark"),
        steps=_integer(s, "solver", "steps", 500, low=1),
        beta=_number(s, "solver", "beta", 0.25, unit="-", positive=True),
        gamma=_number(s, "solver", "gamma", 0.5, unit="-", positive=True),
        rtol=_number(s, "solver", "rtol", 1e-8, unit="-", positive=True),
        atol=_number(s, "solver", "atol", 1e-12, unit="m", positive=True),
    )
    if solver.beta > 0.5:
        raise InputError("solver.beta", solver.beta, "0 < beta <= 1/2 (1/4: average acceleration)")
    if solver.gamma > 1:
        raise InputError("solver.gamma", solver.gamma, "0 < gamma <= 1 (1/2: no numerical damping)")

    o = _check_keys("output", data.get("output", {}))
    raw = o.get("points", [beam.length / 2])
    if not isinstance(raw, list) or not raw:
        raise InputError("output.points", raw, "a non-empty list of positions x (m) with 0 <= x <= L")
    points = []
    for k, x in enumerate(raw):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise InputError(f"output.points[{k}]", x, "a number (m)")
        if not 0 <= x <= beam.length:
            raise InputError(f"output.points[{k}]", x, f"a position on the beam, 0 <= x <= {beam.length:g} m")
        points.append(x)
    return Case(beam=beam, vehicle=(axle,), motion=motion, modes=modes, basis=basis, solver=solver,
                points=tuple(float(x) for x in points), point_labels=tuple(point_label(x) for x in points),
                gravity=gravity, name=name, description=description, source=source)
