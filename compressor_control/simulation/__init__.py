"""Exact-delay time simulation: packing of named parameters, the compiled kernel, results.

:func:`simulate` (:mod:`~compressor_control.simulation.simulator`) is the entry point;
:func:`piecewise_linear` makes inputs whose corners the kernel steps onto.
"""

from .pack import PiecewiseLinear, piecewise_linear
from .simulator import MAX_BYTES, MAX_STEPS, RunPlan, simulate

__all__ = ["MAX_BYTES", "MAX_STEPS", "PiecewiseLinear", "RunPlan", "piecewise_linear",
           "simulate"]
