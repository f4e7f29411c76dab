"""A nonlinear observer of the compressor mass flow that holds through deep surge.

A linear estimator (:func:`~compressor_control.surge_control.kalman_estimator`) knows the
compressor's slope at one point; over a surge cycle the slope runs from steeply negative
(reversed flow) to its positive peak left of the surge line. Bøhagen & Gravdahl's
circle-criterion observer (ACC 2007) instead copies the nonlinear duct law
ṁ̂' = (A_c/L_c)(Δp_c(ṁ̂, N) - (p̂_c - p_1)) with the rest of the rig, driven by the
measured pressures and speed, and injects the errors of what it predicts:

- the pressure p_c at the compressor outlet (with a discharge line: the observer's Padé
  model of the line carries q̂_i = (ṁ̂ - ṁ_b)/ρ to the measured plenum pressure p_2 at its
  far end and returns p̂_c);
- the plenum pressure's rate ṗ_2 = (c²/V)(ṁ_p - ṁ_t(p_2)), in the reduced-order form that
  needs no derivative: the state is w = x̂ - L_2 p_2.

With p_c alone a flow error that the line's inertance carries is seen only through the
line's resistance (the error's slowest mode is the zero of the line's input impedance,
about R A/(ρ l) = 0.4/s for the paper's line); the plenum's rate sees it at once.

**Convergence** (the circle criterion in Arcak & Kokotović's observer form). The map's
chord slope (Δp_c(ṁ̂) - Δp_c(ṁ_c))/(ṁ̂ - ṁ_c) is a_max - φ(t) with φ >= 0 wherever the
slope stays at or below a_max (mean value theorem). The error x̂ - x then obeys
ė = A_L e - (A_c/L_c) φ e_m b, A_L the injected error dynamics at the slope a_max: it tends
to zero for every such φ if A_L is Hurwitz and P(s) = (A_c/L_c) bᵀ(sI - A_L)⁻¹b is positive
real. The gain L is the Kalman gain (``ct.lqe``) of the error dynamics at a_max, and
:func:`mass_flow_observer` checks both conditions (Re P(jω) >= 0 on a frequency grid
beyond its fastest mode) or refuses. Without a line the result is a decay rate,
|e(t)| <= |e(0)| exp(-:attr:`~MassFlowObserver.slowest` t). With a line, the Padé line of
the observer is not the exact-delay line of the rig: that difference drives a bounded
error.
"""

import dataclasses
from dataclasses import dataclass

import control as ct
import numpy as np

from .. import _checks
from ..components.delay import checked_order
from ..components.greitzer import compressor_rise, greitzer_core
from ..components.map_law import map_weights
from ..components.valves import NO_VALVE_KIND, valve_flow
from ..errors import ConvergenceError, ParameterError
from ..model.operating_point import OperatingPoint
from ..signals import COMMANDS, POSITIONS, VALVE_INPUTS

__all__ = ["MassFlowObserver", "mass_flow_observer"]

#: What the observer reads, in the order of its measurement vector (positions: the valves'
#: actual openings; a valve without an actuator is at its command).
#: The valves of the observer's model (it refuses a suction chain, so a recycle valve too).
_VALVES = ("throttle_opening", "bleed_opening", "ccv_opening")
_POSITIONS, _COMMANDS = ([names[VALVE_INPUTS.index(v)] for v in _VALVES]
                         for names in (POSITIONS, COMMANDS))
MEASURED = ("p_c", "p_2", "speed", *_POSITIONS)
_P_C, _P_2, _SPEED, _THROTTLE, _BLEED, _CCV = range(len(MEASURED))


@dataclass(frozen=True, eq=False)
class MassFlowObserver:
    """The circle-criterion observer of ṁ_c (see :mod:`this module
    <compressor_control.surge_control.observers>`); build it with
    :func:`mass_flow_observer`.

    Parameters
    ----------
    law : GreitzerLaw
        The rig's compiled Greitzer parameters.
    line : tuple or None
        (A, B, C, D) of the Padé model line, inputs (q_i, p_j), outputs (p_i, q_j), in
        deviations from the operating point; None without a line.
    offsets : tuple
        (q_i, p_2, p_c) at that operating point.
    density : float
        The line's gas density in kg/m³ (q = ṁ/ρ).
    gain : numpy.ndarray
        L, (states, 2): the injections of the p_c error (zero without a line) and of the
        ṗ_2 error.
    sector : float
        (A_c/L_c) a_max in 1/s.
    slowest : float
        The slowest decay rate (1/s) of the injected linear error dynamics over the map's
        slopes; without a line the guaranteed rate of the nonlinear error.
    substeps : int
        RK4 steps per sample of a sampled observer.
    dt : float
        The sample period in s (0: continuous only).
    operating_values : dict
        ``m_c``, ``p_c``, ``p_2`` at the operating point (the default set-points).
    """

    law: tuple
    line: tuple | None
    offsets: tuple
    density: float
    gain: np.ndarray
    sector: float = 0.0
    slowest: float = 0.0
    substeps: int = 1
    dt: float = 0.0
    operating_values: dict = dataclasses.field(repr=False, default_factory=dict)

    estimates = ("m_c",)

    @property
    def state_labels(self):
        """The states x̂ (the state is w = x̂ - L_2 p_2): ``m_c_hat``, then the line's."""
        n = 0 if self.line is None else self.line[0].shape[0]
        return ("m_c_hat", *(f"line_x{k}_hat" for k in range(n)))

    def predicted(self, x_hat, measured):
        """(dx̂/dt of the model, p̂_c, ṗ̂_2) at the estimate ``x_hat``: the model's rates
        and the two predicted signals whose errors are injected.

        Parameters
        ----------
        x_hat : numpy.ndarray
            The estimated state.
        measured : numpy.ndarray
            p_c, p_2 (Pa), speed (rev/min), throttle, bleed and CCV openings.
        """
        g = self.law
        m_hat, speed, p_1 = x_hat[0], measured[_SPEED], g.p_ambient
        c, dc = np.empty((2, g.compressor.speeds.size))
        map_weights(g.compressor, speed, c, dc)
        rise = compressor_rise(g, m_hat, speed, c, dc, measured[_CCV])[0]
        p_2 = measured[_P_2]
        m_t = valve_flow(g.throttle, p_2, p_1, measured[_THROTTLE])[0]
        if self.line is None:  # p_c = p_2
            m_b = valve_flow(g.bleed, p_2, p_1, measured[_BLEED])[0]
            duct, plenum = greitzer_core(g, rise, p_2, p_1, m_hat - m_b, m_t)
            return np.array([duct]), p_2, plenum
        A, B, C, D = self.line
        m_b = valve_flow(g.bleed, measured[_P_C], p_1, measured[_BLEED])[0]
        q_i, p_20, p_c0 = self.offsets
        u = np.array([(m_hat - m_b) / self.density - q_i, p_2 - p_20])
        x_line = x_hat[1:]
        p_c = p_c0 + C[0] @ x_line + D[0] @ u
        q_j = -q_i + C[1] @ x_line + D[1] @ u
        duct, plenum = greitzer_core(g, rise, p_c, p_1, -self.density * q_j, m_t)
        return np.concatenate([[duct], A @ x_line + B @ u]), p_c, plenum

    def rates(self, w, measured):
        """dw/dt of the observer at its state ``w`` = x̂ - L_2 p_2.

        Parameters
        ----------
        w : numpy.ndarray
            The observer's state.
        measured : numpy.ndarray
            The measurements (:data:`MEASURED`, SI units).
        """
        f, p_c, p_2_rate = self.predicted(self.estimate(w, measured), measured)
        return f + self.gain[:, 0] * (measured[_P_C] - p_c) - self.gain[:, 1] * p_2_rate

    def estimate(self, w, measured):
        """x̂ at the state ``w`` with the measurements ``measured``.

        Parameters
        ----------
        w : numpy.ndarray
            The observer's state.
        measured : numpy.ndarray
            The measurements (:data:`MEASURED`).
        """
        return w + self.gain[:, 1] * measured[_P_2]

    def mass_flow(self, w, measured):
        """ṁ̂ in kg/s at the state ``w`` with the measurements ``measured``.

        Parameters
        ----------
        w : numpy.ndarray
            The observer's state.
        measured : numpy.ndarray
            The measurements (:data:`MEASURED`).
        """
        return self.estimate(w, measured)[0]

    def initial_state(self, m_c, measured):
        """The state w whose estimate is ``m_c`` (kg/s) at ``measured``, the model line at
        its operating point.

        Parameters
        ----------
        m_c : float
            The initial estimate in kg/s.
        measured : numpy.ndarray
            The measurements then (:data:`MEASURED`).
        """
        x_hat = np.zeros(len(self.state_labels))
        x_hat[0] = m_c
        return x_hat - self.gain[:, 1] * measured[_P_2]

    def advance(self, w, before, after, period):
        """The state ``period`` s on, by RK4 (:attr:`substeps` per :attr:`dt`) with the
        measurements interpolated linearly from ``before`` to ``after``.

        Parameters
        ----------
        w : numpy.ndarray
            The state now.
        before, after : numpy.ndarray
            The measurements now and ``period`` later.
        period : float
            The step in s.
        """
        n = max(1, int(np.ceil(self.substeps * period / self.dt))) if self.dt else 1
        h, slope = period / n, (after - before) / period
        for k in range(n):
            y0, y1 = before + slope * (k * h), before + slope * ((k + 1) * h)
            ym = 0.5 * (y0 + y1)
            k1 = self.rates(w, y0)
            k2 = self.rates(w + 0.5 * h * k1, ym)
            k3 = self.rates(w + 0.5 * h * k2, ym)
            k4 = self.rates(w + h * k3, y1)
            w = w + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(w)):
            raise ParameterError("measured", "drove the mass-flow observer's state to "
                                 "infinity or NaN")
        return w

    @property
    def system(self) -> ct.NonlinearIOSystem:
        """The observer as a continuous python-control system: inputs :data:`MEASURED`,
        output ``m_c_hat``, states w = x̂ - L_2 p_2."""
        def update(t, w, u, params):
            return self.rates(np.asarray(w), np.asarray(u))

        def output(t, w, u, params):
            return np.array([self.mass_flow(np.asarray(w), np.asarray(u))])

        return ct.nlsys(update, output, inputs=list(MEASURED), outputs=["m_c_hat"],
                        states=[f"w_{name}" for name in self.state_labels],
                        name="mass_flow_observer")

    def measured(self, outputs):
        """:data:`MEASURED` from a simulation's signals by name (a valve without its
        actuator is where its command puts it; a valve the rig lacks reads 0).

        Parameters
        ----------
        outputs : dict
            Signals by name: ``p_c``, ``p_2``, ``speed`` and each valve's position or
            command.

        Raises
        ------
        ParameterError
            Naming ``outputs`` where a signal the observer reads is missing.
        """
        has = (True, self.law.bleed.kind != NO_VALVE_KIND, self.law.ccv_gain > 0.0)
        needed = ["p_c", "p_2", "speed"]
        missing = [name for name in needed if name not in outputs]
        values = [outputs.get(name, 0.0) for name in needed]
        for position, command, present in zip(_POSITIONS, _COMMANDS, has, strict=True):
            if position in outputs or command in outputs or not present:
                values.append(outputs.get(position, outputs.get(command, 0.0)))
            else:
                missing.append(f"{position} or {command}")
        if missing:
            raise ParameterError("outputs", f"the mass-flow observer reads {missing}")
        return np.array(values, dtype=float)

    # The loop's sampled form (ObserverController): the state carries the last sample's
    # measurements, so that the next sample interpolates between the two.

    def loop_state(self, m_c, outputs):
        """The sampled loop's first state: the estimate ``m_c`` at the first sample.

        Parameters
        ----------
        m_c : float
            The first estimate in kg/s.
        outputs : dict
            The first sample's signals by name.
        """
        measured = self.measured(outputs)
        return np.concatenate([self.initial_state(m_c, measured), measured])

    def loop_step(self, state, outputs):
        """The loop state at the next sample.

        Parameters
        ----------
        state : numpy.ndarray
            The loop state at the previous sample.
        outputs : dict
            The next sample's signals by name.
        """
        n = len(self.state_labels)
        after = self.measured(outputs)
        return np.concatenate([self.advance(state[:n], state[n:], after, self.dt), after])

    def loop_estimates(self, state):
        """{"m_c": ṁ̂} of a sampled loop state.

        Parameters
        ----------
        state : numpy.ndarray
            The loop state.
        """
        n = len(self.state_labels)
        return {"m_c": float(self.mass_flow(state[:n], state[n:]))}


def _slopes(system, speeds):
    """The map's smallest and largest ∂Δp_c/∂ṁ at ``speeds`` over |ṁ| <= twice its largest
    measured flow (a surge cycle's range), Pa per kg/s."""
    law = system.law()._replace(ccv_gain=0.0)  # a CCV's loss only lowers the slope
    top = max(system.compressor.measured_flow(s) for s in speeds)
    slopes = []
    for speed in speeds:
        c, dc = np.empty((2, law.compressor.speeds.size))
        map_weights(law.compressor, speed, c, dc)
        slopes += [compressor_rise(law, m, speed, c, dc, 1.0)[1]
                   for m in np.linspace(-2.0 * top, 2.0 * top, 801)]
    return min(slopes), max(slopes)


def _linear_parts(observer, op):
    """(J, C) of the model at ``op``: ∂(dx̂/dt)/∂x̂ and the rows ∂p̂_c/∂x̂, ∂ṗ̂_2/∂x̂, by
    central differences (the model is linear in x̂ but for the map, whose slope enters J[0, 0]:
    exact to rounding)."""
    measured = np.array([op.p_c, op.p_2, op.speed, op.throttle_opening, op.bleed_opening,
                         op.ccv_opening])
    x0 = np.zeros(len(observer.state_labels))
    x0[0] = op.m_dot
    J, C = np.empty((x0.size, x0.size)), np.empty((2, x0.size))
    for j in range(x0.size):
        dx = np.zeros(x0.size)
        dx[j] = 1e-6 * max(abs(x0[j]), 1e-2)
        (f1, pc1, r1), (f0, pc0, r0) = (observer.predicted(x0 + s * dx, measured)
                                        for s in (1, -1))
        J[:, j] = (f1 - f0) / (2 * dx[j])
        C[:, j] = [(pc1 - pc0) / (2 * dx[j]), (r1 - r0) / (2 * dx[j])]
    return J, C


def _injection(J, C, line, noise):
    """The Kalman gain of the error dynamics (J, C), with the duct's and line's process
    noise and the two measurements' noise of ``noise``; a p_c row only with a line."""
    flow, line_noise, p_c, p_2_rate = noise
    n = J.shape[0]
    Q = np.diag([flow, *np.full(n - 1, line_noise)])
    rows = [0, 1] if line else [1]
    R = np.diag([p_c, p_2_rate])[np.ix_(rows, rows)]
    L = np.zeros((n, 2))
    L[:, rows] = ct.lqe(J, np.eye(n), C[rows], Q, R)[0]
    return L


def _circle_criterion(J_max, L, C, duct):
    """Raise unless J_max - L C is Hurwitz and P(jω) = duct e₀ᵀ(jωI - J_max + L C)⁻¹e₀ has
    Re >= 0 from 0 to 100 times its fastest mode."""
    A_L = J_max - L @ C
    poles = np.linalg.eigvals(A_L)
    if poles.real.max() >= 0:
        raise ConvergenceError("the mass-flow observer's error dynamics at the map's "
                               "steepest slope are not stable: raise the noise weights' "
                               "ratio of process to measurement noise")
    n = A_L.shape[0]
    omega = np.concatenate([[0.0], np.geomspace(1e-4, 100.0, 4000) * np.abs(poles).max()])
    e0 = np.eye(n)[0]
    P = duct * np.array([np.linalg.solve(1j * w * np.eye(n) - A_L, e0)[0] for w in omega])
    if P.real.min() < 0:
        worst = omega[np.argmin(P.real)]
        raise ConvergenceError(f"the circle criterion fails: Re P(jω) < 0 at ω = {worst:.4g} "
                               "rad/s; change the noise weights")


def mass_flow_observer(system, op, *, dt=None, flow_noise=1e-2, line_noise=1.0,
                       p_c_noise=1.0, p_2_rate_noise=1.0, speeds=None, pade_order=8,
                       ) -> MassFlowObserver:
    """The circle-criterion observer of the compressor mass flow of ``system``.

    Parameters
    ----------
    system : CompressionSystem
        A plenum rig, without a line or with one discharge line (no suction chain, no
        chain of elements).
    op : OperatingPoint
        Where the model line is linearised (the line is linear; with a nonlinear friction
        law its tangent there).
    dt : float, optional
        The sample period in s of the sampled observer (for
        :class:`~compressor_control.surge_control.ObserverController`).
    flow_noise : float, default 1e-2
        The design's process noise on the duct's flow, (kg/s)²/s.
    line_noise : float, default 1.0
        ... on each state of the model line (Pa²/s); with a line only.
    p_c_noise : float, default 1.0
        The design's noise on p_c, Pa²; with a line only.
    p_2_rate_noise : float, default 1.0
        ... on ṗ_2, (Pa/s)²; larger values trust the plenum less and pass less of p_2's
        noise into the estimate (L_2 p_2 is part of it).
    speeds : sequence of float, optional
        The speeds (rev/min) whose map slopes bound the sector; default ``op``'s speed.
    pade_order : int, default 8
        Padé order of the model line's delays.

    Returns
    -------
    MassFlowObserver

    Raises
    ------
    ParameterError
        Naming ``system`` (not a plenum rig with at most one line), ``op``, ``dt``, a noise
        weight, ``speeds`` or ``pade_order``.
    ConvergenceError
        If the gain designed does not pass the circle criterion.
    """
    _checks.instance("op", op, OperatingPoint)
    if not system.has_plenum or system.suction or (system.discharge and not system.single_line):
        raise ParameterError("system", "the mass-flow observer needs a plenum and at most one "
                             "discharge line (no suction chain, no chain of elements)")
    checked_order(pade_order)
    noise = tuple(_checks.positive(name, value) for name, value in [
        ("flow_noise", flow_noise), ("line_noise", line_noise), ("p_c_noise", p_c_noise),
        ("p_2_rate_noise", p_2_rate_noise)])
    speeds = [op.speed] if speeds is None else list(_checks.numbers_array("speeds", speeds))
    if not speeds or min(speeds) <= 0:
        raise ParameterError("speeds", "must be positive speeds in rev/min")
    law = system.law()
    lowest, steepest = _slopes(system, speeds)
    if system.discharge:
        model = system.pipeline.two_port(pade_order)
        parts = tuple(np.asarray(m) for m in (model.A, model.B, model.C, model.D))
        density = system.pipeline.density
        offsets = ((op.m_dot - op.m_bleed) / density, op.p_2, op.p_c)
    else:
        parts, density, offsets = None, 1.0, (0.0, op.p_2, op.p_c)
    n = 1 if parts is None else 1 + parts[0].shape[0]
    draft = MassFlowObserver(law, parts, offsets, density, np.zeros((n, 2)))
    J, C = _linear_parts(draft, op)

    c, dc = np.empty((2, law.compressor.speeds.size))
    map_weights(law.compressor, op.speed, c, dc)
    slope_op = compressor_rise(law, op.m_dot, op.speed, c, dc, op.ccv_opening)[1]

    def at_slope(a):  # J with the map's slope a in place of op's
        shifted = J.copy()
        shifted[0, 0] += law.duct * (a - slope_op)
        return shifted

    L = _injection(at_slope(steepest), C, parts is not None, noise)
    _circle_criterion(at_slope(steepest), L, C, law.duct)
    rates = [np.linalg.eigvals(at_slope(a) - L @ C) for a in np.linspace(lowest, steepest, 9)]
    slowest = float(min(-r.real.max() for r in rates))
    observer = dataclasses.replace(draft, gain=L, sector=law.duct * steepest, slowest=slowest,
                                   operating_values={"m_c": op.m_dot, "p_c": op.p_c,
                                                     "p_2": op.p_2})
    if dt is None:
        return observer
    period = _checks.positive("dt", dt)
    fastest = max(np.abs(r).max() for r in rates)
    return dataclasses.replace(observer, dt=period,
                               substeps=max(1, int(np.ceil(period * fastest))))
