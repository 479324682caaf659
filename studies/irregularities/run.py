"""Track irregularities under Olsson's two-mass vehicle and under a sprung wheel.

Run from the repository: ``python studies/irregularities/run.py`` (about 20 s). Writes
``results.json``, ``profiles.png``, ``two_mass.png`` and ``sprung_wheel.png`` next to this script.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from symbeam import Motion, build_system, simulate
from symbeam.irregularity import RampProfile, SineProfile, StepProfile, iso8608_profile
from symbeam.reproduce.olsson import olsson_beam, olsson_vehicle, static_midspan_deflection
from symbeam.vehicles import SprungWheel

HERE = Path(__file__).resolve().parent
SPEED = 30.0  # m/s
STEPS = 4000  # h = 0.21 ms: 16 steps per period of the shortest ISO wavelength (0.35 m) at 30 m/s
SEED = 1


def main() -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    beam = olsson_beam()
    length = beam.length
    profiles = {"smooth": None, "sine A = 1 mm, 2.5 m": SineProfile(0.001, 2.5)}
    for c in "ABC":
        profiles[f"ISO 8608 class {c}"] = iso8608_profile(c, length, SEED)
    profiles["ISO 8608 class C, wavelengths >= 2 m"] = iso8608_profile("C", length, SEED, highest=0.5)
    results: dict = {"speed_m_s": SPEED, "steps": STEPS, "seed": SEED, "two_mass": {}, "sprung_wheel": {}}

    # -- the profiles ------------------------------------------------------------------------
    x = np.linspace(0, length, 2001)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for name, profile in profiles.items():
        if profile is None:
            continue
        top.plot(x, profile.values(x) * 1e3, lw=1, label=name)
        bottom.plot(x, profile.values(x, 2), lw=0.8, label=name)
    top.set_ylabel("r(x) [mm]")
    bottom.set_ylabel("r''(x) [1/m]")
    bottom.set_xlabel("x [m]")
    top.legend(fontsize=7, ncol=2)
    top.set_title(f"profiles (ISO: seed {SEED}, B-spline tables, r(0) = r(L) = 0)", fontsize=9)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "profiles.png", dpi=150)
    plt.close(fig)

    # -- two-mass vehicle (body in static equilibrium at entry) --------------------------------
    static = static_midspan_deflection(beam)
    weight = olsson_vehicle().mass * 9.81
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for name, profile in profiles.items():
        system = build_system(beam, olsson_vehicle("static", beam), Motion(SPEED), irregularity=profile)
        r = simulate(system, steps=STEPS)
        v, force = r.deflection(length / 2), r.contact_force(0)
        results["two_mass"][name] = {"DAF": float(-v.min() / static), "min_contact_force_ratio": float(
            force.min() / weight), "max_contact_force_ratio": float(force.max() / weight),
            "max_body_displacement_mm": float(np.abs(r.vehicle_displacement(0)).max() * 1e3)}
        top.plot(r.wheel_position(0), v * 1e3, lw=1, label=name)
        bottom.plot(r.wheel_position(0), force / weight, lw=0.8, label=name)
    top.set_ylabel("mid-span deflection [mm]")
    bottom.set_ylabel("contact force / (Mw + Mv) g [-]")
    bottom.set_xlabel("wheel position X [m]")
    top.legend(fontsize=7)
    top.set_title(f"Olsson's two-mass vehicle at {SPEED:g} m/s over irregular tracks (6 modes)", fontsize=9)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "two_mass.png", dpi=150)
    plt.close(fig)

    # -- sprung wheel (Hertz) over a step and a ramp ---------------------------------------------
    mass = 5757.5
    wheel = SprungWheel(mass, "hertz", hertz_coefficient=1e11, separation=True)
    cases = {"smooth": None, "step 2 mm at 12.5 m": StepProfile(0.002, 12.5),
             "step 2 mm over 0.2 m": StepProfile(0.002, 12.5, 0.2), "ramp 2 mm over 1 m": RampProfile(0.002, 12.0, 1.0),
             "ISO 8608 class C": profiles["ISO 8608 class C"]}
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for name, profile in cases.items():
        r = simulate(build_system(beam, wheel, Motion(SPEED), irregularity=profile), steps=STEPS)
        force = r.contact_force(0)
        results["sprung_wheel"][name] = {"flights_s": r.contact_loss(0),
                                         "max_contact_force_ratio": float(force.max() / (mass * 9.81)),
                                         "max_midspan_deflection_mm": float(-r.deflection(length / 2).min() * 1e3)}
        lw = 0.5 if name.startswith("ISO") else 0.9
        top.plot(r.wheel_position(0), r.compression(0) * 1e3, lw=lw, label=name)
        bottom.plot(r.wheel_position(0), force / (mass * 9.81), lw=lw, label=name)
    top.axhline(0, color="0.5", lw=0.6)
    top.set_ylabel("contact compression delta [mm]\n(< 0: in flight)")
    bottom.set_ylabel("contact force / Mw g [-]")
    bottom.set_xlabel("wheel position X [m]")
    bottom.set_xlim(11.5, 16.0)
    top.legend(fontsize=7)
    top.set_title(f"Sprung wheel (Hertz, C_H = 1e11 N/m^1.5, Mw = {mass:g} kg) at {SPEED:g} m/s", fontsize=9)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "sprung_wheel.png", dpi=150)
    plt.close(fig)

    (HERE / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    return results


if __name__ == "__main__":
    print(json.dumps(main(), indent=1))
