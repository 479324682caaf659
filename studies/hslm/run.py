"""HSLM-A1 .. A10 (EN 1991-2, Annex E) over a 25 m simply supported span: envelopes against speed.

Run from the repository root (about five minutes on two shared cores):

    /tmp/venv/bin/python studies/hslm/run.py [--out studies/hslm] [--quick]

Writes ``results.json``, ``envelope.png`` (peak mid-span deflection, DAF and peak deck
acceleration of the ten trains against speed, and their envelope), ``resonance.png``
(the speed of each train's resonance peak against c = f_1 D / k) and
``forces_masses.png`` (HSLM-A1 as moving forces and as unsprung moving masses).
Checks (printed, and in the README): the resonance speeds, the sweep against an
independent solution of the modal equations (SciPy, DOP853), step and mode convergence,
the quasi-static limit.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from symbeam import Beam, Motion, build_system
from symbeam.sweep import sweep
from symbeam.trains import HSLM_A, TRAIN_NAMES, hslm

HERE = Path(__file__).resolve().parent
#: 25 m simply supported single-track deck: f_1 = 3.84 Hz (within EN 1991-2 Figure 6.10's
#: band for L = 25 m, about 3.5 to 8.5 Hz), 1 % damping (prestressed concrete, L >= 20 m)
BRIDGE = Beam(25.0, 3.5e10, 1.0, 15000.0, "pinned-pinned", 0.01)
#: modes 1-3 (3.8, 15.4, 34.6 Hz): EN 1991-2 (6.4.6) asks the deck acceleration to include
#: the frequencies up to the greatest of 30 Hz, 1.5 f_1 and f_3; the deflection is converged
#: (checked below against 6 and 12 modes)
MODES = 3
STEPS = 4000  # at 40 m/s: h = 2.6 ms, 11 steps per period of the third mode, 98 of the first
SPEEDS = np.linspace(40.0, 120.0, 161)  # 144 to 432 km/h, every 0.5 m/s
MIDSPAN = BRIDGE.length / 2
ACCELERATION_LIMIT = 3.5  # m/s^2, EN 1990 Annex A2 (A2.4.4.2.1), ballasted track


def first_frequency() -> float:
    b = BRIDGE
    return math.pi / (2 * b.length**2) * math.sqrt(b.flexural_rigidity / b.mass_per_length)


def modal_reference(name: str, speed: float, times: np.ndarray, modes: int = MODES) -> tuple[np.ndarray, np.ndarray]:
    """Deflection and deck acceleration at mid-span (m, m/s^2) at ``times`` from the modal ODEs, by SciPy.

    Independent of symbeam: phi_n = sqrt(2) sin(n pi x / L), m L (q'' + 2 zeta w_n q' + w_n^2 q)
    = -sum_k P phi_n(X_k) over the axles on the beam, X_k = c t - d_k; DOP853 with
    rtol 1e-10, integrated piecewise between the times where an axle enters or leaves
    (the forcing's derivative jumps there).
    """
    b, train = BRIDGE, HSLM_A[name]
    length, ml = b.length, b.mass_per_length * b.length
    n = np.arange(1, modes + 1)
    omega = (n * math.pi / length) ** 2 * math.sqrt(b.flexural_rigidity / b.mass_per_length)
    offsets, force = train.offsets(), train.axle_force

    def forcing(t):
        x = speed * t - offsets
        on = (x >= 0) & (x <= length)
        return -force * math.sqrt(2) * np.sin(np.outer(n, x[on]) * math.pi / length).sum(axis=1) / ml

    def rhs(t, y):
        q, qd = y[:modes], y[modes:]
        return np.concatenate([qd, forcing(t) - 2 * b.damping_ratio * omega * qd - omega**2 * q])

    breaks = np.unique(np.concatenate([[0.0, times[-1]], offsets / speed, (offsets + length) / speed]))
    breaks = breaks[breaks <= times[-1]]
    y, states = np.zeros(2 * modes), np.zeros((2 * modes, times.size))
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-10, atol=1e-14, dense_output=True)
        inside = (times > t0) & (times <= t1)
        states[:, inside] = sol.sol(times[inside])
        y = sol.y[:, -1]
    shape = math.sqrt(2) * np.sin(n * math.pi * MIDSPAN / length)
    q, qd = states[:modes], states[modes:]
    qdd = np.array([forcing(t) for t in times]).T - 2 * b.damping_ratio * omega[:, None] * qd \
        - omega[:, None] ** 2 * q
    return shape @ q, shape @ qdd


def resonance_peaks(speeds, values, predicted, window=0.06):
    """The speed of the highest value within +-window (relative) of each predicted speed in range."""
    found = {}
    for k, c in predicted.items():
        inside = np.abs(speeds / c - 1) <= window
        if c < speeds[0] or c > speeds[-1] or inside.sum() < 3:
            continue
        i = np.flatnonzero(inside)[int(np.argmax(values[inside]))]
        found[k] = float(speeds[i])
    return found


def reference_check(name: str, speeds: list[float], steps: int) -> list[dict]:
    """The sweep's peaks at mid-span against :func:`modal_reference` on the same samples."""
    system = build_system(BRIDGE, hslm(name), Motion(50.0), modes=MODES)
    swept = sweep(system, speeds, [MIDSPAN], steps=steps)
    rows = []
    for c, v_peak, a_peak in zip(speeds, swept.peak_deflection[:, 0], swept.peak_acceleration[:, 0]):
        v, a = modal_reference(name, c, np.linspace(0.0, system.travel / c, steps + 1))
        v_ref, a_ref = v[np.argmax(np.abs(v))], np.abs(a).max()
        rows.append({"train": name, "speed_m_s": c, "steps": steps, "peak_mm": 1e3 * float(v_peak),
                     "reference_peak_mm": 1e3 * float(v_ref), "peak_relative_difference": float(v_peak / v_ref - 1),
                     "acceleration_m_s2": float(a_peak), "reference_acceleration_m_s2": float(a_ref),
                     "acceleration_relative_difference": float(a_peak / a_ref - 1)})
        print(f"{name} at {c:.2f} m/s, {steps} steps: peak {1e3 * v_peak:.4f} mm (SciPy {1e3 * v_ref:.4f}, "
              f"{v_peak / v_ref - 1:+.1e}), a {a_peak:.4f} m/s2 (SciPy {a_ref:.4f}, {a_peak / a_ref - 1:+.1e})")
    return rows


def main(out: Path, quick: bool) -> None:
    speeds = SPEEDS[::8] if quick else SPEEDS
    steps = 1000 if quick else STEPS
    f1 = first_frequency()
    record = {"bridge": {"length_m": BRIDGE.length, "EI_N_m2": BRIDGE.flexural_rigidity,
                         "mass_per_length_kg_m": BRIDGE.mass_per_length, "damping_ratio": BRIDGE.damping_ratio,
                         "f1_Hz": f1},
              "modes": MODES, "steps": steps, "speeds_m_s": [float(speeds[0]), float(speeds[-1]), int(speeds.size)],
              "trains": {}, "checks": {}}
    grid = float(speeds[1] - speeds[0])

    # -- the ten trains as moving forces -----------------------------------------------------
    results = {}
    total = time.perf_counter()
    for name in TRAIN_NAMES:
        start = time.perf_counter()
        system = build_system(BRIDGE, hslm(name), Motion(float(speeds[0])), modes=MODES)
        built = time.perf_counter() - start
        result = sweep(system, speeds, [MIDSPAN], steps=steps, labels=["12.5"])
        results[name] = result
        train = HSLM_A[name]
        predicted = {k: f1 * train.coach_length / k for k in (1, 2, 3)}
        found = resonance_peaks(speeds, np.abs(result.peak_deflection[:, 0]), predicted)
        worst = result.worst()["12.5"]
        record["trains"][name] = {
            "axles": train.n_axles, "coach_length_m": train.coach_length, "static_deflection_mm":
                1e3 * float(result.static_deflection[0]),
            "max_daf": worst["daf"], "speed_max_daf": worst["speed_daf"],
            "max_peak_deflection_mm": 1e3 * worst["peak_deflection_m"],
            "max_acceleration_m_s2": worst["peak_acceleration_m_s2"],
            "speed_max_acceleration": worst["speed_acceleration"],
            "resonances": {str(k): {"predicted_m_s": predicted[k], "found_m_s": c} for k, c in found.items()},
            "build_s": built, "sweep_s": result.seconds}
        print(f"{name}: {train.n_axles} axles, build {built:.2f} s, sweep {result.seconds:.1f} s "
              f"({1e3 * result.seconds / speeds.size:.0f} ms per passage); max DAF {worst['daf']:.3f} at "
              f"{worst['speed_daf']:.1f} m/s, max a = {worst['peak_acceleration_m_s2']:.2f} m/s2 at "
              f"{worst['speed_acceleration']:.1f} m/s; resonances " +
              ", ".join(f"k={k}: {c:.1f} (f1 D/k = {predicted[k]:.2f})" for k, c in found.items()))
    record["sweeps_total_s"] = time.perf_counter() - total
    envelope = {key: np.max([getattr_or(results[n], key) for n in TRAIN_NAMES], axis=0)
                for key in ("deflection", "daf", "acceleration")}
    i = int(np.argmax(envelope["acceleration"]))
    record["envelope"] = {"max_daf": float(envelope["daf"].max()),
                          "speed_max_daf": float(speeds[int(np.argmax(envelope["daf"]))]),
                          "max_deflection_mm": 1e3 * float(envelope["deflection"].max()),
                          "max_acceleration_m_s2": float(envelope["acceleration"][i]),
                          "speed_max_acceleration": float(speeds[i]),
                          "speeds_above_acceleration_limit_m_s":
                              [float(c) for c in speeds[envelope["acceleration"] > ACCELERATION_LIMIT]]}

    # -- checks ------------------------------------------------------------------------------
    offsets = [abs(r["found_m_s"] / r["predicted_m_s"] - 1) for t in record["trains"].values()
               for k, r in t["resonances"].items() if k == "1"]
    record["checks"]["resonance_k1_max_relative_offset"] = max(offsets)
    record["checks"]["grid_relative_spacing_at_70_m_s"] = grid / 70.0
    print(f"first-order resonances: largest |c_found / (f1 D) - 1| = {max(offsets):.4f} "
          f"(grid {grid:.2f} m/s = {grid / 70:.4f} at 70 m/s)")

    check_speeds = [50.0, f1 * 18.0, 110.0]
    ref = []
    for name, train_speeds in (("HSLM-A1", check_speeds), ("HSLM-A10", [f1 * 27.0])):
        for steps_check in ((steps, 2 * steps) if not quick else (steps,)):
            ref += reference_check(name, train_speeds, steps_check)
    record["checks"]["modal_reference"] = ref

    modes_check = []
    for modes in (3, 6, 12):
        system = build_system(BRIDGE, hslm("HSLM-A1"), Motion(50.0), modes=modes)
        swept = sweep(system, check_speeds, [MIDSPAN], steps=steps)
        daf, acc = swept.daf[:, 0], swept.peak_acceleration[:, 0]
        modes_check.append({"modes": modes, "peak_mm": (1e3 * swept.peak_deflection[:, 0]).tolist(),
                            "daf": daf.tolist(), "acceleration_m_s2": acc.tolist()})
        print(f"A1, {modes} modes at {', '.join(f'{c:.1f}' for c in check_speeds)} m/s: DAF "
              f"{', '.join(f'{d:.5f}' for d in daf)}, a {', '.join(f'{a:.4f}' for a in acc)}")
    record["checks"]["modes"] = {"speeds_m_s": check_speeds, "runs": modes_check}

    slow = [2.0, 5.0]
    system = build_system(BRIDGE, hslm("HSLM-A1"), Motion(5.0), modes=MODES)
    slow_steps = 4000 if quick else 20000
    crawl = sweep(system, slow, [MIDSPAN], steps=slow_steps)
    record["checks"]["quasi_static"] = {"speeds_m_s": slow, "steps": slow_steps, "daf": crawl.daf[:, 0].tolist()}
    print(f"quasi-static: DAF {', '.join(f'{d:.5f}' for d in crawl.daf[:, 0])} at {slow} m/s ({slow_steps} steps)")

    # -- HSLM-A1 as unsprung moving masses -------------------------------------------------------
    system = build_system(BRIDGE, hslm("HSLM-A1", "masses"), Motion(float(speeds[0])), modes=MODES)
    masses = sweep(system, speeds, [MIDSPAN], steps=steps, labels=["12.5"])
    forces = results["HSLM-A1"]
    peak_f = speeds[int(np.argmax(forces.daf[:, 0]))]
    peak_m = speeds[int(np.argmax(masses.daf[:, 0]))]
    record["masses_A1"] = {"speed_max_daf_forces": float(peak_f), "speed_max_daf_masses": float(peak_m),
                           "max_daf_forces": float(forces.daf[:, 0].max()),
                           "max_daf_masses": float(masses.daf[:, 0].max()),
                           "min_contact_force_kN": 1e-3 * float(masses.min_contact_force.min()),
                           "axle_weight_kN": 170.0, "sweep_s": masses.seconds}
    print(f"A1 as masses: max DAF {masses.daf[:, 0].max():.3f} at {peak_m:.1f} m/s (forces: "
          f"{forces.daf[:, 0].max():.3f} at {peak_f:.1f}); min contact force "
          f"{1e-3 * masses.min_contact_force.min():.1f} kN; sweep {masses.seconds:.1f} s")

    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(record, indent=2) + "\n")
    plot_envelope(results, speeds, envelope, f1, out / "envelope.png")
    plot_resonance(record, f1, out / "resonance.png")
    plot_masses(forces, masses, out / "forces_masses.png")
    print(f"wrote {out}/results.json, envelope.png, resonance.png, forces_masses.png")


def getattr_or(result, key):
    if key == "deflection":
        return np.abs(result.peak_deflection[:, 0])
    if key == "daf":
        return result.daf[:, 0]
    return result.peak_acceleration[:, 0]


def plot_envelope(results, speeds, envelope, f1, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True, layout="constrained")
    colours = plt.cm.viridis(np.linspace(0, 0.95, len(results)))
    for ax, key, scale in zip(axes, ("deflection", "daf", "acceleration"), (1e3, 1, 1)):
        # the envelope underneath, wide and light, so that the train defining it stays visible
        ax.plot(speeds, scale * envelope[key], lw=5.0, color="0.82", solid_capstyle="round", zorder=1,
                label="envelope" if key == "deflection" else None)
        ax.grid(True, lw=0.3)
    for colour, (name, result) in zip(colours, results.items()):
        for ax, key, scale in zip(axes, ("deflection", "daf", "acceleration"), (1e3, 1, 1)):
            ax.plot(speeds, scale * getattr_or(result, key), lw=0.9, color=colour, zorder=2,
                    label=name.replace("HSLM-", "") if key == "deflection" else None)
    axes[0].set_ylabel("peak |deflection| at mid-span [mm]")
    axes[1].set_ylabel("DAF at mid-span [-]")
    axes[2].set_ylabel("peak deck acceleration [m/s$^2$]")
    axes[2].axhline(ACCELERATION_LIMIT, color="C3", ls="--", lw=1.0, label="3.5 m/s$^2$ (EN 1990 A2, ballasted)")
    for name in results:
        axes[1].axvline(f1 * HSLM_A[name].coach_length, color="0.75", lw=0.5, zorder=0)
    axes[2].set_xlabel("speed c [m/s]   (grey lines: c = f$_1$ D of each train)")
    top = axes[0].secondary_xaxis("top", functions=(lambda v: 3.6 * v, lambda v: v / 3.6))
    top.set_xlabel("speed [km/h]")
    axes[0].legend(ncol=6, fontsize=7, loc="upper left")
    axes[2].legend(fontsize=7, loc="upper left")
    axes[0].set_title(f"HSLM-A1..A10 over a {BRIDGE.length:g} m simply supported span "
                      f"(f$_1$ = {f1:.2f} Hz, $\\zeta$ = {100 * BRIDGE.damping_ratio:g} %, {MODES} modes)", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def plot_resonance(record, f1, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.5), layout="constrained")
    d = np.linspace(17, 28, 2)
    for k, style in ((1, "-"), (2, "--"), (3, ":")):
        ax.plot(d, f1 * d / k, style, color="0.4", lw=1.0, label=f"c = f$_1$ D / {k}")
        xs = [t["coach_length_m"] for t in record["trains"].values() if str(k) in t["resonances"]]
        ys = [t["resonances"][str(k)]["found_m_s"] for t in record["trains"].values() if str(k) in t["resonances"]]
        ax.plot(xs, ys, "o", ms=5, label=f"peak found, k = {k}")
    ax.set_xlabel("coach length D [m]")
    ax.set_ylabel("speed of the deflection peak [m/s]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Resonance speeds of HSLM-A1..A10 (peak within 6 % of f$_1$ D / k)", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def plot_masses(forces, masses, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True, layout="constrained")
    c = forces.speeds
    for result, style, label in ((forces, "--", "50 moving forces P"), (masses, "-", "50 unsprung masses P / g")):
        axes[0].plot(c, 1e3 * np.abs(result.peak_deflection[:, 0]), style, lw=1.0, label=label)
        axes[1].plot(c, result.daf[:, 0], style, lw=1.0)
        axes[2].plot(c, result.peak_acceleration[:, 0], style, lw=1.0)
    axes[3].plot(c, 1e-3 * masses.min_contact_force, color="C1", lw=1.0)
    axes[3].axhline(170.0, color="0.6", lw=0.8, ls=":", label="axle weight P = 170 kN")
    axes[0].set_ylabel("peak |deflection| [mm]")
    axes[1].set_ylabel("DAF [-]")
    axes[2].set_ylabel("peak acceleration [m/s$^2$]")
    axes[3].set_ylabel("min contact force [kN]")
    axes[3].set_xlabel("speed c [m/s]")
    for ax in axes:
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=8)
    axes[3].legend(fontsize=8)
    axes[0].set_title("HSLM-A1 at mid-span of the 25 m span: forces against unsprung masses", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE)
    parser.add_argument("--quick", action="store_true", help="21 speeds, 1000 steps: a smoke run of about a minute")
    args = parser.parse_args()
    main(args.out, args.quick)
