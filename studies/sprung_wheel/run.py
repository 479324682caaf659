"""Sprung wheel on the paper's cantilever: contact loss and landing (Fig. 6/7), step convergence, stiff limit.

Run from the repository: ``python studies/sprung_wheel/run.py`` (about 30 s). Writes
``results.json``, ``fig7_sprung.png`` and ``convergence.png`` next to this script.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from symbeam import Beam, Motion, MovingMass, build_system, simulate
from symbeam.vehicles import SprungWheel

HERE = Path(__file__).resolve().parent
BEAM = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
MOTION = Motion(50.8)
MASS = 2629.0
GRAVITY = 9.81
HERTZ = 1e11  # N/m^1.5: static compression 40 um, stiffness at it 9.5e8 N/m
STEPS = (250, 500, 1000, 2000, 4000, 8000, 16000, 32000)
STIFFNESSES = (1e7, 1e8, 1e9, 1e10, 1e11, 1e12)


def wheel(law="hertz", value=HERTZ, separation=True):
    kw = {"hertz_coefficient": value} if law == "hertz" else {"stiffness": value}
    return SprungWheel(MASS, law, separation=separation, **kw)


def main() -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results: dict = {"beam": "fixed-free cantilever L = 7.62 m, EI = 9.48e6 N m^2, m = 46 kg/m",
                     "wheel_mass_kg": MASS, "speed_m_s": 50.8, "paper": {"loss_s": 0.085, "landing_s": 0.114}}
    # -- the case of Fig. 6/7 at 4000 steps ---------------------------------------------
    steps = 4000
    rigid = simulate(build_system(BEAM, MovingMass(MASS), MOTION), steps=steps)
    flying = simulate(build_system(BEAM, wheel(), MOTION), steps=steps)
    pulling = simulate(build_system(BEAM, wheel(separation=False), MOTION), steps=steps)
    delta0 = (MASS * GRAVITY / HERTZ) ** (2 / 3)
    results["hertz_coefficient_N_m1.5"] = HERTZ
    results["static_compression_m"] = delta0
    results["rigid_negative_force_s"] = rigid.contact_loss(0)
    results["flights_s"] = flying.contact_loss(0)
    results["tip_at_exit_m"] = {"rigid full": float(rigid.deflection(7.62)[-1]),
                                "sprung, no separation": float(pulling.deflection(7.62)[-1]),
                                "sprung, separation": float(flying.deflection(7.62)[-1])}

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    for r, label, style in ((rigid, "unsprung, full (rigid contact)", "k-"),
                            (pulling, "sprung (Hertz), no separation", "C0--"),
                            (flying, "sprung (Hertz), separation", "C3-")):
        top.plot(r.time, r.deflection(7.62) * 1e3, style, lw=1.2, label=label)
        bottom.plot(r.time, r.contact_force(0) / (MASS * GRAVITY), style, lw=1.0, label=label)
    for a, b in flying.contact_loss(0):
        for ax in (top, bottom):
            ax.axvspan(a, b, color="C3", alpha=0.12, lw=0)
    bottom.axvline(0.085, color="0.5", ls=":", lw=1)
    bottom.axvline(0.114, color="0.5", ls=":", lw=1)
    bottom.text(0.0855, bottom.get_ylim()[1] * 0.85, "paper: 0.085 s, 0.114 s", fontsize=8, color="0.4")
    bottom.axhline(0, color="0.6", lw=0.6)
    top.set_ylabel("free-end deflection [mm]")
    bottom.set_ylabel("contact force F / (Mw g) [-]")
    bottom.set_xlabel("time t [s]")
    top.legend(fontsize=8)
    top.set_title(f"Sprung wheel on the fixed-free cantilever, 50.8 m/s, C_H = {HERTZ:.0e} N/m^1.5 "
                  "(shaded: flights)", fontsize=9)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "fig7_sprung.png", dpi=150)
    plt.close(fig)

    # -- step convergence of the loss and landing times ------------------------------------
    conv = {}
    for law, value in (("hertz", HERTZ), ("linear", 1e9)):
        system = build_system(BEAM, wheel(law, value), MOTION)
        conv[law] = [simulate(system, steps=n).contact_loss(0)[0] for n in STEPS]
    results["step_convergence"] = {law: {"steps": list(STEPS), "loss_s": [f[0] for f in rows],
                                         "landing_s": [f[1] for f in rows]} for law, rows in conv.items()}
    # -- stiff limit: no separation, linear spring, against the rigid model at 2000 steps ---
    rigid2000 = simulate(build_system(BEAM, MovingMass(MASS), MOTION), steps=2000).deflection(7.62)
    errors = []
    for k in STIFFNESSES:
        v = simulate(build_system(BEAM, wheel("linear", k, separation=False), MOTION), steps=2000).deflection(7.62)
        errors.append(float(np.abs(v - rigid2000).max() / np.abs(rigid2000).max()))
    results["stiff_limit"] = {"stiffness_N_m": list(STIFFNESSES), "relative_tip_error": errors}
    # -- sensitivity to the contact stiffness -----------------------------------------------
    sens = {}
    for law, value in (("hertz", 1e10), ("hertz", 1e11), ("hertz", 1e12), ("linear", 1e8), ("linear", 1e9),
                       ("linear", 1e10)):
        f = simulate(build_system(BEAM, wheel(law, value), MOTION), steps=8000).contact_loss(0)[0]
        sens[f"{law} {value:.0e}"] = f
    results["sensitivity_8000_steps"] = sens

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for law, rows in conv.items():
        rows = np.array(rows)
        for j, (name, marker) in enumerate((("loss", "o"), ("landing", "s"))):
            diff = np.abs(rows[:-1, j] - rows[-1, j])
            left.loglog(STEPS[:-1], np.maximum(diff, 1e-12), marker + ("-" if law == "hertz" else "--"),
                        label=f"{name}, {law}")
    n = np.array(STEPS[2:-1], float)
    left.loglog(n, 2e-5 * (n / n[0]) ** -2, "k:", lw=1, label="slope -2")
    left.set_xlabel("Newmark steps over the traversal [-]")
    left.set_ylabel("|t(N) - t(32000)| [s]")
    left.set_title("step convergence of the first loss and landing", fontsize=9)
    left.legend(fontsize=7)
    left.grid(True, which="both", alpha=0.3)
    right.loglog(STIFFNESSES, errors, "o-", label="sprung (linear, no separation) vs rigid")
    ks = np.array(STIFFNESSES[2:])
    right.loglog(ks, errors[2] * (ks / ks[0]) ** -1, "k:", lw=1, label="slope -1")
    right.set_xlabel("contact stiffness k [N/m]")
    right.set_ylabel("max |v_tip - v_tip,rigid| / max |v_tip,rigid| [-]")
    right.set_title("stiff limit (2000 steps)", fontsize=9)
    right.legend(fontsize=7)
    right.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "convergence.png", dpi=150)
    plt.close(fig)

    (HERE / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    return results


if __name__ == "__main__":
    out = main()
    print(json.dumps({k: out[k] for k in ("flights_s", "rigid_negative_force_s", "sensitivity_8000_steps")},
                     indent=1))
