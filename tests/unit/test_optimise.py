"""symbeam.optimise: worst-case speed, static reference, design NLP, identification, CLI.

Small models (1-3 modes, 100-1000 steps) keep the file fast; every tolerance is argued
next to its assertion.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from symbeam import Beam, Motion, MovingForce, MovingMass, build_system
from symbeam.cli import main
from symbeam.damper import add_damper
from symbeam.errors import ConvergenceError, InputError
from symbeam.optimise import (
    design_scan,
    identify,
    minimise_peak,
    response_model,
    speed_grid,
    static_reference,
    worst_speed,
)

# Olsson's simply supported beam (Bowe & Mullarkey 2008, Fig. 11), a 100 kN moving force
L, E, I, M = 25.0, 2.87e9, 2.9, 2303.0
FORCE = 1e5


def closed_form(speed: float, t: np.ndarray, x: float, modes: int) -> np.ndarray:
    """Exact modal solution (undamped, from rest) for a moving force on a simply supported beam.

    v(x, t) = -(2 P / m L) sum_n sin(n pi x / L) [sin(W_n t) - (W_n / w_n) sin(w_n t)] / (w_n^2 - W_n^2),
    W_n = n pi c / L, w_n = (n pi / L)^2 sqrt(EI / m); valid while the force is on the beam.
    """
    v = np.zeros_like(t)
    for n in range(1, modes + 1):
        w = (n * math.pi / L) ** 2 * math.sqrt(E * I / M)
        big = n * math.pi * speed / L
        v -= 2 * FORCE / (M * L) * math.sin(n * math.pi * x / L) * (np.sin(big * t) - big / w * np.sin(w * t)) / (
            w**2 - big**2)
    return v


@pytest.fixture(scope="module")
def force_system():
    return build_system(Beam(L, E, I, M), MovingForce(FORCE), Motion(30.0), modes=3)


def test_speed_grid_is_uniform_in_traversal_time(force_system):
    speeds = speed_grid(force_system, 10.0, 150.0, steps=500, after_exit_steps=100, points_per_period=8)
    assert speeds[0] == 10.0 and speeds[-1] == 150.0 and np.all(np.diff(speeds) > 0)
    times = L / speeds
    period = 2 * math.pi / force_system.natural_frequencies()[0]
    theta = 600 / 500
    # no gap in traversal time exceeds T_1 / (8 theta), no gap in speed (150 - 10) / 31
    assert -np.diff(times).min() <= period / (8 * theta) * (1 + 1e-12)
    assert np.diff(speeds).max() <= 140.0 / 31 * (1 + 1e-12)
    # and the T grid is what sets the count: span / dT + 1 points, plus at most the 32 floor ones
    n_t = math.ceil((L / 10 - L / 150) * 8 * theta / period) + 1
    assert n_t <= speeds.size <= n_t + 32
    with pytest.raises(InputError):
        speed_grid(force_system, 10.0, 10.0)


def test_static_reference_simply_supported_mid_span(force_system):
    ref = static_reference(force_system, [L / 2])
    # the model's own static deflection is the truncated series (odd modes <= 3), to rounding
    series = -2 * FORCE * L**3 / (math.pi**4 * E * I) * (1 + 1 / 3**4)
    assert ref.deflection[0] == pytest.approx(series, rel=1e-12)
    # against the Euler-Bernoulli closed form P L^3 / 48 EI = (2 P L^3 / pi^4 EI) sum_odd n^-4, with
    # sum_odd n^-4 = pi^4 / 96: the ratio is exactly the truncated sum over the full one (2.3e-3 short)
    exact = -FORCE * L**3 / (48 * E * I)
    assert ref.deflection[0] / exact == pytest.approx((1 + 3**-4) / (math.pi**4 / 96), rel=1e-12)
    # worst wheel position: mid-span (Brent polishes to ~1e-10 L)
    assert ref.wheel_position[0] == pytest.approx(L / 2, abs=1e-6 * L)


def test_worst_speed_matches_brute_force_scan(force_system):
    steps = 200
    result = worst_speed(force_system, (25.0, 45.0), steps=steps)
    model = response_model(force_system, steps=steps)
    scan = np.linspace(25.0, 45.0, 3001)
    v, _ = model.evaluate(model.columns(force_system.defaults, "speed", scan))
    peaks = np.abs(v).reshape(scan.size, -1).max(axis=1)
    i = int(np.argmax(peaks))
    # the refine finds the scan's maximum to within the scan's own spacing, and it is a true
    # local maximum of the same sampled function: never below the best scanned value
    assert abs(result.speed - scan[i]) <= scan[1] - scan[0]
    assert result.value >= peaks[i] * (1 - 1e-12)
    assert result.value <= peaks[i] * (1 + 1e-6)
    assert result.converged and result.status == "Solve_Succeeded" and not result.at_bound
    # where and when: constant speed, so sample k is at t = k T / N and X = k L / N
    assert result.t_peak == pytest.approx(result.sample * L / result.speed / steps, rel=1e-12)
    assert result.wheel_position == pytest.approx(result.sample * L / steps, rel=1e-12)
    assert result.peak < 0 and abs(result.peak) == result.value
    # the DAF is reported beside the peak (a moving force has a static reference)
    static = static_reference(force_system, [L / 2]).deflection[0]
    assert result.daf == pytest.approx(result.value / abs(static), rel=1e-12)


def test_worst_speed_against_closed_form(force_system):
    """The moving force on a simply supported beam: exact modal solution on the same samples."""
    steps = 1000
    result = worst_speed(force_system, (25.0, 45.0), steps=steps)
    exact = np.array([np.abs(closed_form(c, np.linspace(0, L / c, steps + 1), L / 2, 3)).max()
                      for c in result.grid_speeds])
    # Newmark's phase error at the lowest speed: w1 T (w1 h)^2 / 12 = 30 * 0.03^2 / 12 = 2.3e-3 rad,
    # times the dynamic share of the response (< 0.2 here): < 5e-4 of the peak
    assert np.max(np.abs(result.grid_values - exact) / exact) < 5e-4
    # the worst speed: Newmark shifts the feature by (w1 h)^2 / 12 = 7.5e-5 of c (0.003 m/s);
    # the scan of the exact curve has a resolution of 5e-4 m/s; both sample the same instants
    scan = np.linspace(result.speed - 0.5, result.speed + 0.5, 2001)
    exact = [np.abs(closed_form(c, np.linspace(0, L / c, steps + 1), L / 2, 3)).max() for c in scan]
    assert abs(result.speed - scan[int(np.argmax(exact))]) < 0.01
    assert result.value == pytest.approx(max(exact), rel=5e-4)
    # the physical maxima (one per dip of the landscape) are listed, the worst among them
    assert any(abs(m.speed - result.speed) < 1e-9 for m in result.local_maxima)


def test_crawling_daf_is_one_plus_speed_parameter(force_system):
    result = worst_speed(force_system, (0.5, 1.0), steps=200, measure="daf")
    alpha = 1.0 * math.pi / (force_system.natural_frequencies()[0] * L)  # c / c_cr at the top speed
    # one mode: v / v_st = [sin(W t) - alpha sin(w t)] / (1 - alpha^2), so 1 <= DAF <= 1 / (1 - alpha);
    # the higher modes and the sampling change it by far less than alpha^2
    assert 1.0 <= result.daf <= 1 / (1 - alpha) + alpha**2
    assert result.measure == "daf" and result.value == pytest.approx(result.daf, rel=1e-12)


def test_peak_anywhere_among_points(force_system):
    one = worst_speed(force_system, (25.0, 45.0), steps=100)
    many = worst_speed(force_system, (25.0, 45.0), steps=100, points=[L / 4, L / 2, 0.6 * L])
    assert many.point in (L / 4, L / 2, 0.6 * L)
    assert many.value >= one.value * (1 - 1e-12)  # a superset of points cannot lower the worst peak


def test_non_converged_refine_raises_with_result(force_system):
    with pytest.raises(ConvergenceError) as info:
        worst_speed(force_system, (25.0, 45.0), steps=100, max_iter=1)
    result = info.value.result
    assert not result.converged and result.status == "Maximum_Iterations_Exceeded"
    assert result.to_dict()["converged"] is False


@pytest.mark.parametrize("bad", [(45.0, 25.0), (0.0, 10.0), (10.0,), "10:20", (10.0, math.inf)])
def test_bad_speed_range(force_system, bad):
    with pytest.raises(InputError):
        worst_speed(force_system, bad, steps=50)


def test_bad_measure_and_points(force_system):
    with pytest.raises(InputError):
        worst_speed(force_system, (10.0, 20.0), steps=50, measure="energy")
    with pytest.raises(InputError):
        worst_speed(force_system, (10.0, 20.0), steps=50, points=[L + 1])
    with pytest.raises(InputError):
        worst_speed(force_system, (10.0, 20.0), steps=50, grid=[12.0, 11.0, 13.0])


def test_design_epigraph_matches_scan():
    """Tuned mass damper frequency on a one-mode beam under three forces: NLP against a dense 1-D scan."""
    beam = Beam(L, E, I, M, damping_ratio=0.01)
    system = build_system(beam, [MovingForce(FORCE, offset=15.0 * k) for k in range(3)], Motion(70.0), modes=1)
    w1 = system.natural_frequencies()[0]
    damped = add_damper(system, mass=0.02 * beam.mass, frequency=w1, damping_ratio=0.1, position=L / 2)
    speeds = np.linspace(60.0, 80.0, 9)
    model = response_model(damped, steps=120)
    result = minimise_peak(damped, {"damper_frequency": (0.8 * w1, 1.2 * w1)}, speeds, model=model)
    grid = np.linspace(0.8 * w1, 1.2 * w1, 161)
    scan = design_scan(damped, {"damper_frequency": grid}, speeds, model=model)
    i = int(np.argmin(scan))
    assert result.converged
    # the epigraph optimum is at least as good as the best scanned design (to the NLP tolerance)
    # and lies within one scan spacing of it: the objective is unimodal on this interval
    assert abs(result.peak) <= scan[i] * (1 + 1e-6)
    assert abs(result.variables["damper_frequency"] - grid[i]) <= grid[1] - grid[0]
    assert abs(result.peak) < result.initial_peak


def test_identification_recovers_parameters_within_noise():
    beam = Beam(L, E, I, M, damping_ratio=0.02)
    system = build_system(beam, MovingMass(10000.0), Motion(40.0), modes=3)
    points = (L / 4, L / 2, 3 * L / 4)
    model = response_model(system, points, steps=150, after_exit_steps=100)
    truth = system.defaults
    clean, _ = model.evaluate(truth)
    sigma = 0.02 * np.abs(clean).max()
    rng = np.random.default_rng(20080101)
    measured = clean[0] + sigma * rng.standard_normal(clean[0].shape)
    names = ("youngs_modulus", "damping_ratio", "mass")
    result = identify(system, measured, names, model=model,
                      initial={"youngs_modulus": 1.15 * E, "damping_ratio": 0.01, "mass": 8000.0})
    for name in names:
        true = truth[system.parameter_names.index(name)]
        # (estimate - truth) / standard error is Student-t with n - 3 = 750 dof (linearised):
        # |t| <= 4 fails with probability < 1e-4
        assert abs(result.values[name] - true) <= 4 * result.standard_errors[name]
    # noise estimate s: relative standard error 1 / sqrt(2 (n - p)) = 2.6 %; 4 of them: 10.4 %
    assert result.noise == pytest.approx(sigma, rel=0.104)
    with pytest.raises(InputError):
        identify(system, measured[:, :10], names, model=model)


def test_cli_optimise_writes_json_and_plot(tmp_path):
    case = tmp_path / "force.toml"
    case.write_text(f"""
[beam]
length = {L}
youngs_modulus = {E}
second_moment = {I}
mass_per_length = {M}
supports = "pinned-pinned"
[vehicle]
type = "moving_force"
force = {FORCE}
[motion]
speed = 30.0
[model]
modes = 2
[solver]
steps = 100
""")
    out = tmp_path / "out"
    assert main(["optimise", str(case), "--worst-speed", "25:45", "--out", str(out)]) == 0
    data = json.loads((out / "worst_speed.json").read_text())
    for key in ("speed", "peak", "t_peak", "local_maxima", "status", "daf"):
        assert key in data
    assert 25 <= data["speed"] <= 45 and data["status"] == "Solve_Succeeded" and data["peak"] < 0
    assert all(len(pair) == 2 for pair in data["local_maxima"])
    assert (out / "landscape.png").stat().st_size > 10000
    assert main(["optimise", str(case), "--worst-speed", "45:25", "--out", str(out)]) == 2
    assert main(["optimise", str(case), "--design", "damping_ratio=0:0.05", "--speed", "30", "--out",
                 str(out), "--no-plots"]) == 0
    design = json.loads((out / "design.json").read_text())
    # more damping never raises a single-passage peak here: the optimum is the upper bound
    assert design["converged"] and design["at_bounds"] == ["damping_ratio"]
    assert design["variables"]["damping_ratio"] == pytest.approx(0.05, abs=1e-6)


def test_finite_element_basis_fits():
    """The same search on Hermite elements (10 elements): the static reference is exact at the mid-span node."""
    from symbeam.basis.fe import FiniteElementBasis

    beam = Beam(L, E, I, M)
    weight = 5000.0 * 9.81
    results = []
    for basis in (None, FiniteElementBasis(beam, 10)):
        system = build_system(beam, MovingMass(5000.0), Motion(30.0), modes=6, basis=basis)
        results.append(worst_speed(system, (25.0, 45.0), steps=150, measure="daf"))
    modal, fe = results
    # Hermite cubics reproduce the static Euler-Bernoulli solution at nodes exactly
    assert fe.static.deflection[0] == pytest.approx(-weight * L**3 / (48 * E * I), rel=1e-10)
    # 10 elements against 6 modes, two discretisations of one beam: their DAFs differ by 3.7e-4
    # (measured); asserted to 1e-3, and the worst speeds to 0.05 m/s (measured 0.0016)
    assert fe.daf == pytest.approx(modal.daf, rel=1e-3)
    assert abs(fe.speed - modal.speed) < 0.05


def test_worst_speed_at_an_end_of_the_range():
    """The paper's cantilever with the full 2629 kg moving mass (Mw / m L = 7.5): the free-end
    peak falls with speed over [10, 60] m/s (the tip-loaded system's period, ~1.3 s, exceeds the
    traversal), so the worst speed is the range's start, reported exactly and flagged."""
    beam = Beam(7.62, 2.07e11, 4.58e-5, 46.0, "fixed-free")
    system = build_system(beam, MovingMass(2629.0), Motion(50.8), modes=3)
    result = worst_speed(system, (10.0, 60.0), points=[7.62], steps=150, after_exit_steps=30)
    assert result.at_bound and result.speed == 10.0
    assert result.converged and result.status == "Solve_Succeeded"
    # the free-end static reference, wheel at the tip: modes normalised to integral phi^2 = L have
    # |phi_n(L)| = 2, so v = -P L^3 / EI sum_n 4 / beta_n^4 (-> P L^3 / 3 EI with all modes)
    assert result.static.wheel_position[0] == pytest.approx(7.62, abs=1e-6)
    betas = (1.8751040687, 4.6940911330, 7.8547574382)
    series = -2629.0 * 9.81 * 7.62**3 / (2.07e11 * 4.58e-5) * sum(4 / b**4 for b in betas)
    assert result.static.deflection[0] == pytest.approx(series, rel=1e-9)
