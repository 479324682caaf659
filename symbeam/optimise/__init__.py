"""Optimisation on the symbolic model: worst-case speeds, design NLPs, exact gradients, identification.

Everything here consumes a built :class:`~symbeam.system.System` through one object,
:class:`~symbeam.optimise.model.ResponseModel`: the deflection histories at output points
as a single CasADi Function of the parameter vector, integrated by Newmark-beta with a
fixed number of steps (so the time step scales with 1/speed), mapped over parameter
columns for sweeps and differentiated exactly by AD through ``mapaccum`` for NLPs.

- :mod:`~symbeam.optimise.model`: histories, static reference, gradients of measures.
- :mod:`~symbeam.optimise.worst_speed`: the speed maximising the peak deflection or DAF
  (:mod:`~symbeam.optimise.landscape`: its result and plot).
- :mod:`~symbeam.optimise.design`: min-max (epigraph) design over a speed grid.
- :mod:`~symbeam.optimise.identify`: least-squares identification with exact Jacobians.
- :mod:`~symbeam.optimise.cli`: ``symbeam optimise``.
"""

from .design import DesignResult, DesignVariable, design_scan, minimise_peak, worst_peak
from .identify import IdentificationResult, identify
from .model import ResponseModel, StaticReference, response_model, static_reference
from .worst_speed import MEASURES, LocalMaximum, WorstSpeedResult, plot_landscape, speed_grid, worst_speed

__all__ = ["ResponseModel", "StaticReference", "response_model", "static_reference", "worst_speed", "speed_grid",
           "WorstSpeedResult", "LocalMaximum", "MEASURES", "plot_landscape", "minimise_peak", "design_scan",
           "worst_peak", "DesignVariable", "DesignResult", "identify", "IdentificationResult"]
