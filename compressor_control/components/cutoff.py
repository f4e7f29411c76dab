"""The paper's §4 cut-off ω_l switched by the sign of the flow (Fig. 18)."""

from dataclasses import dataclass

from .. import _checks

__all__ = ["SwitchedCutoff"]


@dataclass(frozen=True, kw_only=True)
class SwitchedCutoff:
    """ω_l switched by the sign of the line flow (paper §4, Fig. 18), with hysteresis.

    Parameters
    ----------
    positive : float
        ω_l·τ while the flow is positive (the paper: 1.4, i.e. 31.7 rad/s).
    negative : float
        ω_l·τ during reverse flow (the paper: 4.0).
    hysteresis : float, default 0.05
        Half-width of the relay's band in kg/s: switch to ``negative`` when
        ṁ_c < -hysteresis, back to ``positive`` when ṁ_c > +hysteresis, so
        the filter does not chatter around zero flow.
    """

    positive: float
    negative: float
    hysteresis: float = 0.05

    def __post_init__(self):
        _checks.positive("positive", self.positive)
        _checks.positive("negative", self.negative)
        _checks.nonnegative("hysteresis", self.hysteresis)
