"""Compressor characteristics Δp_c(ṁ, N): fitted speed lines with fan-law interpolation.

Each speed line is built as the paper describes for its Fig. 3:

* **stable branch** (ṁ >= ṁ_peak): a least-squares polynomial through the
  measured (stable) points; beyond the largest measured flow it continues
  linearly with the end slope;
* **positive-slope branch** (0 <= ṁ < ṁ_peak), unmeasurable in steady
  operation: the Moore–Greitzer cubic Δp_0 + (Δp_peak - Δp_0)(3x² - 2x³),
  x = ṁ/ṁ_peak, from the shut-off head Δp_0 (zero slope at ṁ = 0) to the
  polynomial's peak (zero slope there);
* **reverse flow** (ṁ < 0): Δp_0 + k_r ṁ², by default with the cubic's
  curvature at ṁ = 0 (k_r = 3 (Δp_peak - Δp_0)/ṁ_peak²), so the line is C²
  at ṁ = 0 and C¹ at the peak.

Between speed lines the map interpolates in the fan-law variables: with
F_k(μ) = Δp_k(μ N_k)/N_k² (μ = ṁ/N), Δp_c(ṁ, N) = N² Σ_k c_k(N) F_k(ṁ/N),
where c_k(N) are the weights of a cubic Hermite interpolant in N whose node
slopes are the three-point (parabolic) derivatives. The map is therefore
exact on the fan laws (ṁ ∝ N, Δp ∝ N²) wherever the lines are similar,
equals each measured line at its speed, and is C¹ in N, so ∂Δp_c/∂N is
continuous at the measured speeds. With two lines it is linear in N.
Speeds are in rev/min, mass flows in kg/s, pressures in Pa.
"""

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ApproximationWarning, ParameterError
from .map_law import MapTable, map_points, map_table, map_weights, read_only, speed_line_points

__all__ = ["EXTRAPOLATION_MARGIN", "CompressorMap", "SpeedLine"]

#: How far beyond its measured speeds (relative) a map scaled by the fan laws
#: (``extrapolate=True``) is used without an ApproximationWarning.
EXTRAPOLATION_MARGIN = 0.2


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class SpeedLine:
    """One speed line Δp_c(ṁ) at a fixed speed, piecewise as in the module notes.

    Build it with :meth:`fit` (from measured points) or :meth:`moore_greitzer`.

    Parameters
    ----------
    speed : float
        Rotor speed in rev/min.
    stable : numpy.ndarray
        Polynomial coefficients (highest power first, ``numpy.polyval`` order)
        of the stable branch in ṁ (kg/s) → Δp (Pa).
    peak_flow, peak_pressure : float
        ṁ_peak (kg/s) and Δp_peak (Pa), where the stable branch has zero slope.
    shutoff_pressure : float
        Δp_0 at ṁ = 0, in Pa.
    max_flow : float
        Largest measured flow; beyond it the stable branch is linear.
    reverse_coefficient : float
        k_r in Pa/(kg/s)² of the reverse-flow branch.
    points : numpy.ndarray
        The (ṁ, Δp) points the line was fitted to, shape (n, 2).
    cubic_stable : bool, default False
        The stable branch is the Moore–Greitzer cubic itself (no linear continuation).
    """

    speed: float
    stable: np.ndarray
    peak_flow: float
    peak_pressure: float
    shutoff_pressure: float
    max_flow: float
    reverse_coefficient: float
    points: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    cubic_stable: bool = False

    @classmethod
    def fit(cls, speed, m_dot, pressure_rise, *, shutoff_pressure, degree: int = 3,
            reverse_coefficient: float | None = None) -> "SpeedLine":
        """Fit a speed line through measured stable points.

        Parameters
        ----------
        speed : float
            Rotor speed in rev/min.
        m_dot, pressure_rise : array_like
            Measured mass flows (kg/s, > 0) and pressure rises (Pa, > 0).
        shutoff_pressure : float
            Shut-off head Δp_0 in Pa (the valley of the characteristic), below
            the peak of the fitted polynomial.
        degree : int, default 3
            Degree of the least-squares polynomial (2 or more, below the
            number of points unless it interpolates).
        reverse_coefficient : float, optional
            k_r of the reverse-flow branch in Pa/(kg/s)²; default: the cubic's
            curvature at ṁ = 0.

        Raises
        ------
        ParameterError
            If the points are too few, not positive, or the fitted polynomial
            has no peak at or left of the smallest measured flow.
        """
        speed = _checks.positive("speed", speed)
        m = _checks.numbers_array("m_dot", m_dot)
        dp = _checks.numbers_array("pressure_rise", pressure_rise)
        degree = _checks.integer("degree", degree, 2)
        if m.ndim != 1 or m.shape != dp.shape:
            raise ParameterError("points", f"speed {speed:g}: m_dot and pressure_rise must be "
                                 "1-D arrays of equal length")
        if m.size < degree + 1:
            raise ParameterError("points", f"speed {speed:g}: {m.size} points cannot fit a "
                                 f"degree-{degree} polynomial (need {degree + 1})")
        if not (np.all(np.isfinite(m)) and np.all(np.isfinite(dp))) or np.any(m <= 0) or np.any(
                dp <= 0):
            raise ParameterError("points", f"speed {speed:g}: mass flows and pressure rises "
                                 "must be finite and > 0")
        order = np.argsort(m)
        m, dp = m[order], dp[order]
        coeffs = np.polyfit(m, dp, degree)
        peak_flow = _peak(coeffs, m[0], speed)
        peak_pressure = float(np.polyval(coeffs, peak_flow))
        shutoff = _checks.positive("shutoff_pressure", shutoff_pressure)
        if shutoff >= peak_pressure:
            raise ParameterError("shutoff_pressure", f"speed {speed:g}: {shutoff:g} Pa must lie "
                                 f"below the peak {peak_pressure:g} Pa")
        if reverse_coefficient is None:
            reverse_coefficient = 3.0 * (peak_pressure - shutoff) / peak_flow**2
        reverse = _checks.nonnegative("reverse_coefficient", reverse_coefficient)
        return cls(speed, coeffs, peak_flow, peak_pressure, shutoff, float(m[-1]), reverse,
                   np.column_stack([m, dp]))

    @classmethod
    def moore_greitzer(cls, speed, *, shutoff_pressure, semi_height, semi_width) -> "SpeedLine":
        """The Moore–Greitzer cubic Δp_0 + H (1 + 1.5 (ṁ/W - 1) - 0.5 (ṁ/W - 1)³).

        Parameters
        ----------
        speed : float
            Rotor speed in rev/min at which the cubic holds.
        shutoff_pressure : float
            Δp_0 in Pa.
        semi_height : float
            H in Pa: the peak is Δp_0 + 2H.
        semi_width : float
            W in kg/s: the peak lies at ṁ = 2W.

        Notes
        -----
        The same cubic holds for all ṁ, reverse flow included; its stable branch
        is the cubic's right half, so the line is C^∞.
        """
        speed = _checks.positive("speed", speed)
        dp0 = _checks.positive("shutoff_pressure", shutoff_pressure)
        h = _checks.positive("semi_height", semi_height)
        w = _checks.positive("semi_width", semi_width)
        # Δp_0 + H(3x² - 2x³)·... with x = ṁ/(2W) written as a polynomial in ṁ.
        coeffs = np.array([-0.5 * h / w**3, 1.5 * h / w**2, 0.0, dp0])
        return cls(speed, coeffs, 2.0 * w, dp0 + 2.0 * h, dp0, np.inf, 0.0, cubic_stable=True)

    def __post_init__(self):
        speed = _checks.positive("speed", self.speed)
        stable = _checks.frozen_array("stable", self.stable, ndim=1)
        if stable.size < 2:
            raise ParameterError("stable", f"speed {speed:g}: needs two or more coefficients")
        points = _checks.frozen_array("points", np.reshape(self.points, (-1, 2))
                                      if np.size(self.points) else np.empty((0, 2)), ndim=2)
        peak_flow = _checks.positive("peak_flow", self.peak_flow)
        peak = _checks.positive("peak_pressure", self.peak_pressure)
        shutoff = _checks.positive("shutoff_pressure", self.shutoff_pressure)
        if shutoff >= peak:
            raise ParameterError("shutoff_pressure", f"speed {speed:g}: {shutoff:g} Pa must lie "
                                 f"below the peak {peak:g} Pa")
        if _checks.positive_or_inf("max_flow", self.max_flow) < peak_flow:
            raise ParameterError("max_flow", f"speed {speed:g}: must be >= peak_flow "
                                 f"{peak_flow:g}, got {self.max_flow!r}")
        _checks.nonnegative("reverse_coefficient", self.reverse_coefficient)
        _checks.boolean("cubic_stable", self.cubic_stable)
        # The branches join at the peak: the stable polynomial must pass through it flat.
        at_peak = float(np.polyval(stable, peak_flow))
        slope = float(np.polyval(np.polyder(stable), peak_flow))
        if abs(at_peak - peak) > 1e-6 * peak:
            raise ParameterError("peak_pressure", f"speed {speed:g}: {peak:g} Pa, but the stable "
                                 f"polynomial gives {at_peak:g} Pa at peak_flow")
        if abs(slope) * peak_flow > 1e-6 * peak:
            raise ParameterError("peak_flow", f"speed {speed:g}: the stable polynomial's slope "
                                 f"there is {slope:g} Pa/(kg/s), not zero")
        object.__setattr__(self, "stable", stable)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "_table", map_table([self]))

    def pressure_rise(self, m_dot):
        """Δp_c in Pa at mass flows ``m_dot`` (kg/s), vectorised (a float for a float).

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow in kg/s.
        """
        return self._evaluate(m_dot)[0]

    def slope(self, m_dot):
        """∂Δp_c/∂ṁ in Pa/(kg/s) at ``m_dot`` (kg/s), vectorised (a float for a float).

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow in kg/s.
        """
        return self._evaluate(m_dot)[1]

    def _evaluate(self, m_dot):
        m = _checks.numbers_array("m_dot", m_dot)
        if not np.all(np.isfinite(m)):
            raise ParameterError("m_dot", "must be finite")
        out = np.empty((2, m.size))
        speed_line_points(self._table, 0, np.ascontiguousarray(m).ravel(), out)
        return tuple(float(r[0]) if m.ndim == 0 else r.reshape(m.shape) for r in out)


def _peak(coeffs, smallest_flow, speed):
    """The maximum of the stable polynomial at or left of the smallest measured flow."""
    derivative = np.polyder(coeffs)
    roots = np.roots(derivative)
    curvature = np.polyval(np.polyder(derivative), roots.real)
    candidates = [r.real for r, c in zip(roots, curvature, strict=True)
                  if abs(r.imag) < 1e-9 * max(1.0, abs(r)) and c < 0 and 0 < r.real]
    # Allow the peak a hair right of the first point (rounding of an exact fit).
    candidates = [r for r in candidates if r <= smallest_flow * (1 + 1e-9)]
    if not candidates:
        raise ParameterError("points", f"speed {speed:g}: the fitted polynomial has no peak "
                             f"in (0, {smallest_flow:g}] kg/s; measured points must lie on the "
                             "stable (negative-slope) side, right of the peak")
    return min(max(candidates), smallest_flow)


@dataclass(frozen=True)
class CompressorMap:
    """A compressor map: speed lines interpolated with fan-law scaling.

    Parameters
    ----------
    lines : sequence of SpeedLine
        At distinct speeds (sorted on construction).
    extrapolate : bool, default False
        Outside the speed range, scale the nearest line by the fan laws instead
        of raising; more than :data:`EXTRAPOLATION_MARGIN` (20 %) beyond the measured
        speeds with an :class:`ApproximationWarning`. A single-line map (for example
        :meth:`moore_greitzer`) always scales that way.

    Examples
    --------
    >>> cmap = CompressorMap.moore_greitzer(speed=15000.0, shutoff_pressure=3e4,
    ...                                     semi_height=1.5e4, semi_width=1.5)
    >>> round(float(cmap.pressure_rise(3.0, 15000.0)), 6)  # the peak, Δp_0 + 2H
    60000.0
    """

    lines: tuple
    extrapolate: bool = False

    def __post_init__(self):
        _checks.boolean("extrapolate", self.extrapolate)
        lines = tuple(self.lines)
        if not all(isinstance(line, SpeedLine) for line in lines):
            raise ParameterError("lines", "must be SpeedLine objects")
        lines = tuple(sorted(lines, key=lambda line: line.speed))
        if not lines:
            raise ParameterError("lines", "a map needs at least one speed line")
        speeds = [line.speed for line in lines]
        if len(set(speeds)) != len(speeds):
            raise ParameterError("lines", f"speeds must be distinct, got {speeds}")
        object.__setattr__(self, "lines", lines)
        object.__setattr__(self, "_table", map_table(lines))

    @property
    def table(self) -> MapTable:
        """The map as the compiled law takes it (a :class:`~.map_law.MapTable`, read-only)."""
        return read_only(self._table)

    def law(self) -> MapTable:
        """The map's :class:`~.map_law.MapTable` for the compiled laws (the types the
        simulator's copies have: not for editing, the map is frozen)."""
        return self._table

    @classmethod
    def from_points(cls, points, *, shutoff_pressure, degree: int = 3,
                    extrapolate: bool = False,
                    reverse_coefficient=None) -> "CompressorMap":
        """Build a map from measured points.

        Parameters
        ----------
        points : array_like, shape (n, 3)
            Rows (speed in rev/min, mass flow in kg/s, pressure rise in Pa)
            of stable operating points; rows of equal speed form a line.
        shutoff_pressure : float or mapping of speed to float
            Shut-off head Δp_0 in Pa per line; a single value is taken at the
            lowest speed and fan-law scaled (∝ N²) to the others.
        degree : int, default 3
            Polynomial degree of each stable branch.
        extrapolate : bool, default False
            See the class.
        reverse_coefficient : mapping of speed to float, optional
            k_r of the reverse-flow branch per line in Pa/(kg/s)² (see :meth:`SpeedLine.fit`);
            lines not in it take the default.
        """
        arr = _checks.numbers_array("points", points)
        reverse = {} if reverse_coefficient is None else reverse_coefficient
        if not isinstance(reverse, Mapping):
            raise ParameterError("reverse_coefficient", f"must map speeds to k_r, got "
                                 f"{reverse_coefficient!r}")
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise ParameterError("points", "must have shape (n, 3): speed, m_dot, pressure_rise")
        speeds = np.unique(arr[:, 0])
        lines = []
        for speed in speeds:
            rows = arr[arr[:, 0] == speed]
            if isinstance(shutoff_pressure, Mapping):
                if speed not in shutoff_pressure:
                    raise ParameterError("shutoff_pressure", f"no value for speed {speed:g}")
                dp0 = shutoff_pressure[speed]
            else:
                dp0 = _checks.positive("shutoff_pressure", shutoff_pressure) * (
                    speed / speeds[0]) ** 2
            lines.append(SpeedLine.fit(speed, rows[:, 1], rows[:, 2], shutoff_pressure=dp0,
                                       degree=degree, reverse_coefficient=reverse.get(speed)))
        for name, given in (("reverse_coefficient", reverse), ("shutoff_pressure",
                                                               shutoff_pressure)):
            unused = sorted(set(given) - set(speeds.tolist())) if isinstance(
                given, Mapping) else []
            if unused:  # a speed the map does not have: a typo, not to be dropped silently
                raise ParameterError(name, f"no speed line at {unused[0]:g} rev/min (the "
                                     f"map's speeds: {speeds.tolist()})")
        return cls(tuple(lines), extrapolate=extrapolate)

    @classmethod
    def moore_greitzer(cls, *, speed, shutoff_pressure, semi_height,
                       semi_width) -> "CompressorMap":
        """A single Moore–Greitzer cubic at ``speed`` (rev/min), fan-law scaled to other speeds.

        See :meth:`SpeedLine.moore_greitzer` for the parameters.

        Parameters
        ----------
        speed : float
            Speed of the cubic in rev/min.
        shutoff_pressure : float
            Δp_0 in Pa.
        semi_height : float
            H in Pa.
        semi_width : float
            W in kg/s.
        """
        line = SpeedLine.moore_greitzer(speed, shutoff_pressure=shutoff_pressure,
                                        semi_height=semi_height, semi_width=semi_width)
        return cls((line,), extrapolate=True)

    @property
    def speeds(self):
        """Speeds of the speed lines in rev/min."""
        return np.array([line.speed for line in self.lines])

    def pressure_rise(self, m_dot, speed):
        """Δp_c(ṁ, N) in Pa, broadcasting ``m_dot`` (kg/s) against ``speed`` (rev/min).

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow in kg/s.
        speed : float or array_like
            Rotor speed in rev/min.
        """
        return self._evaluate(m_dot, speed, derivative=None)

    def slope(self, m_dot, speed):
        """∂Δp_c/∂ṁ in Pa/(kg/s), broadcasting like :meth:`pressure_rise`.

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow in kg/s.
        speed : float or array_like
            Rotor speed in rev/min.
        """
        return self._evaluate(m_dot, speed, derivative="flow")

    def speed_derivative(self, m_dot, speed):
        """∂Δp_c/∂N in Pa/(rev/min), analytic, broadcasting like :meth:`pressure_rise`.

        Continuous in N inside the measured range (the interpolation is C¹);
        outside it, with ``extrapolate=True``, the fan-law derivative of the
        nearest line.

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow in kg/s.
        speed : float or array_like
            Rotor speed in rev/min.
        """
        return self._evaluate(m_dot, speed, derivative="speed")

    def measured_flow(self, speed) -> float:
        """The largest measured flow at ``speed`` in kg/s: that of each speed line carrying
        weight there, scaled by the fan law ṁ ∝ N, the smallest of them. Beyond it the map
        continues the measured points linearly (an :class:`ApproximationWarning` where an
        equilibrium or a simulation goes there).

        Parameters
        ----------
        speed : float
            Rotor speed in rev/min.
        """
        speed = self._check_speed(speed)
        weights, _ = self._weights(speed)
        return float(min(line.max_flow * speed / line.speed
                         for line, c in zip(self.lines, weights, strict=True) if c != 0.0))

    def warn_beyond_measured(self, m_dot, speed, what: str, *, stacklevel: int = 3) -> None:
        """An :class:`ApproximationWarning` if ``m_dot`` (kg/s) exceeds :meth:`measured_flow`
        at ``speed``; ``what`` says where the flow comes from.

        Parameters
        ----------
        m_dot : float
            Mass flow in kg/s.
        speed : float
            Rotor speed in rev/min.
        what : str
            Where the flow comes from, to start the message.
        stacklevel : int, default 3
            As for ``warnings.warn``.
        """
        limit = self.measured_flow(speed)
        if m_dot > limit:  # never for a line measured to infinity (Moore–Greitzer)
            warnings.warn(ApproximationWarning(
                f"{what}: compressor flow {m_dot:.4g} kg/s at {speed:g} rev/min is beyond the "
                f"largest measured flow there, {limit:.4g} kg/s; the map continues its "
                "measured points linearly"), stacklevel=stacklevel)

    def peak(self, speed):
        """(ṁ_peak, Δp_peak) of the characteristic at ``speed``: the top of the speed line.

        Found as the zero of the slope between the fan-law-scaled peaks of the
        lines that carry weight at ``speed``.

        Parameters
        ----------
        speed : float
            Rotor speed in rev/min.
        """
        return _map_peak(self, float(self._check_speed(speed)))

    def _check_speed(self, speed):
        speed = _checks.positive("speed", speed)
        low, high = self.lines[0].speed, self.lines[-1].speed
        if len(self.lines) == 1 or low <= speed <= high:
            return speed
        if not self.extrapolate:
            raise ParameterError("speed", f"{speed:g} rev/min is outside the measured speeds "
                                 f"{low:g}-{high:g} rev/min "
                                 "(CompressorMap(..., extrapolate=True) scales the nearest line)")
        if not (1.0 - EXTRAPOLATION_MARGIN) * low <= speed <= (1.0 + EXTRAPOLATION_MARGIN) * high:
            warnings.warn(ApproximationWarning(
                f"speed {speed:g} rev/min is more than {EXTRAPOLATION_MARGIN:.0%} beyond the "
                f"measured speeds {low:g}-{high:g} rev/min: the fan-law scaling of the nearest "
                f"line is an extrapolation there"), stacklevel=4)
        return speed

    def _weights(self, speed):
        """Interpolation weights c_k(N) over the lines and their derivatives dc_k/dN."""
        c, dc = np.empty(len(self.lines)), np.empty(len(self.lines))
        map_weights(self._table, float(speed), c, dc)
        return c, dc

    def _evaluate(self, m_dot, speed, *, derivative):
        which = {None: 0, "flow": 1, "speed": 2}[derivative]
        m, n = _checks.broadcast(m_dot=m_dot, speed=speed)
        if np.any(~np.isfinite(m)):
            raise ParameterError("m_dot", "must be finite")
        for value in np.unique(n):
            self._check_speed(float(value))
        out = np.empty((3, m.size))
        map_points(self._table, np.ascontiguousarray(m).ravel(),
                   np.ascontiguousarray(n).ravel(), out)
        return float(out[which, 0]) if m.ndim == 0 else out[which].reshape(m.shape)


@lru_cache(maxsize=256)  # an equilibrium needs the peak; a surge-line scan asks ~50 times
def _map_peak(compressor, speed):
    weights, _ = compressor._weights(speed)
    flows = [line.peak_flow * speed / line.speed
             for line, c in zip(compressor.lines, weights, strict=True) if c != 0.0]
    a, b = min(flows), max(flows)
    if b - a < 1e-12 * b:
        m_peak = a
    else:
        m_peak = brentq(lambda m: float(compressor.slope(m, speed)), 0.9 * a, 1.1 * b,
                        xtol=1e-14 * b)
    return float(m_peak), float(compressor.pressure_rise(m_peak, speed))
