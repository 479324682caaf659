"""Bowe & Mullarkey (2008), modal and finite element models: Table 1 and Figs. 5, 6, 7, 9, 10.

C.J. Bowe, T.P. Mullarkey, "Unsprung wheel-beam interactions using modal and finite element
models", Adv. Eng. Software 39 (2008). Akin & Mofid's cantilever (L = 7.62 m, E = 2.07e11 Pa,
I = 4.58e-5 m^4, m = 46 kg/m, so omega_1 = 27.49 rad/s) is crossed at constant speed c by a
moving load P = 25.79 kN or by an unsprung wheel Mw = 2629 kg (Mw / mL = 7.5) whose
acceleration is either local only, d2Y/dt2 = v_tt, or full, v_tt + 2 c v_xt + c^2 v_xx, at
x = X(t) = c t. Supports: ``fixed-free`` (clamped at x = 0, the wheel runs toward the free end
x = L) and ``free-fixed`` (clamped at x = L, the wheel starts at the free end x = 0). Each run
is a case file in ``studies/bowe2008/cases/`` (6 modes, 500 average-acceleration Newmark steps
over the traversal L / c, as in the paper); the output is the free-end deflection.

Two models, as in the paper: the modal one (Eq. 20, 6 cantilever modes, the case files) and
the finite element one (Eq. 33): the same beam, wheel and motion on
:class:`~symbeam.basis.fe.FiniteElementBasis` with :data:`FE_ELEMENTS` = 10 Hermite cubic
elements, through the same coupling (``build_system(..., basis=...)``), same Newmark steps.

:func:`reproduce` writes into ``out`` (SI units in every CSV header):

- ``table1.md`` / ``table1.csv``: roots beta_n of cos b cosh b + 1 = 0 against (n - 1/2) pi,
  omega_n, and the residual of the equation at the paper's printed first root 1.875190.
- ``fig5a`` ... ``fig10c`` (``.png`` and ``.csv`` of the plotted curves, modal and FE, the
  columns named with the model; below each plot modal - FE); Fig. 10 against c t / L.
- ``comparison.md`` / ``comparison.csv``: each quantity the paper states beside both models';
  ``comparison_curves.csv``: per figure, max |modal - FE| of the plotted curve over its peak.
- ``convergence.md`` / ``convergence.csv`` / ``convergence_summary.csv`` / ``convergence.png``
  / ``convergence_elements.png`` (unless ``quick``): the paper's settings against 6 to 48
  modes and 500 to 8000 steps, and 10 to 80 elements at 500 and 8000 steps (2000 steps at 80).
- ``runs/<case>/response.csv`` and ``summary.json`` of each case (modal), as ``symbeam run``
  writes them.

Limits: the paper's sprung wheel and Akin & Mofid's curves are not reproduced. The contact is
rigid and permanent, so F < 0 intervals are where a real wheel would separate, not separations
that were modelled.
"""

from __future__ import annotations

import csv
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..basis.fe import FiniteElementBasis
from ..basis.modal import characteristic_roots
from ..cases import Case, load_case
from ..errors import InputError
from ..export import write_csv, write_summary
from ..integrate import simulate
from ..response import Response
from ..system import System, build_system

__all__ = [
    "reproduce", "case_paths", "load_cases", "Runs", "QUANTITIES", "Quantity", "PAPER", "PRINTED_FIRST_ROOT",
    "MODES_GRID", "STEPS_GRID", "FE_ELEMENTS", "ELEMENTS_GRID", "FE_STEPS_GRID", "FIGURE_CURVES", "table1",
    "static_free_end_deflection", "free_end_deflection", "oscillation_envelope", "evaluate", "convergence_grid",
    "figure_curves", "curve_differences",
]

log = logging.getLogger("symbeam")

#: the paper's Table 1 prints this first root (a misprint: the equation's residual there is ~4e-4)
PRINTED_FIRST_ROOT = 1.875190

#: what the paper states (read off its figures and text; approximate)
PAPER = {
    "omega_1": 27.49,  # rad/s
    "fig5_range": (-0.5, -0.4),  # m, free-end deflection "roughly -0.4 to -0.5 m"
    "ratio_6": 4.0,  # local / full free-end deflection at t = 0.15 s, fixed-free: "about 4"
    "loss_start": 0.085,  # s, F < 0 from ...
    "loss_end": 0.099,  # s, ... to
    "ratio_9": 4.0,  # free-fixed, local vs full: "again a factor of about 4"
    "factor_10a": 3.0,  # 27.78 m/s, free-fixed: "about 3"
}

CASE_NAMES = ("fig5a", "fig5b", "fig6a_local", "fig6b_full", "fig9a_local", "fig9b_full",
              "fig10a_local", "fig10a_full", "fig10b_local", "fig10b_full", "fig10c_local", "fig10c_full")

#: the convergence study's grid: modes at each step count, steps at each mode count
MODES_GRID = (6, 12, 24, 48)
STEPS_GRID = (500, 1000, 2000, 4000, 8000)

#: the paper's finite element model: 10 Hermite cubic elements (its Eq. 33)
FE_ELEMENTS = 10
#: the finite element convergence study: elements at each step count, steps at each element count
ELEMENTS_GRID = (10, 20, 40, 80)
FE_STEPS_GRID = (500, 2000, 8000)


# -- cases and runs ---------------------------------------------------------------------------
def case_paths() -> dict[str, Path]:
    """The study's case files, name -> path (``studies/bowe2008/cases/<name>.toml``)."""
    from . import studies_dir
    folder = studies_dir() / "bowe2008" / "cases"
    paths = {name: folder / f"{name}.toml" for name in CASE_NAMES}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise InputError("bowe2008 case files", ", ".join(missing), "the case files shipped in studies/bowe2008/cases/")
    return paths


def load_cases() -> dict[str, Case]:
    """Every case of the study, validated (name -> :class:`~symbeam.cases.Case`)."""
    return {name: load_case(path) for name, path in case_paths().items()}


class Runs:
    """Responses of the study's cases, each system built once and reused.

    Cases that differ only in parameters of the system (here the speed) share one built
    system, and so one Newmark Function per step count: a system is built once per
    (beam, vehicle model, discretisation) and each case runs it with its own parameter
    vector. ``response(name)`` runs the case as its file says (6 modes, 500 steps);
    ``modes`` and ``steps`` override them (the convergence study), and ``elements`` runs
    the same beam, vehicle and motion on :class:`~symbeam.basis.fe.FiniteElementBasis`
    with that many Hermite elements instead of the modes (the paper's second model).
    """

    def __init__(self, cases: dict[str, Case]):
        self.cases = cases
        self._systems: dict[tuple, System] = {}
        own = {name: case.build_system() for name, case in cases.items()}
        self._parameters = {name: (system.parameter_names, system.defaults) for name, system in own.items()}
        self._responses: dict[tuple[str, str, int, int], Response] = {}

    @staticmethod
    def _signature(case: Case, model: str, size: int) -> tuple:
        """What fixes a built system's structure; everything else is in its parameter vector."""
        axles = tuple((type(a).__name__, getattr(a, "inertia", None), a.offset) for a in case.vehicle)
        return (case.beam, axles, case.motion.after_exit, model, size)

    @staticmethod
    def _model(case: Case, modes: int | None, elements: int | None) -> tuple[str, int]:
        if elements is not None:
            if modes is not None:
                raise InputError("modes, elements", (modes, elements), "one of them (a modal or an FE run)")
            return "fe", int(elements)
        return case.basis, case.modes if modes is None else int(modes)

    def system(self, name: str, modes: int | None = None, elements: int | None = None) -> System:
        """The built system of case ``name`` with ``modes`` modes (default: the case's), or ``elements`` elements."""
        case = self.cases[name]
        model, size = self._model(case, modes, elements)
        key = self._signature(case, model, size)
        if key not in self._systems:
            if model == "fe":
                self._systems[key] = build_system(case.beam, case.vehicle, case.motion, gravity=case.gravity,
                                                  basis=FiniteElementBasis(case.beam, size))
            else:
                self._systems[key] = replace(case, modes=size).build_system()
        return self._systems[key]

    def response(self, name: str, modes: int | None = None, steps: int | None = None,
                 elements: int | None = None) -> Response:
        """The response of case ``name`` (default: its own modes and steps; ``elements``: the FE model)."""
        case = self.cases[name]
        model, size = self._model(case, modes, elements)
        steps = case.solver.steps if steps is None else steps
        key = (name, model, size, steps)
        if key not in self._responses:
            system = self.system(name, *((None, size) if model == "fe" else (size, None)))
            names, values = self._parameters[name]
            if system.parameter_names != names:  # pragma: no cover - would be a bug in _signature
                raise RuntimeError(f"the shared system does not fit case {name}")
            s = case.solver
            self._responses[key] = simulate(system, method=s.method, steps=steps, params=values,
                                            beta=s.beta, gamma=s.gamma, rtol=s.rtol, atol=s.atol)
        return self._responses[key]

    def forget(self, modes: int | None, steps: int, elements: int | None = None) -> None:
        """Drop the cached responses of one discretisation (memory of the convergence study)."""
        model, size = ("fe", elements) if elements is not None else ("modal", modes)
        for key in [k for k in self._responses if k[1:] == (model, size, steps)]:
            del self._responses[key]


# -- measures -------------------------------------------------------------------------------
def free_end(case: Case) -> float:
    """x of the free end (m): the case's output point."""
    return case.points[0]


def free_end_deflection(response: Response, case: Case) -> np.ndarray:
    """v at the free end (m) at every sample, computed once per response.

    Several quantities read the same curve; evaluating the field over thousands of samples
    of a fine FE mesh is a noticeable part of the convergence study, so the curve is kept
    in the response's instance dict (a private cache of this module, read-only use).
    """
    cache = response.__dict__.setdefault("_bowe2008_free_end", {})
    x = free_end(case)
    if x not in cache:
        cache[x] = response.deflection(x)
        cache[x].setflags(write=False)
    return cache[x]


def static_free_end_deflection(case: Case, weight: float, position) -> np.ndarray:
    """Static free-end deflection (m, upward positive) of the cantilever under ``weight`` (N) at ``position`` (m).

    With a the distance from the clamp to the load: -W a^2 (3 L - a) / (6 EI) (Euler-Bernoulli,
    closed form). Valid for ``fixed-free`` and ``free-fixed`` only.
    """
    beam = case.beam
    length = beam.length
    position = np.asarray(position, dtype=float)
    if beam.supports == "fixed-free":
        a = position
    elif beam.supports == "free-fixed":
        a = length - position
    else:
        raise InputError("beam.supports", beam.supports, "fixed-free or free-fixed (a cantilever)")
    a = np.clip(a, 0.0, length)
    return -weight * a**2 * (3 * length - a) / (6 * beam.flexural_rigidity)


def _weight(case: Case) -> float:
    axle = case.vehicle[0]
    return axle.force if not axle.has_inertia else axle.mass * case.gravity


def oscillation_envelope(response: Response, case: Case, window: tuple[float, float]) -> float:
    """Largest |v - v_static| (m) of the free end while c t / L is in ``window``.

    v_static is the closed-form static free-end deflection under the wheel's weight at X(t)
    (:func:`static_free_end_deflection`), so what remains is the oscillation about the
    quasi-static curve.
    """
    v = free_end_deflection(response, case)
    travel = response.wheel_position(0) / case.beam.length
    dynamic = v - static_free_end_deflection(case, _weight(case), response.wheel_position(0))
    sel = (travel >= window[0] - 1e-12) & (travel <= window[1] + 1e-12) & (np.arange(v.size) <= response.steps)
    return float(np.max(np.abs(dynamic[sel])))


def _at_exit(response: Response, case: Case) -> float:
    return float(free_end_deflection(response, case)[response.steps])


def _force_ratio(response: Response, case: Case) -> np.ndarray:
    """F / (Mw g) while on the beam (-)."""
    on = response.on_beam(0)
    return response.contact_force(0)[on] / _weight(case)


def _interval(response: Response, k: int, end: int) -> float:
    intervals = response.contact_loss(0)
    return float(intervals[k][end]) if len(intervals) > k else math.nan


@dataclass(frozen=True)
class Quantity:
    """One number of the study, measured on the responses of ``cases``."""

    key: str
    label: str
    unit: str
    cases: tuple[str, ...]
    measure: Callable[..., float]  #: (responses..., cases...) -> value
    grows: bool = False  #: known not to converge (reported, never extrapolated)


def _q(key, label, unit, cases, measure, grows=False):
    return Quantity(key, label, unit, tuple(cases), measure, grows)


def _ratio(r_num, r_den, c_num, c_den):
    return _at_exit(r_num, c_num) / _at_exit(r_den, c_den)


def _peak_factor(r_full, r_local, c_full, c_local):
    return float(np.max(np.abs(free_end_deflection(r_full, c_full)))
                 / np.max(np.abs(free_end_deflection(r_local, c_local))))


def _relative_difference(r_full, r_local, c_full, c_local):
    v_full, v_local = free_end_deflection(r_full, c_full), free_end_deflection(r_local, c_local)
    return float(np.max(np.abs(v_full - v_local)) / np.max(np.abs(v_local)))


def _envelope_ratio(r, c):
    return oscillation_envelope(r, c, (2 / 3, 1.0)) / oscillation_envelope(r, c, (0.0, 1 / 3))


#: every number the study reports (and the convergence study follows)
QUANTITIES: tuple[Quantity, ...] = (
    _q("5a_end", "Fig. 5a free-end deflection at T", "m", ["fig5a"], _at_exit),
    _q("5b_min", "Fig. 5b least free-end deflection", "m", ["fig5b"],
       lambda r, c: float(free_end_deflection(r, c).min())),
    _q("6a_end", "Fig. 6a (local) free-end deflection at T", "m", ["fig6a_local"], _at_exit),
    _q("6b_end", "Fig. 6b (full) free-end deflection at T", "m", ["fig6b_full"], _at_exit),
    _q("ratio_6", "fixed-free local / full free-end deflection at t = 0.15 s", "-",
       ["fig6a_local", "fig6b_full"], _ratio),
    _q("loss_start", "Fig. 7 first F < 0 interval: start", "s", ["fig6b_full"], lambda r, c: _interval(r, 0, 0)),
    _q("loss_end", "Fig. 7 first F < 0 interval: end", "s", ["fig6b_full"], lambda r, c: _interval(r, 0, 1)),
    _q("loss2_start", "Fig. 7 second F < 0 interval: start", "s", ["fig6b_full"], lambda r, c: _interval(r, 1, 0)),
    _q("loss2_end", "Fig. 7 second F < 0 interval: end", "s", ["fig6b_full"], lambda r, c: _interval(r, 1, 1)),
    _q("7_min_force", "Fig. 7 least contact force F / (Mw g)", "-", ["fig6b_full"],
       lambda r, c: float(_force_ratio(r, c).min())),
    _q("9a_end", "Fig. 9a (local) free-end deflection at T", "m", ["fig9a_local"], _at_exit),
    _q("9b_end", "Fig. 9b (full) free-end deflection at T", "m", ["fig9b_full"], _at_exit),
    _q("ratio_9", "free-fixed full / local free-end deflection at t = 0.15 s", "-",
       ["fig9b_full", "fig9a_local"], _ratio),
    _q("9a_min_force", "Fig. 9a (local) least contact force F / (Mw g)", "-", ["fig9a_local"],
       lambda r, c: float(_force_ratio(r, c).min())),
    _q("9b_min_force", "Fig. 9b (full) least contact force F / (Mw g)", "-", ["fig9b_full"],
       lambda r, c: float(_force_ratio(r, c).min()), grows=True),
    _q("factor_10a", "Fig. 10a (27.78 m/s, free-fixed) peak |v| full / local", "-",
       ["fig10a_full", "fig10a_local"], _peak_factor),
    _q("difference_10b", "Fig. 10b (1 m/s, fixed-free) max |v_full - v_local| / max |v_local|", "-",
       ["fig10b_full", "fig10b_local"], _relative_difference),
    _q("envelope_10c_local", "Fig. 10c (1 m/s, free-fixed) local: envelope last third / first third", "-",
       ["fig10c_local"], _envelope_ratio),
    _q("envelope_10c_full", "Fig. 10c (1 m/s, free-fixed) full: envelope last third / first third", "-",
       ["fig10c_full"], _envelope_ratio),
)
_BY_KEY = {q.key: q for q in QUANTITIES}


def evaluate(runs: Runs, key: str, modes: int | None = None, steps: int | None = None,
             elements: int | None = None) -> float:
    """The value of quantity ``key`` at one discretisation (default: the case files', 6 modes, 500 steps).

    ``elements``: the finite element model with that many elements instead of the modes.
    """
    q = _BY_KEY[key]
    responses = [runs.response(name, modes, steps, elements) for name in q.cases]
    return float(q.measure(*responses, *(runs.cases[name] for name in q.cases)))


# -- writing ----------------------------------------------------------------------------------
def _write_columns(path: Path, columns: dict[str, np.ndarray]) -> Path:
    n = max(len(v) for v in columns.values())
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns.keys())
        for i in range(n):
            writer.writerow("" if i >= len(v) else repr(float(v[i])) for v in columns.values())
    return path


def _write_rows(path: Path, header: list[str], rows: list[list]) -> Path:
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def _markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(str(h).replace("|", "\\|") for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _fmt(value: float, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}g}"


# -- Table 1 ---------------------------------------------------------------------------------
def table1(runs: Runs, n_roots: int = 6) -> tuple[list[str], list[list]]:
    """Rows of Table 1: n, exact beta_n, (n - 1/2) pi, % difference, omega_n (rad/s), paper's root."""
    case = runs.cases["fig5a"]
    beam = case.beam
    betas = characteristic_roots("fixed-free", n_roots)
    omegas = betas**2 / beam.length**2 * math.sqrt(beam.flexural_rigidity / beam.mass_per_length)
    header = ["n", "beta_n exact [-]", "(n - 1/2) pi [-]", "difference [%]", "omega_n [rad/s]",
              "paper's printed beta_n [-]"]
    rows = []
    for n, (beta, omega) in enumerate(zip(betas, omegas), start=1):
        approx = (n - 0.5) * math.pi
        rows.append([n, f"{beta:.10f}", f"{approx:.10f}", f"{100 * (approx - beta) / beta:.4g}", f"{omega:.4f}",
                     f"{PRINTED_FIRST_ROOT:.6f}" if n == 1 else ""])
    return header, rows


def _residual(beta: float) -> float:
    return math.cos(beta) * math.cosh(beta) + 1.0


def _write_table1(runs: Runs, out: Path) -> list[Path]:
    header, rows = table1(runs)
    beta1 = float(characteristic_roots("fixed-free", 1)[0])
    omega1 = float(runs.system("fig5a").natural_frequencies()[0])
    case = runs.cases["fig5a"]
    omega1_printed = PRINTED_FIRST_ROOT**2 / case.beam.length**2 * math.sqrt(
        case.beam.flexural_rigidity / case.beam.mass_per_length)
    csv_path = _write_rows(out / "table1.csv", header, rows)
    text = ["# Table 1: cantilever (fixed-free) roots of cos(b) cosh(b) + 1 = 0\n\n",
            "Exact roots (symbeam.basis.modal.characteristic_roots) against the approximation "
            "(n - 1/2) pi; omega_n = beta_n^2 / L^2 sqrt(EI / m) for L = 7.62 m, EI = 2.07e11 x 4.58e-5 N m^2, "
            "m = 46 kg/m.\n\n", _markdown_table(header, rows),
            "\n## The paper's printed first root\n\n",
            _markdown_table(["root", "beta_1 [-]", "cos b cosh b + 1 [-]", "omega_1 [rad/s]"], [
                ["paper (printed)", f"{PRINTED_FIRST_ROOT:.6f}", f"{_residual(PRINTED_FIRST_ROOT):.3e}",
                 f"{omega1_printed:.4f}"],
                ["ours", f"{beta1:.10f}", f"{_residual(beta1):.3e}", f"{omega1:.4f}"]]),
            f"\nThe printed 1.875190 is {PRINTED_FIRST_ROOT - beta1:.2e} above the root and leaves a residual "
            f"of {_residual(PRINTED_FIRST_ROOT):.1e}: a misprint (the root rounds to {beta1:.6f}). It does not change "
            f"omega_1 = {omega1:.2f} rad/s at the paper's four digits ({PAPER['omega_1']} rad/s).\n"]
    md_path = out / "table1.md"
    md_path.write_text("".join(text))
    return [md_path, csv_path]


# -- figures ----------------------------------------------------------------------------------
#: line styles: the modal curve solid, the FE curve dashed on top of it (so agreement shows as a
#: dashed line inside a solid one); the main curve in colour, a curve for comparison in grey
_STYLES = {
    ("main", "modal"): {"color": "C0", "lw": 2.0, "alpha": 0.8},
    ("main", "fe"): {"color": "C3", "lw": 1.2, "ls": (0, (5, 3))},
    ("reference", "modal"): {"color": "0.6", "lw": 1.6},
    ("reference", "fe"): {"color": "0.15", "lw": 1.0, "ls": (0, (1.5, 2))},
    ("local", "modal"): {"color": "C1", "lw": 2.0, "alpha": 0.8},
    ("local", "fe"): {"color": "C4", "lw": 1.2, "ls": (0, (5, 3))},
}
_STATIC_STYLE = {"color": "0.35", "lw": 0.9, "ls": "-."}


def _model_label(model: str, case: Case) -> str:
    """'modal, 6 modes' or 'FE, 10 elements' (the legend's and the CSV's name of a model)."""
    return f"modal, {case.modes} modes" if model == "modal" else f"FE, {FE_ELEMENTS} elements"


def _model_response(runs: Runs, name: str, model: str) -> Response:
    return runs.response(name) if model == "modal" else runs.response(name, elements=FE_ELEMENTS)


def _kind(case: Case) -> str:
    axle = case.vehicle[0]
    return "moving load" if not axle.has_inertia else f"moving mass, {axle.inertia}"


def _deflection_column(case: Case, name: str, model: str) -> str:
    return f"{_model_label(model, case)}: {name} free-end deflection x={case.point_labels[0]} [m]"


def _two_panels():
    """(top, bottom) axes: the curves, and modal - FE below them."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    _, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True, layout="constrained",
                                    gridspec_kw={"height_ratios": [3, 1.15]})
    for ax in (top, bottom):
        ax.grid(True, lw=0.3)
        ax.axhline(0.0, color="0.7", lw=0.6)
    return top, bottom


def _finish(top, bottom, path: Path, title: str, xlabel: str, difference_unit: str) -> Path:
    import matplotlib.pyplot as plt
    top.set_title(title, fontsize=10)
    top.legend(fontsize=7.5)
    bottom.set_xlabel(xlabel)
    bottom.set_ylabel(f"modal - FE {difference_unit}", fontsize=8)
    if bottom.get_legend_handles_labels()[0]:
        bottom.legend(fontsize=7)
    top.figure.savefig(path, dpi=130)
    plt.close(top.figure)
    return path


def _deflection_figure(runs: Runs, out: Path, stem: str, title: str, curves: list[tuple[str, str]],
                       static: str | None = None, dimensionless: bool = False) -> list[Path]:
    """Free-end deflection of each (case, role) in ``curves``, modal and FE, against t or c t / L.

    Below: modal - FE of each curve. ``static``: a case whose closed-form static curve is added.
    """
    top, bottom = _two_panels()
    first = runs.cases[curves[0][0]]
    base = runs.response(curves[0][0])
    axis = base.time * first.motion.speed / first.beam.length if dimensionless else base.time
    columns: dict[str, np.ndarray] = {"time [s]": base.time}
    if dimensionless:
        columns["dimensionless time c t/L [-]"] = axis
    else:
        columns["wheel position [m]"] = base.wheel_position(0)
    for name, role in curves:
        case = runs.cases[name]
        values = {}
        for model in ("modal", "fe"):
            resp = _model_response(runs, name, model)
            if resp.time.shape != base.time.shape:  # pragma: no cover - every case has 500 steps, no free vibration
                raise RuntimeError(f"case {name}: time grids differ")
            values[model] = free_end_deflection(resp, case)
            suffix = ", for comparison" if role == "reference" else ""
            top.plot(axis, 1e3 * values[model], label=f"{_kind(case)}: {_model_label(model, case)}{suffix}",
                     **_STYLES[(role, model)])
            columns[_deflection_column(case, name, model)] = values[model]
        style = dict(_STYLES[(role, "modal")], lw=1.0, alpha=1.0)
        bottom.plot(axis, 1e3 * (values["modal"] - values["fe"]), label=_kind(case), **style)
    if static is not None:
        case = runs.cases[static]
        v_static = static_free_end_deflection(case, _weight(case), base.wheel_position(0))
        top.plot(axis, 1e3 * v_static, label="static, load at X(t) (closed form)", **_STATIC_STYLE)
        columns[f"static free-end deflection x={case.point_labels[0]} [m]"] = v_static
    top.set_ylabel(f"free-end deflection v(x = {first.point_labels[0]} m) [mm]")
    if dimensionless:
        top.set_xlim(0, 1)
    title += f"\n{base.steps} Newmark steps; modal (solid) and finite elements (dashed)"
    xlabel = "dimensionless time c t / L [-]" if dimensionless else "time t [s]"
    png = _finish(top, bottom, out / f"{stem}.png", title, xlabel, "[mm]")
    return [png, _write_columns(out / f"{stem}.csv", columns)]


def _figure_contact(runs: Runs, out: Path) -> list[Path]:
    """Fig. 7: F / (Mw g) of the fixed-free full model, modal and FE, with their F < 0 intervals."""
    name = "fig6b_full"
    case = runs.cases[name]
    top, bottom = _two_panels()
    columns: dict[str, np.ndarray] = {}
    ratios, interval_rows = {}, []
    shade = {"modal": {"color": "C0", "alpha": 0.16, "lw": 0},
             "fe": {"facecolor": "none", "edgecolor": "C3", "hatch": "////", "lw": 0, "alpha": 0.6}}
    for model in ("modal", "fe"):
        resp = _model_response(runs, name, model)
        on = resp.on_beam(0)
        ratio = resp.contact_force(0)[on] / _weight(case)
        ratios[model] = ratio
        label = _model_label(model, case)
        top.plot(resp.time[on], ratio, label=f"F / (Mw g), full model: {label}", **_STYLES[("main", model)])
        for k, (t0, t1) in enumerate(resp.contact_loss(0)):
            top.axvspan(t0, t1, label=f"F < 0, {label}" if k == 0 else None, **shade[model])
            interval_rows.append([label, repr(t0), repr(t1)])
        if not columns:
            columns = {"time [s]": resp.time[on], "wheel position [m]": resp.wheel_position(0)[on]}
        columns[f"{label}: contact force [N]"] = resp.contact_force(0)[on]
        columns[f"{label}: contact force ratio F/(Mw g) [-]"] = ratio
    for k, t in enumerate((PAPER["loss_start"], PAPER["loss_end"])):
        top.axvline(t, color="k", ls=":", lw=1.0, label="paper: F < 0 from 0.085 to 0.099 s" if k == 0 else None)
    bottom.plot(columns["time [s]"], ratios["modal"] - ratios["fe"], color="C0", lw=1.0)
    top.set_ylabel("contact force F / (Mw g) [-]")
    top.set_xlim(0, float(columns["time [s]"][-1]))
    title = ("Fig. 7: fixed-free, moving mass 2629 kg at 50.8 m/s, contact force\n"
             "500 Newmark steps; modal solid, FE dashed; shaded: F < 0 (a real wheel would separate)")
    png = _finish(top, bottom, out / "fig7.png", title, "time t [s]", "[-]")
    paths = [png, _write_columns(out / "fig7.csv", columns)]
    paths.append(_write_rows(out / "fig7_contact_loss.csv", ["model", "t_start [s]", "t_end [s]"], interval_rows))
    return paths


def _figures(runs: Runs, out: Path) -> list[Path]:
    paths = []
    paths += _deflection_figure(runs, out, "fig5a", "Fig. 5a: fixed-free, moving load 25.79 kN at 50.8 m/s",
                                [("fig5a", "main")], static="fig5a")
    paths += _deflection_figure(runs, out, "fig5b", "Fig. 5b: free-fixed, moving load 25.79 kN at 50.8 m/s",
                                [("fig5b", "main")], static="fig5b")
    paths += _deflection_figure(runs, out, "fig6a", "Fig. 6a: fixed-free, moving mass 2629 kg at 50.8 m/s, local only",
                                [("fig6a_local", "main"), ("fig5a", "reference")])
    paths += _deflection_figure(runs, out, "fig6b", "Fig. 6b: fixed-free, moving mass 2629 kg at 50.8 m/s, full",
                                [("fig6b_full", "main"), ("fig6a_local", "reference")])
    paths += _figure_contact(runs, out)
    paths += _deflection_figure(runs, out, "fig9a", "Fig. 9a: free-fixed, moving mass 2629 kg at 50.8 m/s, local only",
                                [("fig9a_local", "main"), ("fig5b", "reference")])
    paths += _deflection_figure(runs, out, "fig9b", "Fig. 9b: free-fixed, moving mass 2629 kg at 50.8 m/s, full",
                                [("fig9b_full", "main"), ("fig9a_local", "reference")])
    for stem, title, local, full in (
            ("fig10a", "Fig. 10a: free-fixed, moving mass at 27.78 m/s", "fig10a_local", "fig10a_full"),
            ("fig10b", "Fig. 10b: fixed-free, moving mass at 1 m/s", "fig10b_local", "fig10b_full"),
            ("fig10c", "Fig. 10c: free-fixed, moving mass at 1 m/s", "fig10c_local", "fig10c_full")):
        paths += _deflection_figure(runs, out, stem, title, [(full, "main"), (local, "local")], dimensionless=True)
    return paths


def _case_outputs(runs: Runs, out: Path) -> list[Path]:
    paths = []
    for name, case in runs.cases.items():
        folder = out / "runs" / name
        folder.mkdir(parents=True, exist_ok=True)
        resp = runs.response(name)
        paths.append(write_csv(resp, folder / "response.csv", case.points, case.point_labels))
        paths.append(write_summary(resp, folder / "summary.json", case.points, case.point_labels, case.name))
    return paths


# -- comparison -------------------------------------------------------------------------------
#: the plotted curve of each figure compared between the models: (figure, case, kind), kind
#: "deflection" (free-end deflection, m) or "contact" (F / (Mw g) on the beam, -)
FIGURE_CURVES: tuple[tuple[str, str, str], ...] = (
    ("5a", "fig5a", "deflection"), ("5b", "fig5b", "deflection"), ("6a", "fig6a_local", "deflection"),
    ("6b", "fig6b_full", "deflection"), ("7", "fig6b_full", "contact"), ("9a", "fig9a_local", "deflection"),
    ("9b", "fig9b_full", "deflection"), ("10a", "fig10a_full", "deflection"), ("10a", "fig10a_local", "deflection"),
    ("10b", "fig10b_full", "deflection"), ("10b", "fig10b_local", "deflection"),
    ("10c", "fig10c_full", "deflection"), ("10c", "fig10c_local", "deflection"),
)


def figure_curves(runs: Runs, modes: int | None = None, steps: int | None = None,
                  elements: int | None = None) -> dict[tuple[str, str], np.ndarray]:
    """The plotted curve of every figure at one discretisation: (case, kind) -> values."""
    out = {}
    for _, name, kind in FIGURE_CURVES:
        case, resp = runs.cases[name], runs.response(name, modes, steps, elements)
        out[(name, kind)] = free_end_deflection(resp, case) if kind == "deflection" else _force_ratio(resp, case)
    return out


def curve_differences(modal: dict, fe: dict) -> list[dict]:
    """Per figure curve: its peak max |modal| and max |modal - FE| (same time grid), and their ratio."""
    rows = []
    for figure, name, kind in FIGURE_CURVES:
        a, b = modal[(name, kind)], fe[(name, kind)]
        if a.shape != b.shape:  # pragma: no cover - both models run on one grid
            raise RuntimeError(f"{name}: the modal and FE curves have different time grids")
        peak, difference = float(np.max(np.abs(a))), float(np.max(np.abs(a - b)))
        rows.append({"figure": figure, "case": name, "kind": kind, "peak": peak, "difference": difference,
                     "relative": difference / peak})
    return rows


def _stated(runs: Runs, model: str) -> dict:
    """The paper's stated quantities for one model at its setting (6 modes or 10 elements, 500 steps)."""
    disc = {} if model == "modal" else {"elements": FE_ELEMENTS}
    v: dict = {q.key: evaluate(runs, q.key, **disc) for q in QUANTITIES}
    case = runs.cases["fig5a"]
    v["omega_1"] = float(runs.system("fig5a", **disc).natural_frequencies()[0])
    v["beta_1"] = (float(characteristic_roots("fixed-free", 1)[0]) if model == "modal"
                   else _beta_of(v["omega_1"], case))
    resp7 = runs.response("fig6b_full", **disc)
    v["intervals"] = resp7.contact_loss(0)
    v["f0"] = float(_force_ratio(resp7, runs.cases["fig6b_full"])[0])
    return v


def _beta_of(omega: float, case: Case) -> float:
    """beta = L (omega^2 m / EI)^(1/4): the root a frequency stands for (-)."""
    beam = case.beam
    return beam.length * (omega**2 * beam.mass_per_length / beam.flexural_rigidity) ** 0.25


def _comparison_rows(runs: Runs, converged: dict[str, float] | None,
                     fe_converged: dict[str, float] | None) -> list[list[str]]:
    """[quantity, paper, modal, FE, modal - paper, FE - paper, modal converged, FE converged, note]."""
    modal, fe = _stated(runs, "modal"), _stated(runs, "fe")
    case5 = runs.cases["fig5a"]
    omega_fine = float(runs.system("fig5a", elements=ELEMENTS_GRID[-1]).natural_frequencies()[0])
    conv = {"modal": dict(converged or {}), "fe": dict(fe_converged or {})}
    conv["modal"].update(omega_1=modal["omega_1"], beta_1=modal["beta_1"])
    conv["fe"].update(omega_1=omega_fine, beta_1=_beta_of(omega_fine, case5))
    quick = converged is None

    def c(model, key, digits=4):
        if quick:
            return "(quick run: see convergence.md)"
        return _fmt(conv[model].get(key), digits)

    def pct(ours, paper):
        return f"{ours - paper:+.3g} ({100 * (ours - paper) / abs(paper):+.2g} %)"

    low, high = PAPER["fig5_range"]

    def in_range(value):
        if low <= value <= high:
            return "inside the range"
        edge = high if value > high else low
        return f"{value - edge:+.4f} m outside the range"

    def intervals(v):
        return ", ".join(f"{a:.4f}-{b:.4f}" for a, b in v["intervals"])

    def conv_intervals(model):
        if quick:
            return c(model, "loss2_start")
        t = conv[model]
        return f"{t['loss_start']:.5f}-{t['loss_end']:.5f}, {t['loss2_start']:.5f}-{t['loss2_end']:.5f}"

    static_tip = float(static_free_end_deflection(case5, _weight(case5), case5.beam.length))
    # (label, paper, value -> text, value -> difference text, converged key or (model -> text), note)
    specs = [
        ("omega_1 [rad/s]", f"{PAPER['omega_1']}", lambda v: f"{v['omega_1']:.4f}",
         lambda v: pct(v["omega_1"], PAPER["omega_1"]), lambda model: f"{conv[model]['omega_1']:.4f}",
         f"modal: exact; FE: {FE_ELEMENTS} elements (converged column: {ELEMENTS_GRID[-1]} elements)"),
        ("first root beta_1 [-]", f"{PRINTED_FIRST_ROOT:.6f}", lambda v: f"{v['beta_1']:.10f}",
         lambda v: pct(v["beta_1"], PRINTED_FIRST_ROOT), lambda model: f"{conv[model]['beta_1']:.10f}",
         f"printed root is a misprint: residual {_residual(PRINTED_FIRST_ROOT):.1e} vs "
         f"{_residual(modal['beta_1']):.1e}; FE: L (omega_1^2 m / EI)^(1/4)"),
        ("Fig. 5a free-end deflection at T (its extreme) [m]", "roughly -0.4 to -0.5",
         lambda v: f"{v['5a_end']:.4f}", lambda v: in_range(v["5a_end"]), "5a_end",
         f"static tip deflection P L^3 / (3 EI) = {static_tip:.4f} m"),
        ("Fig. 5b least free-end deflection [m]", "roughly -0.4 to -0.5", lambda v: f"{v['5b_min']:.4f}",
         lambda v: in_range(v["5b_min"]), "5b_min", "sudden load at the free end at t = 0"),
        ("local / full free-end deflection at t = 0.15 s, fixed-free [-]", "about 4",
         lambda v: f"{v['ratio_6']:.3f}", lambda v: pct(v["ratio_6"], PAPER["ratio_6"]), "ratio_6",
         f"modal: local {modal['6a_end']:.4f} m, full {modal['6b_end']:.4f} m; FE: local {fe['6a_end']:.4f} m, "
         f"full {fe['6b_end']:.4f} m; the local model converges slowly"),
        ("F / (Mw g) at t = 0 [-]", "1", lambda v: f"{v['f0']:.4f}", lambda v: f"{v['f0'] - 1:+.1e}",
         lambda model: f"{(modal if model == 'modal' else fe)['f0']:.4f}", "wheel at the clamp"),
        ("F < 0 from (first interval) [s]", f"{PAPER['loss_start']}", lambda v: f"{v['loss_start']:.4f}",
         lambda v: pct(v["loss_start"], PAPER["loss_start"]), "loss_start", "see 'Differences'"),
        ("F < 0 until (first interval) [s]", f"{PAPER['loss_end']}", lambda v: f"{v['loss_end']:.4f}",
         lambda v: pct(v["loss_end"], PAPER["loss_end"]), "loss_end", ""),
        ("all F < 0 intervals, fixed-free full [s]", "0.085-0.099 (only one stated)", intervals,
         lambda v: f"{len(v['intervals'])} intervals", conv_intervals, "the paper's text names the first only"),
        ("least F / (Mw g), fixed-free full [-]", "(not stated)", lambda v: f"{v['7_min_force']:.3f}",
         lambda v: "-", "7_min_force", "converges"),
        ("free-fixed full / local free-end deflection at t = 0.15 s [-]", "about 4",
         lambda v: f"{v['ratio_9']:.3f}", lambda v: pct(v["ratio_9"], PAPER["ratio_9"]), "ratio_9",
         f"modal: full {modal['9b_end']:.4f} m, local {modal['9a_end']:.4f} m; FE: full {fe['9b_end']:.4f} m, "
         f"local {fe['9a_end']:.4f} m: on this beam the full model deflects more"),
        ("least F / (Mw g), free-fixed full [-]", "(not stated)", lambda v: f"{v['9b_min_force']:.1f}",
         lambda v: "-", "9b_min_force", "grows without bound with refinement (wheel running into the clamp)"),
        ("Fig. 10a, 27.78 m/s free-fixed: peak |v| full / local [-]", "about 3", lambda v: f"{v['factor_10a']:.3f}",
         lambda v: pct(v["factor_10a"], PAPER["factor_10a"]), "factor_10a", ""),
        ("Fig. 10b, 1 m/s fixed-free: max |v_full - v_local| / max |v_local| [-]", "no significant difference",
         lambda v: f"{v['difference_10b']:.4f}", lambda v: f"{100 * v['difference_10b']:.2f} % of the peak",
         "difference_10b", "agrees"),
        ("Fig. 10c, 1 m/s free-fixed, local: envelope last / first third [-]", "decreasing amplitude",
         lambda v: f"{v['envelope_10c_local']:.3f}",
         lambda v: "decreasing" if v["envelope_10c_local"] < 1 else "NOT decreasing", "envelope_10c_local",
         "|v - v_static| over c t / L in [0, 1/3] and [2/3, 1]"),
        ("Fig. 10c, 1 m/s free-fixed, full: envelope last / first third [-]", "increasing amplitude",
         lambda v: f"{v['envelope_10c_full']:.3f}",
         lambda v: "increasing" if v["envelope_10c_full"] > 1 else "NOT increasing", "envelope_10c_full", ""),
    ]
    rows = []
    for label, paper, value, difference, key, note in specs:
        converged_text = [key(m) if callable(key) else c(m, key) for m in ("modal", "fe")]
        rows.append([label, paper, value(modal), value(fe), difference(modal), difference(fe), *converged_text, note])
    return rows


_COMPARISON_HEADER = ["quantity", "paper", f"modal ({MODES_GRID[0]} modes, 500 steps)",
                      f"FE ({FE_ELEMENTS} elements, 500 steps)", "modal - paper", "FE - paper",
                      f"modal converged ({MODES_GRID[-1]} modes, {STEPS_GRID[-1]} steps)",
                      f"FE converged ({ELEMENTS_GRID[-1]} elements, {FE_STEPS_GRID[-1]} steps)", "note"]

_CURVE_HEADER = ["figure", "case", "plotted quantity", "unit", "peak max |modal|",
                 f"max |modal - FE| ({MODES_GRID[0]} modes vs {FE_ELEMENTS} elements, 500 steps)",
                 "relative to the peak",
                 f"relative, converged ({MODES_GRID[-1]} modes vs {ELEMENTS_GRID[-1]} elements, "
                 f"{STEPS_GRID[-1]} steps)"]


def _curve_rows(runs: Runs, study: dict | None) -> tuple[list[list[str]], list[dict], list[dict] | None]:
    paper = curve_differences(figure_curves(runs), figure_curves(runs, elements=FE_ELEMENTS))
    fine = curve_differences(study["curves"]["modal"], study["curves"]["fe"]) if study else None
    rows = []
    for k, r in enumerate(paper):
        deflection = r["kind"] == "deflection"
        rows.append([r["figure"], r["case"], "free-end deflection" if deflection else "contact force F / (Mw g)",
                     "m" if deflection else "-", _fmt(r["peak"], 4), _fmt(r["difference"], 3),
                     f"{100 * r['relative']:.2g} %",
                     f"{100 * fine[k]['relative']:.2g} %" if fine else "(quick run)"])
    return rows, paper, fine


def _differences(runs: Runs, study: dict | None) -> str:
    """The differences between the paper and us, explained (markdown); needs the convergence study."""
    if study is None:
        return ("\n## Differences, explained\n\nThis was a quick run (no convergence study): run "
                "`symbeam reproduce bowe2008` without `quick` for the explanations, which rest on it.\n")
    v = {q.key: evaluate(runs, q.key) for q in QUANTITIES}
    conv = study["converged"]
    rows = {r["key"]: r for r in study["rows"]}
    grid = study["grid"]

    def c(key, digits=4):
        return _fmt(conv[key], digits)

    def spread(key):  # ms, over the whole grid
        values = [x for x in grid[key].values() if not math.isnan(x)]
        return 1e3 * (max(values) - min(values))

    def rel(key):  # %, paper setting against the reference
        return 100 * abs(rows[key]["relative"])

    static_tip = float(static_free_end_deflection(runs.cases["fig5a"], _weight(runs.cases["fig5a"]), 7.62))
    resp7 = runs.response("fig6b_full")
    f7 = resp7.contact_force(0) / _weight(runs.cases["fig6b_full"])
    slope = float(np.interp(v["loss_start"], resp7.time[1:], np.diff(f7) / np.diff(resp7.time)))
    shift = PAPER["loss_start"] - v["loss_start"]
    return "".join([
        "\n## Differences, explained\n\n",
        f"- **Fig. 5, free-end deflection.** Fig. 5a ends at {v['5a_end']:.4f} m at t = T, just above the "
        f"'roughly -0.4 to -0.5 m' read for both panels of Fig. 5; the static tip deflection under the load at "
        f"the tip is P L^3 / (3 EI) = {static_tip:.4f} m, which the moving load approaches from above "
        f"(it arrives at the tip at t = T). Fig. 5b peaks at {v['5b_min']:.4f} m. Both are within "
        f"{max(rel('5a_end'), rel('5b_min')):.2f} % of the converged values: no difference beyond the "
        "paper's reading accuracy.\n",
        f"- **Local / full ratio at t = 0.15 s (fixed-free).** {v['ratio_6']:.2f} with the paper's 6 modes, "
        f"matching 'about 4'; converged (48 modes) it is {c('ratio_6', 3)}, and about "
        f"{_fmt(rows['ratio_6']['extrapolated'], 3)} extrapolated in the modes. The full model's free-end "
        f"deflection is converged at 6 modes ({v['6b_end']:.5f} m vs {c('6b_end', 5)} m), the local model's "
        f"is not ({v['6a_end']:.4f} m vs {c('6a_end')} m at 48 modes, observed order "
        f"{_fmt(rows['6a_end']['order_sizes'], 2)} in the number of modes): the paper's factor of 4 is a "
        "6-mode number, and the local-only model it criticises deflects "
        f"{100 * (conv['6a_end'] / v['6a_end'] - 1):.0f} % more at 48 modes.\n",
        f"- **First F < 0 interval (Fig. 7).** Ours {v['loss_start']:.4f}-{v['loss_end']:.4f} s (converged "
        f"{c('loss_start')}-{c('loss_end')} s) against the paper's 0.085-0.099 s: the start is "
        f"{1e3 * shift:.1f} ms earlier ({1e3 * (PAPER['loss_start'] - conv['loss_start']):.1f} ms converged), "
        f"the end {1e3 * (PAPER['loss_end'] - v['loss_end']):.1f} ms earlier "
        f"({1e3 * (PAPER['loss_end'] - conv['loss_end']):.1f} ms converged). Discretisation does not explain "
        f"it: over 6-48 modes and 500-8000 steps the start moves by {spread('loss_start'):.1f} ms in all "
        f"(convergence.md), and studies/bowe2008/check_contact_loss.py, an independent NumPy Newmark loop of "
        "the paper's Eq. 20 (matrices at t_(n+1) or at t_n) and of its finite element Eq. 33 (10 and 40 "
        "Hermite elements), gives 0.081-0.082 s for the start in every variant. F crosses zero at "
        f"dF/dt = {slope:.0f} Mw g per second, so the paper's time is a shift of "
        f"{abs(slope * shift):.2f} Mw g in the level of the curve, or of {1e3 * shift:.1f} ms "
        f"({100 * shift / resp7.exit_time:.1f} % of the 0.15 s time axis). The paper gives the same 0.085 s "
        "for the loss of contact of its stiff sprung wheel; its rigid-contact times may have been read off a "
        "figure. We leave the start unexplained; the end agrees to within 2 ms.\n",
        "- **Further F < 0 intervals.** Ours has more: "
        + ", ".join(f"{a:.4f}-{b:.4f} s" for a, b in resp7.contact_loss(0)[1:])
        + f" (converged {c('loss2_start')}-{c('loss2_end')} s); the least F over the traversal is "
        f"{v['7_min_force']:.2f} Mw g at 6 modes, {c('7_min_force', 3)} Mw g converged. The paper's text names "
        "only the first interval; its sprung wheel, separated at 0.085 s, lands at 0.114 s and so does not "
        "follow the rigid-contact history after the first interval.\n",
        f"- **Free-fixed local vs full (Fig. 9).** The factor is {v['ratio_9']:.2f} (converged "
        f"{c('ratio_9', 3)}), the paper's 'about 4'. Its direction: on this beam the full model deflects more "
        f"({v['9b_end']:.4f} m) than the local one ({v['9a_end']:.4f} m), the opposite of the fixed-free "
        "beam.\n",
        f"- **Contact force on the free-fixed beam.** As the wheel runs into the clamp, the c^2 v_xx term "
        f"drives F / (Mw g) to {v['9b_min_force']:.0f} at 6 modes and {c('9b_min_force')} at 48 modes and "
        f"8000 steps ({', '.join(_fmt(x, 4) for x in rows['9b_min_force']['in_sizes'])} at "
        f"{', '.join(map(str, MODES_GRID))} modes): it grows without bound as the modes are refined (at a "
        "fixed number of modes it settles as the step shrinks), while the free-end deflection converges "
        f"({v['9b_end']:.4f} m at 6 modes, {c('9b_end')} m at 48). This is the model, not a bug; the paper "
        "does not report this force. The local model's least force converges, slowly "
        f"({v['9a_min_force']:.2f} at 6 modes, {c('9a_min_force', 3)} at 48).\n",
        f"- **Fig. 10.** Our reading of its panels: 10a = 27.78 m/s free-fixed, 10b = 1 m/s fixed-free, "
        f"10c = 1 m/s free-fixed. 10a: peak |v| full / local = {v['factor_10a']:.2f} (converged "
        f"{c('factor_10a', 3)}), 'about 3'. 10b: the two models differ by at most "
        f"{100 * v['difference_10b']:.2f} % of the peak deflection: 'no significant difference'. 10c: the "
        "oscillation of the free end about its static curve (|v - v_static|, largest in the last third of "
        "the traversal over largest in the first) shrinks to "
        f"{v['envelope_10c_local']:.2f} without the convective terms and grows to "
        f"{v['envelope_10c_full']:.2f} with them: 'decreasing' and 'increasing'. These ratios are within "
        f"{max(rel('envelope_10c_local'), rel('envelope_10c_full')):.0f} % of the converged ones; the "
        "deflection at t = T itself is not converged at 500 steps at 1 m/s (the oscillation's phase "
        "drifts over the two dozen periods of the traversal, and the wheel stiffens the beam without limit "
        "near the clamp).\n",
        "- **Not compared here:** Akin & Mofid's curves (Figs. 5, 6a) and the sprung wheel (Fig. 6b's "
        "comparison, the 0.114 s landing): they need models outside this study (a Hertzian spring, "
        "separation). The paper's finite element curves are compared above.\n",
    ])


def _model_differences(runs: Runs, study: dict | None, paper: list[dict], fine: list[dict] | None) -> str:
    """What the per-figure table says (markdown), with the FE numbers of the paper's statements."""
    modal, fe = _stated(runs, "modal"), _stated(runs, "fe")
    case7 = runs.cases["fig6b_full"]

    def pct(r):
        return f"{100 * r['relative']:.2g} %"

    def listing(rows):
        return ", ".join(f"{r['figure']} ({r['case'].split('_')[-1] if '_' in r['case'] else 'load'}"
                         f"{', contact force' if r['kind'] == 'contact' else ''}) {pct(r)}" for r in rows)

    deflections = [r for r in paper if r["kind"] == "deflection"]
    worst = max(deflections, key=lambda r: r["relative"])
    contact = next(r for r in paper if r["kind"] == "contact")
    text = ["\n### Modal vs finite elements: what the table says\n\n",
            f"- **At the paper's setting** ({MODES_GRID[0]} modes against {FE_ELEMENTS} elements, 500 steps) the "
            f"free-end deflection curves differ by {listing(deflections)} of their peaks; the largest is Fig. "
            f"{worst['figure']} ({worst['case']}). The contact force of Fig. 7 differs by {pct(contact)} of its "
            f"peak ({contact['peak']:.3g} Mw g). Both models meet every statement of the paper: local / full "
            f"fixed-free {modal['ratio_6']:.2f} (modal) and {fe['ratio_6']:.2f} (FE), free-fixed full / local "
            f"{modal['ratio_9']:.2f} and {fe['ratio_9']:.2f} ('about 4'), Fig. 10a {modal['factor_10a']:.2f} and "
            f"{fe['factor_10a']:.2f} ('about 3'), Fig. 10b {100 * modal['difference_10b']:.2f} % and "
            f"{100 * fe['difference_10b']:.2f} % ('no significant difference'), Fig. 10c envelopes "
            f"{modal['envelope_10c_local']:.3f} / {fe['envelope_10c_local']:.3f} (local, decreasing) and "
            f"{modal['envelope_10c_full']:.3f} / {fe['envelope_10c_full']:.3f} (full, increasing).\n",
            f"- **Fig. 7 with elements.** The first F < 0 interval is {fe['loss_start']:.4f}-{fe['loss_end']:.4f} s "
            f"with {FE_ELEMENTS} elements against {modal['loss_start']:.4f}-{modal['loss_end']:.4f} s with "
            f"{MODES_GRID[0]} modes: the FE start is {1e3 * (fe['loss_start'] - modal['loss_start']):.1f} ms "
            f"later and still {1e3 * (PAPER['loss_start'] - fe['loss_start']):.1f} ms before the paper's 0.085 s; "
            f"its end is {1e3 * (PAPER['loss_end'] - fe['loss_end']):.1f} ms before the paper's 0.099 s. So the "
            "paper's finite element model does not explain its 0.085 s either. The FE contact force has a kink "
            "at every node crossing (U'' jumps there, and F contains Mw c^2 v_xx), visible in fig7.png every "
            f"L / ({FE_ELEMENTS} c) = {1e3 * case7.beam.length / FE_ELEMENTS / case7.motion.speed:.0f} ms; "
            "studies/bowe2008/check_contact_loss.py, an independent NumPy loop of Eq. 33, gives the same "
            "F history (tests/regression/test_bowe2008.py checks it to 1e-9).\n"]
    if fine is not None:
        conv, fe_conv = study["converged"], study["fe_converged"]
        fine_deflections = [r for r in fine if r["kind"] == "deflection"]
        fine_worst = max(fine_deflections, key=lambda r: r["relative"])
        fine_contact = next(r for r in fine if r["kind"] == "contact")

        def extrapolated(rows):
            return next(r for r in study[rows] if r["key"] == "6a_end")["extrapolated"]
        text.append(
            f"- **Converged** ({MODES_GRID[-1]} modes against {ELEMENTS_GRID[-1]} elements, {STEPS_GRID[-1]} "
            f"steps) every deflection curve agrees within {pct(fine_worst)} of its peak (largest: Fig. "
            f"{fine_worst['figure']}, {fine_worst['case']}, the local-only model, which converges like 1/N in "
            f"modes and in elements) and the contact force within {pct(fine_contact)}. The differences at the "
            "paper's setting are each model's own discretisation error, not a difference between the models: "
            f"Fig. 9b ends at {modal['9b_end']:.4f} m (modal) and {fe['9b_end']:.4f} m (FE), converged "
            f"{conv['9b_end']:.5f} m and {fe_conv['9b_end']:.5f} m; Fig. 6a at {modal['6a_end']:.4f} m "
            f"and {fe['6a_end']:.4f} m, converged {conv['6a_end']:.5f} m (48 modes) and "
            f"{fe_conv['6a_end']:.5f} m (80 elements), both still approaching about "
            f"{_fmt(extrapolated('rows'), 4)} m (modal) or {_fmt(extrapolated('fe_rows'), 4)} m (FE), "
            "extrapolated. The first F < 0 interval converges to "
            f"{conv['loss_start']:.5f}-{conv['loss_end']:.5f} s (modal) and "
            f"{fe_conv['loss_start']:.5f}-{fe_conv['loss_end']:.5f} s (FE).\n")
        grow = [study["fe_grid"]["9b_min_force"][(n, FE_STEPS_GRID[-1])] for n in ELEMENTS_GRID]
        text.append(
            "- **The free-fixed full contact force grows without bound in elements too**: least F / (Mw g) "
            f"{', '.join(_fmt(x, 4) for x in grow)} at {', '.join(map(str, ELEMENTS_GRID))} elements "
            f"({FE_STEPS_GRID[-1]} steps), while the free-end deflection converges (convergence.md).\n")
    return "".join(text)


def _write_comparison(runs: Runs, out: Path, study: dict | None) -> list[Path]:
    converged = study["converged"] if study else None
    fe_converged = study["fe_converged"] if study else None
    rows = _comparison_rows(runs, converged, fe_converged)
    csv_path = _write_rows(out / "comparison.csv", _COMPARISON_HEADER, rows)
    curve_rows, paper_curves, fine_curves = _curve_rows(runs, study)
    curve_csv = _write_rows(out / "comparison_curves.csv", _CURVE_HEADER, curve_rows)
    text = ["# Bowe & Mullarkey (2008): the paper's statements beside ours, modal and finite elements\n\n",
            "Paper: values read off its figures and text (approximate). Ours: the case files in "
            f"studies/bowe2008/cases, as in the paper: {MODES_GRID[0]} modes or {FE_ELEMENTS} Hermite cubic "
            "elements (the same beam, wheel and motion on the finite element basis), 500 Newmark steps. "
            f"'Converged': {MODES_GRID[-1]} modes or {ELEMENTS_GRID[-1]} elements, {STEPS_GRID[-1]} steps "
            "(see convergence.md for how far that is from the limit).\n\n",
            _markdown_table(_COMPARISON_HEADER, rows),
            "\n## Modal vs finite elements, per figure\n\n",
            "The paper: the modal and finite element results agree. Here, for each figure's curve, the "
            "largest difference between the models over the traversal, relative to the curve's peak "
            "(max |modal|); the figures show it in their lower panels.\n\n",
            _markdown_table(_CURVE_HEADER, curve_rows),
            _model_differences(runs, study, paper_curves, fine_curves),
            _differences(runs, study)]
    md_path = out / "comparison.md"
    md_path.write_text("".join(text))
    return [md_path, csv_path, curve_csv]


# -- convergence ------------------------------------------------------------------------------
def _discretisation(model: str, size: int, steps: int) -> dict:
    """Keyword arguments of :func:`evaluate` / :meth:`Runs.response` for one discretisation."""
    return {"modes": size, "steps": steps} if model == "modal" else {"elements": size, "steps": steps}


def convergence_grid(runs: Runs, sizes=MODES_GRID, steps_grid=STEPS_GRID, *, model: str = "modal",
                     curves: dict | None = None, full: bool = True) -> dict[str, dict]:
    """Every quantity at every (size, steps): key -> {(size, steps): value}.

    ``size`` is the number of modes (``model="modal"``) or of finite elements (``model="fe"``).
    ``full=False`` runs the intermediate step counts at the finest size only (the sequences
    in size need the first and last step counts, the sequence in steps the finest size).
    Each system is built once per size; responses of one discretisation are dropped once
    measured, except the paper's (6 modes or 10 elements at 500 steps, used by the figures).
    ``curves``: a dict that receives the plotted curve of every figure (:data:`FIGURE_CURVES`)
    at the finest discretisation, (case, kind) -> array.
    """
    if model not in ("modal", "fe"):
        raise InputError("model", model, "modal or fe")
    keep = (MODES_GRID[0] if model == "modal" else FE_ELEMENTS, STEPS_GRID[0])
    grid: dict[str, dict] = {q.key: {} for q in QUANTITIES}
    for size in sizes:
        for steps in steps_grid:
            if not (full or size == sizes[-1] or steps in (steps_grid[0], steps_grid[-1])):
                continue
            disc = _discretisation(model, size, steps)
            for q in QUANTITIES:
                grid[q.key][(size, steps)] = evaluate(runs, q.key, **disc)
            if curves is not None and (size, steps) == (sizes[-1], steps_grid[-1]):
                curves.update(figure_curves(runs, **disc))
            if (size, steps) != keep:
                if model == "modal":
                    runs.forget(size, steps)
                else:
                    runs.forget(None, steps, elements=size)
    return grid


#: observed orders below this are reported as none (see :func:`_order`)
MIN_ORDER = 0.5


def _order(values: list[float], ratio: float = 2.0) -> float:
    """Observed order from the last three of a sequence refined by ``ratio``.

    nan where the changes are not monotone and contracting, contract too little (order below
    :data:`MIN_ORDER`), or are already below 1e-6 of the value (converged to the digits shown:
    an order from such changes is noise).
    """
    if len(values) < 3:
        return math.nan
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    if abs(d1) <= 1e-6 * abs(values[-1]):
        return math.nan
    if d2 == 0 or np.sign(d1) != np.sign(d2) or abs(d2) >= abs(d1):
        return math.nan
    order = math.log(abs(d1 / d2)) / math.log(ratio)
    # changes that barely contract are not in the asymptotic range (an extrapolation from them
    # divides by ratio^p - 1 ~ 0): no order
    return order if order >= MIN_ORDER else math.nan


def _summarise(grid: dict[str, dict], sizes=MODES_GRID, steps_grid=STEPS_GRID) -> list[dict]:
    """Per quantity: the paper's setting against the finest pair, sequences, observed orders, extrapolation.

    Both grids refine by a constant ratio (2 in modes and elements; 2 or 4 in steps).
    """
    n_ref, s_ref = sizes[-1], steps_grid[-1]
    size_ratio, step_ratio = sizes[-1] / sizes[-2], steps_grid[-1] / steps_grid[-2]
    rows = []
    for q in QUANTITIES:
        g = grid[q.key]
        ref = g[(n_ref, s_ref)]
        paper = g[(sizes[0], steps_grid[0])]
        in_sizes = [g[(n, s_ref)] for n in sizes]
        in_steps = [g[(n_ref, s)] for s in steps_grid]
        p_sizes, p_steps = _order(in_sizes, size_ratio), _order(in_steps, step_ratio)
        extrapolated = ref
        if not q.grows:
            for values, p, ratio in ((in_sizes, p_sizes, size_ratio), (in_steps, p_steps, step_ratio)):
                if not math.isnan(p):
                    extrapolated += (values[-1] - values[-2]) / (ratio**p - 1)
        uncertainty = max(abs(in_sizes[-1] - in_sizes[-2]), abs(in_steps[-1] - in_steps[-2]))
        rows.append({"key": q.key, "label": q.label, "unit": q.unit, "paper_setting": paper, "reference": ref,
                     "difference": paper - ref, "relative": (paper - ref) / abs(ref) if ref else math.nan,
                     "in_sizes": in_sizes, "in_steps": in_steps, "order_sizes": p_sizes, "order_steps": p_steps,
                     "extrapolated": extrapolated if not q.grows else math.nan, "uncertainty": uncertainty,
                     "grows": q.grows})
    return rows


def _write_convergence(runs: Runs, out: Path) -> tuple[list[Path], dict]:
    curves: dict[str, dict] = {"modal": {}, "fe": {}}
    start = time.perf_counter()
    grid = convergence_grid(runs, curves=curves["modal"])
    elapsed = time.perf_counter() - start
    start = time.perf_counter()
    fe_grid = convergence_grid(runs, ELEMENTS_GRID, FE_STEPS_GRID, model="fe", curves=curves["fe"], full=False)
    fe_elapsed = time.perf_counter() - start
    rows = _summarise(grid)
    fe_rows = _summarise(fe_grid, ELEMENTS_GRID, FE_STEPS_GRID)
    header = ["quantity", "unit", "model", "modes or elements", "steps", "value"]
    csv_rows = [[q.key, q.unit, model, n, s, repr(v)]
                for model, g in (("modal", grid), ("fe", fe_grid)) for q in QUANTITIES
                for (n, s), v in sorted(g[q.key].items())]
    csv_path = _write_rows(out / "convergence.csv", header, csv_rows)
    summary_path = _write_rows(
        out / "convergence_summary.csv",
        ["quantity", "unit", "model", "paper's setting (6 modes or 10 elements, 500 steps)",
         "reference (48 modes or 80 elements, 8000 steps)", "difference", "relative difference",
         "observed order in modes or elements", "observed order in steps", "extrapolated",
         "uncertainty of reference", "grows without bound"],
        [[r["key"], r["unit"], model, repr(r["paper_setting"]), repr(r["reference"]), repr(r["difference"]),
          repr(r["relative"]), repr(r["order_sizes"]), repr(r["order_steps"]), repr(r["extrapolated"]),
          repr(r["uncertainty"]), r["grows"]] for model, rs in (("modal", rows), ("fe", fe_rows)) for r in rs])
    png = _plot_convergence(grid, rows, out / "convergence.png")
    fe_png = _plot_fe_convergence(fe_grid, fe_rows, grid, out / "convergence_elements.png")
    md = _convergence_markdown(rows, elapsed) + _fe_convergence_markdown(fe_grid, fe_rows, rows, fe_elapsed)
    md_path = out / "convergence.md"
    md_path.write_text(md)
    study = {"grid": grid, "rows": rows, "converged": {r["key"]: r["reference"] for r in rows},
             "fe_grid": fe_grid, "fe_rows": fe_rows, "fe_converged": {r["key"]: r["reference"] for r in fe_rows},
             "curves": curves, "elapsed": (elapsed, fe_elapsed)}
    return [md_path, csv_path, summary_path, png, fe_png], study


def _convergence_markdown(rows: list[dict], elapsed: float) -> str:
    m_ref, s_ref = MODES_GRID[-1], STEPS_GRID[-1]
    head = ["quantity", "unit", "6 modes, 500 steps", f"{m_ref} modes, {s_ref} steps", "difference",
            "relative", "order (modes)", "order (steps)", "extrapolated"]
    table = []
    for r in rows:
        table.append([r["label"], r["unit"], _fmt(r["paper_setting"], 5), _fmt(r["reference"], 5),
                      _fmt(r["difference"], 3), "-" if math.isnan(r["relative"]) else f"{100 * r['relative']:+.2f} %",
                      _fmt(r["order_sizes"], 2), _fmt(r["order_steps"], 2),
                      "grows" if r["grows"] else _fmt(r["extrapolated"], 5)])
    seq_head = ["quantity"] + [f"{m} modes" for m in MODES_GRID] + [f"{s} steps" for s in STEPS_GRID]
    seq = [[r["key"]] + [_fmt(v, 6) for v in r["in_sizes"]] + [_fmt(v, 6) for v in r["in_steps"]] for r in rows]
    return "".join([
        "# Convergence of the paper's settings (6 modes or 10 elements, 500 Newmark steps)\n\n",
        "## Modal model\n\n",
        f"Every quantity at modes {', '.join(map(str, MODES_GRID))} and steps {', '.join(map(str, STEPS_GRID))} "
        f"(all {len(MODES_GRID) * len(STEPS_GRID)} pairs in convergence.csv). Reference: {m_ref} modes, {s_ref} "
        "steps. 'Order': observed order of the last three refinements (halving h, doubling modes), '-' where the "
        "sequence is not monotone and contracting; 'extrapolated': Richardson estimate from those orders "
        "(only where they exist). Grid computed in "
        f"{elapsed:.1f} s.\n\n",
        _markdown_table(head, table),
        f"\n### Sequences: in modes at {s_ref} steps, in steps at {m_ref} modes\n\n",
        _markdown_table(seq_head, seq),
    ])


def _fe_convergence_markdown(fe_grid: dict[str, dict], fe_rows: list[dict], modal_rows: list[dict],
                             elapsed: float) -> str:
    n_ref, s_ref, m_ref = ELEMENTS_GRID[-1], FE_STEPS_GRID[-1], MODES_GRID[-1]
    modal = {r["key"]: r for r in modal_rows}
    head = ["quantity", "unit", f"{FE_ELEMENTS} elements, 500 steps", f"{n_ref} elements, {s_ref} steps",
            "difference", "relative", "order (elements)", "order (steps)", "extrapolated",
            f"modal, {m_ref} modes, {STEPS_GRID[-1]} steps", "FE - modal (references)"]
    table = []
    for r in fe_rows:
        m = modal[r["key"]]["reference"]
        gap = r["reference"] - m
        table.append([r["label"], r["unit"], _fmt(r["paper_setting"], 5), _fmt(r["reference"], 5),
                      _fmt(r["difference"], 3), "-" if math.isnan(r["relative"]) else f"{100 * r['relative']:+.2f} %",
                      _fmt(r["order_sizes"], 2), _fmt(r["order_steps"], 2),
                      "grows" if r["grows"] else _fmt(r["extrapolated"], 5), _fmt(m, 5),
                      f"{gap:+.3g} ({100 * gap / abs(m):+.2g} %)" if m else "-"])
    seq_head = (["quantity"] + [f"{n} el., {FE_STEPS_GRID[0]} steps" for n in ELEMENTS_GRID]
                + [f"{n} el., {s_ref} steps" for n in ELEMENTS_GRID]
                + [f"{n_ref} el., {s} steps" for s in FE_STEPS_GRID[1:-1]])
    seq = []
    for r in fe_rows:
        coarse = [fe_grid[r["key"]][(n, FE_STEPS_GRID[0])] for n in ELEMENTS_GRID]
        seq.append([r["key"]] + [_fmt(v, 6) for v in coarse] + [_fmt(v, 6) for v in r["in_sizes"]]
                   + [_fmt(v, 6) for v in r["in_steps"][1:-1]])
    return "".join([
        "\n## Finite element model\n\n",
        f"The same quantities with {', '.join(map(str, ELEMENTS_GRID))} Hermite cubic elements at "
        f"{FE_STEPS_GRID[0]} and {s_ref} steps, and at {', '.join(map(str, FE_STEPS_GRID[1:-1]))} steps with "
        f"{n_ref} elements (convergence.csv). Reference: {n_ref} elements, "
        f"{s_ref} steps. 'Order (elements)': from {', '.join(map(str, ELEMENTS_GRID[1:]))} elements at {s_ref} "
        f"steps; 'order (steps)': from {', '.join(map(str, FE_STEPS_GRID))} steps at {n_ref} elements (ratio 4). "
        "The last column compares the two references: how far apart the converged models are. Grid computed "
        f"in {elapsed:.1f} s.\n\n",
        _markdown_table(head, table),
        f"\n### Sequences: in elements at {FE_STEPS_GRID[0]} and {s_ref} steps, in steps at {n_ref} elements\n\n",
        _markdown_table(seq_head, seq),
    ])


def _style_axes_log(ax, ticks) -> None:
    from matplotlib.ticker import NullFormatter, ScalarFormatter
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    ax.set_xticks(ticks)
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())


_SHOWN = ("6a_end", "6b_end", "9a_end", "9b_end", "5a_end", "loss_start")


def _plot_convergence(grid: dict[str, dict], rows: list[dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 3, figsize=(15, 4.6), layout="constrained")
    s_ref, m_ref = STEPS_GRID[-1], MODES_GRID[-1]
    for k, key in enumerate(_SHOWN):
        r = next(r for r in rows if r["key"] == key)
        ref = abs(r["reference"])
        dm = [abs(b - a) / ref for a, b in zip(r["in_sizes"][:-1], r["in_sizes"][1:])]
        ds = [abs(b - a) / ref for a, b in zip(r["in_steps"][:-1], r["in_steps"][1:])]
        style = {"marker": "o", "color": f"C{k}", "label": r["label"]}
        axs[0].loglog(MODES_GRID[1:], np.maximum(dm, 1e-16), **style)
        axs[1].loglog(STEPS_GRID[1:], np.maximum(ds, 1e-16), **style)
    axs[0].set_xlabel("modes N [-]")
    axs[0].set_ylabel("|q(N) - q(N/2)| / |q_ref| [-]")
    axs[0].set_title(f"modal: change on doubling the modes ({s_ref} steps)")
    axs[1].set_xlabel("Newmark steps over the traversal [-]")
    axs[1].set_ylabel("|q(n) - q(n/2)| / |q_ref| [-]")
    axs[1].set_title(f"modal: change on doubling the steps ({m_ref} modes)")
    s = np.array(STEPS_GRID[1:], dtype=float)
    axs[1].loglog(s, 1e-3 * (s / s[0])**-2.0, color="0.5", ls="--", lw=0.8, label="slope -2 (second order)")
    m = np.array(MODES_GRID[1:], dtype=float)
    axs[0].loglog(m, 5e-2 * (m / m[0])**-1.0, color="0.5", ls="--", lw=0.8, label="slope -1")
    for k, (key, name) in enumerate((("9b_min_force", "free-fixed full"), ("9a_min_force", "free-fixed local"),
                                     ("7_min_force", "fixed-free full"))):
        for j, steps in enumerate((STEPS_GRID[0], STEPS_GRID[-1])):
            values = [-grid[key][(m, steps)] for m in MODES_GRID]
            axs[2].loglog(MODES_GRID, values, marker="os"[j], ls="-:"[j], color=f"C{k}",
                          label=f"{name}, {steps} steps")
    axs[2].set_xlabel("modes N [-]")
    axs[2].set_ylabel("-min F / (Mw g) [-]")
    axs[2].set_title("modal: least contact force at 50.8 m/s")
    for ax, ticks in ((axs[0], MODES_GRID[1:]), (axs[1], STEPS_GRID[1:]), (axs[2], MODES_GRID)):
        _style_axes_log(ax, ticks)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _plot_fe_convergence(fe_grid: dict[str, dict], fe_rows: list[dict], modal_grid: dict[str, dict],
                         path: Path) -> Path:
    """Left: change on doubling the elements; right: least contact force against elements (and modes)."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(12, 4.8), layout="constrained")
    s_ref = FE_STEPS_GRID[-1]
    for k, key in enumerate(_SHOWN):
        r = next(r for r in fe_rows if r["key"] == key)
        ref = abs(r["reference"])
        de = [abs(b - a) / ref for a, b in zip(r["in_sizes"][:-1], r["in_sizes"][1:])]
        axs[0].loglog(ELEMENTS_GRID[1:], np.maximum(de, 1e-16), marker="o", color=f"C{k}", label=r["label"])
    e = np.array(ELEMENTS_GRID[1:], dtype=float)
    axs[0].loglog(e, 3e-2 * (e / e[0])**-1.0, color="0.5", ls="--", lw=0.8, label="slope -1")
    axs[0].loglog(e, 1e-4 * (e / e[0])**-4.0, color="0.5", ls=":", lw=0.8, label="slope -4")
    axs[0].set_xlabel("finite elements N [-]")
    axs[0].set_ylabel("|q(N) - q(N/2)| / |q_ref| [-]")
    axs[0].set_title(f"FE: change on doubling the elements ({s_ref} steps)")
    for k, (key, name) in enumerate((("9b_min_force", "free-fixed full"), ("9a_min_force", "free-fixed local"),
                                     ("7_min_force", "fixed-free full"))):
        for j, steps in enumerate((FE_STEPS_GRID[0], FE_STEPS_GRID[-1])):
            values = [-fe_grid[key][(n, steps)] for n in ELEMENTS_GRID]
            axs[1].loglog(ELEMENTS_GRID, values, marker="os"[j], ls="-:"[j], color=f"C{k}",
                          label=f"{name}, FE, {steps} steps")
        values = [-modal_grid[key][(m, STEPS_GRID[-1])] for m in MODES_GRID]
        axs[1].loglog(MODES_GRID, values, marker="^", ls="--", lw=0.8, color=f"C{k}", alpha=0.6,
                      label=f"{name}, modal (N = modes), {STEPS_GRID[-1]} steps")
    axs[1].set_xlabel("finite elements N (modal: modes N) [-]")
    axs[1].set_ylabel("-min F / (Mw g) [-]")
    axs[1].set_title("least contact force at 50.8 m/s")
    _style_axes_log(axs[0], ELEMENTS_GRID[1:])
    _style_axes_log(axs[1], sorted(set(ELEMENTS_GRID) | set(MODES_GRID)))
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# -- the study --------------------------------------------------------------------------------
def reproduce(out: Path, *, quick: bool = False) -> list[Path]:
    """Write Table 1, Figs. 5-10 and 12, the comparison and (unless ``quick``) the convergence study into ``out``.

    Parameters
    ----------
    out
        Output folder (created if missing).
    quick
        Skip the convergence studies (their files are then absent, and the comparison's
        'converged' columns say so); the figures still show both models.

    Returns
    -------
    list of Path
        Every file written.
    """
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = Runs(load_cases())
    written = _write_table1(runs, out)
    written += _figures(runs, out)
    written += _case_outputs(runs, out)
    from .olsson import figure12  # Fig. 12: Olsson's two-mass vehicle, DAF vs speed ratio
    written += figure12(out)
    study = None
    if not quick:
        paths, study = _write_convergence(runs, out)
        written += paths
    written += _write_comparison(runs, out, study)
    log.info("bowe2008: %d files in %.1f s", len(written), time.perf_counter() - start)
    return written
