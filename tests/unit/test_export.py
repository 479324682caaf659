"""The response.csv / summary.json contract (symbeam.export, as written by ``symbeam run``).

Users' scripts read these files by name, so the names are pinned here exactly:
``time [s]``, ``wheel position [m]``, ``deflection x=<x> [m]`` and ``bending moment x=<x> [N m]``
per output point with x written as in the case file, ``wheel acceleration [m/s2]`` and
``contact force [N]`` only for a wheel with inertia. A run of ``steps`` steps has
``steps + 1`` samples with the last at the exit time T = L / c, then the free-vibration
samples of ``after_exit``. summary.json holds ``natural_frequencies_rad_s``, ``points``
(x, min, t_min, max, t_max, final) and ``contact_loss``; each is checked against the CSV.
"""

from __future__ import annotations

import csv
import json
import math
import textwrap

import numpy as np
import pytest

from symbeam.cases import load_case
from symbeam.cli import run_case

# The paper's cantilever (omega_1 = 27.49 rad/s) crossed by the 2629 kg full-model wheel at
# 50.8 m/s: T = 0.15 s; the wheel would separate (F < 0) twice on the way (Bowe & Mullarkey 2008).
PAPER = """\
    name = "paper"
    [beam]
    length = 7.62
    youngs_modulus = 2.07e11
    second_moment = 4.58e-5
    mass_per_length = 46.0
    supports = "fixed-free"
    [vehicle]
    type = "{type}"
    {load}
    [motion]
    speed = 50.8
    after_exit = {after_exit}
    [model]
    modes = 6
    [solver]
    steps = {steps}
    [output]
    points = [7.620, 0, 3.81]
"""
MASS = "mass = 2629.0"
FORCE = "force = 25790.0"


def run(tmp_path, *, kind="moving_mass", load=MASS, after_exit=0.0, steps=100):
    path = tmp_path / "case.toml"
    path.write_text(textwrap.dedent(PAPER.format(type=kind, load=load, after_exit=after_exit, steps=steps)))
    run_case(path, tmp_path / "out", plots=False)
    with (tmp_path / "out" / "response.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    return load_case(path), header, {name: values[:, k] for k, name in enumerate(header)}, summary


POINT_COLUMNS = ["deflection x=7.620 [m]", "bending moment x=7.620 [N m]", "deflection x=0 [m]",
                 "bending moment x=0 [N m]", "deflection x=3.81 [m]", "bending moment x=3.81 [N m]"]


def test_columns_of_a_moving_mass(tmp_path):
    _, header, _, _ = run(tmp_path)
    assert header == ["time [s]", "wheel position [m]", *POINT_COLUMNS, "wheel acceleration [m/s2]",
                      "contact force [N]"]


def test_columns_of_a_moving_force(tmp_path):
    _, header, _, summary = run(tmp_path, kind="moving_force", load=FORCE)
    assert header == ["time [s]", "wheel position [m]", *POINT_COLUMNS]  # no inertia: no contact force
    assert summary["contact_loss"] == []


@pytest.mark.parametrize("after_exit", [0.0, 0.0301])
def test_samples(tmp_path, after_exit):
    steps = 100
    _, _, cols, summary = run(tmp_path, after_exit=after_exit, steps=steps)
    t = cols["time [s]"]
    exit_time, h = 7.62 / 50.8, 7.62 / 50.8 / steps
    n_after = math.ceil(after_exit / h)  # 0.0301 s / 1.5e-3 s = 20.07: 21 more samples
    assert len(t) == steps + 1 + n_after == summary["samples"]
    assert t[0] == 0.0
    # t_k = k h, computed as k (T / steps): a few ulps from k T / steps
    assert t[steps] == pytest.approx(exit_time, rel=4e-16 * 8)
    assert np.allclose(np.diff(t), h, rtol=1e-12, atol=0)
    assert summary["exit_time_s"] == t[steps]
    if n_after:
        assert exit_time + after_exit <= t[-1] + 1e-15 < exit_time + after_exit + h
    # X(t) = c t; the wheel is at the free end x = L at the exit time
    assert np.allclose(cols["wheel position [m]"], 50.8 * t, rtol=1e-14, atol=1e-15)
    assert cols["wheel position [m]"][steps] == pytest.approx(7.62, rel=1e-14)


def test_values_are_the_response_to_the_last_bit(tmp_path):
    case, _, cols, _ = run(tmp_path, after_exit=0.01, steps=60)
    response = case.run()
    assert np.array_equal(cols["time [s]"], response.time)
    assert np.array_equal(cols["deflection x=7.620 [m]"], response.deflection(7.62))
    assert np.array_equal(cols["bending moment x=3.81 [N m]"], response.bending_moment(3.81))
    assert np.array_equal(cols["contact force [N]"], response.contact_force())


def test_summary_points(tmp_path):
    steps = 100
    _, _, cols, summary = run(tmp_path, after_exit=0.02, steps=steps)
    t = cols["time [s]"]
    assert [p["x"] for p in summary["points"]] == [7.62, 0.0, 3.81]
    for point, label in zip(summary["points"], ["7.620", "0", "3.81"]):
        assert {"x", "min", "t_min", "max", "t_max", "final"} <= set(point)
        v = cols[f"deflection x={label} [m]"]
        assert point["min"] == v.min() and point["t_min"] == t[np.argmin(v)]
        assert point["max"] == v.max() and point["t_max"] == t[np.argmax(v)]
        assert point["final"] == v[steps]  # at the exit time T, not the end of the free vibration
    # the clamped end x = 0 does not move (phi(0) = 0 to round-off)
    assert max(abs(summary["points"][1]["min"]), abs(summary["points"][1]["max"])) < 1e-15


def test_summary_natural_frequencies(tmp_path):
    _, _, _, summary = run(tmp_path, steps=20)
    omega = summary["natural_frequencies_rad_s"]
    assert len(omega) == 6 and omega == sorted(omega)
    # the paper's omega_1 = 27.49 rad/s (given to 4 digits); closed form beta_1^2 / L^2 sqrt(EI / m)
    assert abs(omega[0] - 27.49) < 0.005
    beta1 = 1.8751040687119611  # root of cos b cosh b + 1 = 0
    assert omega[0] == pytest.approx(beta1**2 / 7.62**2 * math.sqrt(2.07e11 * 4.58e-5 / 46.0), rel=1e-12)


def test_summary_contact_loss_matches_the_contact_force(tmp_path):
    _, _, cols, summary = run(tmp_path, steps=200)
    t, force = cols["time [s]"], cols["contact force [N]"]
    intervals = summary["contact_loss"]
    assert len(intervals) >= 1  # the paper's case separates
    on_beam = cols["wheel position [m]"] <= 7.62 * (1 + 1e-9)
    for start, end in intervals:
        assert 0 <= start <= end <= t[200] + 1e-15
        inside = (t > start) & (t < end)
        assert np.all(force[inside] < 0)
    covered = np.zeros_like(t, dtype=bool)
    for start, end in intervals:
        covered |= (t >= start) & (t <= end)
    assert np.all(covered[(force < 0) & on_beam])  # every negative sample on the beam is in an interval
    assert summary["min_contact_force_N"] == force[on_beam].min() < 0
