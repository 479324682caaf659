"""Tuned mass damper design: minimise the worst mid-span deflection of a train crossing at resonance.

Olsson's simply supported beam (L = 25 m, EI = 8.32e9 N m^2, m = 2303 kg/m, f1 = 4.78 Hz)
with 1 % modal damping, crossed by ten 100 kN axles 15 m apart: the first resonance is at
c = f1 d = 71.7 m/s. A damper of 1 % of the beam's mass (2 % of the first mode's mass at
mid-span, m L / 2) hangs at mid-span; its frequency and damping ratio are designed

- robustly: minimise the worst peak over 200 speeds in [55, 85] m/s (epigraph min-max);
- at one speed: the speed at which the undamped beam is worst.

Checked against a brute-force 13 x 13 scan of the same objective over the design box,
and started from five points (the centre and four corners-ish) to see which optimum.
Den Hartog's tuning for harmonic forcing (f = 1/(1+mu), zeta = sqrt(3 mu / (8 (1+mu)^3)))
is shown for reference; the passage of a finite train is not harmonic.

Run from the repository root (about two minutes, the scan dominates):

    /tmp/venv/bin/python studies/damper_design/run.py [--out studies/damper_design]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from symbeam import Beam, Motion, MovingForce, build_system
from symbeam.damper import add_damper
from symbeam.optimise import DesignVariable, design_scan, minimise_peak, response_model, worst_peak

HERE = Path(__file__).resolve().parent
BEAM = Beam(25.0, 2.87e9, 2.9, 2303.0, damping_ratio=0.01)
AXLES = [MovingForce(1e5, offset=15.0 * k) for k in range(10)]
MODES, STEPS = 3, 400
SPEEDS = np.linspace(55.0, 85.0, 200)
MASS_RATIO = 0.01  # damper mass / beam mass
BOX = {"ratio": (0.85, 1.1), "zeta": (0.01, 0.3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(HERE))
    parser.add_argument("--scan", type=int, default=13, help="scan points per design variable")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    bare = build_system(BEAM, AXLES, Motion(70.0), modes=MODES)
    w1 = float(bare.natural_frequencies()[0])
    damped = add_damper(bare, mass=MASS_RATIO * BEAM.mass, frequency=w1, damping_ratio=0.1, position=BEAM.length / 2)
    model = response_model(damped, steps=STEPS)
    bare_model = response_model(bare, steps=STEPS)
    names = ("damper_frequency", "damper_damping_ratio")
    bounds = {"damper_frequency": (BOX["ratio"][0] * w1, BOX["ratio"][1] * w1), "damper_damping_ratio": BOX["zeta"]}
    mu = 2 * MASS_RATIO  # damper mass over the modal mass m L / 2 seen at mid-span
    den_hartog = {"damper_frequency": w1 / (1 + mu), "damper_damping_ratio": math.sqrt(3 * mu / (8 * (1 + mu) ** 3))}

    bare_peak, bare_speed, bare_curve = worst_peak(bare_model, bare.defaults, SPEEDS)
    dh_peak, dh_speed, dh_curve = worst_peak(model, damped.parameters(**den_hartog), SPEEDS)
    print(f"no damper: worst {1e3 * bare_peak:.4f} mm at {bare_speed:.3f} m/s; "
          f"Den Hartog: {1e3 * dh_peak:.4f} mm at {dh_speed:.3f} m/s")

    starts = [(1.0, 0.1), (0.88, 0.03), (0.88, 0.25), (1.07, 0.03), (1.07, 0.25)]
    runs = []
    for ratio, zeta in starts:
        variables = [DesignVariable(
            n, *bounds[n], initial=v) for n, v in zip(names, (ratio * w1, zeta))]
        start = time.perf_counter()
        r = minimise_peak(damped, variables, SPEEDS, model=model)
        runs.append({"start": [ratio, zeta], "seconds": time.perf_counter() - start,
                     "ratio": r.variables["damper_frequency"] / w1, "zeta": r.variables["damper_damping_ratio"],
                     "peak": r.peak, "worst_speed": r.worst_speed, "status": r.status, "rounds": r.rounds,
                     "iterations": r.iterations, "constraints": r.constraints, "at_bounds": r.at_bounds})
        print(f"robust from {ratio:.2f}, {zeta:.2f}: ratio {runs[-1]['ratio']:.5f}, zeta {runs[-1]['zeta']:.5f}, "
              f"peak {1e3 * r.peak:.4f} mm at {r.worst_speed:.3f} m/s, {r.rounds} rounds, {r.iterations} it, "
              f"{runs[-1]['seconds']:.1f} s, {r.status}")
    best = min(runs, key=lambda r: abs(r["peak"]))
    robust_p = damped.parameters(damper_frequency=best["ratio"] * w1, damper_damping_ratio=best["zeta"])
    _, _, robust_curve = worst_peak(model, robust_p, SPEEDS)

    single = minimise_peak(damped, bounds, [bare_speed], model=model)
    single_p = damped.parameters(**single.variables)
    _, _, single_curve = worst_peak(model, single_p, SPEEDS)
    print(f"single speed {bare_speed:.3f} m/s: ratio {single.variables['damper_frequency'] / w1:.5f}, zeta "
          f"{single.variables['damper_damping_ratio']:.5f}, peak there {1e3 * single.peak:.4f} mm; "
          f"its worst over the range {1e3 * single_curve.max():.4f} mm")

    ratios = np.linspace(*BOX["ratio"], args.scan)
    zetas = np.geomspace(*BOX["zeta"], args.scan)
    start = time.perf_counter()
    scan = design_scan(damped, {"damper_frequency": ratios * w1, "damper_damping_ratio": zetas}, SPEEDS, model=model)
    scan_time = time.perf_counter() - start
    i, j = np.unravel_index(int(np.argmin(scan)), scan.shape)
    print(f"scan {args.scan}x{args.scan} x {SPEEDS.size} speeds ({scan_time:.1f} s): min {1e3 * scan[i, j]:.4f} mm "
          f"at ratio {ratios[i]:.4f}, zeta {zetas[j]:.4f}")

    results = {
        "beam": {"length": BEAM.length, "EI": BEAM.flexural_rigidity, "m": BEAM.mass_per_length,
                 "damping_ratio": BEAM.damping_ratio, "omega_1": w1},
        "train": {"axles": len(AXLES), "spacing": 15.0, "force": 1e5, "resonance_speed": w1 / (2 * math.pi) * 15.0},
        "model": {"modes": MODES, "steps": STEPS, "speeds": [SPEEDS[0], SPEEDS[-1], SPEEDS.size]},
        "damper": {"mass": MASS_RATIO * BEAM.mass, "mass_ratio_beam": MASS_RATIO, "mass_ratio_modal": mu,
                   "position": BEAM.length / 2},
        "no_damper": {"peak": bare_peak, "speed": bare_speed},
        "den_hartog": {"ratio": den_hartog["damper_frequency"] / w1, "zeta": den_hartog["damper_damping_ratio"],
                       "peak": dh_peak, "speed": dh_speed},
        "robust_runs": runs,
        "robust_best": best,
        "single_speed": {"speed": bare_speed, "ratio": single.variables["damper_frequency"] / w1,
                         "zeta": single.variables["damper_damping_ratio"], "peak": single.peak,
                         "worst_over_range": float(single_curve.max()), "status": single.status},
        "scan": {"points": args.scan, "seconds": scan_time, "min_peak": float(scan[i, j]),
                 "ratio": float(ratios[i]), "zeta": float(zetas[j])},
    }
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    plot(out, w1, ratios, zetas, scan, runs, best, den_hartog, single,
         (bare_curve, dh_curve, robust_curve, single_curve), bare_speed)


def plot(out, w1, ratios, zetas, scan, runs, best, den_hartog, single, curves, bare_speed) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    cs = ax.contourf(ratios, zetas, 1e3 * scan.T, levels=24, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="worst mid-span |deflection| over 55-85 m/s [mm]")
    i, j = np.unravel_index(int(np.argmin(scan)), scan.shape)
    ax.plot(ratios[i], zetas[j], "s", mfc="none", mec="w", ms=10, label="scan minimum")
    for n, r in enumerate(runs):
        ax.plot([r["start"][0], r["ratio"]], [r["start"][1], r["zeta"]], "-", color="w", lw=0.6)
        ax.plot(r["start"][0], r["start"][1], "o", color="w", ms=3, label="IPOPT starts" if n == 0 else None)
    ax.plot(best["ratio"], best["zeta"], "*", color="C3", ms=15, label="robust optimum (min-max NLP)")
    ax.plot(single.variables["damper_frequency"] / w1, single.variables["damper_damping_ratio"], "D", color="C1",
            ms=7, label=f"optimum at {bare_speed:.1f} m/s only")
    ax.plot(den_hartog["damper_frequency"] / w1, den_hartog["damper_damping_ratio"], "^", color="C6", ms=8,
            label="Den Hartog (harmonic)")
    ax.set_yscale("log")
    ax.set_xlabel("damper frequency / beam frequency omega_d / omega_1 [-]")
    ax.set_ylabel("damper damping ratio zeta_d [-]")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("TMD design: worst peak over the speed grid")
    fig.savefig(out / "design_map.png", dpi=130)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.5, 4.2), layout="constrained")
    labels = ("no damper", "Den Hartog tuning", "robust optimum", f"optimised at {bare_speed:.1f} m/s")
    for curve, label, style in zip(curves, labels, ("-", "--", "-", ":")):
        ax.plot(SPEEDS, 1e3 * curve, style, label=f"{label}: worst {1e3 * curve.max():.2f} mm")
    ax.set_xlabel("speed c [m/s]")
    ax.set_ylabel("peak mid-span |deflection| [mm]")
    ax.set_title("ten 100 kN axles, 15 m apart, on Olsson's beam (1 % damping)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    fig.savefig(out / "speed_curves.png", dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    main()
