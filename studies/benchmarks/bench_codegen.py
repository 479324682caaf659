"""Speed of the code-generated traversal, side by side in one run (a script, not a test).

The generated code tabulates the mode shapes at the wheel (symbeam.integrate.tabulated,
codegen's default at constant speed); one row times the same traversal with the shapes
evaluated at every step (``tabulate=False``) for comparison.

The paper's full fixed-free cantilever (Bowe & Mullarkey 2008, Fig. 6b): L = 7.62 m,
E = 2.07e11 Pa, I = 4.58e-5 m^4, m = 46 kg/m, a 2629 kg wheel with full (local +
convective) inertia at 50.8 m/s, 6 modes, 500 Newmark steps; output: the free-end
deflection history. Per traversal:

1. a plain NumPy Newmark loop on the paper's Eq. 20 (written here, dense 6 x 6 solve);
2. CasADi's virtual machine (symbeam.codegen.response_function, uncompiled);
3. the compiled library called from Python (f(p), and through f.buffer(), which leaves out
   the conversion of arguments and results);
4. the standalone executable, timed inside one process run (--repeat N).

Then a compiled 2000-speed sweep (peak deflections), the cost against modes (6 .. 96) and
steps, build + code generation + compilation times for 6, 12, 24 modes, and the instruction
counts of the generated functions. "stepped" is what ``symbeam.codegen.compiled_traversal``
and ``compiled_sweep`` return for a tabulated case: a C loop (codegen_stepper.c) over the
generated step functions, here (a linear vehicle) the per-mode kernels of the reduced step
(symbeam.integrate.reduced) rolled over the modes; "full step" the same loop over the full
step's unrolled pieces; "response Function" is the same traversal as one CasADi Function
(mapaccum), compiled: the numbers agree to rounding. Every figure is a median of repeated batches; the machine may be
shared, so minima are printed too. Goals from issue 6 are printed beside the figures.

Usage::

    /tmp/venv/bin/python studies/benchmarks/bench_codegen.py            # everything (minutes)
    /tmp/venv/bin/python studies/benchmarks/bench_codegen.py --quick    # fewer sizes, shorter batches
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from symbeam import Beam, Motion, MovingMass, build_system, codegen
from symbeam.basis.modal import mode_values
from symbeam.integrate.newmark import newmark_function, step_function

LENGTH, YOUNGS, SECOND, MASS_PER_LENGTH = 7.62, 2.07e11, 4.58e-5, 46.0
WHEEL, SPEED, GRAVITY = 2629.0, 50.8, 9.81
TIP = (LENGTH,)


def cantilever(modes: int):
    beam = Beam(LENGTH, YOUNGS, SECOND, MASS_PER_LENGTH, "fixed-free")
    return build_system(beam, MovingMass(WHEEL, "full"), Motion(SPEED), modes=modes)


def hertzian(modes: int):
    """A sprung wheel on a Hertzian contact spring that may lose contact (nonlinear: Newton in each step)."""
    from symbeam.vehicles import SprungWheel
    beam = Beam(LENGTH, YOUNGS, SECOND, MASS_PER_LENGTH, "pinned-pinned")
    wheel = SprungWheel(WHEEL, "hertz", hertz_coefficient=1e11, separation=True)
    return build_system(beam, wheel, Motion(SPEED), modes=modes)


def per_call(fn, budget: float) -> tuple[float, float]:
    """(median, min) seconds per call of fn() over 5 batches of about budget / 5 seconds each."""
    fn()
    start = time.perf_counter()
    fn()
    once = max(time.perf_counter() - start, 1e-7)
    n = max(1, int(budget / 5 / once))
    times = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        times.append((time.perf_counter() - start) / n)
    return float(np.median(times)), float(np.min(times))


def us(t: float) -> str:
    return f"{t * 1e6:10.1f} us"


def numpy_traversal(modes: int, steps: int, beta: float = 0.25, gamma: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """A plain Newmark loop on the paper's Eq. 20 (full moving mass, constant speed): (time, tip deflection)."""
    from symbeam.basis.modal import characteristic_roots
    betas = characteristic_roots("fixed-free", modes)
    ei = YOUNGS * SECOND
    m_s = MASS_PER_LENGTH * LENGTH * np.eye(modes)
    k_s = np.diag(ei * LENGTH * (betas / LENGTH) ** 4)
    h = LENGTH / SPEED / steps
    tip = mode_values("fixed-free", modes, 1.0)

    def matrices(t):
        x = SPEED * t
        if not -1e-9 * LENGTH <= x <= LENGTH * (1 + 1e-9):
            return m_s, np.zeros((modes, modes)), k_s, np.zeros(modes)
        xi = np.array(x / LENGTH)
        phi = mode_values("fixed-free", modes, xi)
        d1 = mode_values("fixed-free", modes, xi, 1) / LENGTH
        d2 = mode_values("fixed-free", modes, xi, 2) / LENGTH**2
        return (m_s + WHEEL * np.outer(phi, phi), 2 * WHEEL * SPEED * np.outer(phi, d1),
                k_s + WHEEL * SPEED**2 * np.outer(phi, d2), -WHEEL * GRAVITY * phi)

    d, v = np.zeros(modes), np.zeros(modes)
    m, _, _, f = matrices(0.0)
    a = np.linalg.solve(m, f)
    out = np.empty(steps + 1)
    out[0] = 0.0
    for k in range(1, steps + 1):
        t = k * h
        d_pred = d + h * v + h * h * (0.5 - beta) * a
        v_pred = v + h * (1 - gamma) * a
        m, c, kk, f = matrices(t)
        a = np.linalg.solve(m + gamma * h * c + beta * h * h * kk, f - c @ v_pred - kk @ d_pred)
        d = d_pred + beta * h * h * a
        v = v_pred + gamma * h * a
        out[k] = tip @ d
    return h * np.arange(steps + 1), out


def buffered(f: ca.Function, *args: np.ndarray):
    """A zero-copy caller of f(*args) (casadi's Function.buffer), arguments dense.

    The buffer holds raw pointers to the arrays: the returned closure keeps them (and the
    buffer) alive for as long as it is used.
    """
    buf, trigger = f.buffer()
    arg = [np.ascontiguousarray(np.asarray(a, dtype=float).ravel(order="F")) for a in args]
    outs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
    for i, a in enumerate(arg):
        buf.set_arg(i, memoryview(a))
    for i, o in enumerate(outs):
        buf.set_res(i, memoryview(o))
    keep = (buf, arg, outs)

    def call():
        trigger()
        return keep[2]
    return call


def rel_error(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def compile_timed(f: ca.Function, flags) -> tuple[ca.Function, float, float, float, int]:
    """(compiled, generation s, compilation wall s, compiler CPU s, C bytes), in a fresh cache."""
    with tempfile.TemporaryDirectory() as cache:
        start = time.perf_counter()
        source, _ = codegen._generate([f], Path(cache), f.name())
        generated = time.perf_counter() - start
        size = source.stat().st_size
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        compiled = codegen.compile_function(f, cache_dir=cache, flags=flags)
        wall = time.perf_counter() - start
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime)
    return compiled, generated, wall, cpu, size


def split_parts(system, steps: int):
    """The step split into its state-free table and its recursion (newmark.split_step), compiled apart.

    Returns (table_map, chain, width) or None if newmark has no ``split_step``: ``table_map``:
    (times, h, p) -> G, the ``width`` state-free values of every step (the mode values at the
    wheel among them); ``chain``: (z0, G) -> tip deflection history after t = 0, the recursion
    alone, one step per mapaccum call. ``chain`` with G given is what a traversal costs when
    the state-free part is tabulated and passed in as an input.
    """
    from symbeam.integrate import newmark
    if not hasattr(newmark, "split_step"):
        return None
    n = system.n_dof
    table, core = newmark.split_step(step_function(system))
    qs = ca.SX.sym("q", n)
    tip = ca.Function("tip", [system.p], [ca.jacobian(system.field(LENGTH, qs, system.p)[0], qs)])(system.defaults)
    z0 = ca.MX.sym("z0", 3 * n)
    # the core is (z, g_1, .., g_k) -> z1 with (g_1, .., g_k) the table's outputs
    tables = [ca.MX.sym(f"G{i}", table.size1_out(i), steps) for i in range(table.n_out())]
    zs = core.mapaccum("chain_steps", steps)(z0, *tables)
    chain = ca.Function("chain", [z0, *tables], [ca.DM(tip) @ zs[:n, :]])
    times, h, pp = ca.MX.sym("t", 1, steps), ca.MX.sym("h"), ca.MX.sym("p", system.p.shape[0])
    table_map = ca.Function("table_map", [times, h, pp], table.map(steps)(times, h, pp))
    return table_map, chain, sum(table.size1_out(i) for i in range(table.n_out()))


def op_histogram(f: ca.Function) -> collections.Counter:
    names = {getattr(ca, k): k[3:].lower() for k in dir(ca) if k.startswith("OP_")}
    return collections.Counter(names.get(f.instruction_id(k), "?") for k in range(f.n_instructions()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer sizes, shorter batches")
    ap.add_argument("--budget", type=float, default=None, help="seconds per timing (default 2, quick 0.5)")
    ap.add_argument("--max-modes", type=int, default=96, help="largest mode count in the modes sweep")
    args = ap.parse_args()
    budget = args.budget or (0.5 if args.quick else 2.0)
    flags = codegen.DEFAULT_FLAGS
    if codegen.find_compiler() is None:
        sys.exit("no C compiler found: nothing to benchmark")
    print(f"casadi {ca.__version__}, compiler {codegen.find_compiler()}, flags {' '.join(flags)}, "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    steps, modes = 500, 6
    system = cantilever(modes)
    p = system.defaults

    # -- 1. side by side: per traversal -----------------------------------------------------------
    print(f"\n== per traversal: fixed-free cantilever, full moving mass, {modes} modes, {steps} steps ==")
    # the code generated (layout "step", codegen's default) and, for the VM rows, the VM's fastest layout
    vm = codegen.response_function(system, steps, TIP, outputs=("time", "deflection"))
    vm_csv = codegen.response_function(system, steps, TIP)  # all response.csv outputs (what the program writes)
    vm_split = codegen.response_function(system, steps, TIP, outputs=("time", "deflection"), layout="split")
    vm_csv_split = codegen.response_function(system, steps, TIP, layout="split")
    t_np, v_np = numpy_traversal(modes, steps)
    reference = np.asarray(vm(p)[1]).ravel()
    print(f"NumPy loop vs VM: max |difference| / max |v| = {rel_error(v_np, reference):.1e} (Woodbury vs dense solve)")
    rows = []
    rows.append(("NumPy loop (Eq. 20, dense solve)", *per_call(lambda: numpy_traversal(modes, steps), budget)))
    print(f"layout 'split' vs 'step' in the VM: max relative difference {rel_error(vm_split(p)[1], vm(p)[1]):.1e}")
    rows.append(("CasADi VM (layout split), time + deflection", *per_call(lambda: vm_split(p), budget)))
    rows.append(("CasADi VM (layout split), all CSV outputs", *per_call(lambda: vm_csv_split(p), budget)))
    # the same traversal with the mode shapes evaluated at every step (what codegen did before tabulation,
    # and still does for accelerating vehicles, finite elements, offsets and irregular tracks)
    evaluated = codegen.response_function(system, steps, TIP, outputs=("time", "deflection"), tabulate=False)
    print(f"tabulated vs evaluated shapes (VM): max relative difference "
          f"{rel_error(vm(p)[1], evaluated(p)[1]):.1e} (tip deflection)")
    # what symbeam.codegen.compiled_traversal returns: the stepped loop (codegen_stepper.c) for this case
    with tempfile.TemporaryDirectory() as cache:
        start = time.perf_counter()
        fast = codegen.compiled_traversal(system, steps, TIP, outputs=("time", "deflection"), cache_dir=cache)
        fast_build = time.perf_counter() - start
    fast_csv = codegen.compiled_traversal(system, steps, TIP)
    lib, gen_s, wall_s, cpu_s, size = compile_timed(vm, flags)  # the response Function itself (mapaccum)
    lib_csv = codegen.compile_function(vm_csv, flags=flags)
    lib_evaluated = codegen.compile_function(evaluated, flags=flags)
    print(f"compiled vs VM: max relative difference {rel_error(np.asarray(fast(p)[1]), reference):.1e} (stepped, "
          f"time + deflection), {max(rel_error(a, b) for a, b in zip(fast_csv(p), vm_csv(p))):.1e} (stepped, CSV "
          f"outputs), {rel_error(np.asarray(lib(p)[1]), reference):.1e} (response Function)")
    rows.append(("compiled (stepped), time + deflection, f(p)", *per_call(lambda: fast(p), budget)))
    rows.append(("compiled (stepped), time + deflection, f.buffer()", *per_call(buffered(fast, p), budget)))
    rows.append(("compiled (stepped), all CSV outputs, f(p)", *per_call(lambda: fast_csv(p), budget)))
    rows.append(("compiled (stepped), all CSV outputs, f.buffer()", *per_call(buffered(fast_csv, p), budget)))
    rows.append(("compiled response Function, time + defl., f.buffer()", *per_call(buffered(lib, p), budget)))
    rows.append(("compiled response Function, all CSV, f.buffer()", *per_call(buffered(lib_csv, p), budget)))
    rows.append(("compiled, shapes evaluated, time + defl., f.buffer()", *per_call(buffered(lib_evaluated, p), budget)))
    with tempfile.TemporaryDirectory() as folder:
        paths = codegen.write_standalone(system, folder, steps=steps, points=TIP, flags=flags)
        out = subprocess.run([str(paths["executable"])], capture_output=True, text=True, check=True).stdout
        table = np.loadtxt(out.splitlines()[1:], delimiter=",")
        print(f"program vs VM: max relative difference {rel_error(table[:, 2], reference):.1e} (tip deflection)")
        repeat = max(100, int(budget / 5 / max(rows[4][2], 1e-6)))
        times = []
        for _ in range(5):
            r = subprocess.run([str(paths["executable"]), "--repeat", str(repeat), "--out", os.devnull],
                               capture_output=True, text=True, check=True)
            times.append(float(re.search(r"([0-9.]+) us per traversal", r.stderr).group(1)) * 1e-6)
        rows.append((f"standalone, all CSV outputs (--repeat {repeat})", float(np.median(times)), float(np.min(times))))
        # the same program evaluating the library's response function (CasADi's mapaccum) instead of its own loop
        subprocess.run(["cc", *flags, "-DSB_NO_STEPPED", "traversal_main.c", "traversal.o", "-o", "plain", "-lm"],
                       cwd=folder, check=True)
        times = []
        for _ in range(5):
            r = subprocess.run([str(Path(folder) / "plain"), "--repeat", str(repeat), "--out", os.devnull],
                               capture_output=True, text=True, check=True)
            times.append(float(re.search(r"([0-9.]+) us per traversal", r.stderr).group(1)) * 1e-6)
        rows.append(("standalone, -DSB_NO_STEPPED (response function)", float(np.median(times)),
                     float(np.min(times))))
    base = rows[1][1]
    print(f"{'':54s} {'median':>13s} {'min':>13s}  {'VM / this':>9s}")
    for name, med, low in rows:
        print(f"{name:54s} {us(med)}    {us(low)}  {base / med:9.1f}")
    print("goals: compiled from Python <= 50 us, standalone <= 25 us")
    print(f"stepped library: build + code generation + compilation {fast_build:.2f} s; response Function: code "
          f"generation {gen_s:.2f} s + compilation {wall_s:.2f} s wall ({cpu_s:.2f} s compiler CPU), "
          f"{size / 1e3:.0f} kB of C")

    # -- 2. a compiled 2000-speed sweep -------------------------------------------------------------
    count = 2000
    print(f"\n== {count}-speed sweep (5 .. 60 m/s), peak tip deflections, compiled ==")
    speeds = np.linspace(5.0, 60.0, count)
    columns = np.column_stack([system.parameters(speed=c) for c in speeds])
    start = time.perf_counter()
    sweep = codegen.compiled_sweep(system, steps, TIP, count, flags=flags)
    print(f"build + codegen + compile (or cache load): {time.perf_counter() - start:.1f} s")
    med, low = per_call(lambda: sweep(columns), max(budget, 3.0))
    lows = np.asarray(sweep(columns)[0]).ravel()
    check = [int(i) for i in np.linspace(0, count - 1, 5)]
    err = max(abs(lows[i] - float(np.min(np.asarray(vm(columns[:, i])[1])))) / abs(lows[i]) for i in check)
    print(f"sweep: median {med * 1e3:.1f} ms, min {low * 1e3:.1f} ms ({med / count * 1e6:.1f} us per speed); "
          f"goal <= 60 ms. Spot check against the VM at 5 speeds: max relative difference {err:.1e}")
    print(f"VM estimate for the sweep: {count} x {rows[1][1] * 1e3:.2f} ms = {count * rows[1][1]:.1f} s")

    # -- 3. cost against modes and steps --------------------------------------------------------------
    mode_list = [m for m in ((6, 12, 24) if args.quick else (6, 12, 24, 48, 96)) if m <= args.max_modes]
    print(f"\n== cost against modes ({steps} steps), time + tip deflection, f.buffer(); build per size "
          "(fresh cache) ==")
    print("stepped: the loop over the reduced step's per-mode kernels; full step: the same loop over the full "
          "step's unrolled pieces (fast_functions(reduce=False))")
    print(f"{'modes':>5s} {'stepped':>13s} {'(min)':>13s} {'build':>7s} {'full step':>13s} {'build':>7s} "
          f"{'response Function':>18s} {'compile':>8s}")
    per_mode, per_mode_full, per_mode_mx = {}, {}, {}
    for m in mode_list:
        s_m = cantilever(m)
        with tempfile.TemporaryDirectory() as cache:
            start = time.perf_counter()
            stepped = codegen.compiled_traversal(s_m, steps, TIP, outputs=("time", "deflection"), cache_dir=cache)
            build = time.perf_counter() - start
            start = time.perf_counter()
            full = codegen.fast_functions(s_m, steps, TIP, outputs=("time", "deflection"), reduce=False,
                                          cache_dir=cache)[0]
            build_full = time.perf_counter() - start
        med, low = per_call(buffered(stepped, s_m.defaults), budget)
        med_full, _ = per_call(buffered(full, s_m.defaults), budget)
        f = codegen.response_function(s_m, steps, TIP, outputs=("time", "deflection"))
        compiled, g, w, c, size = compile_timed(f, flags)
        med_mx, _ = per_call(buffered(compiled, s_m.defaults), budget)
        per_mode[m], per_mode_full[m], per_mode_mx[m] = med, med_full, med_mx
        print(f"{m:5d} {us(med)}    {us(low)} {build:6.2f}s {us(med_full)} {build_full:6.2f}s {us(med_mx):>18s} "
              f"{w:7.2f}s", flush=True)
    if 12 in per_mode and max(per_mode) > 12:
        top = max(per_mode)
        print(f"time({top}) / time(12) = {per_mode[top] / per_mode[12]:.1f} stepped, "
              f"{per_mode_full[top] / per_mode_full[12]:.1f} full step, "
              f"{per_mode_mx[top] / per_mode_mx[12]:.1f} response Function (goal <= 10 for 96 / 12; "
              f"linear would be {top / 12:.0f})")
    print(f"\n== cost against steps ({modes} modes), stepped, time + tip deflection, f.buffer() ==")
    step_list = (250, 500, 1000) if args.quick else (250, 500, 1000, 2000)
    for n in step_list:
        f = codegen.compiled_traversal(system, n, TIP, outputs=("time", "deflection"))
        med, low = per_call(buffered(f, p), budget)
        print(f"{n:5d} steps {us(med)} median {us(low)} min  ({med / n * 1e9:.0f} ns per step)", flush=True)

    # -- 3b. nonlinear contact: the reduced step's Newton iterations on the forces alone ---------------
    print("\n== a Hertzian wheel that may separate (pinned-pinned, sprung 2629 kg, C_H = 1e11), time + "
          "mid-span deflection, f.buffer(): reduced step against the full step ==")
    for m in [m for m in ((6, 24) if args.quick else (6, 24, 96)) if m <= args.max_modes]:
        s_h = hertzian(m)
        with tempfile.TemporaryDirectory() as cache:
            times = {}
            for reduce in (True, False):
                f = codegen.fast_functions(s_h, steps, (LENGTH / 2,), outputs=("time", "deflection"), reduce=reduce,
                                           cache_dir=cache)[0]
                times[reduce] = per_call(buffered(f, s_h.defaults), budget)[0]
        print(f"{m:3d} modes: reduced {us(times[True])}, full step {us(times[False])} "
              f"({times[False] / times[True]:.1f} x)", flush=True)

    # -- 4. code generation + compilation for 6, 12, 24 modes ---------------------------------------
    print("\n== build + code generation + compilation (fresh cache), 500 steps ==")
    for m in (6, 12, 24):
        times = {}
        for kind in ("traversal", "sweep"):
            with tempfile.TemporaryDirectory() as cache:
                start = time.perf_counter()
                if kind == "traversal":
                    codegen.compiled_traversal(cantilever(m), steps, TIP, cache_dir=cache)
                else:
                    codegen.compiled_sweep(cantilever(m), steps, TIP, 2000, cache_dir=cache)
                times[kind] = time.perf_counter() - start
        start = time.perf_counter()
        f = codegen.response_function(cantilever(m), steps, TIP, outputs=("time", "deflection"))
        built = time.perf_counter() - start
        _, g, w, c, size = compile_timed(f, flags)
        print(f"{m:3d} modes: stepped traversal {times['traversal']:.2f} s, stepped 2000-speed sweep "
              f"{times['sweep']:.2f} s; response Function {built + g + w:.2f} s (build {built:.2f}, codegen {g:.2f}, "
              f"compile {w:.2f} s); goal < 2 s", flush=True)

    # -- 5. what the generated code is made of --------------------------------------------------------
    print(f"\n== instructions of the generated functions ({modes} modes, {steps} steps) ==")
    for g in [vm, *vm.find_functions()]:
        line = f"{g.name():36s} {g.class_name():14s} {g.n_instructions():7d} instructions"
        if g.class_name() == "SXFunction":
            ops = op_histogram(g)
            transcendental = sum(ops[k] for k in ("sin", "cos", "exp", "log", "sqrt", "pow", "tan"))
            arithmetic = sum(ops[k] for k in ("add", "sub", "mul", "div", "neg", "sq", "twice", "inv", "fmin",
                                               "fmax", "if_else_zero"))
            line += f"  ({arithmetic} arithmetic, {transcendental} sin/cos/exp/sqrt)"
        print(line)
    step = step_function(system)
    ops = op_histogram(step)
    print(f"one step (step_function): {step.n_instructions()} instructions, of which sin {ops['sin']}, "
          f"cos {ops['cos']}, exp {ops['exp']}; mul {ops['mul']}, add {ops['add']}, sub {ops['sub']}, "
          f"div {ops['div']}")

    # -- 6. newmark_function's two layouts ---------------------------------------------------------------
    print("\n== layout='split' (the VM's default) against layout='step' (codegen's default), compiled ==")
    for m in ((6, 24) if args.quick else (6, 24, 96)):
        if m > args.max_modes:
            continue
        s = cantilever(m)
        for layout in ("step", "split"):
            f = codegen.response_function(s, steps, TIP, outputs=("time", "deflection"), layout=layout)
            compiled, g, w, c, size = compile_timed(f, flags)
            med, low = per_call(buffered(compiled, s.defaults), budget)
            vm_med, _ = per_call(lambda f=f, s=s: f(s.defaults), budget / 2)
            print(f"{m:3d} modes, {layout:5s}: compiled {us(med)} median {us(low)} min; VM {us(vm_med)}; "
                  f"codegen {g:.2f} s + compile {w:.2f} s ({c:.2f} s CPU), {size / 1e3:.0f} kB", flush=True)

    # -- 7. where the time goes: the state-free table against the recursion ----------------------------
    parts = split_parts(system, steps)
    if parts is None:
        print("\n(newmark.split_step not available: no table / recursion split)")
        return
    table_map, chain, width = parts
    print(f"\n== the step split (newmark.split_step): state-free table ({width} values per step) and recursion, "
          f"{modes} modes, {steps} steps, compiled ==")
    t, _, _, qdd = (np.asarray(o) for o in newmark_function(system, steps)(p))
    h = float(t[0, 1])
    times = h * np.arange(1, steps + 1)[None, :]
    table_c = codegen.compile_function(table_map, flags=flags)
    chain_c, g, w, c, size = compile_timed(chain, flags)
    tables = table_c(times, h, p)
    tables = [np.asarray(g) for g in (tables if isinstance(tables, (list, tuple)) else [tables])]
    z0 = np.concatenate([np.zeros(2 * modes), qdd[:, 0]])
    error = rel_error(np.asarray(chain_c(z0, *tables)).ravel()[:steps], reference[1:])
    med_t, low_t = per_call(buffered(table_c, times, np.array([h]), p), budget)
    med_c, low_c = per_call(buffered(chain_c, z0, *tables), budget)
    print(f"table (sin/cos/exp of the mode shapes at the wheel, axle rows): {us(med_t)} median {us(low_t)} min")
    print(f"recursion alone, table given as an input:                      {us(med_c)} median {us(low_c)} min "
          f"({med_c / steps * 1e9:.0f} ns per step; codegen {g:.2f} s + compile {w:.2f} s; "
          f"vs VM {error:.1e})")


if __name__ == "__main__":
    main()
