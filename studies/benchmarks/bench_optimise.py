"""Benchmark: worst-case speed, gradient cost and a robust damper design (symbeam.optimise).

1. Worst-case speed of a 100 kN moving force on Olsson's simply supported beam
   (L = 25 m, EI = 8.32e9 N m^2, m = 2303 kg/m) over [10, 150] m/s, mid-span, 6 modes,
   500 Newmark steps: ``worst_speed`` cold (system, traversal and NLPs built in the call)
   and warm (median over ``--repeats`` calls on the built system), against a brute-force
   scan of the same sampled peak at 20000 speeds (goal: <= 0.5 s, within 0.01 m/s).
2. Gradient cost, same model: the smooth (log-sum-exp) peak alone, with its full gradient
   (one reverse sweep through mapaccum), and one forward directional derivative (speed);
   medians, ratios to the objective.
3. Robust tuned-mass-damper design: ten 100 kN axles 15 m apart on the same beam (1 %
   damping, 3 modes, 400 steps), damper 1 % of the beam's mass at mid-span, frequency and
   damping ratio minimising the worst peak over a 200-speed grid in [55, 85] m/s
   (goal: < 60 s).

Run:  /tmp/venv/bin/python studies/benchmarks/bench_optimise.py [--repeats 5] [--skip-design]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import casadi as ca
import numpy as np

from symbeam import Beam, Motion, MovingForce, build_system
from symbeam.damper import add_damper
from symbeam.optimise import minimise_peak, response_model, worst_speed

BEAM = Beam(25.0, 2.87e9, 2.9, 2303.0)


def median_time(f, repeats: int) -> tuple[float, object]:
    out = f()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def bench_worst_speed(repeats: int) -> None:
    start = time.perf_counter()
    system = build_system(BEAM, MovingForce(1e5), Motion(50.0), modes=6)
    result = worst_speed(system, (10.0, 150.0), steps=500)
    cold = time.perf_counter() - start
    warm, result = median_time(lambda: worst_speed(system, (10.0, 150.0), steps=500), repeats)
    model = response_model(system, steps=500)
    speeds = np.linspace(10.0, 150.0, 20000)
    start = time.perf_counter()
    peaks = np.concatenate([np.abs(model.evaluate(model.columns(system.defaults, "speed", speeds[s:s + 2000]))[0])
                            .reshape(-1, model.n_samples).max(axis=1) for s in range(0, speeds.size, 2000)])
    brute_time = time.perf_counter() - start
    i = int(np.argmax(peaks))
    print("1. worst-case speed, moving force, Olsson's beam, [10, 150] m/s, 6 modes, 500 steps")
    print(f"   worst_speed cold (build + solve)   {cold:8.3f} s")
    print(f"   worst_speed warm (median of {repeats})     {warm:8.3f} s   (goal <= 0.5 s)")
    print(f"     grid {result.settings['grid_points']} speeds, {len(result.solves)} IPOPT solves, "
          f"{result.iterations} iterations, status {result.status}")
    print(f"     speed {result.speed:.5f} m/s, peak {1e3 * result.peak:.6f} mm, DAF {result.daf:.6f}, "
          f"t {result.t_peak:.5f} s, X {result.wheel_position:.3f} m")
    print(f"   brute force 20000 speeds           {brute_time:8.3f} s   ratio {brute_time / warm:.0f}x warm")
    print(f"     speed {speeds[i]:.5f} m/s (spacing {speeds[1] - speeds[0]:.5f}), peak {1e3 * peaks[i]:.6f} mm")
    print(f"   difference {result.speed - speeds[i]:+.5f} m/s (goal |.| <= 0.01); "
          f"peak ratio {abs(result.peak) / peaks[i]:.12f}")


def bench_gradient(repeats: int) -> None:
    system = build_system(BEAM, MovingForce(1e5), Motion(100.0), modes=6)
    model = response_model(system, steps=500)
    p = system.defaults
    p_sym = ca.MX.sym("p", p.size)
    v = ca.vec(model.history(p_sym)[0])
    value = 1e-6 * ca.logsumexp(ca.vertcat(v, -v) / 1e-6)
    objective = ca.Function("objective", [p_sym], [value])
    both = model.smooth_peak(1e-6)
    seed = np.zeros(p.size)
    seed[system.parameter_names.index("speed")] = 1.0
    forward = ca.Function("forward", [p_sym], [value, ca.jtimes(value, p_sym, ca.DM(seed))])
    t_obj, _ = median_time(lambda: objective(p), repeats * 4)
    t_rev, _ = median_time(lambda: both(p), repeats * 4)
    t_fwd, _ = median_time(lambda: forward(p), repeats * 4)
    t_hist, _ = median_time(lambda: model.history(p), repeats * 4)
    print("2. gradient cost, smooth mid-span peak, 6 modes, 500 steps, 9 parameters")
    print(f"   traversal + deflection history     {1e3 * t_hist:8.3f} ms")
    print(f"   objective (log-sum-exp peak)       {1e3 * t_obj:8.3f} ms   1.00")
    print(f"   objective + full gradient (rev)    {1e3 * t_rev:8.3f} ms   {t_rev / t_obj:.2f}x   (goal <= 5x)")
    print(f"   objective + d/dspeed (forward)     {1e3 * t_fwd:8.3f} ms   {t_fwd / t_obj:.2f}x")


def bench_design() -> None:
    beam = Beam(25.0, 2.87e9, 2.9, 2303.0, damping_ratio=0.01)
    axles = [MovingForce(1e5, offset=15.0 * k) for k in range(10)]
    start = time.perf_counter()
    system = build_system(beam, axles, Motion(70.0), modes=3)
    w1 = float(system.natural_frequencies()[0])
    damped = add_damper(system, mass=0.01 * beam.mass, frequency=w1, damping_ratio=0.1, position=12.5)
    speeds = np.linspace(55.0, 85.0, 200)
    result = minimise_peak(damped, {"damper_frequency": (0.85 * w1, 1.1 * w1),
                                    "damper_damping_ratio": (0.01, 0.3)}, speeds, steps=400)
    total = time.perf_counter() - start
    print("3. robust TMD design, 10 axles, 200 speeds in [55, 85] m/s, 3 modes + damper, 400 steps")
    print(f"   minimise_peak (build + solve)      {total:8.3f} s   (goal < 60 s)")
    print(f"     {result.rounds} exchange rounds, {result.iterations} IPOPT iterations, {result.constraints} "
          f"entries, status {result.status}")
    print(f"     frequency ratio {result.variables['damper_frequency'] / w1:.5f}, damping ratio "
          f"{result.variables['damper_damping_ratio']:.5f}; worst peak {1e3 * result.peak:.4f} mm "
          f"(start {1e3 * result.initial_peak:.4f} mm)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skip-design", action="store_true")
    args = parser.parse_args()
    print(f"casadi {ca.__version__}, numpy {np.__version__}, {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}")
    bench_worst_speed(args.repeats)
    bench_gradient(args.repeats)
    if not args.skip_design:
        bench_design()


if __name__ == "__main__":
    main()
