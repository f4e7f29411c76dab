"""State estimation without a mass-flow sensor: a Kalman estimator on the linearised plant.

Anti-surge and active surge controllers most often measure pressures only; the compressor
mass flow is estimated. :func:`kalman_estimator` is the steady-state Kalman filter of the
Padé-linearised coupled plant (``ct.lqe``, or ``ct.dlqe`` on its zero-order-hold
discretisation), a python-control system in absolute units: it takes the named measurements
and the plant inputs and returns ``m_c_hat``, ``p_2_hat`` and the valves' ``<position>_hat``.
:class:`~compressor_control.surge_control.ObserverController` runs it in the loop.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field

import control as ct
import numpy as np

from .. import _checks
from ..errors import ParameterError
from ..signals import POSITIONS, VALVE_INPUTS
from .loop import operating_values

__all__ = ["KalmanEstimator", "kalman_estimator"]


def _variances(name, given, allowed):
    """The mapping ``given`` of signal names to variances (> 0), each name in ``allowed``."""
    if not isinstance(given, Mapping) or not given:
        raise ParameterError(name, f"must map signal names {list(allowed)} to variances")
    unknown = [k for k in given if k not in allowed]
    if unknown:
        raise ParameterError(name, f"{unknown} are not among {list(allowed)}")
    return {k: _checks.positive(f"{name}['{k}']", v) for k, v in given.items()}


@dataclass(frozen=True, eq=False)
class KalmanEstimator:
    """A steady-state Kalman estimator of a linearised compression system.

    x̂' = A x̂ + B δu + L (δy - C x̂) (continuous), or x̂[k+1] = A x̂[k] + B δu[k] +
    L (δy[k] - C x̂[k]) (sampled, the one-step predictor of ``ct.dlqe``), δ the deviations
    from the operating point; the estimates are the operating point's values plus C_e x̂.

    Parameters
    ----------
    model : control.StateSpace
        The (discretised) linear plant, states named.
    gain : numpy.ndarray
        L, (states, measurements).
    measurements, inputs : tuple of str
        The measured outputs and the plant inputs, in order.
    estimates : tuple of str
        The states estimated, named ``<state>_hat`` in :attr:`system`.
    operating_values : dict
        Every measurement, input and estimated state at the operating point (SI units).
    """

    model: ct.StateSpace
    gain: np.ndarray
    measurements: tuple
    inputs: tuple
    estimates: tuple
    operating_values: Mapping = field(repr=False)

    @property
    def dt(self):
        """The sample period in s (0: continuous)."""
        return self.model.dt if self.model.isdtime(strict=True) else 0

    def __post_init__(self):
        object.__setattr__(self, "_cached", self._build())  # (each sample uses them)

    def _matrices(self):
        """(A, B, C and D of the measurements, E selecting the estimated states)."""
        return self._cached

    def _build(self):
        M = self.model
        rows = [M.output_labels.index(name) for name in self.measurements]
        C, D = np.asarray(M.C)[rows], np.asarray(M.D)[rows]
        E = np.zeros((len(self.estimates), M.nstates))
        for i, name in enumerate(self.estimates):
            E[i, M.state_labels.index(name)] = 1.0
        return np.asarray(M.A), np.asarray(M.B), C, D, E

    def advance(self, state, measured, inputs):
        """The next state x̂[k+1] of a sampled estimator.

        Parameters
        ----------
        state : numpy.ndarray
            x̂[k], deviations from the operating point.
        measured : sequence of float
            The measurements at sample k (absolute, in the order of ``measurements``).
        inputs : sequence of float
            The plant inputs held over the sample (absolute, in the order of ``inputs``).
        """
        A, B, C, D, _ = self._matrices()
        du = np.asarray(inputs, dtype=float) - self._offsets(self.inputs)
        dy = np.asarray(measured, dtype=float) - self._offsets(self.measurements)
        return A @ state + B @ du + self.gain @ (dy - C @ state - D @ du)

    def estimate(self, state):
        """The estimates (absolute, in the order of ``estimates``) at state x̂.

        Parameters
        ----------
        state : numpy.ndarray
            x̂, deviations from the operating point.
        """
        return self._offsets(self.estimates) + self._matrices()[4] @ state

    def _offsets(self, names):
        return np.array([self.operating_values[name] for name in names])

    @property
    def system(self) -> ct.NonlinearIOSystem:
        """The estimator as a python-control system: inputs the measurements then the plant
        inputs (absolute), outputs ``<state>_hat`` (absolute); continuous or with the
        model's ``dt``."""
        A, B, C, D, _ = self._matrices()
        m = len(self.measurements)
        L = self.gain
        y0, u0 = self._offsets(self.measurements), self._offsets(self.inputs)

        def update(t, x, u, params):
            dy, du = np.asarray(u[:m]) - y0, np.asarray(u[m:]) - u0
            return A @ x + B @ du + L @ (dy - C @ x - D @ du)

        def output(t, x, u, params):
            return self.estimate(np.asarray(x))

        return ct.nlsys(update, output, inputs=[*self.measurements, *self.inputs],
                        outputs=[f"{name}_hat" for name in self.estimates],
                        states=[f"{name}_hat" for name in self.model.state_labels],
                        dt=self.model.dt, name="kalman_estimator")


def _with_offsets(model, names):
    """``model`` with a constant offset state ``<name>_offset`` added to each output
    ``names`` (held: d[k+1] = d[k], or d' = 0)."""
    n, k = model.nstates, len(names)
    A = np.zeros((n + k, n + k))
    A[:n, :n] = model.A
    if model.isdtime(strict=True):
        A[n:, n:] = np.eye(k)
    B = np.vstack([np.asarray(model.B), np.zeros((k, model.ninputs))])
    C = np.hstack([np.asarray(model.C), np.zeros((model.noutputs, k))])
    for j, name in enumerate(names):
        C[model.output_labels.index(name), n + j] = 1.0
    return ct.ss(A, B, C, model.D, model.dt, inputs=model.input_labels,
                 outputs=model.output_labels,
                 states=[*model.state_labels, *(f"{name}_offset" for name in names)])


def kalman_estimator(system, op, *, measurements, process_noise, sensor_noise, dt=None,
                     output_disturbances=None, pade_order=8) -> KalmanEstimator:
    """The steady-state Kalman estimator of ``system`` linearised at ``op``.

    Parameters
    ----------
    system : CompressionSystem
        The rig (a valve driven by a controller needs its actuator: its position is a
        state).
    op : OperatingPoint
        The operating point.
    measurements : sequence of str
        The measured outputs (``"p_2"``, ``"p_c"``, ...): no mass flow needed.
    process_noise : mapping of str to float
        Variance of the white noise entering through each named plant input (the
        throttle's: the unknown load), in its unit squared (per second for a continuous
        estimator, per sample for a sampled one).
    sensor_noise : mapping of str to float
        Variance of each measurement's noise in its SI unit squared (every measurement).
    dt : float, optional
        A sample period in s: the plant discretised with a zero-order hold
        (``ct.c2d``) and the estimator the one-step predictor of ``ct.dlqe``.
    output_disturbances : mapping of str to float, optional
        Measurements that carry a constant unknown offset d (y = C x + d, d' = 0: the
        model error an offset-free controller removes), each with the variance of d's
        random walk (per second, or per sample); d is the state ``<measurement>_offset``.
    pade_order : int, default 8
        Padé order of the line's delays.

    Returns
    -------
    KalmanEstimator
        Its :attr:`~KalmanEstimator.system` is the python-control system.

    Raises
    ------
    ParameterError
        Naming the argument: an unknown measurement or input, a variance <= 0, a
        measurement without its noise.
    """
    measurements = tuple(measurements)
    if not measurements:
        raise ParameterError("measurements", "needs at least one measured output")
    unknown = [k for k in measurements if k not in system.outputs]
    if unknown:
        raise ParameterError("measurements", f"{unknown} are not outputs {system.outputs}")
    model = system.linearize(op, pade_order=pade_order)
    q = _variances("process_noise", process_noise, model.input_labels)
    r = _variances("sensor_noise", sensor_noise, measurements)
    missing = [k for k in measurements if k not in r]
    if missing:
        raise ParameterError("sensor_noise", f"no variance for {missing}")
    if dt is not None:
        model = ct.c2d(model, _checks.positive("dt", dt), method="zoh")
    G = np.asarray(model.B)[:, [model.input_labels.index(k) for k in q]]
    Q = G @ np.diag(list(q.values())) @ G.T
    if output_disturbances is not None:
        offsets = _variances("output_disturbances", output_disturbances, measurements)
        model = _with_offsets(model, list(offsets))
        Q = np.block([[Q, np.zeros((Q.shape[0], len(offsets)))],
                      [np.zeros((len(offsets), Q.shape[0])), np.diag(list(offsets.values()))]])
    rows = [model.output_labels.index(k) for k in measurements]
    C = np.asarray(model.C)[rows]
    Q = 0.5 * (Q + Q.T)  # symmetric to the bit (python-control checks it exactly)
    R = np.diag([r[k] for k in measurements])
    eye = np.eye(model.nstates)
    solve = ct.lqe if dt is None else ct.dlqe
    gain = solve(model.A, eye, C, Q, R)[0]
    estimates = ("m_c", "p_2", *(name for name in POSITIONS if name in model.state_labels))
    values = operating_values(op, ["m_c", "p_c", "p_2", "m_t", "m_b"])
    for position, valve in zip(POSITIONS, VALVE_INPUTS, strict=True):
        values[valve] = values[position] = getattr(op, valve)
    values["speed"], values["drive_torque"] = op.speed, op.drive_torque
    return KalmanEstimator(model, np.asarray(gain), measurements, tuple(model.input_labels),
                           estimates, values)
