"""Case files: TOML <-> a :class:`Case`, with every field validated where it enters.

Schema (SI units; optional fields show their default)::

    name = "fig6b"                 # optional, used in titles
    description = "..."            # optional
    gravity = 9.81                 # m/s^2, > 0, optional

    [beam]
    length = 7.62                  # m, > 0
    youngs_modulus = 2.07e11       # Pa, > 0
    second_moment = 4.58e-5        # m^4, > 0
    mass_per_length = 46.0         # kg/m, > 0
    supports = "fixed-free"        # pinned-pinned | fixed-free | free-fixed | fixed-fixed | fixed-pinned | pinned-fixed
    damping_ratio = 0.0            # modal, 0 <= zeta < 1

    [vehicle]
    type = "moving_mass"           # moving_mass | moving_force
    mass = 2629.0                  # kg, > 0 (moving_mass; for moving_force: force = mass * gravity)
    force = 25790.0                # N, > 0 (moving_force only; give force or mass, not both)
    inertia = "full"               # full | local (moving_mass only)

    [vehicle]                      # a wheel on a contact spring
    type = "sprung_wheel"
    mass = 2629.0                  # wheel mass, kg, > 0
    contact_law = "hertz"          # linear (F = k delta) | hertz (F = C_H delta^1.5)
    hertz_coefficient = 1e11       # N/m^1.5, > 0 (hertz only); or contact_stiffness = 1e9 (N/m, linear only)
    separation = true              # true: the wheel may fly (F = 0 in tension) | false: the spring also pulls

    [vehicle]                      # Olsson's two-mass vehicle: a wheel in contact carrying a body
    type = "two_mass"
    wheel_mass = 5757.5            # kg, > 0
    body_mass = 23030.0            # kg, > 0
    suspension_stiffness = 2.306e6 # N/m, > 0
    suspension_damping = 5.76e4    # N s/m, >= 0 (default 0)
    inertia = "full"               # full | local (the wheel's acceleration)
    initial = "static"             # static (body in equilibrium on its spring at entry) | zero (spring unstretched)

    [vehicle]                      # a train: a named one ...
    type = "train"
    name = "HSLM-A1"               # HSLM-A1 .. HSLM-A10 (EN 1991-2, Annex E; see symbeam.trains)
    as = "forces"                  # forces (P per axle, the standard's model) | masses (Mw = P / g per axle)
    inertia = "full"               # full | local (as = "masses" only)

    [vehicle]                      # ... or a table of axles, one [[vehicle.axles]] per axle
    type = "train"
    [[vehicle.axles]]
    offset = 0.0                   # m behind the leading axle, >= 0 (the smallest must be 0)
    force = 170e3                  # N, > 0: a moving force; or mass = ... (kg, > 0): a moving mass
    # inertia = "full"             # full | local (with mass only)

    [irregularity]                 # optional: a vertical track profile r(x) under every wheel (m)
    type = "sine"                  # sine | step | ramp | csv | iso8608
    amplitude = 0.001              # m (sine)
    wavelength = 2.5               # m, > 0 (sine)
    phase = 0.0                    # rad (sine, default 0)
    # height = 0.002               # m (step, ramp)
    # position = 12.5              # m (step); transition = 0.2 (m, >= 0, default 0: sharp)
    # start = 12.0                 # m (ramp); length = 1.0 (m, > 0)
    # file = "profile.csv"         # csv: columns position (m), height (m); relative to the case file
    # interpolation = "bspline"    # bspline | linear (csv, iso8608; default bspline)
    # scale = 1.0                  # factor on the heights (csv, default 1)
    # class = "B"                  # iso8608: A .. H; seed = 1 (integer >= 0, required)
    # lowest = 0.011               # iso8608: spatial frequency band, cycle/m (defaults 0.011, 2.83)
    # highest = 2.83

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
    beta = 0.25                    # Newmark, 0 < beta <= 1/2
    gamma = 0.5                    # Newmark, 1/2 <= gamma <= 1
    rtol = 1e-8                    # idas / cvodes, 0 < rtol < 1
    atol = 1e-12                   # idas / cvodes, > 0, in the units of q (m)

    [output]
    points = [7.62]                # x of the output points, m, 0 <= x <= L, distinct (default: mid-span)

Unknown keys and sections are errors (with the nearest valid name suggested, or the
section the key belongs to). Besides each field on its own, a case is checked as a whole
before any computation:

- the traversal time T, the time step h = T / steps and the beam's highest natural
  frequency are finite numbers (so that absurd magnitudes stop here, not in the solver);
- a conditionally stable Newmark scheme (2 beta < gamma, e.g. beta = 1/6) is accepted only
  with h omega_max <= Omega_crit, the scheme's stability limit; gamma < 1/2 is refused
  (it amplifies every mode): both would otherwise return large, finite, wrong numbers;
- the histories fit in memory: (samples) x (modes) <= :data:`MAX_HISTORY_VALUES`, with
  samples = steps + 1 + the free-vibration steps of ``after_exit``.

Output points keep the text they were written with in the file (``7.620`` stays
``7.620``): it names the columns of ``response.csv``. The full list of errors is in
``docs/errors.md``.
"""

from __future__ import annotations

import difflib
import math
import numbers
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .beam import SUPPORTS, Beam
from .errors import InputError
from .integrate import METHODS
from .motion import Motion
from .system import GRAVITY, System, build_system
from .vehicles import (
    AXLE_TYPES,
    CONTACT_LAWS,
    INERTIA,
    INITIAL_STATES,
    MovingForce,
    MovingMass,
    SprungWheel,
    TwoMassVehicle,
    as_axles,
)

__all__ = ["Case", "SolverSettings", "load_case", "parse_case", "point_label", "SCHEMA", "MAX_HISTORY_VALUES"]

_MISSING = InputError.MISSING  # type: ignore[attr-defined]

#: allowed keys per section (top level: None)
SCHEMA: dict[str | None, tuple[str, ...]] = {
    None: ("name", "description", "gravity", "beam", "vehicle", "irregularity", "motion", "model", "solver",
           "output"),
    "beam": ("length", "youngs_modulus", "second_moment", "mass_per_length", "supports", "damping_ratio"),
    "vehicle": ("type", "mass", "force", "inertia", "name", "as", "axles", "contact_law", "contact_stiffness",
                "hertz_coefficient", "separation", "wheel_mass", "body_mass", "suspension_stiffness",
                "suspension_damping", "initial"),
    "irregularity": ("type", "amplitude", "wavelength", "phase", "height", "position", "transition", "start", "length",
                     "file", "interpolation", "scale", "class", "seed", "lowest", "highest"),
    "motion": ("speed", "acceleration", "after_exit"),
    "model": ("basis", "modes"),
    "solver": ("method", "steps", "beta", "gamma", "rtol", "atol"),
    "output": ("points",),
}
SECTIONS = ("beam", "vehicle", "irregularity", "motion", "model", "solver", "output")
VEHICLE_TYPES = ("moving_mass", "moving_force", "train", "sprung_wheel", "two_mass")
#: keys of [vehicle] that only a sprung wheel or a two-mass vehicle has
_WHEEL_KEYS = {"sprung_wheel": ("contact_law", "contact_stiffness", "hertz_coefficient", "separation"),
               "two_mass": ("wheel_mass", "body_mass", "suspension_stiffness", "suspension_damping", "initial")}
IRREGULARITY_TYPES = ("sine", "step", "ramp", "csv", "iso8608")
#: keys of [irregularity] per type (besides type)
_IRREGULARITY_KEYS = {"sine": ("amplitude", "wavelength", "phase"), "step": ("height", "position", "transition"),
                      "ramp": ("height", "start", "length"), "csv": ("file", "interpolation", "scale"),
                      "iso8608": ("class", "seed", "lowest", "highest", "interpolation")}
#: keys of [vehicle] that only a train has
_TRAIN_KEYS = ("name", "as", "axles")
BASES = ("modal",)

#: largest (samples x modes) of one run: each of q, q', q'' then takes at most 160 MB
MAX_HISTORY_VALUES = 20_000_000


# -- validation helpers -------------------------------------------------------------------
class _Shown:
    """A value shown in an error message by a short description instead of its repr."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _shown(value: Any) -> Any:
    """Tables and long lists are shown briefly in messages (the line must stay short)."""
    if isinstance(value, dict):
        keys = ", ".join(map(str, value)) or "no keys"
        return _Shown(f"a table ({keys[:60]})")
    text = repr(value)
    return _Shown(text[:57] + "...") if len(text) > 60 else value


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _as_float(value: numbers.Real) -> float:
    """float(value), with integers too large for a float (TOML allows any) as +-inf, not OverflowError."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _is_integer(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _type_hint(value: Any) -> str | None:
    """A hint for a value of the wrong type."""
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return None
        return "a string: write the number without quotes"
    return None


def _check_number(name: str, value: Any, *, unit: str, low: float | None = None, high: float | None = None,
                  low_open: bool = True, high_open: bool = False) -> float:
    """``value`` as a float if it is a finite real number within the bounds, else InputError."""
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    allowed = "a finite number" + (" " + " and ".join(parts) if parts else "") + f" ({unit})"
    if not _is_real(value):
        raise InputError(name, _shown(value), allowed, hint=_type_hint(value))
    x = _as_float(value)
    if not math.isfinite(x):
        raise InputError(name, _shown(value), allowed)
    if low is not None and (x <= low if low_open else x < low):
        raise InputError(name, value, allowed)
    if high is not None and (x >= high if high_open else x > high):
        raise InputError(name, value, allowed)
    return x


def _check_integer(name: str, value: Any, *, low: int, high: int | None = None) -> int:
    allowed = f"an integer >= {low}" if high is None else f"an integer from {low} to {high}"
    if not _is_integer(value):
        hint = _type_hint(value)
        if _is_real(value) and math.isfinite(_as_float(value)) and _as_float(value).is_integer():
            hint = "a float: write it without a decimal point"
        raise InputError(name, _shown(value), allowed, hint=hint)
    if value < low or (high is not None and value > high):
        raise InputError(name, _shown(value), allowed)
    return int(value)


def _check_choice(name: str, value: Any, choices) -> str:
    allowed = "one of " + ", ".join(choices)
    if not isinstance(value, str):
        raise InputError(name, _shown(value), allowed)
    if value not in choices:
        close = difflib.get_close_matches(value.lower(), choices, n=1, cutoff=0.6)
        raise InputError(name, value, allowed, hint=f"did you mean {close[0]!r}?" if close else None)
    return value


def _home_of(key: str, here: str | None) -> str | None:
    """Where ``key`` belongs, if it is valid in another section than ``here``."""
    for section, keys in SCHEMA.items():
        if section != here and key in keys:
            return "at the top level (before the first [section])" if section is None else f"in [{section}]"
    return None


def _close_elsewhere(key: str, here: str | None) -> str | None:
    """A near match of ``key`` among the keys of the other sections."""
    for section, keys in SCHEMA.items():
        close = difflib.get_close_matches(key.lower(), keys, n=1, cutoff=0.75) if section != here else []
        if close:
            return f"did you mean {close[0]!r} " + ("at the top level?" if section is None else f"in [{section}]?")
    return None


def _check_keys(section: str | None, table: Any) -> dict:
    where = f"[{section}]" if section else "case"
    if not isinstance(table, dict):
        raise InputError(section or "case", _shown(table), f"a table of keys ({where})")
    allowed = SCHEMA[section]
    for key in table:
        if key in allowed:
            continue
        shown = key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else repr(key)  # a key may hold a newline
        name = f"{section}.{shown}" if section else shown
        home = _home_of(key, section)
        close = difflib.get_close_matches(key.lower(), allowed, n=1, cutoff=0.6)
        if home:
            hint = f"{shown!r} belongs {home}"
        elif close:
            hint = f"did you mean {close[0]!r}?"
        else:
            hint = _close_elsewhere(key, section) or "unknown key"
        kind = "one of the top-level keys " if section is None else f"one of the keys of {where}: "
        raise InputError(name, _shown(table[key]), kind + ", ".join(allowed), hint=hint)
    return table


def _number(table: dict, section: str | None, key: str, default=_MISSING, *, unit: str, positive=False,
            nonnegative=False) -> float:
    name = f"{section}.{key}" if section else key
    value = table.get(key, default)
    low = 0.0 if (positive or nonnegative) else None
    if value is _MISSING:
        bound = " > 0" if positive else " >= 0" if nonnegative else ""
        raise InputError(name, _MISSING, f"a finite number{bound} ({unit}); the key is required")
    return _check_number(name, value, unit=unit, low=low, low_open=positive)


def _choice(table: dict, section: str, key: str, choices, default=_MISSING) -> str:
    name = f"{section}.{key}"
    value = table.get(key, default)
    if value is _MISSING:
        raise InputError(name, _MISSING, "one of " + ", ".join(choices) + "; the key is required")
    return _check_choice(name, value, choices)


def _integer(table: dict, section: str, key: str, default, *, low: int, high: int | None = None) -> int:
    return _check_integer(f"{section}.{key}", table.get(key, default), low=low, high=high)


def _check_point(k: int, x: Any, length: float) -> float:
    allowed = f"a position on the beam, 0 <= x <= {length:g} (m)"
    if not _is_real(x):
        raise InputError(f"output.points[{k}]", _shown(x), allowed, hint=_type_hint(x))
    if not (math.isfinite(_as_float(x)) and 0 <= x <= length):
        raise InputError(f"output.points[{k}]", _shown(x), allowed)
    return float(x)


def newmark_stability_limit(beta: float, gamma: float, damping_ratio: float = 0.0) -> float:
    """Omega_crit: Newmark-beta is stable for h omega <= Omega_crit (inf if unconditionally stable).

    For gamma >= 1/2: unconditionally stable when 2 beta >= gamma; otherwise (Hughes, *The
    Finite Element Method*, 2000, Sec. 9.1) Omega_crit = (xi (gamma - 1/2) + sqrt(gamma/2 - beta
    + xi^2 (gamma - 1/2)^2)) / (gamma/2 - beta) with xi the modal damping ratio.
    """
    if 2 * beta >= gamma:
        return math.inf
    xi, g = damping_ratio, gamma - 0.5
    return (xi * g + math.sqrt(gamma / 2 - beta + xi**2 * g**2)) / (gamma / 2 - beta)


# -- the case --------------------------------------------------------------------------------
@dataclass(frozen=True)
class SolverSettings:
    """How to integrate.

    Parameters
    ----------
    method
        ``"newmark"``, ``"idas"`` or ``"cvodes"``.
    steps
        Equal steps over the traversal [0, T], >= 1.
    beta, gamma
        Newmark parameters, 0 < beta <= 1/2 and 1/2 <= gamma <= 1 (1/4, 1/2: average acceleration).
    rtol, atol
        Relative (0 < rtol < 1) and absolute (> 0, m) tolerances of IDAS and CVODES.
    """

    method: str = "newmark"
    steps: int = 500
    beta: float = 0.25
    gamma: float = 0.5
    rtol: float = 1e-8
    atol: float = 1e-12

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "method", _check_choice("solver.method", self.method, METHODS))
        put(self, "steps", _check_integer("solver.steps", self.steps, low=1))
        put(self, "beta", _check_number("solver.beta", self.beta, unit="-", low=0.0, high=0.5))
        gamma = _check_number("solver.gamma", self.gamma, unit="-", low=0.5, high=1.0, low_open=False)
        put(self, "gamma", gamma)
        put(self, "rtol", _check_number("solver.rtol", self.rtol, unit="-", low=0.0, high=1.0, high_open=True))
        put(self, "atol", _check_number("solver.atol", self.atol, unit="m", low=0.0))


@dataclass
class Case:
    """A validated case: everything needed to build and run one simulation.

    The constructor checks every argument and the case as a whole (see the module
    docstring); after changing a field, call :meth:`check` again.
    """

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
    irregularity: object = None  #: a symbeam.irregularity.Profile or None

    def __post_init__(self) -> None:
        if isinstance(self.beam, Beam) and isinstance(self.points, (list, tuple)) and not self.points:
            self.points = (self.beam.length / 2,)
        if not self.point_labels and isinstance(self.points, (list, tuple)) and all(map(_is_real, self.points)):
            self.point_labels = tuple(point_label(x) for x in self.points)
        self.check()

    def check(self) -> None:
        """Validate every field and the case as a whole; raise InputError on the first problem."""
        from .basis.modal import MAX_MODES, characteristic_roots

        if not isinstance(self.beam, Beam):
            raise InputError("beam", _shown(self.beam), "a symbeam.Beam")
        if not isinstance(self.vehicle, (*AXLE_TYPES, list, tuple)):
            raise InputError("vehicle", _shown(self.vehicle), "a MovingForce, a MovingMass, a SprungWheel, a "
                             "TwoMassVehicle or a sequence of them")
        self.vehicle = as_axles(self.vehicle)
        if not isinstance(self.motion, Motion):
            raise InputError("motion", _shown(self.motion), "a symbeam.Motion")
        self.modes = _check_integer("model.modes", self.modes, low=1, high=MAX_MODES)
        _check_choice("model.basis", self.basis, BASES)
        if not isinstance(self.solver, SolverSettings):
            raise InputError("solver", _shown(self.solver), "a symbeam.cases.SolverSettings")
        self.gravity = _check_number("gravity", self.gravity, unit="m/s^2", low=0.0)
        for key in ("name", "description"):
            if not isinstance(getattr(self, key), str):
                raise InputError(key, _shown(getattr(self, key)), "a string")
        beam, length = self.beam, self.beam.length
        points = tuple(self.points) if isinstance(self.points, (list, tuple)) else None
        if not points:
            raise InputError("output.points", _shown(self.points),
                             f"a non-empty list of positions x (m) with 0 <= x <= {length:g}")
        for k, x in enumerate(points):
            _check_point(k, x, length)
        for k, x in enumerate(points):
            if x in points[:k]:
                raise InputError(f"output.points[{k}]", x, "distinct positions (m)",
                                 hint=f"the same as output.points[{points.index(x)}]")
        self.points = tuple(float(x) for x in points)
        labels = tuple(self.point_labels)
        if len(labels) != len(points) or not all(isinstance(s, str) and s for s in labels) \
                or len(set(labels)) != len(labels):
            raise InputError("point_labels", _shown(self.point_labels),
                             f"{len(points)} distinct non-empty strings, one per point")
        self.point_labels = labels

        # -- the case as a whole: magnitudes the solver can work with --------------------
        if not math.isfinite(beam.flexural_rigidity):
            raise InputError("beam.second_moment", beam.second_moment,
                             f"a value with youngs_modulus * second_moment finite (E = {beam.youngs_modulus:g} Pa)")
        if not math.isfinite(beam.mass):
            raise InputError("beam.mass_per_length", beam.mass_per_length,
                             f"a value with mass_per_length * length finite (L = {length:g} m)")
        for axle in self.vehicle:
            if isinstance(axle, MovingMass) and not math.isfinite(axle.mass * self.gravity):
                raise InputError("vehicle.mass", axle.mass, "a value with mass * gravity finite (N)")
            if isinstance(axle, (SprungWheel, TwoMassVehicle)) and not math.isfinite(axle.mass * self.gravity):
                key = "mass" if isinstance(axle, SprungWheel) else "body_mass"
                raise InputError(f"vehicle.{key}", getattr(axle, key), "a value with mass * gravity finite (N)")
        if self.irregularity is not None:
            from .irregularity import Profile, check_profile
            if not isinstance(self.irregularity, Profile):
                raise InputError("irregularity", _shown(self.irregularity), "a symbeam.irregularity.Profile or None")
            check_profile(self.irregularity, self.vehicle, length)
        travel = length + max(a.offset for a in self.vehicle)
        # Motion.check_exits squares the speed with **: it must neither underflow (0 / 0 when
        # a = 0) nor overflow (OverflowError)
        if not 1.5e-154 < self.motion.speed < 1.3e154:
            raise InputError("motion.speed", self.motion.speed, "a finite number > 1.5e-154 and < 1.3e154 (m/s)")
        exit_time = self.motion.exit_time(travel)
        if not (math.isfinite(exit_time) and exit_time > 0):
            raise InputError("motion.speed", self.motion.speed,
                             f"a speed that crosses the beam in a finite time (T = {exit_time:g} s)")
        solver = self.solver
        if (solver.steps + 1) * self.modes > MAX_HISTORY_VALUES:
            raise InputError("solver.steps", solver.steps,
                             f"an integer from 1 to {MAX_HISTORY_VALUES // self.modes - 1} with {self.modes} modes "
                             f"(samples x modes <= {MAX_HISTORY_VALUES:g})")
        step = exit_time / solver.steps
        if not step > 0:
            raise InputError("solver.steps", solver.steps, f"fewer steps: the time step T / steps = {step:g} s")
        roots = characteristic_roots(beam.supports, self.modes)
        # products, not ** (a float ** overflows with OverflowError, a product to inf), and
        # beta / L first (L * L may underflow to 0: ZeroDivisionError)
        alpha = float(roots[-1]) / length
        omega_max = alpha * alpha * math.sqrt(beam.flexural_rigidity / beam.mass_per_length)
        if not (math.isfinite(omega_max) and omega_max > 0 and math.isfinite(omega_max * step)):
            raise InputError("beam", _Shown(f"omega_{self.modes} = {omega_max:g} rad/s"),
                             "properties whose natural frequencies are finite and > 0")
        after = self.motion.after_exit
        ratio = after / step
        n_after = math.ceil(ratio - 1e-9) if 0 < ratio <= MAX_HISTORY_VALUES else 0 if ratio <= 0 else math.inf
        if (solver.steps + 1 + n_after) * self.modes > MAX_HISTORY_VALUES:
            most = (MAX_HISTORY_VALUES // self.modes - solver.steps - 1) * step
            raise InputError("motion.after_exit", after,
                             f"at most {most:.6g} s with {solver.steps} steps and {self.modes} modes "
                             f"(samples x modes <= {MAX_HISTORY_VALUES:g}; the time step is {step:.6g} s)")
        if solver.method == "newmark":
            limit = newmark_stability_limit(solver.beta, solver.gamma, beam.damping_ratio)
            for axle in self.vehicle:
                if math.isfinite(limit) and isinstance(axle, SprungWheel):
                    if axle.contact_law == "hertz":
                        raise InputError("solver.beta", solver.beta, f"a value >= gamma / 2 = {solver.gamma / 2:g} "
                                         "with a Hertzian contact (its stiffness grows with the compression: no "
                                         "stability limit holds for a conditionally stable scheme)")
                    omega_max = max(omega_max, math.sqrt(axle.stiffness / axle.mass))  # wheel on its spring
            if omega_max * step > limit:
                fewest = math.ceil(omega_max * exit_time / limit)
                raise InputError("solver.steps", solver.steps,
                                 f"an integer >= {fewest} for beta = {solver.beta:g}, gamma = {solver.gamma:g} "
                                 f"(stable only for h omega_max <= {limit:.4g}; omega_max = {omega_max:.6g} rad/s)",
                                 hint="or 2 beta >= gamma, e.g. beta = 1/4, gamma = 1/2: unconditionally stable")

    def build_system(self) -> System:
        """The symbolic system of this case (see :func:`symbeam.system.build_system`)."""
        return build_system(self.beam, self.vehicle, self.motion, modes=self.modes, gravity=self.gravity,
                            irregularity=self.irregularity)

    def run(self, system: System | None = None):
        """Build (unless given) and integrate; returns a :class:`~symbeam.response.Response`."""
        from .integrate import simulate
        system = system or self.build_system()
        s = self.solver
        return simulate(system, method=s.method, steps=s.steps, beta=s.beta, gamma=s.gamma, rtol=s.rtol, atol=s.atol)


class _LiteralFloat(float):
    """A TOML float that remembers the text it was written with (for column names)."""

    text: str

    def __new__(cls, text: str):
        obj = super().__new__(cls, text)
        obj.text = text
        return obj


def point_label(x: float) -> str:
    """x as written in a column name: as in the case file when read from one, else ``7.62``, ``0``, ``3.81``."""
    text = getattr(x, "text", None)
    if isinstance(text, str):
        return text
    if isinstance(x, numbers.Integral) or float(x).is_integer():
        return str(int(x))
    return repr(float(x))


# -- reading ------------------------------------------------------------------------------
_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)$|\s*\(at end of document\)$")


def load_case(path: str | Path) -> Case:
    """Read and validate a TOML case file.

    Raises
    ------
    InputError
        The file is missing or unreadable, is not valid TOML (the message gives the line,
        its text and the column), or a field is invalid (see :func:`parse_case`). The
        error's ``source`` attribute is the file's path.
    """
    if not isinstance(path, (str, Path)) or not str(path):
        raise InputError("case file", _shown(path), "a path to a TOML file")
    path = Path(path)
    if not path.is_file():
        hint = None
        if path.parent.is_dir():
            stems = {p.stem: p.name for p in path.parent.iterdir() if p.suffix == ".toml"}
            close = difflib.get_close_matches(path.stem, list(stems), n=1, cutoff=0.7)
            hint = f"did you mean {stems[close[0]]!r}?" if close else None
        what = "a directory" if path.is_dir() else "no such file"
        raise InputError("case file", str(path), "an existing TOML file", hint=hint or what)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError("case file", str(path), "a UTF-8 text file", hint=str(exc)) from None
    except OSError as exc:
        raise InputError("case file", str(path), "a readable file", hint=exc.strerror or str(exc)) from None
    try:
        data = tomllib.loads(text, parse_float=_LiteralFloat)
    except tomllib.TOMLDecodeError as exc:
        raise _syntax_error(path, text, exc) from None
    try:
        return parse_case(data, source=str(path))
    except InputError as exc:
        exc.source = str(path)  # type: ignore[attr-defined]
        raise


def _syntax_error(path: Path, text: str, exc: tomllib.TOMLDecodeError) -> InputError:
    message = str(exc)
    match = _TOML_POSITION.search(message)
    reason = message[:match.start()] if match else message
    reason = reason[:1].lower() + reason[1:]
    if match and match.group(1):
        line, column = int(match.group(1)), int(match.group(2))
        lines = text.splitlines()
        shown = lines[line - 1].strip() if 0 < line <= len(lines) else ""
        error = InputError(f"{path} line {line}", _shown(shown), "valid TOML", hint=f"column {column}: {reason}")
    else:
        error = InputError(f"{path} end of file", _Shown("the end of the file"), "valid TOML", hint=reason)
    error.source = str(path)  # type: ignore[attr-defined]
    return error


def parse_case(data: dict, source: str | None = None) -> Case:
    """Validate a case given as a dict (the parsed TOML) and build a :class:`Case`.

    Raises :class:`~symbeam.errors.InputError` naming the field (``section.key``), the value
    and what is allowed, for the first invalid, missing or unknown field.
    """
    from .basis.modal import MAX_MODES

    _check_keys(None, data)
    for section in SECTIONS:
        if section in data:
            _check_keys(section, data[section])
    for section in ("beam", "vehicle", "motion"):
        if section not in data:
            raise InputError(f"[{section}]", _MISSING, f"a [{section}] section with keys " + ", ".join(SCHEMA[section]))
    gravity = _number(data, None, "gravity", GRAVITY, unit="m/s^2", positive=True)
    name = data.get("name", Path(source).stem if source else "case")
    if not isinstance(name, str):
        raise InputError("name", _shown(name), "a string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise InputError("description", _shown(description), "a string")

    b = data["beam"]
    beam = Beam(
        length=_number(b, "beam", "length", unit="m", positive=True),
        youngs_modulus=_number(b, "beam", "youngs_modulus", unit="Pa", positive=True),
        second_moment=_number(b, "beam", "second_moment", unit="m^4", positive=True),
        mass_per_length=_number(b, "beam", "mass_per_length", unit="kg/m", positive=True),
        supports=_choice(b, "beam", "supports", SUPPORTS),
        damping_ratio=_check_number("beam.damping_ratio", b.get("damping_ratio", 0.0), unit="-", low=0.0, high=1.0,
                                    low_open=False, high_open=True),
    )

    v = data["vehicle"]
    kind = _choice(v, "vehicle", "type", VEHICLE_TYPES)
    for key in _TRAIN_KEYS:
        if kind != "train" and key in v:
            raise InputError(f"vehicle.{key}", _shown(v[key]), f"no {key} for a {kind}", hint="or type = \"train\"")
    for owner, keys in _WHEEL_KEYS.items():
        for key in keys:
            if kind != owner and key in v:
                raise InputError(f"vehicle.{key}", _shown(v[key]), f"no {key} for a {kind}",
                                 hint=f"or type = \"{owner}\"")
    if kind == "train":
        axles = _train_axles(v, gravity)
    elif kind in _WHEEL_KEYS:
        axle = _wheel_axle(kind, v)
    elif kind == "moving_mass":
        if "force" in v:
            raise InputError("vehicle.force", _shown(v["force"]), "no force for a moving_mass (give its mass, kg)",
                             hint="or type = \"moving_force\"")
        axle = MovingMass(_number(v, "vehicle", "mass", unit="kg", positive=True),
                          _choice(v, "vehicle", "inertia", INERTIA, "full"))
    else:
        if "inertia" in v:
            raise InputError("vehicle.inertia", _shown(v["inertia"]), "no inertia for a moving_force (it has none)",
                             hint="or type = \"moving_mass\"")
        if ("force" in v) == ("mass" in v):
            raise InputError("vehicle.force", _shown(v.get("force", _MISSING)),
                             "exactly one of vehicle.force (N) or vehicle.mass (kg, force = mass * gravity)")
        if "force" in v:
            force = _number(v, "vehicle", "force", unit="N", positive=True)
        else:
            mass = _number(v, "vehicle", "mass", unit="kg", positive=True)
            force = mass * gravity
            if not math.isfinite(force):
                raise InputError("vehicle.mass", mass, "a value with mass * gravity finite (N)")
        axle = MovingForce(force)
    if kind != "train":
        axles = (axle,)

    irregularity = _irregularity(data["irregularity"], source, beam.length) if "irregularity" in data else None

    m = data["motion"]
    motion = Motion(speed=_number(m, "motion", "speed", unit="m/s", positive=True),
                    acceleration=_number(m, "motion", "acceleration", 0.0, unit="m/s^2"),
                    after_exit=_number(m, "motion", "after_exit", 0.0, unit="s", nonnegative=True))

    mo = data.get("model", {})
    basis = _choice(mo, "model", "basis", BASES, "modal")
    modes = _integer(mo, "model", "modes", 6, low=1, high=MAX_MODES)

    s = data.get("solver", {})
    solver = SolverSettings(method=_choice(s, "solver", "method", METHODS, "newmark"),
                            **{k: s[k] for k in ("steps", "beta", "gamma", "rtol", "atol") if k in s})

    o = data.get("output", {})
    raw = o.get("points", [beam.length / 2])
    if not isinstance(raw, list) or not raw:
        raise InputError("output.points", _shown(raw),
                         f"a non-empty list of positions x (m) with 0 <= x <= {beam.length:g}",
                         hint=f"write a list: points = [{raw}]" if _is_real(raw) else None)
    for k, x in enumerate(raw):
        _check_point(k, x, beam.length)
    return Case(beam=beam, vehicle=axles, motion=motion, modes=modes, basis=basis, solver=solver,
                points=tuple(float(x) for x in raw), point_labels=tuple(point_label(x) for x in raw),
                gravity=gravity, name=name, description=description, source=source, irregularity=irregularity)


def _wheel_axle(kind: str, v: dict):
    """The axle of ``[vehicle] type = "sprung_wheel"`` or ``"two_mass"``."""
    if kind == "sprung_wheel":
        for key, why in (("force", "give its mass, kg"), ("inertia", "its acceleration is its own coordinate's")):
            if key in v:
                raise InputError(f"vehicle.{key}", _shown(v[key]), f"no {key} for a sprung_wheel ({why})")
        law = _choice(v, "vehicle", "contact_law", CONTACT_LAWS)
        given, other = ("contact_stiffness", "hertz_coefficient") if law == "linear" else \
            ("hertz_coefficient", "contact_stiffness")
        if other in v:
            raise InputError(f"vehicle.{other}", _shown(v[other]), f"no {other} with contact_law = {law!r}",
                             hint=f"give {given}")
        unit = "N/m" if law == "linear" else "N/m^1.5"
        value = _number(v, "vehicle", given, unit=unit, positive=True)
        separation = v.get("separation", _MISSING)
        if not isinstance(separation, bool):
            raise InputError("vehicle.separation", _shown(separation), "true or false" +
                             ("; the key is required" if separation is _MISSING else ""))
        return SprungWheel(_number(v, "vehicle", "mass", unit="kg", positive=True), law,
                           stiffness=value if law == "linear" else None,
                           hertz_coefficient=value if law == "hertz" else None, separation=separation)
    for key in ("mass", "force"):
        if key in v:
            raise InputError(f"vehicle.{key}", _shown(v[key]), f"no {key} for a two_mass vehicle",
                             hint="give wheel_mass and body_mass (kg)")
    return TwoMassVehicle(_number(v, "vehicle", "wheel_mass", unit="kg", positive=True),
                          _number(v, "vehicle", "body_mass", unit="kg", positive=True),
                          _number(v, "vehicle", "suspension_stiffness", unit="N/m", positive=True),
                          _number(v, "vehicle", "suspension_damping", 0.0, unit="N s/m", nonnegative=True),
                          inertia=_choice(v, "vehicle", "inertia", INERTIA, "full"),
                          initial=_choice(v, "vehicle", "initial", INITIAL_STATES, "static"))


def _irregularity(r: dict, source: str | None, length: float):
    """The profile of an ``[irregularity]`` section (see the module docstring); ISO 8608 over [0, length] (m)."""
    from .irregularity import (
        INTERPOLATIONS,
        ISO8608_CLASSES,
        RampProfile,
        SineProfile,
        StepProfile,
        TabulatedProfile,
        iso8608_profile,
    )
    kind = _choice(r, "irregularity", "type", IRREGULARITY_TYPES)
    for key in r:
        if key != "type" and key not in _IRREGULARITY_KEYS[kind]:
            owners = [k for k, keys in _IRREGULARITY_KEYS.items() if key in keys]
            raise InputError(f"irregularity.{key}", _shown(r[key]), f"no {key} for type = {kind!r} (its keys: "
                             + ", ".join(_IRREGULARITY_KEYS[kind]) + ")",
                             hint=f"{key} belongs to type = {owners[0]!r}" if owners else None)

    def number(key, default=_MISSING, **kw):
        return _number(r, "irregularity", key, default, unit=kw.pop("unit", "m"), **kw)

    if kind == "sine":
        return SineProfile(number("amplitude"), number("wavelength", positive=True),
                           number("phase", 0.0, unit="rad"))
    if kind == "step":
        return StepProfile(number("height"), number("position"), number("transition", 0.0, nonnegative=True))
    if kind == "ramp":
        return RampProfile(number("height"), number("start"), number("length", positive=True))
    interpolation = _choice(r, "irregularity", "interpolation", INTERPOLATIONS, "bspline")
    if kind == "csv":
        path = r.get("file", _MISSING)
        if not isinstance(path, str) or not path:
            raise InputError("irregularity.file", _shown(path), "a path to a CSV file (relative to the case file)"
                             + ("; the key is required" if path is _MISSING else ""))
        full = Path(path) if Path(path).is_absolute() or source is None else Path(source).parent / path
        return TabulatedProfile.from_csv(full, interpolation, number("scale", 1.0, unit="-"))
    road = _choice(r, "irregularity", "class", tuple(ISO8608_CLASSES))
    if "seed" not in r:
        raise InputError("irregularity.seed", _MISSING, "an integer >= 0; the key is required")
    seed = _check_integer("irregularity.seed", r["seed"], low=0)
    return iso8608_profile(road, length, seed,
                           lowest=number("lowest", 0.011, unit="cycle/m", positive=True),
                           highest=number("highest", 2.83, unit="cycle/m", positive=True), interpolation=interpolation)


def _train_axles(v: dict, gravity: float) -> tuple:
    """The axles of ``[vehicle] type = "train"``: a named train (``name``, ``as``, ``inertia``) or ``axles``."""
    from .trains import AXLE_MODELS, TRAIN_NAMES, axles_from_table, hslm
    for key in ("mass", "force"):
        if key in v:
            raise InputError(f"vehicle.{key}", _shown(v[key]), f"no {key} for a train (give name, or axles with "
                             "offset and force or mass)")
    if ("name" in v) == ("axles" in v):
        raise InputError("vehicle.name", _shown(v.get("name", _MISSING)),
                         "exactly one of vehicle.name (" + ", ".join(TRAIN_NAMES) + ") or a [[vehicle.axles]] table")
    if "axles" in v:
        for key, why in (("as", "each axle is a force or a mass"), ("inertia", "give it per axle, with its mass")):
            if key in v:
                raise InputError(f"vehicle.{key}", _shown(v[key]), f"no {key} with a table of axles ({why})",
                                 hint="or name = \"HSLM-A1\" .. \"HSLM-A10\"")
        return axles_from_table(v["axles"], field="vehicle.axles", gravity=gravity)
    name = v["name"]
    if isinstance(name, str) and name not in TRAIN_NAMES:
        close = [n for n in TRAIN_NAMES if n in (name.upper(), "HSLM-" + name.upper())]
        if close:
            raise InputError("vehicle.name", name, "one of " + ", ".join(TRAIN_NAMES),
                             hint=f"did you mean {close[0]!r}?")
    name = _check_choice("vehicle.name", name, TRAIN_NAMES)
    model = _choice(v, "vehicle", "as", AXLE_MODELS, "forces")
    if model == "forces" and "inertia" in v:
        raise InputError("vehicle.inertia", _shown(v["inertia"]), "no inertia for a train of forces",
                         hint="or as = \"masses\"")
    inertia = _choice(v, "vehicle", "inertia", INERTIA, "full")
    return hslm(name, model, inertia=inertia, gravity=gravity)
