"""Worst-case speed study: a moving force and a moving mass on Olsson's simply supported beam.

Run from the repository root (about a minute; the brute-force scans dominate):

    /tmp/venv/bin/python studies/worst_speed/run.py [--out studies/worst_speed]

Writes ``results.json``, ``landscape.png`` (the sweep, the brute-force curve, the exact
modal solution, the local maxima and the optimum) and ``zoom.png`` (the sampled envelope
near the optimum: its scallops and the refine's solves).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system
from symbeam.optimise import response_model, worst_speed

HERE = Path(__file__).resolve().parent
BEAM = Beam(25.0, 2.87e9, 2.9, 2303.0)  # Olsson (1985), Bowe & Mullarkey (2008) Fig. 11
FORCE = 1e5  # N
MODES, STEPS = 6, 500
RANGE = (10.0, 150.0)  # the benchmark's range (moving force)
MASS_RANGE = (10.0, 250.0)  # the moving mass's worst speed lies above 150 m/s
BRUTE = 20000


def closed_form_peak(speed: float, modes: int = 51, samples: int = 10001) -> float:
    """Exact peak |v(L/2, t)| of a moving force while on the beam (undamped modal series, continuous t)."""
    L, ei, m = BEAM.length, BEAM.flexural_rigidity, BEAM.mass_per_length
    t = np.linspace(0.0, L / speed, samples)
    v = np.zeros_like(t)
    for n in range(1, modes + 1):
        w = (n * math.pi / L) ** 2 * math.sqrt(ei / m)
        big = n * math.pi * speed / L
        v -= 2 * FORCE / (m * L) * math.sin(n * math.pi / 2) * (np.sin(big * t) - big / w * np.sin(w * t)) / (
            w**2 - big**2)
    return float(np.abs(v).max())


def brute_force(system, speed_range) -> tuple[np.ndarray, np.ndarray, float]:
    model = response_model(system, None, steps=STEPS)
    speeds = np.linspace(*speed_range, BRUTE)
    start = time.perf_counter()
    peaks = np.empty(BRUTE)
    for s in range(0, BRUTE, 2000):
        v, _ = model.evaluate(model.columns(system.defaults, "speed", speeds[s:s + 2000]))
        peaks[s:s + 2000] = np.abs(v).reshape(v.shape[0], -1).max(axis=1)
    return speeds, peaks, time.perf_counter() - start


def run_case(name: str, system, static_closed: float | None, speed_range) -> dict:
    start = time.perf_counter()
    result = worst_speed(system, speed_range, steps=STEPS, measure="daf")
    cold = time.perf_counter() - start
    start = time.perf_counter()
    result = worst_speed(system, speed_range, steps=STEPS, measure="daf")
    warm = time.perf_counter() - start
    speeds, peaks, brute_time = brute_force(system, speed_range)
    i = int(np.argmax(peaks))
    static = float(result.static.deflection[0])
    out = {
        "case": name, "speed_range": list(speed_range), "cold_s": cold, "warm_s": warm,
        "grid_points": result.settings["grid_points"],
        "speed": result.speed, "peak": result.peak, "daf": result.daf, "t_peak": result.t_peak,
        "wheel_position": result.wheel_position, "status": result.status, "iterations": result.iterations,
        "solves": len(result.solves), "local_maxima": [[m.speed, m.value] for m in result.local_maxima],
        "static_model": static, "static_closed_form": static_closed,
        "brute": {"points": BRUTE, "speed": float(speeds[i]), "peak": float(-peaks[i]), "seconds": brute_time,
                  "spacing": float(speeds[1] - speeds[0])},
        "speed_difference": result.speed - float(speeds[i]),
        "critical_speed": float(system.natural_frequencies()[0] * BEAM.length / math.pi),
    }
    out["alpha"] = result.speed / out["critical_speed"]
    return out, result, (speeds, peaks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(HERE))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    force = build_system(BEAM, MovingForce(FORCE), Motion(50.0), modes=MODES)
    mass = build_system(BEAM, MovingMass(0.2 * BEAM.mass), Motion(50.0), modes=MODES)
    static_cf = -FORCE * BEAM.length**3 / (48 * BEAM.flexural_rigidity)
    rows, results, scans = [], [], []
    for name, system, st, speed_range in (
            ("moving force 100 kN", force, static_cf, RANGE),
            ("moving mass 0.2 m L (full)", mass, static_cf * 0.2 * BEAM.mass * 9.81 / FORCE, MASS_RANGE)):
        row, result, scan = run_case(name, system, st, speed_range)
        rows.append(row)
        results.append(result)
        scans.append(scan)
        print(f"{name}: worst {row['speed']:.4f} m/s (alpha {row['alpha']:.4f}), DAF {row['daf']:.6f}, "
              f"peak {1e3 * row['peak']:.4f} mm at t {row['t_peak']:.4f} s, X {row['wheel_position']:.3f} m; "
              f"brute {row['brute']['speed']:.4f} m/s (diff {row['speed_difference']:+.4f}); "
              f"cold {row['cold_s']:.3f} s, warm {row['warm_s']:.3f} s, {row['solves']} solves, "
              f"{row['iterations']} IPOPT iterations")
    # exact modal solution (51 modes, continuous time) for the moving force
    cf_speeds = np.linspace(*RANGE, 701)
    cf = np.array([closed_form_peak(c) for c in cf_speeds]) / abs(static_cf)
    j = int(np.argmax(cf))
    fine = np.linspace(cf_speeds[max(j - 1, 0)], cf_speeds[min(j + 1, cf_speeds.size - 1)], 101)
    fine_cf = np.array([closed_form_peak(c, samples=50001) for c in fine]) / abs(static_cf)
    k = int(np.argmax(fine_cf))
    rows[0]["closed_form"] = {"speed": float(fine[k]), "daf": float(fine_cf[k]),
                              "alpha": float(fine[k] / rows[0]["critical_speed"]),
                              "note": "51 modes, continuous time, during the passage, static P L^3 / 48 EI"}
    print(f"closed form: worst {fine[k]:.3f} m/s (alpha {fine[k] / rows[0]['critical_speed']:.4f}), "
          f"DAF {fine_cf[k]:.6f}")
    (out / "results.json").write_text(json.dumps(rows, indent=2) + "\n")
    plot(out, results, scans, (cf_speeds, cf), static_cf)


def plot(out: Path, results, scans, closed, static_cf) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 8), layout="constrained")
    for ax, result, (speeds, peaks), title in zip(axes, results, scans,
                                                   ("moving force 100 kN", "moving mass 0.2 m L (full model)")):
        static = abs(result.static.deflection[0])
        ax.plot(speeds, peaks / static, color="0.75", lw=2.5, label=f"brute force ({speeds.size} speeds)")
        result.plot(ax=ax)
        if result is results[0]:
            ax.plot(closed[0], closed[1] * abs(static_cf) / static, "--", color="k", lw=0.8,
                    label="exact modal solution (51 modes, continuous t)")
        ax.set_title(f"{title}: mid-span DAF, 6 modes, 500 steps")
        ax.legend(fontsize=7, loc="upper left")
    fig.savefig(out / "landscape.png", dpi=130)
    plt.close(fig)

    result, (speeds, peaks) = results[0], scans[0]
    static = abs(result.static.deflection[0])
    fig, ax = plt.subplots(figsize=(8, 4.2), layout="constrained")
    window = speeds > result.speed - 3.0
    ax.plot(speeds[window], peaks[window] / static, ".", ms=2, color="0.5",
            label="brute force: sampled peak (scallops: the active sample changes)")
    first = True
    for s in result.solves:
        if s.point < 0:
            ax.axvline(s.speed, ls="--", color="C0", lw=0.8, label="IPOPT on the smoothed envelope")
            continue
        ax.plot([s.speed], [s.value], "o", mfc="none", color="C1", ms=7,
                label="IPOPT on one sample (then the next scallop)" if first else None)
        ax.annotate(f"k={s.sample}", (s.speed, s.value), textcoords="offset points", xytext=(4, -12), fontsize=7)
        first = False
    ax.plot([result.speed], [result.value], "*", color="C3", ms=14, label=f"worst {result.speed:.4f} m/s")
    ax.set_ylim(peaks[window].min() / static - 2e-5, result.value + 1e-5)
    ax.set_xlabel("speed c [m/s]")
    ax.set_ylabel("DAF [-]")
    ax.set_title("moving force near the optimum: the sampled envelope and the refine")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.savefig(out / "zoom.png", dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    main()
