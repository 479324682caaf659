"""Benchmark: trains and speed sweeps (issue 4's speed figures).

1. An HSLM-A1 passage (50 moving forces) over a 25 m simply supported span, 6 modes,
   500 steps: build (build_system, newmark_function), first call, warm calls. Goal: under 1 s.
2. HSLM-A1 as 50 unsprung moving masses: the structured (Woodbury, a 50 x 50 capacitance
   system per step) against the dense (6 x 6) Newmark solve, side by side.
3. A 2000-speed sweep on Olsson's beam (6 modes, 500 steps per traversal), the two-mass
   vehicle of Bowe & Mullarkey Fig. 12 and an unsprung moving mass of the same total mass:
   symbeam.sweep (one Function mapped over the speeds, peaks reduced in the graph) against
   a Python loop of simulate() (per speed, measured on a subset). Goal: at most 2 s.

Run from the repository root: ``/tmp/venv/bin/python studies/benchmarks/bench_trains.py [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from symbeam import Beam, Motion, MovingMass, build_system, simulate
from symbeam.integrate.newmark import newmark_function, step_function
from symbeam.sweep import sweep
from symbeam.trains import hslm

BRIDGE = Beam(25.0, 3.5e10, 1.0, 15000.0, "pinned-pinned", 0.01)
OLSSON = Beam(25.0, 2.87e9, 2.9, 2303.0)


def timed(f, *args, **kwargs):
    start = time.perf_counter()
    out = f(*args, **kwargs)
    return time.perf_counter() - start, out


def median_min(f, rounds: int) -> tuple[float, float]:
    times = [timed(f)[0] for _ in range(rounds)]
    return statistics.median(times), min(times)


def passage(kind: str, solve: str, rounds: int) -> dict:
    t_build, system = timed(build_system, BRIDGE, hslm("HSLM-A1", kind), Motion(80.0), modes=6)
    t_newmark, f = timed(newmark_function, system, 500, solve=solve)
    p = system.defaults
    t_first, out = timed(f, p)
    med, low = median_min(lambda: f(p), rounds)
    return {"build_system": t_build, "newmark_function": t_newmark, "first call": t_first, "median": med, "min": low,
            "instructions": step_function(system, solve=solve).n_instructions(), "q": np.asarray(out[1])}


def olsson_two_mass():
    from symbeam.vehicles import TwoMassVehicle
    omega_1 = (math.pi / OLSSON.length) ** 2 * math.sqrt(OLSSON.flexural_rigidity / OLSSON.mass_per_length)
    total = 0.5 * OLSSON.mass_per_length * OLSSON.length  # (Mw + Mv) / (m L) = 0.5
    body = total / 1.25  # Mw / Mv = 0.25
    stiffness = body * (omega_1 / 3) ** 2  # omega_1 / sqrt(k1 / Mv) = 3
    damping = 0.125 * 2 * math.sqrt(stiffness * body)  # c1 / (2 sqrt(k1 Mv)) = 0.125
    return TwoMassVehicle(total - body, body, stiffness, damping), total, omega_1


def sweep_case(name: str, vehicle, speeds: np.ndarray, loop_speeds: int, rounds: int) -> dict:
    t_build, system = timed(build_system, OLSSON, vehicle, Motion(float(speeds[0])), modes=6)
    t_first, _ = timed(sweep, system, speeds[:2], steps=500)  # builds and caches the sweep Function
    t_first_peaks, _ = timed(sweep, system, speeds[:2], steps=500, contact_force=False)
    subset = speeds[:: max(1, speeds.size // loop_speeds)][:loop_speeds]
    full, peaks, loop = [], [], []
    for _ in range(rounds):  # interleaved, so that load changes weigh on every variant alike
        result = sweep(system, speeds, steps=500)
        full.append(result.seconds)
        peaks.append(sweep(system, speeds, steps=500, contact_force=False).seconds)
        loop.append(timed(lambda: [simulate(system, params=system.parameters(speed=c), steps=500).deflection(12.5)
                                   for c in subset])[0] / subset.size)
    return {"name": name, "build_system": t_build, "first": t_first + t_first_peaks, "full": statistics.median(full),
            "full min": min(full), "peaks": statistics.median(peaks), "peaks min": min(peaks),
            "loop per speed": statistics.median(loop), "max DAF": float(np.nanmax(result.daf)),
            "speed at max DAF": float(speeds[int(np.nanargmax(result.daf[:, 0]))])}


def main(quick: bool) -> None:
    rounds = 3 if quick else 7
    print("1. HSLM-A1 passage, 50 moving forces, 25 m span, 6 modes, 500 steps")
    forces = passage("forces", "structured", rounds)
    cold = forces["build_system"] + forces["newmark_function"] + forces["first call"]
    print(f"   build_system {forces['build_system']:.3f} s, newmark_function {forces['newmark_function']:.3f} s, "
          f"first call {forces['first call']:.3f} s: cold passage {cold:.2f} s")
    print(f"   warm passage: median {1e3 * forces['median']:.1f} ms (min {1e3 * forces['min']:.1f}); "
          f"step: {forces['instructions']} SX instructions")

    print("2. HSLM-A1 as 50 unsprung moving masses (full inertia), 6 modes, 500 steps")
    rows = {solve: passage("masses", solve, max(1, rounds // 2)) for solve in ("structured", "dense")}
    for solve, r in rows.items():
        print(f"   {solve:10s}: step {r['instructions']:6d} instructions, "
              f"newmark_function {r['newmark_function']:.2f} s, "
              f"passage median {1e3 * r['median']:.0f} ms (min {1e3 * r['min']:.0f})")
    q_s, q_d = rows["structured"]["q"], rows["dense"]["q"]
    print(f"   structured / dense: {rows['structured']['median'] / rows['dense']['median']:.1f} x; "
          f"max |q_structured - q_dense| / max |q| = {np.abs(q_s - q_d).max() / np.abs(q_d).max():.1e}")

    count = 200 if quick else 2000
    print(f"3. {count}-speed sweep on Olsson's beam (L = 25 m), 6 modes, 500 steps, speed ratio 0.05 to 1")
    vehicle, total, omega_1 = olsson_two_mass()
    critical = 2 * OLSSON.length * omega_1 / (2 * math.pi)  # c_cr = 2 L f_1
    speeds = critical * np.linspace(0.05, 1.0, count)
    for name, v in (("two-mass vehicle (Olsson)", vehicle), (f"moving mass {total:.0f} kg", MovingMass(total))):
        r = sweep_case(name, v, speeds, 20, 3 if quick else 5)
        n = speeds.size
        print(f"   {r['name']}: build_system {r['build_system']:.3f} s, sweep Functions (build + first call) "
              f"{r['first']:.2f} s")
        print(f"      {n} speeds with min contact force: median {r['full']:.2f} s (min {r['full min']:.2f}; "
              f"{1e3 * r['full'] / n:.2f} ms per speed)")
        print(f"      {n} speeds, peaks only (contact_force=False): median {r['peaks']:.2f} s "
              f"(min {r['peaks min']:.2f}; {1e3 * r['peaks'] / n:.2f} ms per speed)")
        print(f"      simulate() in a Python loop: {1e3 * r['loop per speed']:.2f} ms per speed "
              f"({r['loop per speed'] * n / r['full']:.1f} x the sweep with contact force); "
              f"max DAF {r['max DAF']:.4f} at {r['speed at max DAF']:.1f} m/s")
    import os
    print(f"load average at the end: {os.getloadavg()[0]:.2f} (2 cores)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds and 200 speeds")
    main(parser.parse_args().quick)
