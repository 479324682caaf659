"""Command line: ``symbeam run | reproduce``.

User errors (bad case files, bad arguments) print one line ``symbeam: error: ...`` and
exit with status 2, without a traceback; solver failures exit with status 3.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from .errors import InputError, SolverError, SymbeamError

__all__ = ["main", "run_case"]

log = logging.getLogger("symbeam")


def run_case(case_path: str | Path, out: str | Path, *, method: str | None = None, steps: int | None = None,
             plots: bool = True) -> dict:
    """Run one case file and write ``response.csv``, ``summary.json`` and plots into ``out``."""
    from dataclasses import replace

    from .cases import load_case
    from .export import summary, write_csv, write_summary

    case = load_case(case_path)
    if method is not None:
        from .integrate import METHODS
        if method not in METHODS:
            raise InputError("--method", method, "one of " + ", ".join(METHODS))
        case.solver = replace(case.solver, method=method)
    if steps is not None:
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise InputError("--steps", steps, "an integer >= 1")
        case.solver = replace(case.solver, steps=steps)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    response = case.run()
    write_csv(response, out / "response.csv", case.points, case.point_labels)
    write_summary(response, out / "summary.json", case.points, case.point_labels, case.name)
    if plots:
        from .plots import plot_contact_force, plot_deflection, save_figure
        ax = None
        for x, label in zip(case.points, case.point_labels):
            ax = plot_deflection(response, x, ax=ax, label=f"x = {label} m")
        save_figure(ax, out / "deflection.png", title=f"{case.name}: deflection")
        for k, axle in enumerate(response.system.axles):
            if axle.has_inertia:
                name = "contact_force.png" if response.system.n_axles == 1 else f"contact_force_{k + 1}.png"
                ax = plot_contact_force(response, k)
                save_figure(ax, out / name, title=f"{case.name}: contact force")
    return summary(response, case.points, case.point_labels, case.name)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="symbeam", description="Beams crossed by moving wheels, derived in CasADi.")
    sub = p.add_subparsers(dest="command", required=True, metavar="{run,reproduce}")
    r = sub.add_parser("run", help="run one TOML case file",
                       description="Run one case file; writes response.csv, summary.json and PNG plots into --out.")
    r.add_argument("case", help="path to a TOML case file (schema: symbeam.cases)")
    r.add_argument("--out", required=True, help="output folder (created if missing)")
    r.add_argument("--method", help="override [solver] method: newmark, idas or cvodes")
    r.add_argument("--steps", type=int, help="override [solver] steps")
    r.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    rp = sub.add_parser("reproduce", help="reproduce a published study",
                        description="Reproduce a published study's figures and tables into --out.")
    rp.add_argument("study", help="study name: bowe2008")
    rp.add_argument("--out", required=True, help="output folder (created if missing)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``symbeam`` command; returns the exit status."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            result = run_case(args.case, args.out, method=args.method, steps=args.steps, plots=not args.no_plots)
            print(f"wrote {args.out}/response.csv and summary.json ({result['samples']} samples)")
        else:
            from .reproduce import reproduce
            written = reproduce(args.study, Path(args.out))
            print(f"wrote {len(written)} files into {args.out}")
    except SolverError as exc:
        print(f"symbeam: solver error: {exc}", file=sys.stderr)
        return 3
    except SymbeamError as exc:
        print(f"symbeam: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
