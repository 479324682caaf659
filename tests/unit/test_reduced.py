"""The tabulated step in reduced coordinates (symbeam.integrate.reduced).

Checked against the full step (the Newmark step of the full system's AD equations, with the
shapes tabulated: symbeam.integrate.tabulated._hoisted), for every vehicle type (the Hertzian
wheel that separates with Newton's iterations), on the three supports, with free vibration after
the exit; the model's identity check must catch a wrong coupling; what cannot be reduced is named
and keeps the full step.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from test_tabulated import VEHICLES, make_system
from unit_helpers import assert_close

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system, codegen
from symbeam.integrate import reduced, tabulated

VEHICLE_NAMES = list(VEHICLES)
needs_compiler = pytest.mark.skipif(codegen.find_compiler() is None,
                                    reason="no C compiler found ($CC, cc, gcc or clang on the PATH)")


def traversal(system, steps: int, after: int, units) -> ca.Function:
    """p -> [z_1 .. z_N+after] with the given (on, off) units (constants, unit), as tabulated_newmark_function."""
    parts = tabulated._parts(system, steps, 0.25, 0.5, "structured")
    p = ca.MX.sym("p", system.p.shape[0])
    h = tabulated._constant_speed_time(system)(p) / steps
    z0 = tabulated._initial_state(system, parts, p)
    (g_on, on), (g_off, off) = units
    states = on.mapaccum(steps)(z0, ca.DM(parts.table[:, 1:]), g_on(h, p))
    n = system.n_dof
    z_exit = states[:, -1]
    z_free = ca.vertcat(z_exit[:2 * n], parts.restart(z_exit[:n], z_exit[n:2 * n], p))
    free = off.mapaccum(after)(z_free, ca.DM.zeros(1, after), g_off(h, p))
    return ca.Function("traversal", [p], [ca.horzcat(states, free)])


def rounding_spread(f: ca.Function, system, p: np.ndarray) -> float:
    """The model's own sensitivity to rounding: f's largest relative change (per third of its rows) when
    one of a few parameters moves by 1 to 3 units in the last place."""
    reference = np.asarray(f(p))
    third = reference.shape[0] // 3
    worst = 0.0
    for name in ("speed", "youngs_modulus", "mass"):
        for ulps in (1, 3):
            nudged = p.copy()
            nudged[system.parameter_names.index(name)] *= 1 + ulps * 2.0**-52
            change = np.abs(np.asarray(f(nudged)) - reference)
            for i in range(3):
                rows = slice(i * third, (i + 1) * third)
                worst = max(worst, np.max(change[rows]) / np.max(np.abs(reference[rows])))
    return worst


@pytest.mark.parametrize("vehicle", VEHICLE_NAMES)
@pytest.mark.parametrize("supports", ["fixed-free", "pinned-pinned", "free-fixed"])
def test_the_reduced_step_is_the_full_step(supports, vehicle):
    system = make_system(supports, vehicle, modes=5, after_exit=0.03)
    assert reduced.reduction_problem(system) is None
    steps, after = 150, 30
    parts = tabulated._parts(system, steps, 0.25, 0.5, "structured")
    assert parts.reduced is not None
    full = traversal(system, steps, after, (tabulated._hoisted(parts.on_step), tabulated._hoisted(parts.off_step)))
    mine = traversal(system, steps, after, (parts.on_unit, parts.off_unit))
    assert parts.on_unit[1].name() == "newmark_reduced_step"
    p = system.parameters(speed=41.0, youngs_modulus=1.9e11)
    a, b = np.asarray(mine(p)), np.asarray(full(p))
    n = system.n_dof
    # the stiff contact spring (1e9 N/m) amplifies rounding in the accelerations: 1.5e-13 measured
    # (pinned-pinned); the full step and the dense LU solve differ by 1e-10 there
    rtol = 1e-11 if vehicle == "sprung-linear" else 1e-12
    if system.nonlinear:
        # where the wheel separates, rounding decides the step of a contact switch: the full step itself moves
        # by up to 4e-9 (q'') and 3e-11 (q) when a parameter moves by an ulp; reduced - full measured 6e-10, 4e-12
        rtol = max(rtol, 10 * rounding_spread(full, system, p))
    for i, name in enumerate(("q", "qd", "qdd")):
        assert_close(a[i * n:(i + 1) * n], b[i * n:(i + 1) * n], f"{supports} {vehicle} {name}", rtol)


@pytest.mark.parametrize("vehicle", ["full", "two-mass"])
def test_the_wheel_outputs_of_the_step_are_the_systems(vehicle):
    """The step's own wheel acceleration and contact force at z1 equal the full system's at z1."""
    system = make_system("pinned-pinned", vehicle, modes=4)
    steps = 60
    parts = tabulated._parts(system, steps, 0.25, 0.5, "structured")
    on_units = parts.reduced[0]
    on, _ = tabulated.tabulated_systems(system)
    p = system.parameters(speed=44.0)
    h = float(tabulated._constant_speed_time(system)(p)) / steps
    g = on_units.constants(h, p)
    rng = np.random.default_rng(3)
    n = system.n_dof
    z = np.concatenate([rng.standard_normal(n) * 1e-3, rng.standard_normal(n) * 1e-2, rng.standard_normal(n)])
    column = parts.table[:, 17]
    z1, acc, force = (np.asarray(v).ravel() for v in on_units.unit_outputs(z, column, g))
    args = (z1[:n], z1[n:2 * n], z1[2 * n:], np.concatenate([p, column]))
    for name, mine in (("acceleration", acc), ("contact_force", force)):
        expected = ca.Function("f", [on.q, on.qd, on.qdd, on.p], [reduced._stacked(on, name)])(*args)
        assert_close(mine, np.asarray(expected).ravel(), name, 1e-12)
    # and at a state (the first sample)
    g_s = on_units.sample_constants(p)
    for mine, name in zip(on_units.state_outputs(z, column, g_s), ("acceleration", "contact_force")):
        expected = ca.Function("f", [on.q, on.qd, on.qdd, on.p], [reduced._stacked(on, name)])(
            z[:n], z[n:2 * n], z[2 * n:], np.concatenate([p, column]))
        assert_close(np.asarray(mine).ravel(), np.asarray(expected).ravel(), f"{name} at a state", 1e-12)


def test_the_kernels_rolled_by_hand_are_the_unit():
    """The unit is mode_pre for each mode, the sums added in mode order, vehicle_step, mode_post: what the
    C loop does. Rolled here with numbers, mode by mode, it gives the unit's z1 to the last bit."""
    system = make_system("fixed-free", "two-mass", modes=5)
    parts = tabulated._parts(system, 40, 0.25, 0.5, "structured")
    units = parts.reduced[0]
    pre, vehicle, post = (units.kernels[k] for k in ("mode_pre", "vehicle_step", "mode_post"))
    p = system.defaults
    h = float(tabulated._constant_speed_time(system)(p)) / 40
    g = np.asarray(units.constants(h, p)).ravel()
    nb, n = system.n_beam, system.n_dof
    rng = np.random.default_rng(7)
    z = np.concatenate([rng.standard_normal(n) * 1e-3, rng.standard_normal(n) * 1e-2, rng.standard_normal(n)])
    column = parts.table[:, 9]
    sums, per_mode = None, []
    for j in range(nb):
        tables = column[j::nb][:3]  # T0, T1, T2 of mode j (one axle)
        out = pre(z[j], z[n + j], z[2 * n + j], *tables, g[j], g[nb + j], g[2 * nb + j], g[3 * nb:3 * nb + 3])
        per_mode.append(out[:4])
        sums = np.asarray(out[4]) if sums is None else sums + np.asarray(out[4])
    own = np.concatenate([z[nb:n], z[n + nb:2 * n], z[2 * n + nb:]])
    forces, zv1, _, _ = vehicle(sums, own, g[3 * nb:])
    beam = np.array([[float(v) for v in post(*values, forces, g[3 * nb + 3:3 * nb + 5])] for values in per_mode])
    zv1 = np.asarray(zv1).ravel()
    m = n - nb
    expected = np.concatenate([np.concatenate([beam[:, i], zv1[i * m:(i + 1) * m]]) for i in range(3)])
    assert np.array_equal(np.asarray(units.unit(z, column, g)).ravel(), expected)


def test_the_identity_check_catches_a_wrong_coupling():
    system = make_system("fixed-free", "full", modes=4)
    model = reduced.reduced_model(system)
    assert reduced._identity_error(system, model) < 1e-14
    # a contact force off by one part in a million: the check sees it
    rq, rqd, rqdd, w, wd, wdd, p = model.on.sx_in()
    f, rows, acc = model.on(rq, rqd, rqdd, w, wd, wdd, p)
    wrong = ca.Function("wrong", [rq, rqd, rqdd, w, wd, wdd, p], [f * (1 + 1e-6), rows, acc])
    assert reduced._identity_error(system, dataclasses.replace(model, on=wrong)) > 1e-7
    system._functions["reduced_identity_error"] = 1e-7  # as if the check had found it
    problem = reduced.reduction_problem(system)
    assert problem is not None and "differ" in problem


def test_what_cannot_be_reduced_is_named_and_keeps_the_full_step():
    system = make_system("fixed-free", "full", modes=3)
    assert "dense" in reduced.reduction_problem(system, "dense")
    assert tabulated._parts(system, 20, 0.25, 0.5, "dense").reduced is None
    assert tabulated._parts(system, 20, 0.25, 0.5, "structured", reduce=False).reduced is None
    accelerating = build_system(Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free"), MovingMass(2629.0, "full"),
                                Motion(40.0, acceleration=2.0), modes=3)
    assert "constant speed" in reduced.reduction_problem(accelerating)


def test_two_axles_at_one_point():
    """Two coincident axles, one without inertia: two forces in the scalar solve (a 2 x 2 system)."""
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "pinned-pinned", damping_ratio=0.03)
    system = build_system(beam, [MovingMass(1500.0, "full"), MovingForce(8000.0)], Motion(40.0, after_exit=0.02),
                          modes=4)
    assert reduced.reduction_problem(system) is None
    parts = tabulated._parts(system, 100, 0.25, 0.5, "structured")
    full = traversal(system, 100, 20, (tabulated._hoisted(parts.on_step), tabulated._hoisted(parts.off_step)))
    mine = traversal(system, 100, 20, (parts.on_unit, parts.off_unit))
    p = system.parameters(speed=55.0)
    assert_close(mine(p), full(p), "two axles: z", 1e-12)


def test_the_newton_iterations_are_those_of_the_full_step():
    """The separating Hertzian wheel: the reduced solve takes the full step's Newton iterations, from the
    previous step's accelerations; the step then also reads the sums T_k . a."""
    from symbeam.integrate.structured import NEWTON_ITERATIONS
    system = make_system("fixed-free", "sprung-hertz-separating", modes=3)
    assert system.nonlinear and reduced._iterations(system) == NEWTON_ITERATIONS
    units = tabulated._parts(system, 20, 0.25, 0.5, "structured").reduced[0]
    assert units.kernels["mode_pre"].size1_out(4) > 0
    solve = reduced._step_solve(reduced.reduced_model(system), True, NEWTON_ITERATIONS)
    assert any(s[0] == "A" for s in solve.sums)
    assert not any(s[0] == "A" for s in reduced._step_solve(reduced.reduced_model(
        make_system("fixed-free", "sprung-linear", modes=3)), True).sums)


@needs_compiler
def test_the_compiled_loop_over_many_modes_equals_the_compiled_full_step(tmp_path):
    """30 modes and a two-mass vehicle (two coordinates of its own), free vibration after the exit: the C loop
    over the per-mode kernels against the full step's pieces compiled the same way, and the virtual machine."""
    from symbeam.vehicles import TwoMassVehicle
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "pinned-pinned", damping_ratio=0.02)
    vehicle = TwoMassVehicle(wheel_mass=500.0, body_mass=2000.0, suspension_stiffness=5e5, suspension_damping=1e4)
    system = build_system(beam, vehicle, Motion(40.0, after_exit=0.02), modes=30)
    steps, points = 120, (2.0, 3.81)
    flags = ("-O1", "-ffp-contract=off")
    p = system.parameters(speed=33.0, body_mass=1800.0)
    loop, loop_sweep = codegen.fast_functions(system, steps, points, 3, cache_dir=tmp_path, flags=flags)
    full, full_sweep = codegen.fast_functions(system, steps, points, 3, cache_dir=tmp_path, flags=flags, reduce=False)
    vm = codegen.response_function(system, steps, points)
    for name, a, b, c in zip(vm.name_out(), loop(p), full(p), vm(p)):
        assert_close(a, b, f"loop against the full step: {name}", 1e-12)
        assert_close(a, c, f"loop against the VM: {name}", 1e-12)
    columns = np.column_stack([system.parameters(speed=c) for c in (20.0, 33.0, 47.0)])
    for a, b in zip(loop_sweep(columns), full_sweep(columns)):
        assert_close(a, b, "sweep extremes", 1e-12)


@needs_compiler
@pytest.mark.parametrize("vehicle", VEHICLE_NAMES)
def test_the_compiled_loop_equals_the_virtual_machine_for_every_vehicle(tmp_path, vehicle):
    system = make_system("free-fixed", vehicle, modes=4, after_exit=0.03)
    steps, points = 60, (1.5, 5.0)
    fast, _ = codegen.fast_functions(system, steps, points, cache_dir=tmp_path, flags=("-O1", "-ffp-contract=off"))
    vm = codegen.response_function(system, steps, points)
    p = system.parameters(speed=38.0)
    for name, a, b in zip(vm.name_out(), fast(p), vm(p)):
        assert_close(a, b, f"{vehicle}: {name}", 1e-12)
