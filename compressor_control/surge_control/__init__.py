"""Surge-controller design on the coupled model: controllers, loop analysis, anti-surge control.

Controllers (:mod:`~compressor_control.surge_control.controllers`) command one valve from
measured outputs; the loop analysis (:mod:`~compressor_control.surge_control.loop`) judges a
loop around the linearised plant by its closed-loop poles and by the Nyquist criterion with
exact delays.
"""

from .controllers import *  # noqa: F403
from .controllers import __all__ as _controllers
from .loop import *  # noqa: F403
from .loop import __all__ as _loop

__all__ = [*_controllers, *_loop]
