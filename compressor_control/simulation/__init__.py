"""Exact-delay time simulation: packing of named parameters, the compiled kernel, results."""

from .simulate import simulate

__all__ = ["simulate"]
