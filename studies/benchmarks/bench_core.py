"""One traversal of the paper's full-model cantilever, timed side by side (a script, not a test).

Bowe & Mullarkey (2008), Fig. 6b: fixed-free cantilever, L = 7.62 m, E = 2.07e11 Pa,
I = 4.58e-5 m^4, m = 46 kg/m, a 2629 kg wheel with full (local + convective) inertia at a
constant 50.8 m/s, 6 modes, 500 equal steps over the traversal T = L / c = 0.15 s. Per
traversal (one call each, results on the same 501-sample grid):

numpy         a plain NumPy Newmark loop (average acceleration) on the paper's Eq. 20, typed
              in here from ``symbeam.basis.modal.mode_values``, with a dense ``np.linalg.solve``
              per step; its answer is checked against symbeam's (same method: ~1e-14 expected);
numpy-table   the same loop with the mode values of all 500 positions computed before the loop
              (vectorised): what is left is the assembly and the solve. A reference for how
              much of ``numpy`` is the mode evaluation; the ratios use ``numpy``;
solve_ivp     ``scipy.integrate.solve_ivp`` (LSODA, rtol 1e-8, atol 1e-12 in modal coordinates)
              on the ODE x = [q, q'], q'' = M^-1 (f - C q' - K q), with the NumPy Eq. 20 above;
cvodes        CasADi CVODES on the same ODE at the same tolerances
              (``symbeam.integrate.sundials.sundials_function``; own ``ca.integrator`` if absent);
symbeam       ``newmark_function(system, 500)(p)``: the whole traversal in CasADi's virtual
              machine (a Python call with the numeric parameter vector, DM results);
symbeam-step  ``newmark_function(system, 500, layout="step")(p)``: the same step rolled one
              SX call per step, everything evaluated in the step (the layout meant for code
              generation; how the traversal was evaluated before the state-free part was
              split off and evaluated row-wise).

Build: ``build_system`` + ``newmark_function`` (first construction, nothing cached) and
the first call. Every time is a median over rounds in which each method runs in turn (the
machine may be shared), minima beside. Goals (issue 2): symbeam <= 1 ms, >= 10x faster
than numpy, >= 200x faster than solve_ivp.

    /tmp/venv/bin/python studies/benchmarks/bench_core.py            # about 30 s
    /tmp/venv/bin/python studies/benchmarks/bench_core.py --quick    # a few seconds
"""

from __future__ import annotations

import argparse
import platform
import time

import casadi as ca
import numpy as np
import scipy
from scipy.integrate import solve_ivp

from symbeam import Beam, Motion, MovingMass, build_system
from symbeam.basis.modal import characteristic_roots, mode_values
from symbeam.integrate.newmark import newmark_function, split_step, step_function

LENGTH, YOUNGS, SECOND, MASS_PER_LENGTH = 7.62, 2.07e11, 4.58e-5, 46.0  # m, Pa, m^4, kg/m
WHEEL, SPEED, GRAVITY = 2629.0, 50.8, 9.81  # kg, m/s, m/s^2
SUPPORTS, MODES, STEPS = "fixed-free", 6, 500
RTOL, ATOL = 1e-8, 1e-12
ON_BEAM = 1e-9  # relative tolerance of "the wheel is on the beam", as in symbeam.coupling


def cantilever():
    beam = Beam(LENGTH, YOUNGS, SECOND, MASS_PER_LENGTH, SUPPORTS)
    return build_system(beam, MovingMass(WHEEL, "full"), Motion(SPEED), modes=MODES)


# -- NumPy: the paper's Eq. 20 ---------------------------------------------------------------
BETAS = characteristic_roots(SUPPORTS, MODES)
M_S = MASS_PER_LENGTH * LENGTH * np.eye(MODES)
K_S = np.diag(YOUNGS * SECOND * LENGTH * (BETAS / LENGTH) ** 4)
ZERO = np.zeros((MODES, MODES))


def eq20(phi, d1, d2):
    """(M, C, K, f) of Eq. 20 for the mode values phi, phi' (1/m), phi'' (1/m^2) at the wheel."""
    return (M_S + WHEEL * np.outer(phi, phi), 2 * WHEEL * SPEED * np.outer(phi, d1),
            K_S + WHEEL * SPEED**2 * np.outer(phi, d2), -WHEEL * GRAVITY * phi)


def matrices(t: float):
    """Eq. 20 at time t (s), mode values from ``mode_values`` at the wheel's position."""
    x = SPEED * t
    if not -ON_BEAM * LENGTH <= x <= LENGTH * (1 + ON_BEAM):
        return M_S, ZERO, K_S, np.zeros(MODES)
    xi = x / LENGTH
    return eq20(mode_values(SUPPORTS, MODES, xi), mode_values(SUPPORTS, MODES, xi, 1) / LENGTH,
                mode_values(SUPPORTS, MODES, xi, 2) / LENGTH**2)


def numpy_newmark(tabulated: bool = False, beta: float = 0.25, gamma: float = 0.5) -> np.ndarray:
    """Plain Newmark loop: the (3 n x steps + 1) history [q; q'; q''] on t_k = k T / steps."""
    h = LENGTH / SPEED / STEPS
    if tabulated:  # every position is on the beam (the last at x = L)
        xi = SPEED * h * np.arange(STEPS + 1) / LENGTH
        table = [mode_values(SUPPORTS, MODES, xi, k) / LENGTH**k for k in range(3)]
        mats = lambda k: eq20(table[0][k], table[1][k], table[2][k])  # noqa: E731
    else:
        mats = lambda k: matrices(k * h)  # noqa: E731
    d, v = np.zeros(MODES), np.zeros(MODES)
    m, c, kk, f = mats(0)
    a = np.linalg.solve(m, f - c @ v - kk @ d)
    out = np.empty((3 * MODES, STEPS + 1))
    out[:, 0] = np.concatenate([d, v, a])
    for k in range(1, STEPS + 1):
        d_pred = d + h * v + h * h * (0.5 - beta) * a
        v_pred = v + h * (1 - gamma) * a
        m, c, kk, f = mats(k)
        a = np.linalg.solve(m + gamma * h * c + beta * h * h * kk, f - c @ v_pred - kk @ d_pred)
        d = d_pred + beta * h * h * a
        v = v_pred + gamma * h * a
        out[:, k] = np.concatenate([d, v, a])
    return out


def ode_rhs(t: float, x: np.ndarray) -> np.ndarray:
    m, c, kk, f = matrices(t)
    q, qd = x[:MODES], x[MODES:]
    return np.concatenate([qd, np.linalg.solve(m, f - c @ qd - kk @ q)])


def scipy_lsoda():
    grid = LENGTH / SPEED / STEPS * np.arange(STEPS + 1)
    return solve_ivp(ode_rhs, (0.0, grid[-1]), np.zeros(2 * MODES), method="LSODA", t_eval=grid,
                     rtol=RTOL, atol=ATOL)


# -- CasADi CVODES ---------------------------------------------------------------------------
def cvodes_function(system) -> tuple[ca.Function, str]:
    """p -> q history (n x steps + 1) by CVODES, and where it comes from."""
    try:
        from symbeam.integrate.sundials import restart_times, sundials_function
    except ImportError:
        pass
    else:
        f = sundials_function(system, "cvodes", STEPS, rtol=RTOL, atol=ATOL,
                              restarts=restart_times(system, system.defaults))
        p = ca.MX.sym("p", system.p.shape[0])
        return ca.Function("cvodes_q", [p], [f(p)[1]]), "symbeam.integrate.sundials"
    n = system.n_dof
    t, x, p = ca.MX.sym("t"), ca.MX.sym("x", 2 * n), ca.MX.sym("p", system.p.shape[0])
    m, c, k, f = system.matrices(t, p)
    qdd = ca.solve(m, f - c @ x[n:] - k @ x[:n], "lapacklu")
    grid = list(LENGTH / SPEED / STEPS * np.arange(1, STEPS + 1))
    integrator = ca.integrator("cvodes", "cvodes", {"t": t, "x": x, "p": p, "ode": ca.vertcat(x[n:], qdd)},
                               0.0, grid, {"reltol": RTOL, "abstol": ATOL})
    xf = integrator(x0=ca.MX.zeros(2 * n), p=p)["xf"]
    return ca.Function("cvodes_q", [p], [ca.horzcat(ca.MX.zeros(n), xf[:n, :])]), "ca.integrator (own)"


# -- timing ----------------------------------------------------------------------------------
def rounds(methods: dict, repeats: dict, n_rounds: int) -> dict:
    """Per-call seconds of each method over ``n_rounds`` rounds, each method in turn per round."""
    times = {name: [] for name in methods}
    for _ in range(n_rounds):
        for name, fn in methods.items():
            for _ in range(repeats[name]):
                start = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - start)
    return times


def relative(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a fast smoke run (few repeats)")
    args = parser.parse_args()
    n_rounds = 2 if args.quick else 5
    print(f"casadi {ca.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"Python {platform.python_version()}, {platform.machine()}")
    print(f"case: {SUPPORTS} cantilever, full moving mass {WHEEL:g} kg at {SPEED:g} m/s, "
          f"{MODES} modes, {STEPS} Newmark steps\n")

    # build: build_system + newmark_function (nothing cached), first call
    builds = []
    for _ in range(1 if args.quick else 3):
        start = time.perf_counter()
        system = cantilever()
        built = time.perf_counter()
        traversal = newmark_function(system, STEPS)
        constructed = time.perf_counter()
        traversal(system.defaults)
        builds.append((built - start, constructed - built, time.perf_counter() - constructed))
    p = system.defaults
    build_system_s, construct_s, first_s = np.median(np.array(builds), axis=0)

    step = step_function(system)
    table, core = split_step(step)
    cvodes, cvodes_source = cvodes_function(system)
    rolled = newmark_function(system, STEPS, layout="step")

    # answers
    _, q, qd, qdd = (np.asarray(o) for o in traversal(p))
    ours = np.vstack([q, qd, qdd])
    plain = numpy_newmark()
    tab = numpy_newmark(tabulated=True)
    lsoda = scipy_lsoda()
    if lsoda.status != 0:
        raise RuntimeError(f"solve_ivp failed: {lsoda.message}")
    q_cvodes = np.asarray(cvodes(p))
    n = MODES
    if relative(np.asarray(rolled(p)[1]), q) > 1e-13:
        raise RuntimeError("the two layouts of newmark_function differ")
    print("answers (max |difference| / max |value|, per quantity):")
    for name, other in (("numpy", plain), ("numpy-table", tab)):
        errors = [relative(other[i * n:(i + 1) * n], ours[i * n:(i + 1) * n]) for i in range(3)]
        print(f"  {name:12s} vs symbeam Newmark: q {errors[0]:.1e}, q' {errors[1]:.1e}, q'' {errors[2]:.1e}"
              f"  (same method; goal ~1e-10)")
        if max(errors) > 1e-10:
            raise RuntimeError(f"{name} differs from symbeam's Newmark by {max(errors):.2e}")
    print(f"  solve_ivp    vs cvodes: q {relative(lsoda.y[:n], q_cvodes):.1e} (both rtol {RTOL:g})"
          f"; LSODA used {lsoda.nfev} right-hand sides")
    print(f"  cvodes       vs symbeam Newmark: q {relative(q_cvodes, q):.1e} (Newmark's own error, 500 steps)\n")

    methods = {
        "numpy": numpy_newmark,
        "numpy-table": lambda: numpy_newmark(tabulated=True),
        "solve_ivp": scipy_lsoda,
        "cvodes": lambda: cvodes(p),
        "symbeam": lambda: traversal(p),
        "symbeam-step": lambda: rolled(p),
    }
    repeats = ({"numpy": 2, "numpy-table": 2, "solve_ivp": 1, "cvodes": 2, "symbeam": 50, "symbeam-step": 20}
               if args.quick else
               {"numpy": 4, "numpy-table": 4, "solve_ivp": 2, "cvodes": 10, "symbeam": 200, "symbeam-step": 50})
    times = rounds(methods, repeats, n_rounds)
    median = {k: float(np.median(v)) for k, v in times.items()}
    low = {k: float(np.min(v)) for k, v in times.items()}

    print(f"one traversal, median (min) over {n_rounds} rounds:")
    notes = {"numpy": "mode_values per step, np.linalg.solve",
             "numpy-table": "mode values before the loop (reference only)",
             "solve_ivp": f"LSODA rtol {RTOL:g} atol {ATOL:g}",
             "cvodes": f"{cvodes_source}, rtol {RTOL:g} atol {ATOL:g}",
             "symbeam": "newmark_function(...)(p), CasADi VM",
             "symbeam-step": "layout='step': one SX call per step"}
    for name in methods:
        print(f"  {name:12s} {median[name] * 1e3:10.3f} ms  ({low[name] * 1e3:9.3f} ms)  "
              f"{median[name] / median['symbeam']:8.1f} x symbeam   {notes[name]}")
    ratio_np = median["numpy"] / median["symbeam"]
    ratio_ivp = median["solve_ivp"] / median["symbeam"]
    print("\ngoals (issue 2):")
    print(f"  symbeam per traversal  {median['symbeam'] * 1e3:.3f} ms  (goal <= 1 ms: "
          f"{'met' if median['symbeam'] <= 1e-3 else 'NOT met'})")
    print(f"  numpy / symbeam        {ratio_np:.1f}  (goal >= 10: {'met' if ratio_np >= 10 else 'NOT met'})")
    print(f"  solve_ivp / symbeam    {ratio_ivp:.0f}  (goal >= 200: {'met' if ratio_ivp >= 200 else 'NOT met'})")
    print(f"  cvodes / symbeam       {median['cvodes'] / median['symbeam']:.0f}")

    print("\nbuild (median of", len(builds), "fresh builds):")
    print(f"  build_system          {build_system_s * 1e3:8.1f} ms")
    print(f"  newmark_function      {construct_s * 1e3:8.1f} ms")
    print(f"  first call            {first_s * 1e3:8.1f} ms")
    print(f"  total                 {(build_system_s + construct_s + first_s) * 1e3:8.1f} ms")
    print("\nSX instructions per step:")
    print(f"  step_function (the whole step, after CSE)   {step.n_instructions()}")
    print(f"  state-free part (evaluated row-wise)        {table.n_instructions()}  "
          f"({table.nnz_out(0)} time-varying and {table.nnz_out(1)} constant values out)")
    print(f"  state recursion (in mapaccum)               {core.n_instructions()}")


if __name__ == "__main__":
    main()
