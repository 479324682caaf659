"""Bowe & Mullarkey (2008), modal part: Table 1 and Figs. 5, 6, 7, 9 and 10 of the cantilever.

C.J. Bowe, T.P. Mullarkey, "Unsprung wheel-beam interactions using modal and finite element
models", Adv. Eng. Software 39 (2008). Akin & Mofid's cantilever (L = 7.62 m, E = 2.07e11 Pa,
I = 4.58e-5 m^4, m = 46 kg/m, so omega_1 = 27.49 rad/s) is crossed at constant speed c by a
moving load P = 25.79 kN or by an unsprung wheel Mw = 2629 kg (Mw / mL = 7.5) whose
acceleration is either local only, d2Y/dt2 = v_tt, or full, v_tt + 2 c v_xt + c^2 v_xx, at
x = X(t) = c t. Supports: ``fixed-free`` (clamped at x = 0, the wheel runs toward the free end
x = L) and ``free-fixed`` (clamped at x = L, the wheel starts at the free end x = 0). Each run
is a case file in ``studies/bowe2008/cases/`` (6 modes, 500 average-acceleration Newmark steps
over the traversal L / c, as in the paper); the output is the free-end deflection.

:func:`reproduce` writes into ``out`` (SI units in every CSV header):

- ``table1.md`` / ``table1.csv``: roots beta_n of cos b cosh b + 1 = 0 against (n - 1/2) pi,
  omega_n, and the residual of the equation at the paper's printed first root 1.875190.
- ``fig5a`` ... ``fig10c`` (``.png`` and ``.csv`` of the plotted curves); Fig. 10 against c t / L.
- ``comparison.md`` / ``comparison.csv``: each quantity the paper states beside ours.
- ``convergence.md`` / ``convergence.csv`` / ``convergence.png`` (unless ``quick``): the
  paper's 6-mode, 500-step answers against 6 to 48 modes and 500 to 8000 steps.
- ``runs/<case>/response.csv`` and ``summary.json`` of each case, as ``symbeam run`` writes them.

Limits: modal basis only (the paper's finite element results and its sprung wheel are not
reproduced here). The contact is rigid and permanent, so F < 0 intervals are where a real
wheel would separate, not separations that were modelled.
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

from ..basis.modal import characteristic_roots
from ..cases import Case, load_case
from ..errors import InputError
from ..export import write_csv, write_summary
from ..integrate import simulate
from ..response import Response
from ..system import System

__all__ = [
    "reproduce", "case_paths", "load_cases", "Runs", "QUANTITIES", "Quantity", "PAPER", "PRINTED_FIRST_ROOT",
    "MODES_GRID", "STEPS_GRID", "table1", "static_free_end_deflection", "oscillation_envelope",
    "evaluate", "convergence_grid",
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
    (beam, vehicle model, modes) and each case runs it with its own parameter vector.
    ``response(name)`` runs the case as its file says (6 modes, 500 steps); ``modes`` and
    ``steps`` override them (the convergence study).
    """

    def __init__(self, cases: dict[str, Case]):
        self.cases = cases
        self._systems: dict[tuple, System] = {}
        own = {name: case.build_system() for name, case in cases.items()}
        self._parameters = {name: (system.parameter_names, system.defaults) for name, system in own.items()}
        self._responses: dict[tuple[str, int, int], Response] = {}

    @staticmethod
    def _signature(case: Case, modes: int) -> tuple:
        """What fixes a built system's structure; everything else is in its parameter vector."""
        axles = tuple((type(a).__name__, getattr(a, "inertia", None), a.offset) for a in case.vehicle)
        return (case.beam, axles, case.motion.after_exit, case.basis, modes)

    def system(self, name: str, modes: int | None = None) -> System:
        """The built system of case ``name`` with ``modes`` modes (default: the case's)."""
        case = self.cases[name]
        modes = case.modes if modes is None else modes
        key = self._signature(case, modes)
        if key not in self._systems:
            self._systems[key] = replace(case, modes=modes).build_system()
        return self._systems[key]

    def response(self, name: str, modes: int | None = None, steps: int | None = None) -> Response:
        """The response of case ``name`` (default: its own modes and steps)."""
        case = self.cases[name]
        modes = case.modes if modes is None else modes
        steps = case.solver.steps if steps is None else steps
        key = (name, modes, steps)
        if key not in self._responses:
            system = self.system(name, modes)
            names, values = self._parameters[name]
            if system.parameter_names != names:  # pragma: no cover - would be a bug in _signature
                raise RuntimeError(f"the shared system does not fit case {name}")
            s = case.solver
            self._responses[key] = simulate(system, method=s.method, steps=steps, params=values,
                                            beta=s.beta, gamma=s.gamma, rtol=s.rtol, atol=s.atol)
        return self._responses[key]

    def forget(self, modes: int, steps: int) -> None:
        """Drop the cached responses of one discretisation (memory of the convergence study)."""
        for key in [k for k in self._responses if k[1:] == (modes, steps)]:
            del self._responses[key]


# -- measures -------------------------------------------------------------------------------
def free_end(case: Case) -> float:
    """x of the free end (m): the case's output point."""
    return case.points[0]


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
    x = free_end(case)
    v = response.deflection(x)
    travel = response.wheel_position(0) / case.beam.length
    dynamic = v - static_free_end_deflection(case, _weight(case), response.wheel_position(0))
    sel = (travel >= window[0] - 1e-12) & (travel <= window[1] + 1e-12) & (np.arange(v.size) <= response.steps)
    return float(np.max(np.abs(dynamic[sel])))


def _at_exit(response: Response, case: Case) -> float:
    return float(response.deflection(free_end(case))[response.steps])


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
    return float(np.max(np.abs(r_full.deflection(free_end(c_full))))
                 / np.max(np.abs(r_local.deflection(free_end(c_local)))))


def _relative_difference(r_full, r_local, c_full, c_local):
    v_full, v_local = r_full.deflection(free_end(c_full)), r_local.deflection(free_end(c_local))
    return float(np.max(np.abs(v_full - v_local)) / np.max(np.abs(v_local)))


def _envelope_ratio(r, c):
    return oscillation_envelope(r, c, (2 / 3, 1.0)) / oscillation_envelope(r, c, (0.0, 1 / 3))


#: every number the study reports (and the convergence study follows)
QUANTITIES: tuple[Quantity, ...] = (
    _q("5a_end", "Fig. 5a free-end deflection at T", "m", ["fig5a"], _at_exit),
    _q("5b_min", "Fig. 5b least free-end deflection", "m", ["fig5b"],
       lambda r, c: float(r.deflection(free_end(c)).min())),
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


def evaluate(runs: Runs, key: str, modes: int | None = None, steps: int | None = None) -> float:
    """The value of quantity ``key`` at one discretisation (default: the case files', 6 modes, 500 steps)."""
    q = _BY_KEY[key]
    responses = [runs.response(name, modes, steps) for name in q.cases]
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
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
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
_PAPER_STYLE = {"color": "0.55", "lw": 1.0, "ls": "--"}
_STATIC_STYLE = {"color": "0.35", "lw": 0.9, "ls": ":"}


def _label(case: Case, response: Response) -> str:
    axle = case.vehicle[0]
    kind = "moving load" if not axle.has_inertia else f"moving mass, {axle.inertia}"
    return f"{kind} ({case.modes} modes, {response.steps} steps)"


def _deflection_columns(response: Response, case: Case, name: str) -> dict[str, np.ndarray]:
    return {f"{name} free-end deflection x={case.point_labels[0]} [m]": response.deflection(free_end(case))}


def _figure_time(runs: Runs, out: Path, stem: str, title: str, main: str, reference: str | None = None,
                 static: bool = False) -> list[Path]:
    """A free-end deflection figure against time: ``main`` solid, ``reference`` dashed grey."""
    from ..plots import plot_deflection, save_figure
    case, resp = runs.cases[main], runs.response(main)
    x = free_end(case)
    ax = plot_deflection(resp, x, label=_label(case, resp), color="C0", lw=1.6)
    columns = {"time [s]": resp.time, "wheel position [m]": resp.wheel_position(0)}
    columns.update(_deflection_columns(resp, case, main))
    if reference is not None:
        rcase, rresp = runs.cases[reference], runs.response(reference)
        plot_deflection(rresp, x, ax=ax, label=_label(rcase, rresp) + ", for comparison", **_PAPER_STYLE)
        columns.update(_deflection_columns(rresp, rcase, reference))
    if static:
        v_static = static_free_end_deflection(case, _weight(case), resp.wheel_position(0))
        ax.plot(resp.time, 1e3 * v_static, label="static, load at X(t) (closed form)", **_STATIC_STYLE)
        columns[f"static free-end deflection x={case.point_labels[0]} [m]"] = v_static
    ax.set_ylabel(f"free-end deflection v(x = {case.point_labels[0]} m) [mm]")
    save_figure(ax, out / f"{stem}.png", title=title)
    return [out / f"{stem}.png", _write_columns(out / f"{stem}.csv", columns)]


def _figure_contact(runs: Runs, out: Path) -> list[Path]:
    from ..plots import plot_contact_force, save_figure
    case, resp = runs.cases["fig6b_full"], runs.response("fig6b_full")
    ax = plot_contact_force(resp, 0, label="F / (Mw g), full model (6 modes, 500 steps)", color="C0", lw=1.6)
    intervals = resp.contact_loss(0)
    for k, (t0, t1) in enumerate(intervals):
        ax.axvspan(t0, t1, color="C3", alpha=0.18, lw=0,
                   label="F < 0 (a real wheel would separate)" if k == 0 else None)
    for k, t in enumerate((PAPER["loss_start"], PAPER["loss_end"])):
        ax.axvline(t, color="k", ls=":", lw=1.0, label="paper: F < 0 from 0.085 to 0.099 s" if k == 0 else None)
    ax.set_xlim(0, resp.exit_time)
    save_figure(ax, out / "fig7.png", title="Fig. 7: fixed-free, moving mass 2629 kg at 50.8 m/s, contact force")
    on = resp.on_beam(0)
    f = resp.contact_force(0)
    columns = {"time [s]": resp.time[on], "wheel position [m]": resp.wheel_position(0)[on],
               "contact force [N]": f[on], "contact force ratio F/(Mw g) [-]": f[on] / _weight(case)}
    paths = [out / "fig7.png", _write_columns(out / "fig7.csv", columns)]
    paths.append(_write_rows(out / "fig7_contact_loss.csv", ["t_start [s]", "t_end [s]"],
                             [[repr(a), repr(b)] for a, b in intervals]))
    return paths


def _figure_dimensionless(runs: Runs, out: Path, stem: str, title: str, local: str, full: str) -> list[Path]:
    """Local vs full free-end deflection against c t / L."""
    from ..plots import save_figure
    ax = _new_axes()
    columns: dict[str, np.ndarray] = {}
    for name, style in ((full, {"color": "C0", "lw": 1.5}), (local, {"color": "C1", "lw": 1.2, "ls": "--"})):
        case, resp = runs.cases[name], runs.response(name)
        s = resp.time * case.motion.speed / case.beam.length
        v = resp.deflection(free_end(case))
        ax.plot(s, 1e3 * v, label=_label(case, resp), **style)
        if not columns:
            columns["time [s]"] = resp.time
            columns["dimensionless time c t/L [-]"] = s
        columns.update(_deflection_columns(resp, case, name))
    case = runs.cases[full]
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.grid(True, lw=0.3)
    ax.set_xlabel("dimensionless time c t / L [-]")
    ax.set_ylabel(f"free-end deflection v(x = {case.point_labels[0]} m) [mm]")
    ax.set_xlim(0, 1)
    save_figure(ax, out / f"{stem}.png", title=title)
    return [out / f"{stem}.png", _write_columns(out / f"{stem}.csv", columns)]


def _new_axes():
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    _, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    return ax


def _figures(runs: Runs, out: Path) -> list[Path]:
    paths = []
    paths += _figure_time(runs, out, "fig5a", "Fig. 5a: fixed-free, moving load 25.79 kN at 50.8 m/s", "fig5a",
                          static=True)
    paths += _figure_time(runs, out, "fig5b", "Fig. 5b: free-fixed, moving load 25.79 kN at 50.8 m/s", "fig5b",
                          static=True)
    paths += _figure_time(runs, out, "fig6a", "Fig. 6a: fixed-free, moving mass 2629 kg at 50.8 m/s, local only",
                          "fig6a_local", reference="fig5a")
    paths += _figure_time(runs, out, "fig6b", "Fig. 6b: fixed-free, moving mass 2629 kg at 50.8 m/s, full",
                          "fig6b_full", reference="fig6a_local")
    paths += _figure_contact(runs, out)
    paths += _figure_time(runs, out, "fig9a", "Fig. 9a: free-fixed, moving mass 2629 kg at 50.8 m/s, local only",
                          "fig9a_local", reference="fig5b")
    paths += _figure_time(runs, out, "fig9b", "Fig. 9b: free-fixed, moving mass 2629 kg at 50.8 m/s, full",
                          "fig9b_full", reference="fig9a_local")
    paths += _figure_dimensionless(runs, out, "fig10a", "Fig. 10a: free-fixed, moving mass at 27.78 m/s",
                                   "fig10a_local", "fig10a_full")
    paths += _figure_dimensionless(runs, out, "fig10b", "Fig. 10b: fixed-free, moving mass at 1 m/s",
                                   "fig10b_local", "fig10b_full")
    paths += _figure_dimensionless(runs, out, "fig10c", "Fig. 10c: free-fixed, moving mass at 1 m/s",
                                   "fig10c_local", "fig10c_full")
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
def _comparison_rows(runs: Runs, converged: dict[str, float] | None) -> list[list[str]]:
    """[quantity, paper, ours (6 modes, 500 steps), difference, ours converged, note]."""
    v = {q.key: evaluate(runs, q.key) for q in QUANTITIES}
    conv = converged or {}
    omega1 = float(runs.system("fig5a").natural_frequencies()[0])
    beta1 = float(characteristic_roots("fixed-free", 1)[0])
    resp7 = runs.response("fig6b_full")
    intervals = resp7.contact_loss(0)
    f0 = float(_force_ratio(resp7, runs.cases["fig6b_full"])[0])

    def c(key, digits=4):
        return _fmt(conv.get(key), digits) if conv else "(quick run: see convergence.md)"

    def pct(ours, paper):
        return f"{ours - paper:+.3g} ({100 * (ours - paper) / abs(paper):+.2g} %)"

    low, high = PAPER["fig5_range"]

    def in_range(value):
        if low <= value <= high:
            return "inside the range"
        edge = high if value > high else low
        return f"{value - edge:+.4f} m outside the range"

    rows = [
        ["omega_1 [rad/s]", f"{PAPER['omega_1']}", f"{omega1:.4f}", pct(omega1, PAPER["omega_1"]), f"{omega1:.4f}",
         "exact for the modal model (no discretisation)"],
        ["first root beta_1 [-]", f"{PRINTED_FIRST_ROOT:.6f}", f"{beta1:.10f}", pct(beta1, PRINTED_FIRST_ROOT),
         f"{beta1:.10f}", f"printed root is a misprint: residual {_residual(PRINTED_FIRST_ROOT):.1e} vs "
                          f"{_residual(beta1):.1e}"],
        ["Fig. 5a free-end deflection at T (its extreme) [m]", "roughly -0.4 to -0.5", f"{v['5a_end']:.4f}",
         in_range(v["5a_end"]), c("5a_end"),
         f"static tip deflection P L^3 / (3 EI) = "
         f"{float(static_free_end_deflection(runs.cases['fig5a'], _weight(runs.cases['fig5a']), 7.62)):.4f} m"],
        ["Fig. 5b least free-end deflection [m]", "roughly -0.4 to -0.5", f"{v['5b_min']:.4f}",
         in_range(v["5b_min"]), c("5b_min"), "sudden load at the free end at t = 0"],
        ["local / full free-end deflection at t = 0.15 s, fixed-free [-]", "about 4", f"{v['ratio_6']:.3f}",
         pct(v["ratio_6"], PAPER["ratio_6"]), c("ratio_6"),
         f"local {v['6a_end']:.4f} m, full {v['6b_end']:.4f} m; the local model converges slowly in modes"],
        ["F / (Mw g) at t = 0 [-]", "1", f"{f0:.4f}", f"{f0 - 1:+.1e}", f"{f0:.4f}", "wheel at the clamp"],
        ["F < 0 from (first interval) [s]", f"{PAPER['loss_start']}", f"{v['loss_start']:.4f}",
         pct(v["loss_start"], PAPER["loss_start"]), c("loss_start"), "see 'Differences'"],
        ["F < 0 until (first interval) [s]", f"{PAPER['loss_end']}", f"{v['loss_end']:.4f}",
         pct(v["loss_end"], PAPER["loss_end"]), c("loss_end"), ""],
        ["all F < 0 intervals, fixed-free full [s]", "0.085-0.099 (only one stated)",
         ", ".join(f"{a:.4f}-{b:.4f}" for a, b in intervals), f"{len(intervals)} intervals",
         (f"{c('loss_start')}-{c('loss_end')}, {c('loss2_start')}-{c('loss2_end')}" if conv else c("loss2_start")),
         "the paper's text names the first only"],
        ["least F / (Mw g), fixed-free full [-]", "(not stated)", f"{v['7_min_force']:.3f}", "-", c("7_min_force"),
         "converges"],
        ["free-fixed full / local free-end deflection at t = 0.15 s [-]", "about 4", f"{v['ratio_9']:.3f}",
         pct(v["ratio_9"], PAPER["ratio_9"]), c("ratio_9"),
         f"full {v['9b_end']:.4f} m, local {v['9a_end']:.4f} m: on this beam the full model deflects more"],
        ["least F / (Mw g), free-fixed full [-]", "(not stated)", f"{v['9b_min_force']:.1f}", "-",
         c("9b_min_force"), "grows without bound with refinement (wheel running into the clamp)"],
        ["Fig. 10a, 27.78 m/s free-fixed: peak |v| full / local [-]", "about 3", f"{v['factor_10a']:.3f}",
         pct(v["factor_10a"], PAPER["factor_10a"]), c("factor_10a"), ""],
        ["Fig. 10b, 1 m/s fixed-free: max |v_full - v_local| / max |v_local| [-]", "no significant difference",
         f"{v['difference_10b']:.4f}", f"{100 * v['difference_10b']:.2f} % of the peak", c("difference_10b"),
         "agrees"],
        ["Fig. 10c, 1 m/s free-fixed, local: envelope last / first third [-]", "decreasing amplitude",
         f"{v['envelope_10c_local']:.3f}", "decreasing" if v["envelope_10c_local"] < 1 else "NOT decreasing",
         c("envelope_10c_local"), "|v - v_static| over c t / L in [0, 1/3] and [2/3, 1]"],
        ["Fig. 10c, 1 m/s free-fixed, full: envelope last / first third [-]", "increasing amplitude",
         f"{v['envelope_10c_full']:.3f}", "increasing" if v["envelope_10c_full"] > 1 else "NOT increasing",
         c("envelope_10c_full"), ""],
    ]
    return rows


_COMPARISON_HEADER = ["quantity", "paper", "ours (6 modes, 500 steps)", "ours - paper", "ours converged",
                      "note"]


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
        f"{_fmt(rows['6a_end']['order_modes'], 2)} in the number of modes): the paper's factor of 4 is a "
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
        f"8000 steps ({', '.join(_fmt(x, 4) for x in rows['9b_min_force']['in_modes'])} at "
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
        "- **Not compared here:** the paper's finite element curves, Akin & Mofid's curves (Figs. 5, 6a) and "
        "the sprung wheel (Fig. 6b's comparison, the 0.114 s landing): they need models outside the modal "
        "part.\n",
    ])


def _write_comparison(runs: Runs, out: Path, study: dict | None) -> list[Path]:
    converged = study["converged"] if study else None
    rows = _comparison_rows(runs, converged)
    csv_path = _write_rows(out / "comparison.csv", _COMPARISON_HEADER, rows)
    text = ["# Bowe & Mullarkey (2008), modal part: the paper's statements beside ours\n\n",
            "Paper: values read off its figures and text (approximate). Ours: the case files in "
            "studies/bowe2008/cases (6 modes, 500 Newmark steps, as in the paper). 'Converged': 48 modes, "
            "8000 steps (see convergence.md for how far that is from the limit).\n\n",
            _markdown_table(_COMPARISON_HEADER, rows), _differences(runs, study)]
    md_path = out / "comparison.md"
    md_path.write_text("".join(text))
    return [md_path, csv_path]


# -- convergence ------------------------------------------------------------------------------
def convergence_grid(runs: Runs, modes_grid=MODES_GRID, steps_grid=STEPS_GRID) -> dict[str, dict]:
    """Every quantity at every (modes, steps): key -> {(modes, steps): value}.

    Each system is built once per modes; responses of one discretisation are dropped once
    measured.
    """
    grid: dict[str, dict] = {q.key: {} for q in QUANTITIES}
    for modes in modes_grid:
        for steps in steps_grid:
            for q in QUANTITIES:
                grid[q.key][(modes, steps)] = evaluate(runs, q.key, modes, steps)
            if (modes, steps) != (6, 500):
                runs.forget(modes, steps)
    return grid


def _order(values: list[float], ratio: float = 2.0) -> float:
    """Observed order from the last three of a sequence refined by ``ratio``.

    nan where the changes are not monotone and contracting, or already below 1e-6 of the
    value (converged to the digits shown: an order from such changes is noise).
    """
    if len(values) < 3:
        return math.nan
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    if abs(d1) <= 1e-6 * abs(values[-1]):
        return math.nan
    if d2 == 0 or np.sign(d1) != np.sign(d2) or abs(d2) >= abs(d1):
        return math.nan
    return math.log(abs(d1 / d2)) / math.log(ratio)


def _summarise(grid: dict[str, dict], modes_grid=MODES_GRID, steps_grid=STEPS_GRID) -> list[dict]:
    m_ref, s_ref = modes_grid[-1], steps_grid[-1]
    rows = []
    for q in QUANTITIES:
        g = grid[q.key]
        ref = g[(m_ref, s_ref)]
        paper = g[(modes_grid[0], steps_grid[0])]
        in_modes = [g[(m, s_ref)] for m in modes_grid]
        in_steps = [g[(m_ref, s)] for s in steps_grid]
        p_modes, p_steps = _order(in_modes), _order(in_steps)
        extrapolated = ref
        if not q.grows:
            for values, p in ((in_modes, p_modes), (in_steps, p_steps)):
                if not math.isnan(p):
                    extrapolated += (values[-1] - values[-2]) / (2**p - 1)
        uncertainty = max(abs(in_modes[-1] - in_modes[-2]), abs(in_steps[-1] - in_steps[-2]))
        rows.append({"key": q.key, "label": q.label, "unit": q.unit, "paper_setting": paper, "reference": ref,
                     "difference": paper - ref, "relative": (paper - ref) / abs(ref) if ref else math.nan,
                     "in_modes": in_modes, "in_steps": in_steps, "order_modes": p_modes, "order_steps": p_steps,
                     "extrapolated": extrapolated if not q.grows else math.nan, "uncertainty": uncertainty,
                     "grows": q.grows})
    return rows


def _write_convergence(runs: Runs, out: Path) -> tuple[list[Path], dict]:
    start = time.perf_counter()
    grid = convergence_grid(runs)
    elapsed = time.perf_counter() - start
    rows = _summarise(grid)
    header = ["quantity", "unit", "modes", "steps", "value"]
    csv_rows = [[q.key, q.unit, m, s, repr(v)] for q in QUANTITIES for (m, s), v in sorted(grid[q.key].items())]
    csv_path = _write_rows(out / "convergence.csv", header, csv_rows)
    summary_path = _write_rows(
        out / "convergence_summary.csv",
        ["quantity", "unit", "6 modes 500 steps", "48 modes 8000 steps", "difference", "relative difference",
         "observed order in modes", "observed order in steps", "extrapolated", "uncertainty of reference",
         "grows without bound"],
        [[r["key"], r["unit"], repr(r["paper_setting"]), repr(r["reference"]), repr(r["difference"]),
          repr(r["relative"]), repr(r["order_modes"]), repr(r["order_steps"]), repr(r["extrapolated"]),
          repr(r["uncertainty"]), r["grows"]] for r in rows])
    png = _plot_convergence(grid, rows, out / "convergence.png")
    md = _convergence_markdown(rows, elapsed)
    md_path = out / "convergence.md"
    md_path.write_text(md)
    study = {"grid": grid, "rows": rows, "converged": {r["key"]: r["reference"] for r in rows}}
    return [md_path, csv_path, summary_path, png], study


def _convergence_markdown(rows: list[dict], elapsed: float) -> str:
    m_ref, s_ref = MODES_GRID[-1], STEPS_GRID[-1]
    head = ["quantity", "unit", "6 modes, 500 steps", f"{m_ref} modes, {s_ref} steps", "difference",
            "relative", "order (modes)", "order (steps)", "extrapolated"]
    table = []
    for r in rows:
        table.append([r["label"], r["unit"], _fmt(r["paper_setting"], 5), _fmt(r["reference"], 5),
                      _fmt(r["difference"], 3), "-" if math.isnan(r["relative"]) else f"{100 * r['relative']:+.2f} %",
                      _fmt(r["order_modes"], 2), _fmt(r["order_steps"], 2),
                      "grows" if r["grows"] else _fmt(r["extrapolated"], 5)])
    seq_head = ["quantity"] + [f"{m} modes" for m in MODES_GRID] + [f"{s} steps" for s in STEPS_GRID]
    seq = [[r["key"]] + [_fmt(v, 6) for v in r["in_modes"]] + [_fmt(v, 6) for v in r["in_steps"]] for r in rows]
    return "".join([
        "# Convergence of the paper's setting (6 modes, 500 Newmark steps)\n\n",
        f"Every quantity at modes {', '.join(map(str, MODES_GRID))} and steps {', '.join(map(str, STEPS_GRID))} "
        f"(all {len(MODES_GRID) * len(STEPS_GRID)} pairs in convergence.csv). Reference: {m_ref} modes, {s_ref} "
        "steps. 'Order': observed order of the last three refinements (halving h, doubling modes), '-' where the "
        "sequence is not monotone and contracting; 'extrapolated': Richardson estimate from those orders "
        "(only where they exist). Grid computed in "
        f"{elapsed:.1f} s.\n\n",
        _markdown_table(head, table),
        f"\n## Sequences: in modes at {s_ref} steps, in steps at {m_ref} modes\n\n",
        _markdown_table(seq_head, seq),
    ])


def _plot_convergence(grid: dict[str, dict], rows: list[dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 3, figsize=(15, 4.6), layout="constrained")
    s_ref, m_ref = STEPS_GRID[-1], MODES_GRID[-1]
    shown = ("6a_end", "6b_end", "9a_end", "9b_end", "5a_end", "loss_start")
    for k, key in enumerate(shown):
        r = next(r for r in rows if r["key"] == key)
        ref = abs(r["reference"])
        dm = [abs(b - a) / ref for a, b in zip(r["in_modes"][:-1], r["in_modes"][1:])]
        ds = [abs(b - a) / ref for a, b in zip(r["in_steps"][:-1], r["in_steps"][1:])]
        style = {"marker": "o", "color": f"C{k}", "label": r["label"]}
        axs[0].loglog(MODES_GRID[1:], np.maximum(dm, 1e-16), **style)
        axs[1].loglog(STEPS_GRID[1:], np.maximum(ds, 1e-16), **style)
    axs[0].set_xlabel("modes N [-]")
    axs[0].set_ylabel("|q(N) - q(N/2)| / |q_ref| [-]")
    axs[0].set_title(f"change on doubling the modes ({s_ref} steps)")
    axs[1].set_xlabel("Newmark steps over the traversal [-]")
    axs[1].set_ylabel("|q(n) - q(n/2)| / |q_ref| [-]")
    axs[1].set_title(f"change on doubling the steps ({m_ref} modes)")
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
    axs[2].set_title("least contact force at 50.8 m/s")
    from matplotlib.ticker import NullFormatter, ScalarFormatter
    for ax in axs:
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    for ax, ticks in ((axs[0], MODES_GRID[1:]), (axs[1], STEPS_GRID[1:]), (axs[2], MODES_GRID)):
        ax.set_xticks(ticks)
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# -- the study --------------------------------------------------------------------------------
def reproduce(out: Path, *, quick: bool = False) -> list[Path]:
    """Write Table 1, Figs. 5-10, the comparison and (unless ``quick``) the convergence study into ``out``.

    Parameters
    ----------
    out
        Output folder (created if missing).
    quick
        Skip the convergence study (its files are then absent, and the comparison's
        'converged' column says so).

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
    study = None
    if not quick:
        paths, study = _write_convergence(runs, out)
        written += paths
    written += _write_comparison(runs, out, study)
    log.info("bowe2008: %d files in %.1f s", len(written), time.perf_counter() - start)
    return written
