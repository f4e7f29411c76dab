"""Time responses of linear systems with exact delays (:class:`~compressor_control.delays.
DelayStateSpace`, issue #24 item 4): ``forced_response``, ``step_response``,
``impulse_response`` and ``initial_response``, returning ``control.TimeResponseData``.

The system is marched by the classical Runge–Kutta method on its rational part::

    dx/dt = A x + B1 u + B2 w,   z = C2 x + D21 u + D22 w,   w_k(t) = z_k(t - tau_k)

with z's history stored at every step with its slope (C2 x' + D21 u' + D22 w') and read τ
later on that step's cubic Hermite interpolant (the kernel's, :func:`.kinks.hermite`), which
needs no neighbouring step: every step is smooth inside. Every discontinuity is known before
the run, so every one is a step's end: the start (z jumps from its past), the corners of a
piecewise-linear input, the impulses, and their echoes k_1 τ_1 + k_2 τ_2 + ... later.
Through a retarded system (D22 = 0) each pass smooths a discontinuity by one derivative, so
echoes are followed to :data:`~.structures.MAX_KINK_ORDER`; through a neutral one (D22 != 0)
a jump comes back as a jump, so every echo within the run is a step's end. At a
discontinuity z's history holds both one-sided values, and each stage of a step reads the
side it lies on: the order holds (fourth) on both kinds.
"""

import warnings

import control as ct
import numpy as np
from numba import njit

from .. import _checks
from .._jit import ALLOCATING, INNER
from ..components.delay_systems import as_delay_system
from ..errors import ParameterError
from .history import locate
from .kinks import hermite, hermite_slope
from .structures import MAX_KINK_ORDER

__all__ = ["forced_response", "impulse_response", "initial_response", "step_response"]

#: The most discontinuities (starts, corners, impulses and their echoes) one response tracks:
#: each is a step's end (a dense input through a neutral loop with incommensurate delays
#: multiplies them).
MAX_KINKS = 2_000_000

#: Kinks and samples closer than this fraction of the step are one instant.
_SAME_INSTANT = 1e-9


# -- the compiled march ---------------------------------------------------------------------
@njit(**INNER)
def _read(Th, Zh, Sh, last, q, side, spacing, column, cursor, work):
    """z_column and its slope at time q from the history (samples 0..last, values Zh and
    slopes Sh): the step's cubic Hermite interpolant; at a sample within rounding of q, its
    left (side < 0) or right (side > 0) value. Returns (value, slope, cursor)."""
    k = locate(Th, 0, last, q, cursor)
    eps = _SAME_INSTANT * spacing + 1e-14 * abs(q)
    j = -1
    if q - Th[k] <= eps:
        j = k
    elif k + 1 <= last and Th[k + 1] - q <= eps:
        j = k + 1
    if j >= 0:  # a sample: at a discontinuity (two samples at one time) the side asked for
        t_j = Th[j]
        while j > 0 and Th[j - 1] == t_j:
            j -= 1
        if side > 0 and j + 1 <= last and Th[j + 1] == t_j:
            j += 1
        return Zh[j, column], Sh[j, column], k
    h = Th[k + 1] - Th[k]
    theta = (q - Th[k]) / h
    hermite(Zh[k], Sh[k], Zh[k + 1], Sh[k + 1], h, theta, work)
    value = work[column]
    hermite_slope(Zh[k], Sh[k], Zh[k + 1], Sh[k + 1], h, theta, work)
    return value, work[column], k


@njit(**INNER)
def _delayed(Th, Zh, Sh, last, t, tau, side, spacing, cursors, work, w, w_slope):
    """The delayed signals w_c(t) = z_c(t - tau_c) and their slopes."""
    for c in range(tau.size):
        w[c], w_slope[c], cursors[c] = _read(Th, Zh, Sh, last, t - tau[c], side, spacing, c,
                                             cursors[c], work)


@njit(**INNER)
def _affine(M1, a, M2, b, M3, c, row):
    """Row ``row`` of M1 a + M2 b + M3 c (loops: the matrices are small)."""
    value = 0.0
    for j in range(a.size):
        value += M1[row, j] * a[j]
    for j in range(b.size):
        value += M2[row, j] * b[j]
    for j in range(c.size):
        value += M3[row, j] * c[j]
    return value


@njit(**INNER)
def _rate(A, B1, B2, x, k, a, u, w, stage, out):
    """out = f(x + a k) = A (x + a k) + B1 u + B2 w."""
    for i in range(x.size):
        stage[i] = x[i] + a * k[i]
    for i in range(x.size):
        out[i] = _affine(A, stage, B1, u, B2, w, i)


@njit(**INNER)
def _store(H, s, t, x, f, u, u_slope, w, w_slope):
    """History sample s: z = C2 x + D21 u + D22 w and its slope C2 f + D21 u' + D22 w'."""
    Th, Zh, Sh, C2, D21, D22 = H
    Th[s] = t
    for c in range(Zh.shape[1]):
        Zh[s, c] = _affine(C2, x, D21, u, D22, w, c)
        Sh[s, c] = _affine(C2, f, D21, u_slope, D22, w_slope, c)


@njit(**ALLOCATING)
def march(A, B1, B2, C2, D21, D22, tau, t, kink, jump, U, U_mid, slope_left, slope_right,
          x0, z_past, spacing, X, W, Th, Zh, Sh):
    """RK4 over the nodes ``t`` (t[0] = 0, every step <= min(tau)); fills the right-hand
    values X (states) and W (delayed signals) at every node and z's history (times Th,
    values Zh, slopes Sh). ``kink[n]``: node n is a discontinuity (z's two one-sided values
    are stored); ``jump[n]``: the state's jump there; the input's slopes on either side of
    each node in ``slope_left``, ``slope_right``."""
    nx, nz = x0.size, tau.size
    H = (Th, Zh, Sh, C2, D21, D22)
    work, cursors = np.zeros(max(nz, 1)), np.zeros(max(nz, 1), dtype=np.int64)
    w, w_slope, w2, w2_slope = np.zeros(nz), np.zeros(nz), np.zeros(nz), np.zeros(nz)
    k1, k2, k3, k4 = np.zeros(nx), np.zeros(nx), np.zeros(nx), np.zeros(nx)
    x, stage = x0 + jump[0], np.zeros(nx)
    far = 2.0 * (tau.max() if nz > 0 else 1.0)
    Th[0], Zh[0], Sh[0] = -far, z_past, 0.0  # the constant past, to its end at 0-
    Th[1], Zh[1], Sh[1] = 0.0, z_past, 0.0
    last = 1
    for n in range(t.size - 1):
        if n == 0 or kink[n] != 0:  # the right-hand side of a discontinuity
            _delayed(Th, Zh, Sh, last, t[n], tau, 1, spacing, cursors, work, w, w_slope)
            _rate(A, B1, B2, x, k1, 0.0, U[n], w, stage, k1)
            last += 1
            _store(H, last, t[n], x, k1, U[n], slope_right[n], w, w_slope)
        X[n], W[n] = x, w
        h = t[n + 1] - t[n]
        _delayed(Th, Zh, Sh, last, t[n] + 0.5 * h, tau, 0, spacing, cursors, work, w2, w2_slope)
        _rate(A, B1, B2, x, k1, 0.5 * h, U_mid[n], w2, stage, k2)
        _rate(A, B1, B2, x, k2, 0.5 * h, U_mid[n], w2, stage, k3)
        _delayed(Th, Zh, Sh, last, t[n + 1], tau, -1, spacing, cursors, work, w, w_slope)
        _rate(A, B1, B2, x, k3, h, U[n + 1], w, stage, k4)
        for i in range(nx):
            x[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        _rate(A, B1, B2, x, k1, 0.0, U[n + 1], w, stage, k1)  # the rate at the step's end
        last += 1
        _store(H, last, t[n + 1], x, k1, U[n + 1], slope_left[n + 1], w, w_slope)
        if kink[n + 1] != 0:
            for i in range(nx):
                x[i] += jump[n + 1, i]
    n = t.size - 1
    if kink[n] != 0:
        _delayed(Th, Zh, Sh, last, t[n], tau, 1, spacing, cursors, work, w, w_slope)
    X[n], W[n] = x, w


# -- the plan: kinks, nodes, inputs ---------------------------------------------------------
def _kinks(tau, neutral, sources, orders, t_end, spacing):
    """Every discontinuity in [0, t_end]: the sources and their echoes (times, sorted)."""
    tol = _SAME_INSTANT * spacing
    known = {}

    def add(times, order):
        fresh = []
        for t, o in zip(times, order, strict=True):
            key = round(t / tol)
            if key not in known or known[key][1] > o:
                known[key] = (t, o)
                fresh.append((t, o))
        if len(known) > MAX_KINKS:
            raise ParameterError("timepts", f"the response would step on more than MAX_KINKS"
                                 f" = {MAX_KINKS:,} discontinuities (the input's corners and "
                                 "their echoes through the delays): take fewer input samples "
                                 "or a shorter run")
        return fresh

    frontier = add(sources, orders)
    delays = np.unique(tau)
    step = 0 if neutral else 1
    while frontier:
        times = np.array([t for t, _ in frontier])
        order = np.array([o for _, o in frontier]) + step
        keep = order <= MAX_KINK_ORDER
        nxt = []
        for d in delays:
            echo = times[keep] + d
            inside = echo <= t_end + tol
            nxt += add(echo[inside], order[keep][inside])
        frontier = nxt
    return np.sort(np.array([t for t, _ in known.values()]))


def _nodes(timepts, kink_times, h):
    """The march's nodes: the output times, the kinks (which win where both fall within
    rounding), and equal steps <= h between; the output times' node indices."""
    tol = _SAME_INSTANT * h
    pos = np.searchsorted(kink_times, timepts)
    near = np.zeros(timepts.size, dtype=bool)
    snapped = timepts.copy()
    for side in (pos - 1, pos):
        ok = (side >= 0) & (side < kink_times.size)
        gap = np.full(timepts.size, np.inf)
        gap[ok] = np.abs(kink_times[side[ok]] - timepts[ok])
        hit = (gap <= tol) & ~near
        snapped[hit] = kink_times[side[hit]]
        near |= hit
    must = np.unique(np.concatenate([snapped, kink_times]))
    gaps = np.diff(must)
    pieces = np.maximum(np.ceil(gaps / h - 1e-9).astype(np.int64), 1)
    fill = np.repeat(must[:-1], pieces) + np.repeat(gaps / pieces, pieces) * (
        np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces))
    t = np.append(fill, must[-1])
    is_kink = np.zeros(t.size, dtype=np.int8)
    is_kink[np.searchsorted(t, kink_times)] = 1
    return t, is_kink, np.searchsorted(t, snapped)


def _matrices(sys):
    P, nu = sys.P, sys.ninputs
    A, B, C, D = (np.ascontiguousarray(np.asarray(M, dtype=float)) for M in
                  (P.A, P.B, P.C, P.D))
    ny = sys.noutputs
    return dict(A=A, B1=B[:, :nu].copy(), B2=B[:, nu:].copy(), C1=C[:ny], C2=C[ny:].copy(),
                D11=D[:ny, :nu], D12=D[:ny, nu:], D21=D[ny:, :nu].copy(),
                D22=D[ny:, nu:].copy())


def _step_bound(M, tau, timepts, max_step):
    """The largest step: the outputs' median spacing, τ_min (a delayed value at a step's end
    is then known), a twentieth of the fastest mode's time constant (RK4's error there
    ~1e-7 of the response), or ``max_step``, whichever is smallest."""
    h = float(np.median(np.diff(timepts)))
    if tau.size:
        h = min(h, float(tau.min()))
    if M["A"].size:
        rate = np.max(np.abs(np.linalg.eigvals(M["A"])))
        if rate > 0:
            h = min(h, 0.05 / rate)
    if max_step is not None:
        h = min(h, _checks.positive("max_step", max_step))
    return h


def _timepts(timepts):
    T = _checks.finite_values("timepts", timepts)
    if T.ndim != 1 or T.size < 2 or np.any(np.diff(T) <= 0):
        raise ParameterError("timepts", f"must be a 1-D array of at least 2 increasing times"
                             f" in s, got {_checks.shown(timepts)}")
    return T


def _inputs(sys, T, U):
    U = _checks.finite_values("inputs", U)
    nu = sys.ninputs
    if U.ndim == 0:
        return np.full((nu, T.size), float(U))
    if U.ndim == 1 and nu == 1 and U.size == T.size:
        return U[None, :].astype(float)
    if U.shape != (nu, T.size):
        raise ParameterError("inputs", f"must be a number or an array of shape ({nu}, "
                             f"{T.size}) (inputs x times), got shape {U.shape}")
    return U.astype(float)


def _corners(T, U):
    """Times of the input's corners (its slope changes there; linear between samples)."""
    if T.size < 3:
        return np.zeros(0)
    slope = np.diff(U, axis=1) / np.diff(T)
    scale = np.max(np.abs(slope), axis=1, keepdims=True) + np.max(np.abs(U), axis=1,
                                                                  keepdims=True)
    bent = np.any(np.abs(np.diff(slope, axis=1)) > 1e-12 * np.maximum(scale, 1e-300), axis=0)
    return T[1:-1][bent]


def _past(sys, M, past, u0):
    """The delayed signals' constant past, and the state at rest with it (None: not asked)."""
    nz = sys.tau.size
    if isinstance(past, str):
        past = _checks.choice("past", past, ("zero", "steady"))
        if past == "zero":
            return np.zeros(nz), None
        nx = M["A"].shape[0]
        lhs = np.block([[M["A"], M["B2"]], [M["C2"], M["D22"] - np.eye(nz)]])
        rhs = -np.concatenate([M["B1"] @ u0, M["D21"] @ u0])
        with np.errstate(all="ignore"):
            try:
                rest = np.linalg.solve(lhs, rhs)
            except np.linalg.LinAlgError:
                rest = np.full(rhs.size, np.nan)
        if not np.all(np.isfinite(rest)) or np.linalg.cond(lhs) > 1e12:
            raise ParameterError("past", "'steady' needs a state at rest under the first "
                                 "input, and this system has none (a pole at s = 0: an "
                                 "integrator); give the past as an array of z values")
        return rest[nx:], rest[:nx]
    z = np.atleast_1d(_checks.finite_values("past", past)).astype(float)
    if z.shape != (nz,):
        raise ParameterError("past", f"must be 'zero', 'steady' or {nz} values of the "
                             f"delayed signals z, got {_checks.shown(past)}")
    return z, None


def _initial(sys, initial_state, rest):
    nx = sys.nstates
    if initial_state is None:
        return np.zeros(nx) if rest is None else rest
    x0 = np.atleast_1d(_checks.finite_values("initial_state", initial_state)).astype(float)
    if x0.size == 1 and nx != 1:
        x0 = np.full(nx, x0[0])
    if x0.shape != (nx,):
        raise ParameterError("initial_state", f"must be {nx} values (the states "
                             f"{sys.state_labels}), got {_checks.shown(initial_state)}")
    return x0


def _impulse_jumps(M, tau, index, t_end, spacing):
    """The state's jumps of a unit impulse into input ``index``: B1 at 0, and where its Dirac
    in z arrives through the delays (B2 times it; through D22 it goes on). Returns (times,
    jumps, whether a Dirac reaches the output)."""
    tol = _SAME_INSTANT * spacing
    to_output = bool(np.any(M["D11"][:, index] != 0))
    jumps = {0: (0.0, M["B1"][:, index].copy())}
    pending = {0: (0.0, M["D21"][:, index].copy())}
    while pending:
        key = min(pending, key=lambda k: pending[k][0])
        t, dirac = pending.pop(key)
        for k in np.flatnonzero(dirac):
            arrive = t + tau[k]
            if arrive > t_end + tol or abs(dirac[k]) < 1e-300:
                continue
            to_output |= bool(np.any(M["D12"][:, k] != 0))
            akey = round(arrive / tol)
            at, jump = jumps.get(akey, (arrive, np.zeros(M["A"].shape[0])))
            jumps[akey] = (at, jump + M["B2"][:, k] * dirac[k])
            onward = M["D22"][:, k] * dirac[k]
            if np.any(onward != 0):
                pt, d = pending.get(akey, (arrive, np.zeros(tau.size)))
                pending[akey] = (pt, d + onward)
            if len(jumps) > MAX_KINKS:
                raise ParameterError("timepts", "the impulse's echoes exceed MAX_KINKS = "
                                     f"{MAX_KINKS:,}: take a shorter run")
    times = np.array([t for t, _ in jumps.values()])
    return times, np.array([j for _, j in jumps.values()]), to_output


def _simulate(sys, T, U, x0, z_past, M, *, max_step, kick=None):
    """One march; returns (y, x) at the times T (right-hand values)."""
    tau, t_end = sys.tau, T[-1] - T[0]
    Ts = T - T[0]
    h = _step_bound(M, tau, Ts, max_step)
    sources = [np.zeros(1), _corners(Ts, U)]
    orders = [np.zeros(1, dtype=int), np.ones(sources[1].size, dtype=int)]
    if kick is not None:
        sources.append(kick[0])
        orders.append(np.zeros(kick[0].size, dtype=int))
    kink_times = _kinks(tau, bool(np.any(M["D22"] != 0)), np.concatenate(sources),
                        np.concatenate(orders), t_end, h)
    t, is_kink, out = _nodes(Ts, kink_times, h)
    nx, nz = x0.size, tau.size
    _checks.within_memory("timepts", 8.0 * t.size * (2 * (nx + nz) + U.shape[0] + 2),
                          "the response's steps")
    jump = np.zeros((t.size, nx))
    if kick is not None:
        jump[np.searchsorted(t, kick[0] - _SAME_INSTANT * h)] += kick[1]
    mid = 0.5 * (t[:-1] + t[1:])
    U_nodes = np.ascontiguousarray(np.array([np.interp(t, Ts, row) for row in U]).reshape(
        -1, t.size).T)
    U_mid = np.ascontiguousarray(np.array([np.interp(mid, Ts, row) for row in U]).reshape(
        -1, mid.size).T)
    # The input's slope on each step: that of the input interval holding the step's middle
    # (no corner lies inside a step).
    piece = np.clip(np.searchsorted(Ts, mid, side="right") - 1, 0, Ts.size - 2)
    slopes = (np.diff(U, axis=1) / np.diff(Ts))[:, piece].T
    slope_right = np.ascontiguousarray(np.vstack([slopes, slopes[-1:]]))
    slope_left = np.ascontiguousarray(np.vstack([slopes[:1], slopes]))
    X, W = np.zeros((t.size, nx)), np.zeros((t.size, nz))
    size = 2 + t.size + int(is_kink.sum()) + 1
    Th, Zh, Sh = np.zeros(size), np.zeros((size, nz)), np.zeros((size, nz))
    march(M["A"], M["B1"], M["B2"], M["C2"], M["D21"], M["D22"], np.asarray(tau, float), t,
          is_kink, jump, U_nodes, U_mid, slope_left, slope_right, x0, z_past, h, X, W, Th, Zh,
          Sh)
    X, W = X[out], W[out]
    y = X @ M["C1"].T + U.T @ M["D11"].T + W @ M["D12"].T
    return y.T, X.T


# -- the responses ----------------------------------------------------------------------------
def forced_response(sys, timepts, inputs=0.0, initial_state=None, *, past="zero",
                    max_step=None) -> ct.TimeResponseData:
    """The response of a system with exact delays to inputs linear between samples.

    Parameters
    ----------
    sys : DelayStateSpace or control LTI system
        The system (python-control's continuous systems are taken as systems without delays).
    timepts : array_like
        Increasing times in s; the response starts at ``timepts[0]``.
    inputs : float or array_like
        The inputs at ``timepts``, shape (inputs, times) (or (times,) for one input),
        linear between samples as python-control's ``forced_response`` takes them.
    initial_state : array_like, optional
        The rational part's state at the start (default 0, or at rest with ``past="steady"``).
    past : {"zero", "steady"} or array_like
        The delayed signals z before the start: zero, the steady state under the first
        input (the system at rest there), or given constant values.
    max_step : float, optional
        The largest step in s (default the outputs' median spacing, τ_min or a twentieth
        of the fastest mode's time constant, whichever is smallest). Steps end on every
        output time and every discontinuity anyway; the error falls as max_step⁴.

    Returns
    -------
    control.TimeResponseData
        Outputs, states and inputs at ``timepts`` (right-hand values at a jump).

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> from compressor_control.delays import delay, forced_response
    >>> G = ct.tf([1.0], [1.0, 1.0]) * delay(0.5)
    >>> r = forced_response(G, np.linspace(0.0, 2.0, 201), 1.0)
    >>> print(f"{r.outputs[-1]:.6f}  {1 - np.exp(-1.5):.6f}")
    0.776870  0.776870
    """
    sys = as_delay_system(sys)
    T = _timepts(timepts)
    U = _inputs(sys, T, inputs)
    M = _matrices(sys)
    z_past, rest = _past(sys, M, past, U[:, 0])
    x0 = _initial(sys, initial_state, rest)
    y, x = _simulate(sys, T, U, x0, z_past, M, max_step=max_step)
    return ct.TimeResponseData(
        T, y, x, U, issiso=sys.ninputs == 1 and sys.noutputs == 1,
        output_labels=sys.output_labels, input_labels=sys.input_labels,
        state_labels=sys.state_labels, sysname=sys.name, plot_inputs=True,
        title="Forced response for " + sys.name, trace_types=["forced"])


def step_response(sys, timepts, initial_state=None, *, input=None, output=None,
                  past="zero", max_step=None) -> ct.TimeResponseData:
    """Unit step responses from each input, the delays exact.

    Parameters
    ----------
    sys : DelayStateSpace or control LTI system
        The system.
    timepts : array_like
        Increasing times in s; the step is at ``timepts[0]``.
    initial_state : array_like, optional
        The rational part's state at the start (default 0, or at rest with ``past="steady"``).
    input, output : str or int, optional
        Only this input's step, only this output (a name or an index).
    past : {"zero", "steady"} or array_like
        The delayed signals before the start, as :func:`forced_response`.
    max_step : float, optional
        The largest step in s, as :func:`forced_response`.

    Returns
    -------
    control.TimeResponseData
        python-control's layout: outputs x inputs x times (squeezed for one of each).

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> from compressor_control.delays import delay, feedback, step_response
    >>> G = feedback(1.0, 0.5 * delay(1.0), sign=1)       # 1 / (1 - 0.5 e^{-s})
    >>> print(step_response(G, [0.0, 0.5, 1.0, 2.5]).outputs)   # the staircase 2 - 0.5^k
    [1.   1.   1.5  1.75]
    """
    return _traces(sys, timepts, "step", initial_state, input, output, past, max_step)


def impulse_response(sys, timepts, *, input=None, output=None,
                     max_step=None) -> ct.TimeResponseData:
    """Unit impulse responses from each input, from rest, the delays exact.

    The impulse enters the states through B1 at once and through the delays where its Dirac
    arrives (and on, through a neutral loop). As python-control, an impulse passed straight
    to an output is not in the response (a warning says so).

    Parameters
    ----------
    sys : DelayStateSpace or control LTI system
        The system.
    timepts : array_like
        Increasing times in s; the impulse is at ``timepts[0]``.
    input, output : str or int, optional
        Only this input's impulse, only this output (a name or an index).
    max_step : float, optional
        The largest step in s, as :func:`forced_response`.

    Returns
    -------
    control.TimeResponseData
        python-control's layout: outputs x inputs x times (squeezed for one of each).

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> from compressor_control.delays import delay, impulse_response
    >>> G = ct.tf([1.0], [1.0, 1.0]) * delay(0.5)
    >>> r = impulse_response(G, [0.0, 0.4, 1.5])
    >>> print(f"{r.outputs[0]:.1f} {r.outputs[1]:.1f} {r.outputs[2]:.6f}")   # e^{-(t - 0.5)}
    0.0 0.0 0.367879
    """
    return _traces(sys, timepts, "impulse", None, input, output, "zero", max_step)


def initial_response(sys, timepts, initial_state, *, output=None, past="zero",
                     max_step=None) -> ct.TimeResponseData:
    """The free response from an initial state (inputs zero), the delays exact.

    Parameters
    ----------
    sys : DelayStateSpace or control LTI system
        The system.
    timepts : array_like
        Increasing times in s.
    initial_state : array_like
        The rational part's state at ``timepts[0]``.
    output : str or int, optional
        Only this output (a name or an index).
    past : {"zero", "steady"} or array_like
        The delayed signals before the start, as :func:`forced_response`.
    max_step : float, optional
        The largest step in s, as :func:`forced_response`.

    Returns
    -------
    control.TimeResponseData
        Outputs and states at ``timepts``, no inputs.
    """
    sys = as_delay_system(sys)
    r = forced_response(sys, timepts, 0.0, initial_state, past=past, max_step=max_step)
    rows = list(range(sys.noutputs)) if output is None else _checks.picked("output", output,
                                                                     sys.output_labels)
    return ct.TimeResponseData(
        r.time, r.outputs.reshape(sys.noutputs, -1)[rows], r.states, None,
        issiso=sys.ninputs == 1 and len(rows) == 1,
        output_labels=[sys.output_labels[i] for i in rows], state_labels=sys.state_labels,
        sysname=sys.name, title="Initial response for " + sys.name, trace_types=["initial"])


def _traces(sys, timepts, kind, initial_state, input, output, past, max_step):
    sys = as_delay_system(sys)
    T = _timepts(timepts)
    M = _matrices(sys)
    columns = list(range(sys.ninputs)) if input is None else _checks.picked("input", input,
                                                                     sys.input_labels)
    rows = list(range(sys.noutputs)) if output is None else _checks.picked("output", output,
                                                                    sys.output_labels)
    y = np.empty((len(rows), len(columns), T.size))
    x = np.empty((sys.nstates, len(columns), T.size))
    u = np.zeros((len(columns), len(columns), T.size))
    for trace, i in enumerate(columns):
        U = np.zeros((sys.ninputs, T.size))
        kick = None
        if kind == "step":
            U[i] = 1.0
            u[trace, trace] = 1.0
        else:
            times, jumps, shown = _impulse_jumps(M, sys.tau, i, T[-1] - T[0],
                                                 _step_bound(M, sys.tau, T - T[0], max_step))
            if shown:
                warnings.warn(f"the impulse into {sys.input_labels[i]!r} reaches an output "
                              "directly (a feedthrough, at once or through a delay): those "
                              "Diracs are not in the response", UserWarning, stacklevel=3)
            kick = (times, jumps)
        z_past, rest = _past(sys, M, past, U[:, 0])
        x0 = _initial(sys, initial_state, rest)
        yi, xi = _simulate(sys, T, U, x0, z_past, M, max_step=max_step, kick=kick)
        y[:, trace], x[:, trace] = yi[rows], xi
    return ct.TimeResponseData(
        T, y, x, u if kind == "step" else np.full(u.shape, None),
        issiso=len(rows) == 1 and len(columns) == 1,
        output_labels=[sys.output_labels[i] for i in rows],
        input_labels=[sys.input_labels[i] for i in columns], state_labels=sys.state_labels,
        sysname=sys.name, trace_labels=[f"From {sys.input_labels[i]}" for i in columns],
        trace_types=[kind] * len(columns), plot_inputs=False,
        title=f"{kind.capitalize()} response for {sys.name}")
