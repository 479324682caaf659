"""Assertions shared by the unit tests."""

from __future__ import annotations

import numpy as np


def assert_close(actual, expected, name: str, rtol: float) -> None:
    """|actual - expected| <= rtol * max|expected| (an output's scale), element by element."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, (name, actual.shape, expected.shape)
    scale = np.max(np.abs(expected))
    assert scale > 0, f"{name}: an all-zero reference proves nothing"
    error = np.max(np.abs(actual - expected))
    assert error <= rtol * scale, f"{name}: max error {error:.3e} > {rtol:g} * {scale:.3e}"
