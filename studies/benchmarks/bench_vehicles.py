"""Benchmark: vehicles with coordinates of their own (the issue's speed goals).

Run: ``python studies/benchmarks/bench_vehicles.py`` from the repository. Prints medians
of repeated runs, measured side by side in one process:

- the Olsson two-mass sweep: 2000 speeds (alpha = 0.05 .. 1.0), 6 modes, 500 steps per
  traversal, one built Function mapped over the speed columns (goal: at most 2 s);
- one traversal of the two-mass vehicle against the moving mass of the same total mass
  (the cost of the body's coordinate and the Schur complement);
- a sprung wheel with separation (Newton iterations in the step) against the linear one;
- structured (Woodbury + Schur) against dense solves on finite elements, and the structured
  cost from 100 to 1000 elements.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from symbeam import Motion, MovingMass, build_system
from symbeam.basis.fe import FiniteElementBasis
from symbeam.integrate.newmark import newmark_function
from symbeam.reproduce.olsson import critical_speed, olsson_beam, olsson_system, olsson_vehicle
from symbeam.vehicles import SprungWheel


def median_time(f, *args, repeat=5):
    f(*args)  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    system = olsson_system("static")
    t0 = time.perf_counter()
    sweep = newmark_function(system, 500).map(2000)
    build = time.perf_counter() - t0
    columns = np.tile(system.defaults[:, None], (1, 2000))
    columns[system.parameter_names.index("speed")] = np.linspace(0.05, 1.0, 2000) * critical_speed()
    run = median_time(sweep, columns, repeat=3)
    print(f"Olsson sweep, 2000 speeds x 500 steps, 6 modes: build {build:.2f} s, run {run:.2f} s (median of 3; "
          f"goal <= 2 s), {run / 2000 * 1e3:.3f} ms per traversal")

    beam = olsson_beam()
    mass = build_system(beam, MovingMass(olsson_vehicle().mass), Motion(critical_speed() / 2))
    p_two, p_mass = system.parameters(speed=critical_speed() / 2), mass.defaults
    two_f, mass_f = newmark_function(system, 500), newmark_function(mass, 500)
    t_two, t_mass = median_time(two_f, p_two, repeat=20), median_time(mass_f, p_mass, repeat=20)
    print(f"one traversal (500 steps, 6 modes): two-mass {t_two * 1e3:.3f} ms, moving mass {t_mass * 1e3:.3f} ms, "
          f"ratio {t_two / t_mass:.2f}")

    cantilever = build_system(beam, SprungWheel(5757.5, stiffness=1e9, separation=False), Motion(30.0))
    flying = build_system(beam, SprungWheel(5757.5, "hertz", hertz_coefficient=1e11), Motion(30.0))
    t_lin = median_time(newmark_function(cantilever, 500), cantilever.defaults, repeat=20)
    t_hz = median_time(newmark_function(flying, 500), flying.defaults, repeat=20)
    print(f"sprung wheel, 500 steps: linear (1 solve per step) {t_lin * 1e3:.3f} ms, Hertz with separation "
          f"(6 Newton iterations) {t_hz * 1e3:.3f} ms, ratio {t_hz / t_lin:.2f}")

    structured = {}
    for elements in (10, 40, 100, 1000):
        fe = build_system(beam, olsson_vehicle(), Motion(60.0), basis=FiniteElementBasis(beam, elements))
        structured[elements] = median_time(newmark_function(fe, 500), fe.defaults, repeat=3)
        line = f"two-mass on {elements} elements ({fe.n_dof} coordinates), 500 steps: structured " \
               f"{structured[elements] * 1e3:.2f} ms"
        if elements <= 40:  # the dense SX LU grows as n^3: 40 elements already take seconds
            dense = median_time(newmark_function(fe, 500, solve="dense"), fe.defaults, repeat=1)
            line += f", dense {dense * 1e3:.2f} ms, dense / structured {dense / structured[elements]:.1f}"
        print(line)
    print(f"structured cost per element, 100 -> 1000 elements: x{structured[1000] / structured[100]:.1f} "
          "for 10x the elements (linear in the beam's coordinates)")

if __name__ == "__main__":
    main()
