"""Benchmark: one 500-step Newmark traversal with the finite element basis, 10 to 1000 elements.

The paper's fixed-free cantilever (L = 7.62 m) crossed by the full moving mass (2629 kg) at
50.8 m/s. For each element count it times, side by side in one run:

- ``simulate``: the traversal Function that :func:`symbeam.simulate` uses
  (:func:`symbeam.integrate.newmark.newmark_function`, ``solve="structured"``: Woodbury for
  the wheel's rank-1 term, :meth:`FiniteElementBasis.solve_structural` for the banded
  structural matrix, a sparse LDL^T);
- ``vm step``: the plain step Function (:func:`symbeam.integrate.newmark.step_function`,
  structured) rolled by ``mapaccum`` in the CasADi virtual machine, step by step;
- ``dense``: ``newmark_function(..., solve="dense")``, the effective matrix assembled and
  solved densely by CasADi's SX ``solve`` (only for small meshes: its instruction count
  grows as n^3, 16.5 million per step at 100 elements, five minutes to build).

Times are medians over ``--repeats`` evaluations of each built Function (build time apart),
taken in interleaved rounds so that the machine's load weighs on every row alike; ratios
are between rows of this run. Run:

    /tmp/venv/bin/python studies/benchmarks/bench_fe.py
    /tmp/venv/bin/python studies/benchmarks/bench_fe.py --elements 10 100 1000 --dense 10 30 --repeats 5
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import casadi as ca
import numpy as np

from symbeam import Beam, Motion, MovingMass, build_system
from symbeam.basis.fe import FiniteElementBasis
from symbeam.integrate.newmark import newmark_function, step_function

BEAM = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
STEPS = 500


def build(n_elements: int, dense: bool) -> dict:
    """Build the traversal Functions of one mesh (timed apart) and check that they agree."""
    row = {"elements": n_elements, "timed": {}}
    start = time.perf_counter()
    system = build_system(BEAM, MovingMass(2629.0), Motion(50.8), basis=FiniteElementBasis(BEAM, n_elements))
    traversal = newmark_function(system, STEPS)
    row["build"] = time.perf_counter() - start
    row["dofs"] = system.n_dof
    p = system.defaults
    _, q, _, qdd = (np.asarray(o) for o in traversal(p))
    row["timed"]["simulate"] = (traversal, [p])

    step = step_function(system)
    row["instructions"] = step.n_instructions()
    rolled = step.mapaccum("vm_steps", STEPS)
    h = float(system.exit_time(p)) / STEPS
    z0 = np.concatenate([np.zeros(2 * system.n_dof), qdd[:, 0]])
    times = h * np.arange(1, STEPS + 1)[None, :]
    row["timed"]["vm step"] = (rolled, [z0, times, h, p])
    z = np.asarray(rolled(z0, times, h, p))
    row["vm vs simulate"] = float(np.max(np.abs(z[:system.n_dof] - q[:, 1:])))
    if dense:
        start = time.perf_counter()
        dense_traversal = newmark_function(system, STEPS, solve="dense")
        row["dense build"] = time.perf_counter() - start
        row["dense instructions"] = step_function(system, solve="dense").n_instructions()
        row["timed"]["dense"] = (dense_traversal, [p])
        row["dense vs structured"] = float(np.max(np.abs(np.asarray(dense_traversal(p)[1]) - q)))
    return row


def time_rows(rows: list[dict], repeats: int) -> None:
    """Median times, measured in interleaved rounds (every Function once per round), so that a
    change of machine load during the run affects all rows alike."""
    samples = {(i, name): [] for i, r in enumerate(rows) for name in r["timed"]}
    for _ in range(repeats + 1):  # the first round warms up and is dropped
        for (i, name), values in samples.items():
            f, args = rows[i]["timed"][name]
            start = time.perf_counter()
            f(*args)
            values.append(time.perf_counter() - start)
    for (i, name), values in samples.items():
        rows[i][name] = statistics.median(values[1:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[10, 100, 1000])
    parser.add_argument("--dense", type=int, nargs="*", default=[10, 30],
                        help="element counts that also run the dense solve (n^3: keep them small)")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    sizes = sorted(set(args.elements) | set(args.dense))
    print(f"casadi {ca.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}; {STEPS} steps, full moving mass on the fixed-free cantilever")
    rows = [build(n, n in args.dense) for n in sizes]
    time_rows(rows, args.repeats)
    header = (f"{'elements':>8} {'DOFs':>5} {'step instr':>10} {'build s':>8} {'simulate s':>10} {'us/step':>8} "
              f"{'vm step s':>10} {'dense s':>9} {'dense/simulate':>14} {'max|dq|':>9}")
    print(header)
    for r in rows:
        dense = f"{r['dense']:9.4f} {r['dense'] / r['simulate']:14.1f} {r['dense vs structured']:9.1e}" \
            if "dense" in r else f"{'-':>9} {'-':>14} {'-':>9}"
        print(f"{r['elements']:8d} {r['dofs']:5d} {r['instructions']:10d} {r['build']:8.2f} {r['simulate']:10.4f} "
              f"{1e6 * r['simulate'] / STEPS:8.1f} {r['vm step']:10.4f} {dense}")
    for r in rows:
        if "dense" in r:
            print(f"dense, {r['elements']} elements: {r['dense instructions']} instructions per step "
                  f"({r['dense instructions'] / r['instructions']:.0f} x structured), build {r['dense build']:.1f} s")
    print("ratios between element counts (per traversal):")
    main_rows = [r for r in rows if r["elements"] in args.elements]
    for a, b in zip(main_rows[:-1], main_rows[1:]):
        print(f"  {b['elements']:>5} / {a['elements']:<5} elements ({b['elements'] / a['elements']:.0f} x): "
              f"simulate {b['simulate'] / a['simulate']:6.2f}, vm step {b['vm step'] / a['vm step']:6.2f}, "
              f"instructions {b['instructions'] / a['instructions']:6.2f}")
    print("simulate and vm step agree to (max |q| difference, m): "
          + ", ".join(f"{r['vm vs simulate']:.1e}" for r in rows))


if __name__ == "__main__":
    main()
