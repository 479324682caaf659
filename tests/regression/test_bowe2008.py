"""Regression: Bowe & Mullarkey (2008), modal part (``symbeam reproduce bowe2008``).

Three kinds of check:

1. the paper's stated numbers, with its setting (6 modes, 500 Newmark steps), within the
   accuracy with which the paper states them;
2. our converged numbers (48 modes, 8000 steps), stored from the convergence study
   (studies/bowe2008/README.md), each within what that study says it is known to: the
   change at the last refinement, max(|q(48, 8000) - q(24, 8000)|, |q(48, 8000) - q(48, 4000)|);
3. the convergence behaviour the study reports, and an end-to-end run of ``reproduce``.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from symbeam.basis.modal import characteristic_roots
from symbeam.reproduce import bowe2008


@pytest.fixture(scope="module")
def runs():
    return bowe2008.Runs(bowe2008.load_cases())


def value(runs, key, modes=None, steps=None):
    return bowe2008.evaluate(runs, key, modes, steps)


# -- 1. the paper's statements, at its setting ------------------------------------------------
def test_first_natural_frequency(runs):
    # the paper prints 27.49 rad/s: half a unit in its last digit
    omega = runs.system("fig6b_full").natural_frequencies()[0]
    assert abs(omega - bowe2008.PAPER["omega_1"]) <= 0.005


def test_table1_roots_and_the_misprinted_first_root():
    # the reference gives the roots to 10 decimals: half a unit in the last is 5e-11
    reference = [1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349, 14.1371683910, 17.2787595321]
    np.testing.assert_allclose(characteristic_roots("fixed-free", 6), reference, rtol=0, atol=6e-11)
    beta = characteristic_roots("fixed-free", 1)[0]
    residual = math.cos(beta) * math.cosh(beta) + 1
    printed = bowe2008.PRINTED_FIRST_ROOT
    printed_residual = math.cos(printed) * math.cosh(printed) + 1
    # ours solves the equation to rounding (|f'| ~ 4 near the root, eps ~ 2e-16); the printed
    # root misses it by ~3.6e-4 (8.6e-5 in beta times |f'|): a misprint, not rounding
    assert abs(residual) < 1e-13
    assert 3e-4 < abs(printed_residual) < 4e-4


def test_table1_rows(runs):
    header, rows = bowe2008.table1(runs)
    assert len(rows) == 6 and "difference [%]" in header[3]
    # (n - 1/2) pi is 16 % below beta_1 and within 0.4 % from n = 2 on (the text: "for n > 1")
    assert float(rows[0][3]) == pytest.approx(-16.23, abs=0.01)
    assert all(abs(float(r[3])) < 0.4 for r in rows[1:])


def test_local_over_full_at_exit_fixed_free_is_about_4(runs):
    # "about 4", a statement to one significant figure: 4 +- 0.5
    assert 3.5 <= value(runs, "ratio_6") <= 4.5


def test_full_over_local_at_exit_free_fixed_is_about_4(runs):
    assert 3.5 <= value(runs, "ratio_9") <= 4.5


def test_fig10a_factor_is_about_3(runs):
    assert 2.5 <= value(runs, "factor_10a") <= 3.5


# The paper's times (0.085 s, 0.099 s) are given to 1 ms on a figure whose time axis spans
# 0.15 s; we take +-2 ms (1.3 % of the axis) as what a zero crossing read off such a figure
# is good to. The end agrees; the start does not (ours is 4.1 ms early at the paper's
# setting, 3.0 ms converged, and no discretisation moves it: studies/bowe2008/README.md).
READING = 2e-3  # s


def test_contact_loss_starts_at_1_and_ends_near_paper(runs):
    resp = runs.response("fig6b_full")
    ratio = resp.contact_force(0) / (2629.0 * 9.81)
    assert ratio[0] == pytest.approx(1.0, abs=1e-12)  # wheel at the clamp: no convective term yet
    assert abs(value(runs, "loss_end") - bowe2008.PAPER["loss_end"]) <= READING


@pytest.mark.xfail(strict=True, reason="known, unexplained: our first F < 0 starts 4.1 ms before the paper's 0.085 s")
def test_contact_loss_start_matches_paper(runs):
    assert abs(value(runs, "loss_start") - bowe2008.PAPER["loss_start"]) <= READING


def test_contact_loss_start_at_paper_setting_within_discretisation_error(runs):
    # over 6-48 modes and 500-8000 steps the start moves by 1.2 ms in all (convergence study):
    # the paper's setting must stay that close to the converged 0.08199 s
    assert abs(value(runs, "loss_start") - CONVERGED["loss_start"][0]) <= 1.2e-3


def test_fig10b_no_significant_difference(runs):
    # "no significant difference": below 1 % of the peak, the resolution of a plotted curve
    assert value(runs, "difference_10b") < 0.01


def test_fig10c_decreasing_and_increasing_amplitude(runs):
    # the envelopes are within 4 % of converged at this setting (convergence study), far from 1
    assert value(runs, "envelope_10c_local") < 1.0
    assert value(runs, "envelope_10c_full") > 1.0


# -- 2. our converged numbers (48 modes, 8000 steps) ------------------------------------------
# (value, uncertainty) from the convergence study: uncertainty = change at the last refinement
CONVERGED = {
    "5a_end": (-0.395012394, 1.1e-6),
    "6a_end": (-0.245702868, 2.9e-3),  # local model: slow in modes (order ~0.9)
    "6b_end": (-0.0581296315, 1e-7),  # full model: fast
    "loss_start": (0.0819940394, 2.3e-5),
    "9a_end": (-0.105875735, 5.7e-4),
    "9b_end": (-0.407152501, 3.3e-4),
}


@pytest.mark.parametrize("key", sorted(CONVERGED))
def test_converged_values(runs, key):
    stored, uncertainty = CONVERGED[key]
    assert abs(value(runs, key, 48, 8000) - stored) <= uncertainty


# -- 3. convergence behaviour -------------------------------------------------------------------
def test_local_model_slow_in_modes_full_model_fast(runs):
    # measured (convergence.md): 6 modes are 7.2 % off for the local model, 0.09 % for the full one
    def off(key):
        return abs(value(runs, key) / value(runs, key, 48, 8000) - 1)
    assert off("6a_end") > 0.05
    assert off("6b_end") < 0.005


def test_free_fixed_contact_force_grows_while_deflection_converges(runs):
    # measured: 24 -> 48 modes at 8000 steps, F_min -742 -> -1738 Mw g (x2.3) while the
    # free-end deflection changes by 0.08 %
    force = [value(runs, "9b_min_force", m, 8000) for m in (24, 48)]
    deflection = [value(runs, "9b_end", m, 8000) for m in (24, 48)]
    assert force[1] / force[0] > 1.5
    assert abs(deflection[1] / deflection[0] - 1) < 5e-3


# -- end to end -----------------------------------------------------------------------------------
def test_reproduce_quick_writes_every_file(tmp_path):
    written = bowe2008.reproduce(tmp_path, quick=True)
    assert all(p.is_file() for p in written)
    names = {p.relative_to(tmp_path).as_posix() for p in written}
    figures = ["fig5a", "fig5b", "fig6a", "fig6b", "fig7", "fig9a", "fig9b", "fig10a", "fig10b", "fig10c"]
    expected = {f"{f}.{ext}" for f in figures for ext in ("png", "csv")}
    expected |= {"table1.md", "table1.csv", "comparison.md", "comparison.csv", "fig7_contact_loss.csv"}
    expected |= {f"runs/{name}/{f}" for name in bowe2008.CASE_NAMES for f in ("response.csv", "summary.json")}
    assert expected <= names
    for name in names:
        path = tmp_path / name
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        elif path.suffix == ".csv":
            with path.open() as fh:
                rows = list(csv.reader(fh))
            assert len(rows) >= 2 and all(len(r) == len(rows[0]) for r in rows)
            if name.startswith(("fig", "runs/")):  # numeric tables: every cell parses
                cells = [c for r in rows[1:] for c in r if c != ""]
                assert cells and all(math.isfinite(float(c)) for c in cells)
    # the plotted curves: the Fig. 7 interval file matches the response's contact loss
    with (tmp_path / "fig7_contact_loss.csv").open() as fh:
        intervals = [[float(a), float(b)] for a, b in list(csv.reader(fh))[1:]]
    assert intervals[0][0] == pytest.approx(0.0809, abs=1e-3)
