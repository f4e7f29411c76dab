"""Exact-delay time simulation: packing of named parameters, the compiled kernel, results.

:func:`simulate` (:mod:`~compressor_control.simulation.simulator`) is the entry point;
:func:`piecewise_linear` makes inputs whose corners the kernel steps onto.
"""

from .pack import PiecewiseLinear, piecewise_linear
from .simulator import simulate

__all__ = ["PiecewiseLinear", "piecewise_linear", "simulate"]
