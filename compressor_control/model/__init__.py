"""The compression system: equilibria, nonlinear I/O system, linearisation, FRDs, surge lines."""

from .stability import SurgeLine, surge_line
from .system import CompressionSystem, OperatingPoint

__all__ = ["CompressionSystem", "OperatingPoint", "SurgeLine", "surge_line"]
