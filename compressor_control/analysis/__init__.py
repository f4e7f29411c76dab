"""Features of time responses (surge, flow reversals, spectra, limit cycles) and figures.

:mod:`~compressor_control.analysis.features` computes; every result object has a
``.plot()``. :mod:`~compressor_control.analysis.plotting` draws models and results.
"""

from .features import *  # noqa: F403
from .features import __all__ as _features
from .periodic import *  # noqa: F403
from .periodic import __all__ as _periodic
from .plotting import *  # noqa: F403
from .plotting import __all__ as _plotting
from .transients import *  # noqa: F403
from .transients import __all__ as _transients

__all__ = [*_features, *_periodic, *_plotting, *_transients]
