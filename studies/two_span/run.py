"""Two-span continuous beam (2 x 20 m) crossed by a moving force and a moving mass.

The same beam and vehicle through two bases of symbeam, side by side:

- direct finite elements (:class:`symbeam.basis.fe.FiniteElementBasis`, Hermite cubics,
  pinned supports at 0, 20 and 40 m);
- modes computed from the finite element eigenproblem
  (:class:`symbeam.basis.fe_modal.FiniteElementModalBasis`), the modal method on a beam
  the analytic modes do not cover.

Checks first: the first two natural frequencies against the closed forms of two equal
spans (the antisymmetric mode is the simply supported span's, beta l = pi; the symmetric
one the propped cantilever's, beta l = 3.9266), and the static deflection under a load at
mid-span of span 1 against 23 P l^3 / (1536 EI). Then one traversal (500 Newmark steps)
per model at 40 m/s: deflections at the mid-spans (10 m, 30 m), bending moment over the
interior support (20 m) and the wheel's contact force, and the convergence of their peaks
in elements (20 to 160) and in modes (4 to 16, from the 160-element eigenproblem).

Run (writes two_span.png and summary.json next to this file, or into --out):

    /tmp/venv/bin/python studies/two_span/run.py
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np
import scipy.sparse.linalg
from scipy.optimize import brentq

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, simulate
from symbeam.basis.fe import FiniteElementBasis, span_supports
from symbeam.basis.fe_modal import FiniteElementModalBasis

SPAN = 20.0  # m, each of the two spans
BEAM = Beam(2 * SPAN, 3.5e10, 0.6, 12000.0)  # concrete-like: E (Pa), I (m^4), m (kg/m)
SUPPORTS = span_supports([SPAN, SPAN])  # pinned at 0, 20, 40 m
WHEEL = 20000.0  # kg: the moving mass; the moving force is its weight
GRAVITY = 9.81
SPEED = 40.0  # m/s
STEPS = 500
POINTS = {"v10": 10.0, "v30": 30.0}  # deflection outputs (m)
SUPPORT_X = 20.0  # bending moment output (m)
ELEMENTS = (20, 40, 80, 160)
MODES = (4, 8, 16)
SHOWN_ELEMENTS, SHOWN_MODES = 40, 8


def elements(n: int) -> FiniteElementBasis:
    return FiniteElementBasis(BEAM, n, supports=SUPPORTS)


def traverse(basis, vehicle) -> dict:
    system = build_system(BEAM, vehicle, Motion(SPEED), basis=basis, gravity=GRAVITY)
    r = simulate(system, steps=STEPS)
    out = {"time": r.time, "moment": r.bending_moment(SUPPORT_X)}
    for name, x in POINTS.items():
        out[name] = r.deflection(x)
    if isinstance(vehicle, MovingMass):
        out["contact"] = r.contact_force() / (WHEEL * GRAVITY)
    return out


def peaks(history: dict) -> dict:
    out = {name: float(np.min(history[name])) for name in POINTS}
    out["moment_min"] = float(np.min(history["moment"]))
    out["moment_max"] = float(np.max(history["moment"]))
    if "contact" in history:
        out["contact_min"] = float(np.min(history["contact"]))
        out["contact_max"] = float(np.max(history["contact"]))
    return out


def checks() -> dict:
    ei, m = BEAM.flexural_rigidity, BEAM.mass_per_length
    propped = brentq(lambda b: np.tan(b) - np.tanh(b), 3.5, 4.5)  # beta l of the clamped-pinned span
    closed = np.array([np.pi, propped]) ** 2 / SPAN**2 * np.sqrt(ei / m)
    fe = elements(160).natural_frequencies(count=2)
    basis = elements(40)
    shapes = _shape_values(basis)
    _, k = basis.numeric_matrices()
    load = WHEEL * GRAVITY
    q = scipy.sparse.linalg.spsolve(k.tocsc(), -load * shapes(SPAN / 2))
    static = float(shapes(SPAN / 2) @ q)
    return {"omega_closed_form": closed.tolist(), "omega_fe160": fe.tolist(),
            "static_mid_span_fe40": static, "static_mid_span_closed_form": -23 * load * SPAN**3 / (1536 * ei)}


def _shape_values(basis):
    import casadi as ca

    from symbeam.basis import BeamSymbols
    s, x = ca.SX.sym("s", 5), ca.SX.sym("x")
    f = ca.Function("u", [x, s], [basis.shapes(x, BeamSymbols(*ca.vertsplit(s)))])
    values = [BEAM.length, BEAM.youngs_modulus, BEAM.second_moment, BEAM.mass_per_length, 0.0]
    return lambda xv: np.array(f(xv, values)).ravel()


def plot(histories: dict, path: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fe, fm = f"FE, {SHOWN_ELEMENTS} elements", f"modes from FE, {SHOWN_MODES} modes"
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5), constrained_layout=True)
    for col, vehicle in enumerate(("force", "mass")):
        ax = axes[0, col]
        a, b = histories[vehicle]["fe"], histories[vehicle]["modal"]
        for name, colour in (("v10", "C0"), ("v30", "C1")):
            ax.plot(a["time"], 1e3 * a[name], color=colour, lw=2.2, alpha=0.55,
                    label=f"{fe}, x = {POINTS[name]:g} m")
            ax.plot(b["time"], 1e3 * b[name], color=colour, ls="--", lw=1.2, label=f"{fm}, x = {POINTS[name]:g} m")
        title = (f"moving force {WHEEL * GRAVITY / 1e3:.1f} kN" if vehicle == "force"
                 else f"moving mass {WHEEL / 1e3:g} t (full model)")
        ax.set_title(f"{title} at {SPEED:g} m/s")
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("mid-span deflection v (mm)")
        ax.axvline(SPAN / SPEED, color="0.6", lw=0.8)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
        ax.grid(alpha=0.3)
    ax = axes[1, 0]
    for vehicle, colour in (("force", "C2"), ("mass", "C3")):
        a, b = histories[vehicle]["fe"], histories[vehicle]["modal"]
        ax.plot(a["time"], a["moment"] / 1e6, color=colour, lw=2.2, alpha=0.55, label=f"{fe}, moving {vehicle}")
        ax.plot(b["time"], b["moment"] / 1e6, color=colour, ls="--", lw=1.2, label=f"{fm}, moving {vehicle}")
    ax.set_title(f"bending moment EI v'' at the interior support (x = {SUPPORT_X:g} m)")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("bending moment (MN m)")
    ax.axvline(SPAN / SPEED, color="0.6", lw=0.8)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.grid(alpha=0.3)
    ax = axes[1, 1]
    a, b = histories["mass"]["fe"], histories["mass"]["modal"]
    ax.plot(a["time"], a["contact"], color="C4", lw=2.2, alpha=0.55, label=fe)
    ax.plot(b["time"], b["contact"], color="C4", ls="--", lw=1.2, label=fm)
    ax.set_title("moving mass: contact force")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("contact force F / (Mw g) (-)")
    ax.axvline(SPAN / SPEED, color="0.6", lw=0.8)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.grid(alpha=0.3)
    fig.suptitle(f"Two-span continuous beam 2 x {SPAN:g} m, EI = {BEAM.flexural_rigidity:.3g} N m^2, "
                 f"m = {BEAM.mass_per_length:g} kg/m\nsolid: direct FE, dashed: modes from FE; "
                 "grey line: wheel over the interior support", fontsize=10)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path(__file__).parent)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    vehicles = {"force": MovingForce(WHEEL * GRAVITY), "mass": MovingMass(WHEEL)}
    fine = elements(max(ELEMENTS))
    summary = {"checks": checks(), "peaks": {}, "shown": {}}
    histories = {}
    for name, vehicle in vehicles.items():
        runs = {f"fe{n}": traverse(elements(n), vehicle) for n in ELEMENTS}
        runs |= {f"modal{k}": traverse(FiniteElementModalBasis(fine, k), vehicle) for k in MODES}
        summary["peaks"][name] = {key: peaks(h) for key, h in runs.items()}
        a, b = runs[f"fe{SHOWN_ELEMENTS}"], runs[f"modal{SHOWN_MODES}"]
        summary["shown"][name] = {
            "max_abs_difference_v10_m": float(np.max(np.abs(a["v10"] - b["v10"]))),
            "max_abs_difference_v30_m": float(np.max(np.abs(a["v30"] - b["v30"]))),
            "max_abs_difference_moment_Nm": float(np.max(np.abs(a["moment"] - b["moment"]))),
            "fe160_vs_modal16_v10_m": float(np.max(np.abs(runs["fe160"]["v10"] - runs["modal16"]["v10"]))),
        }
        if name == "mass":
            summary["shown"][name]["max_abs_difference_contact"] = float(np.max(np.abs(a["contact"] - b["contact"])))
        histories[name] = {"fe": a, "modal": b}
    plot(histories, args.out / "two_span.png")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    c = summary["checks"]
    print("omega (rad/s): closed form", np.round(c["omega_closed_form"], 4), "FE 160", np.round(c["omega_fe160"], 4))
    print(f"static mid-span deflection (m): FE 40 {c['static_mid_span_fe40']:.9e}, "
          f"closed form {c['static_mid_span_closed_form']:.9e}")
    for name in vehicles:
        print(f"moving {name}: peaks (v in m, moment in N m)")
        for key, p in summary["peaks"][name].items():
            print(f"  {key:>8}: " + ", ".join(f"{k} {v:.6g}" for k, v in p.items()))
        print("  shown models:", ", ".join(f"{k} {v:.3g}" for k, v in summary["shown"][name].items()))


if __name__ == "__main__":
    main()
