"""Test-suite configuration.

Hypothesis: under CI (``CI`` set) the examples are derandomised (the same every run, so a
red CI is reproducible and never a coin toss) and no example database is written. Locally
the examples are random: run with ``--hypothesis-seed=N`` to repeat one.
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
