"""Offset-free linear MPC of a valve, solved each sample by OSQP.

The prediction model is the Padé-linearised coupled plant on a zero-order hold at the sample
period, with a constant offset d on the measurement (the disturbance state of offset-free
MPC, estimated with the plant's state by :func:`~.estimators.kalman_estimator`). Each sample
the target (x_s, u_s) that puts the measurement on its set-point r despite d̂ is computed
from the model's steady state, and the controller solves over the horizon N

    min  Σ_(j<N) q (C (x_j - x_s))² + ρ Σ_i (u_i - u_s)² + (x_N - x_s)' P (x_N - x_s)
    s.t. lo <= u_i <= hi,   abs(u_i - u_(i-1)) <= rate_limit T

with P the discrete Riccati solution of the same weights: without active constraints the
solution is the LQR, so the loop around the open-loop unstable plant beyond the surge line
is stabilised whatever N (Mayne et al., Automatica 36 (2000), terminal cost), and N sets
how far ahead the bounds are seen. Solved with OSQP (the ``mpc`` extra:
``pip install compressor_control[mpc]``), warm-started from the last solution; the QP's
matrices are built once, only its linear term and the first move's bounds change.
"""

import time
from collections.abc import Mapping

import numpy as np
import scipy.sparse as sparse
from scipy.linalg import solve_discrete_are

from .. import _checks
from ..errors import ConvergenceError, ParameterError
from .estimators import kalman_estimator
from .sampled import SampledController, advance_estimate

__all__ = ["MPCController", "mpc_controller"]


def _condensed(A, B, Q, P, horizon):
    """(H, F_x, F_s) of the condensed cost over δu_0..δu_(N-1): the states x_1..x_N =
    S_x x_0 + S_u δu with stage weight Q and terminal weight P give
    ½ δu' H δu + (F_x x_0 - F_s x_s)' δu, H without the input weight."""
    n = A.shape[0]
    S_x = np.zeros((horizon * n, n))
    S_u = np.zeros((horizon * n, horizon))
    power = np.eye(n)
    columns = []  # A^k B
    for j in range(horizon):
        columns.append(power @ B[:, 0])
        power = A @ power
        S_x[j * n:(j + 1) * n] = power
    for j in range(horizon):
        for i in range(j + 1):
            S_u[j * n:(j + 1) * n, i] = columns[j - i]
    W = sparse.block_diag([Q] * (horizon - 1) + [P]).toarray()
    WS = W @ S_u
    stack = np.tile(np.eye(n), (horizon, 1))
    return 2.0 * S_u.T @ WS, 2.0 * WS.T @ S_x, 2.0 * WS.T @ stack


class MPCController(SampledController):
    """A linear MPC of one valve from one measurement (see :func:`mpc_controller`).

    Parameters
    ----------
    estimator : KalmanEstimator
        Sampled, with an offset state on the measurement.
    actuator, measurement : str
        The valve and the measured output.
    horizon : int
        N, samples predicted.
    bounds : (float, float)
        The command's range.
    rate_limit : float or None
        Largest command change per second.
    weights : mapping
        ``"output"``: q per SI unit squared; ``"input"``: ρ per unit opening squared.
    setpoint : float
        r, the measurement's target (SI).
    """

    def __init__(self, estimator, *, actuator, measurement, horizon, bounds, rate_limit,
                 weights, setpoint):
        super().__init__(actuator=actuator, sample_time=estimator.dt)
        import osqp  # the mpc extra

        self.estimator, self.measurement = estimator, measurement
        self.horizon = _checks.integer("horizon", horizon, 1)
        lo, hi = (_checks.real("bounds", b) for b in bounds)
        if not 0.0 <= lo < hi <= 1.0:
            raise ParameterError("bounds", f"must be 0 <= lo < hi <= 1, got {bounds!r}")
        self.bounds = (lo, hi)
        self.rate_limit = None if rate_limit is None else _checks.positive("rate_limit",
                                                                           rate_limit)
        if not isinstance(weights, Mapping) or set(weights) != {"output", "input"}:
            raise ParameterError("weights", 'must map "output" and "input" to weights')
        q = _checks.positive("weights['output']", weights["output"])
        rho = _checks.positive("weights['input']", weights["input"])
        self.setpoint = _checks.real("setpoint", setpoint)
        M = estimator.model
        offset = M.state_labels.index(f"{measurement}_offset")
        plant = [k for k in range(M.nstates) if k != offset]
        A = np.asarray(M.A)[np.ix_(plant, plant)]
        B = np.asarray(M.B)[plant][:, [M.input_labels.index(actuator)]]
        C = np.asarray(M.C)[[M.output_labels.index(measurement)]][:, plant]
        Q = q * C.T @ C
        Q = 0.5 * (Q + Q.T) + 1e-12 * np.trace(Q) * np.eye(len(plant))  # detectable
        P = solve_discrete_are(A, B, Q, np.array([[rho]]))
        N = self.horizon
        H, self._F_x, self._F_s = _condensed(A, B, Q, 0.5 * (P + P.T), N)
        self._plant, self._offset, self._rho = plant, offset, rho
        # The steady state of a constant input: x_s = (I - A)^-1 B u_s, its output g u_s.
        self._x_per_u = np.linalg.solve(np.eye(len(plant)) - A, B[:, 0])
        self._dc_gain = float((C @ self._x_per_u)[0])
        if abs(self._dc_gain) < 1e-12 * np.linalg.norm(C) * np.linalg.norm(B):
            raise ParameterError("measurement", f"{measurement!r} does not move with "
                                 f"{actuator!r} in steady state: no offset-free target")
        self._u_op = estimator.operating_values[actuator]
        self._y_op = estimator.operating_values[measurement]
        D = np.eye(N) - np.eye(N, k=-1)  # moves: u_i - u_(i-1)
        rows = [np.eye(N)] + ([D] if self.rate_limit is not None else [])
        self._solver = osqp.OSQP()
        self._solver.setup(sparse.csc_matrix(np.triu(H + 2.0 * rho * np.eye(N))),
                           np.zeros(N), sparse.csc_matrix(np.vstack(rows)),
                           *self._limits(self._u_op), verbose=False, eps_abs=1e-8,
                           eps_rel=1e-8, polishing=False, max_iter=20000)
        self._solved = osqp.SolverStatus.OSQP_SOLVED
        self.reset()

    def _limits(self, u_prev):
        """(l, u) of the constraints in deviations, the first move from ``u_prev``."""
        N, (lo, hi) = self.horizon, self.bounds
        lower, upper = np.full(N, lo - self._u_op), np.full(N, hi - self._u_op)
        if self.rate_limit is not None:
            step = self.rate_limit * self.sample_time
            first = np.zeros(N)
            first[0] = u_prev - self._u_op
            lower = np.concatenate([lower, first - step])
            upper = np.concatenate([upper, first + step])
        return lower, upper

    def reset(self):
        """Start at the operating point; clear the solve times."""
        self.state = np.zeros(self.estimator.model.nstates)
        self.previous = self._u_op
        self.solve_times = []

    def update(self, t, outputs):
        """Solve the QP at sample t and return u_0 (then advance the estimator).

        Parameters
        ----------
        t : float
            The sample instant in s.
        outputs : dict
            The simulation's signals there by name.

        Raises
        ------
        ConvergenceError
            If OSQP does not solve the QP.
        """
        start = time.perf_counter()
        x0 = self.state[self._plant]
        u_s = (self.setpoint - self._y_op - self.state[self._offset]) / self._dc_gain
        linear = (self._F_x @ x0 - self._F_s @ (self._x_per_u * u_s)
                  - 2.0 * self._rho * u_s * np.ones(self.horizon))
        lower, upper = self._limits(self.previous)
        self._solver.update(q=linear, l=lower, u=upper)
        result = self._solver.solve(raise_error=False)  # (a failure is named below)
        if result.info.status_val != self._solved:
            raise ConvergenceError(f"mpc: OSQP {result.info.status} at t = {t:g} s")
        command = float(np.clip(result.x[0] + self._u_op, *self.bounds))
        self.solve_times.append(time.perf_counter() - start)
        self.state = advance_estimate(self.estimator, self.state, self.actuator, command,
                                      outputs, t)
        self.previous = command
        return command


def mpc_controller(system, op, *, actuator, measurement, dt, horizon, bounds=(0.0, 1.0),
                   rate_limit=None, weights, process_noise, sensor_noise,
                   offset_noise=None, setpoint=None, pade_order=8) -> MPCController:
    """Offset-free linear MPC of ``actuator`` from ``measurement`` at ``op``.

    Parameters
    ----------
    system : CompressionSystem
        The rig (the valve with its Actuator).
    op : OperatingPoint
        The point the model is linearised at and held.
    actuator : str
        The valve commanded.
    measurement : str
        The measured output (``"p_2"``, ...).
    dt : float
        The sample period in s.
    horizon : int
        N, samples predicted (and moves optimised).
    bounds : (float, float), default (0.0, 1.0)
        The command's range.
    rate_limit : float, optional
        Largest command change in 1/s.
    weights : mapping
        ``{"output": q, "input": ρ}``: q per SI unit of the measurement squared, ρ per unit
        opening squared (of the command's distance from its target).
    process_noise, sensor_noise : mapping of str to float
        As for :func:`~compressor_control.surge_control.kalman_estimator` (per sample).
    offset_noise : float, optional
        The variance per sample of the measurement offset's random walk (default 1e-2 of
        the sensor's): larger tracks a model error faster.
    setpoint : float, optional
        The measurement's target (default its value at ``op``).
    pade_order : int, default 8
        Padé order of the line's delays.

    Returns
    -------
    MPCController
        A :class:`~compressor_control.surge_control.SampledController` for ``simulate``;
        its ``solve_times`` list the seconds each sample's QP took.

    Raises
    ------
    ParameterError
        Naming the argument; ``ModuleNotFoundError`` without OSQP (the ``mpc`` extra).
    """
    if not isinstance(sensor_noise, Mapping) or measurement not in sensor_noise:
        raise ParameterError("sensor_noise", f"needs the variance of {measurement!r}")
    offset = (1e-2 * _checks.positive(f"sensor_noise['{measurement}']",
                                      sensor_noise[measurement])
              if offset_noise is None else offset_noise)
    estimator = kalman_estimator(system, op, measurements=[measurement], dt=dt,
                                 process_noise=process_noise, sensor_noise=sensor_noise,
                                 output_disturbances={measurement: offset},
                                 pade_order=pade_order)
    target = estimator.operating_values[measurement] if setpoint is None else setpoint
    return MPCController(estimator, actuator=actuator, measurement=measurement,
                         horizon=horizon, bounds=bounds, rate_limit=rate_limit,
                         weights=weights, setpoint=target)
