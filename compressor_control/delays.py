"""Linear systems with exact delays, for a control engineer's own loops
(:mod:`.components.delay_systems`), and the package's Padé forms
(:mod:`.components.delay`), under one name.

``delay(tau)`` is e^{-tau s}; any python-control LTI system joins it by ``*``, ``+``,
``feedback`` or by signal name (``interconnect``); ``G(s)`` and
``G.frequency_response(omega)`` are exact, ``G.pade(order)`` a ``control.StateSpace``;
``step_response``, ``impulse_response``, ``initial_response`` and ``forced_response`` march
it in time with the delays exact (:mod:`.simulation.delay_response`); ``G.poles()``,
``G.is_stable()``, ``delay_margin`` and ``stability_margins`` are exact too
(:mod:`.components.delay_roots`, :mod:`.components.delay_margins`).
"""

from .components.delay import pade_ss, pade_tf
from .components.delay_margins import crossing_gains, delay_margin, stability_margins
from .components.delay_roots import rhp_count
from .components.delay_systems import (
    DelayStateSpace,
    append,
    as_delay_system,
    delay,
    feedback,
    from_blocks,
    interconnect,
    parallel,
    series,
)
from .components.difference_operator import essential_abscissa, strong_stability_radius
from .simulation.delay_response import (
    forced_response,
    impulse_response,
    initial_response,
    step_response,
)

__all__ = ["DelayStateSpace", "append", "as_delay_system", "crossing_gains", "delay",
           "delay_margin",
           "essential_abscissa", "feedback", "forced_response", "from_blocks",
           "impulse_response", "initial_response", "interconnect", "pade_ss", "pade_tf",
           "parallel", "rhp_count", "series", "stability_margins", "step_response",
           "strong_stability_radius"]
