"""Linear systems with exact delays: :class:`DelayStateSpace`, an LFT of a rational part and
a vector of delays (issue #24, the frequency domain; time responses and roots to come).

The system is a rational part P, a ``control.StateSpace`` with inputs ``[u, w]`` and outputs
``[y, z]``, closed through the delays::

    dx/dt = A x + B1 u + B2 w,   y = C1 x + D11 u + D12 w,   z = C2 x + D21 u + D22 w,
    w_k(t) = z_k(t - tau_k)

as ControlSystems.jl's ``DelayLtiSystem`` and python-control's unmerged ``DelayLTI`` (PR
#1148) hold it; D22 may be non-zero (a neutral system). In frequency, exactly,
G(s) = P11 + P12 Δ (I - P22 Δ)^{-1} P21 with Δ = diag(e^{-s tau_k}). Series, parallel,
feedback and connection by signal name join the rational parts exactly -- their static loops
solved, not iterated (:mod:`~compressor_control.components.interconnect`) -- and collect the
delays; python-control's LTI systems and numbers join as systems without delays. The
rational part and the delays stay available (:attr:`DelayStateSpace.P`,
:attr:`DelayStateSpace.tau`) for the characteristic roots of the next issue.
"""

import numbers

import control as ct
import numpy as np

from .. import _checks
from ..errors import ConvergenceError, ParameterError
from . import delay_roots as _roots
from . import interconnect as _interconnect
from .delay import Delay, pade_ss

#: Said when a name is used twice: the delay channels' own names.
_CHANNELS_HINT = " (w[k] and z[k] name the delay channels)"

__all__ = ["DelayStateSpace", "append", "as_delay_system", "delay", "feedback", "from_blocks",
           "interconnect", "parallel", "series"]


class DelayStateSpace:
    """A linear time-invariant system with exact delays (continuous time).

    Parameters
    ----------
    P : control.StateSpace
        The rational part: inputs ``[u, w]``, outputs ``[y, z]``, the last ``len(tau)`` of
        each the delay channels (their names are the system's own).
    tau : array_like
        The delays tau_k in s, > 0.
    name : str, optional
        The system's name (default the rational part's).

    Examples
    --------
    >>> import control as ct
    >>> G = ct.tf([1.0], [0.5, 1.0], inputs="u", outputs="y") * delay(0.2)
    >>> print(f"{abs(G(2j)[0, 0]):.6f}")   # |e^{-0.2 s}/(0.5 s + 1)| at 2 rad/s
    0.707107
    """

    def __init__(self, P, tau, *, name=None):
        if not isinstance(P, ct.StateSpace) or not P.isctime():
            raise ParameterError("P", f"must be a continuous-time control.StateSpace, got "
                                 f"{_checks.shown(P)}")
        tau = np.atleast_1d(_checks.finite_values("tau", tau))
        if tau.ndim != 1 or np.any(tau <= 0):
            raise ParameterError("tau", f"must be a 1-D array of delays > 0 s, got "
                                 f"{_checks.shown(tau.tolist())}")
        n = tau.size
        if P.ninputs < n or P.noutputs < n:
            raise ParameterError("P", f"{n} delays need {n} delay inputs and outputs; P has "
                                 f"{P.ninputs} inputs and {P.noutputs} outputs")
        self._nu, self._ny = P.ninputs - n, P.noutputs - n
        inputs = [*P.input_labels[:self._nu], *_channels("w", n)]
        outputs = [*P.output_labels[:self._ny], *_channels("z", n)]
        _checks.unique_names("inputs", inputs, _CHANNELS_HINT)
        _checks.unique_names("outputs", outputs, _CHANNELS_HINT)
        self._name = P.name if name is None else _checks.instance("name", name, str)
        self._P = _interconnect.read_only_copy(P, inputs=inputs, outputs=outputs,
                                               name=self._name)
        tau.setflags(write=False)
        self._tau = tau

    # -- what it is -----------------------------------------------------------------------
    @property
    def P(self) -> ct.StateSpace:
        """The rational part (inputs ``[u, w]``, outputs ``[y, z]``; read-only matrices)."""
        return self._P

    @property
    def tau(self) -> np.ndarray:
        """The delays in s (read-only)."""
        return self._tau

    @property
    def name(self) -> str:
        """The system's name."""
        return self._name

    @property
    def ninputs(self) -> int:
        """The number of inputs u."""
        return self._nu

    @property
    def noutputs(self) -> int:
        """The number of outputs y."""
        return self._ny

    @property
    def nstates(self) -> int:
        """The rational part's states."""
        return self._P.nstates

    @property
    def input_labels(self) -> list:
        """The inputs' names."""
        return list(self._P.input_labels[:self._nu])

    @property
    def output_labels(self) -> list:
        """The outputs' names."""
        return list(self._P.output_labels[:self._ny])

    @property
    def state_labels(self) -> list:
        """The states' names."""
        return list(self._P.state_labels)

    def __repr__(self):
        return (f"DelayStateSpace({self._name!r}: {self.input_labels} -> {self.output_labels}, "
                f"{self.nstates} states, delays {self._tau.tolist()} s)")

    # -- frequency domain, exact --------------------------------------------------------------
    def __call__(self, s):
        """The transfer matrix at complex frequency ``s`` (rad/s): shape (outputs, inputs),
        or (outputs, inputs, len(s)) for an array, the delays exact.

        Parameters
        ----------
        s : complex or array_like
            Complex frequencies in rad/s.
        """
        scalar = np.ndim(s) == 0
        values = np.atleast_1d(np.asarray(s, dtype=complex))
        if values.ndim != 1 or not np.all(np.isfinite(values)):
            raise ParameterError("s", "must be finite complex frequencies")
        P = _rational_response(self._P, values)  # (len(s), outputs, inputs)
        nu, ny = self._nu, self._ny
        if not self._tau.size:
            G = P
        else:
            delays = np.exp(-values[:, None] * self._tau[None, :])  # Δ's diagonal
            P12 = P[:, :ny, nu:] * delays[:, None, :]
            P22 = P[:, ny:, nu:] * delays[:, None, :]
            eye = np.eye(self._tau.size)
            with np.errstate(all="ignore"):
                try:
                    G = P[:, :ny, :nu] + P12 @ np.linalg.solve(eye - P22, P[:, ny:, :nu])
                except np.linalg.LinAlgError:
                    G = np.full((values.size, ny, nu), np.nan, dtype=complex)
            if not np.all(np.isfinite(G)):
                raise ConvergenceError("s: I - P22 e^{-s tau} is singular at some s (a "
                                       "characteristic root of the delay loop)")
        G = np.moveaxis(G, 0, -1)
        return G[..., 0] if scalar else G

    def frequency_response(self, omega, *, name=None) -> ct.FrequencyResponseData:
        """The frequency response at ``omega`` (rad/s) with the delays exact, as a
        ``control.FrequencyResponseData`` (``ct.bode_plot``, ``ct.nyquist_plot`` and
        ``ct.stability_margins`` take it).

        Parameters
        ----------
        omega : array_like
            Angular frequencies in rad/s (>= 0, increasing).
        name : str, optional
            The FRD's name (default the system's).
        """
        omega = _checks.frequencies("omega", omega)
        return ct.frd(self(1j * omega), omega, inputs=self.input_labels,
                      outputs=self.output_labels, name=self._name if name is None else name)

    def pade(self, order: int = 8) -> ct.StateSpace:
        """The system with each delay replaced by its [n/n] Padé approximant, in the
        package's well-conditioned form (:func:`~compressor_control.components.delay.pade_ss`).

        Parameters
        ----------
        order : int, default 8
            The Padé order of every delay.
        """
        ins, outs = _channels("_in", self._nu), _channels("_out", self._ny)  # an input and
        inner = _renamed(self, inputs=ins, outputs=outs).P  # an output may share a name
        blocks = [inner] + [
            pade_ss(t, order, inputs=z, outputs=w, states=[f"{w}_pade{j}" for j in range(order)])
            for t, z, w in zip(self._tau, _channels("z", self._tau.size),
                               _channels("w", self._tau.size), strict=True)]
        closed = _interconnect.state_space(blocks, ins, outs, pade_order=order)
        return ct.ss(closed.A, closed.B, closed.C, closed.D, inputs=self.input_labels,
                     outputs=self.output_labels, states=list(closed.state_labels),
                     name=self._name)

    # -- characteristic roots (issue #25) ------------------------------------------------
    def poles(self, sigma_min=None, omega_max=None) -> np.ndarray:
        """The characteristic roots (the delays exact) with Re s >= ``sigma_min``, abs(Im s) <=
        ``omega_max``, rightmost first, to rounding (:mod:`~.delay_roots`).

        Parameters
        ----------
        sigma_min, omega_max : float, optional
            The region in rad/s (defaults: :func:`~.delay_roots.default_region`).

        Returns
        -------
        numpy.ndarray
            Complex roots, conjugate pairs exact, a multiple root once.
        """
        return _roots.roots_of(self, sigma_min, omega_max)[0]

    def spectral_abscissa(self, sigma_min=None, omega_max=None) -> float:
        """max Re s over the roots and, for a neutral system, the essential abscissa.

        Parameters
        ----------
        sigma_min, omega_max : float, optional
            The region in rad/s.

        Returns
        -------
        float
            In 1/s; -inf without roots in the region.
        """
        return _roots.abscissa_of(self, sigma_min, omega_max)

    def is_stable(self) -> bool:
        """Whether every characteristic root has Re s < 0 (a neutral system: strongly, its
        difference operator stable for every ratio of the delays); the count of roots
        found in Re s > 0 is checked against the argument principle's.

        Returns
        -------
        bool
        """
        return _roots.stable(self)

    # -- subsystems and algebra ------------------------------------------------------------
    def __getitem__(self, key):
        """The subsystem from some inputs to some outputs: ``G["p_2", "bleed_opening"]``,
        ``G[["p_c"], ["throttle_opening"]]`` or indices, as python-control indexes.

        Parameters
        ----------
        key : tuple
            (outputs, inputs): names, indices, slices or lists of them.
        """
        if not isinstance(key, tuple) or len(key) != 2:
            raise ParameterError("key", "index as G[outputs, inputs]")
        rows = _checks.picked("outputs", key[0], self.output_labels)
        columns = _checks.picked("inputs", key[1], self.input_labels)
        n = self._tau.size
        keep_in = [*columns, *range(self._nu, self._nu + n)]
        keep_out = [*rows, *range(self._ny, self._ny + n)]
        P = self._P
        sub = ct.ss(P.A, P.B[:, keep_in], P.C[keep_out], P.D[np.ix_(keep_out, keep_in)],
                    inputs=[P.input_labels[k] for k in keep_in],
                    outputs=[P.output_labels[k] for k in keep_out],
                    states=list(P.state_labels), name=f"{self._name}$indexed")
        return DelayStateSpace(sub, self._tau)

    def __neg__(self):
        return self._scaled(-1.0)

    def _scaled(self, gain):
        P, ny = self._P, self._ny
        C, D = np.array(P.C), np.array(P.D)
        C[:ny] *= gain
        D[:ny] *= gain
        return DelayStateSpace(ct.ss(P.A, P.B, C, D, inputs=list(P.input_labels),
                                     outputs=list(P.output_labels),
                                     states=list(P.state_labels), name=self._name), self._tau)

    def __mul__(self, other):  # self after other, as python-control's G * H
        if _is_number(other):
            return series(_gain(other, self.ninputs, self.input_labels), self)
        return series(other, self)

    def __rmul__(self, other):
        if _is_number(other):
            return self._scaled(float(other))
        return series(self, other)

    def __add__(self, other):
        return parallel(self, other)

    def __radd__(self, other):
        return parallel(other, self)

    def __sub__(self, other):
        return parallel(self, -as_delay_system(other, like=self))

    def __rsub__(self, other):
        return parallel(other, -self)

    def feedback(self, other=1, sign: int = -1):
        """``self`` with ``other`` in its feedback path: u = r + sign · other(y).

        Parameters
        ----------
        other : DelayStateSpace, control LTI system or number, default 1
            The feedback path.
        sign : {-1, 1}, default -1
            Negative or positive feedback.
        """
        return feedback(self, other, sign)


def delay(tau, *, inputs=None, outputs=None, name=None) -> DelayStateSpace:
    """The pure delay y(t) = u(t - tau) (one per channel for a vector of delays).

    Parameters
    ----------
    tau : float or array_like
        The delay(s) in s, > 0.
    inputs, outputs : str or list of str, optional
        The channels' names (default ``u[k]`` and ``y[k]``).
    name : str, optional
        The system's name.

    Examples
    --------
    >>> D = delay(0.5)
    >>> bool(abs(D(1j)[0, 0] - complex(np.cos(0.5), -np.sin(0.5))) < 1e-15)
    True
    """
    tau = np.atleast_1d(_checks.finite_values("tau", tau))
    n = tau.size
    inputs = _checks.labels("inputs", inputs, n, "u")
    outputs = _checks.labels("outputs", outputs, n, "y")
    eye, zero = np.eye(n), np.zeros((n, n))
    P = ct.ss(np.zeros((0, 0)), np.zeros((0, 2 * n)), np.zeros((2 * n, 0)),
              np.block([[zero, eye], [eye, zero]]), inputs=[*inputs, *_channels("w", n)],
              outputs=[*outputs, *_channels("z", n)], **({"name": name} if name else {}))
    return DelayStateSpace(P, tau)


def as_delay_system(system, *, like=None) -> DelayStateSpace:
    """``system`` as a :class:`DelayStateSpace`: a continuous ``control.StateSpace`` or
    ``TransferFunction`` as one without delays; a number as a static gain (on ``like``'s
    inputs and outputs, or one channel).

    Parameters
    ----------
    system : DelayStateSpace, control.StateSpace, control.TransferFunction or number
        The system.
    like : DelayStateSpace, optional
        For a number: the system whose signals the gain takes (square: its inputs).
    """
    if isinstance(system, DelayStateSpace):
        return system
    if _is_number(system):
        labels = like.output_labels if like is not None else ["u[0]"]
        return _gain(system, len(labels), labels, outputs=labels)
    if isinstance(system, ct.TransferFunction):
        if not system.isctime():
            raise ParameterError("system", "discrete-time systems are not supported (until "
                                 "the sampled-data issue lands)")
        system = ct.ss(system, inputs=list(system.input_labels),
                       outputs=list(system.output_labels), name=system.name)
    if not isinstance(system, ct.StateSpace):
        raise ParameterError("system", f"must be a DelayStateSpace, a control StateSpace or "
                             f"TransferFunction, or a number, got {_checks.shown(system)}")
    if not system.isctime():
        raise ParameterError("system", "discrete-time systems are not supported (until the "
                             "sampled-data issue lands)")
    return DelayStateSpace(system, np.zeros(0))


# -- joining systems ---------------------------------------------------------------------------

def interconnect(systems, inputs, outputs, *, name=None) -> DelayStateSpace:
    """Systems joined by signal name: an input named like another system's output (or an
    external input) is connected to it, as :func:`control.interconnect` does with named
    signals; the static loops are solved exactly, delays and python-control systems mix.

    Parameters
    ----------
    systems : sequence
        :class:`DelayStateSpace`, ``control.StateSpace`` or ``TransferFunction`` systems with
        unique output names.
    inputs, outputs : sequence of str
        The external inputs, and the systems' outputs to expose, in order.
    name : str, optional
        The result's name.

    Raises
    ------
    ParameterError
        For an input connected to nothing, a signal driven twice, an unknown output.
    ConvergenceError
        For a singular static (algebraic) loop.
    """
    systems = [as_delay_system(s) for s in systems]
    inputs, outputs = list(inputs), list(outputs)
    blocks, taus, ws, zs = [], [], [], []
    for k, system in enumerate(systems):  # delay channels and states named apart
        n, first = system.tau.size, len(taus)
        w, z = (_channels(c, n, first) for c in ("w", "z"))
        P = system.P
        blocks.append(ct.ss(P.A, P.B, P.C, P.D, inputs=[*system.input_labels, *w],
                            outputs=[*system.output_labels, *z],
                            states=[f"{system.name}[{k}].{x}" if _clash(systems, x) else x
                                    for x in system.state_labels], name=f"_block{k}"))
        taus += list(system.tau)
        ws += w
        zs += z
    try:
        P = _interconnect.state_space(blocks, [*inputs, *ws], [*outputs, *zs], pade_order=1,
                                      name=name or "interconnected")
    except ParameterError:
        raise
    except ValueError as exc:  # the wiring's: a signal driven twice or connected to nothing
        raise ParameterError("systems", str(exc)) from None
    return DelayStateSpace(P, taus)


def from_blocks(blocks, inputs, outputs, *, name=None) -> DelayStateSpace:
    """The package's named linear blocks (``control.StateSpace`` and
    :class:`~compressor_control.components.delay.Delay`, as the line's ``blocks()`` and the
    model's ``linear_blocks`` give them) joined with every delay exact.

    Parameters
    ----------
    blocks : sequence
        ``control.StateSpace`` and ``Delay`` blocks, connected by signal name.
    inputs, outputs : sequence of str
        External inputs and the outputs to expose.
    name : str, optional
        The result's name.
    """
    systems = [delay(b.tau, inputs=b.input, outputs=b.output, name=b.name)
               if isinstance(b, Delay) else b for b in blocks]
    return interconnect(systems, inputs, outputs, name=name)


def series(*systems) -> DelayStateSpace:
    """``systems`` one after the other: the first's outputs drive the second's inputs by
    position, and so on (python-control's ``series``; ``G2 * G1`` for two).

    Parameters
    ----------
    *systems : DelayStateSpace, control LTI systems or numbers
        In signal order.
    """
    chain = [as_delay_system(s) for s in systems]
    result = chain[0]
    for nxt in chain[1:]:
        if nxt.ninputs != result.noutputs:
            raise ParameterError("systems", f"{result.noutputs} outputs cannot drive "
                                 f"{nxt.ninputs} inputs")
        links = _channels("_link", nxt.ninputs)
        first = _renamed(result, inputs=_channels("_in", result.ninputs), outputs=links)
        second = _renamed(nxt, inputs=links, outputs=_channels("_out", nxt.noutputs))
        joined = interconnect([first, second], _channels("_in", result.ninputs),
                              _channels("_out", nxt.noutputs))
        result = _renamed(joined, inputs=result.input_labels, outputs=nxt.output_labels)
    return result


def parallel(*systems) -> DelayStateSpace:
    """The sum of ``systems`` on the same inputs (by position; python-control's
    ``parallel``, ``G1 + G2``).

    Parameters
    ----------
    *systems : DelayStateSpace, control LTI systems or numbers
        Of one shape.
    """
    first = next((s for s in systems if isinstance(s, DelayStateSpace)), None)
    terms = [as_delay_system(s, like=first) for s in systems]
    shape = (terms[0].noutputs, terms[0].ninputs)
    if any((t.noutputs, t.ninputs) != shape for t in terms):
        raise ParameterError("systems", f"must share one shape, got "
                             f"{[(t.noutputs, t.ninputs) for t in terms]}")
    ins = _channels("_in", shape[1])
    parts = [_renamed(t, inputs=ins, outputs=_channels(f"_out{k}_", shape[0]))
             for k, t in enumerate(terms)]
    total = _static(np.hstack([np.eye(shape[0])] * len(terms)),
                    [y for p in parts for y in p.output_labels], _channels("_sum", shape[0]))
    joined = interconnect([*parts, total], ins, _channels("_sum", shape[0]))
    return _renamed(joined, inputs=terms[0].input_labels, outputs=terms[0].output_labels)


def feedback(sys1, sys2=1, sign: int = -1) -> DelayStateSpace:
    """``sys1`` with ``sys2`` in its feedback path: u = r + sign · sys2(y), y = sys1(u)
    (python-control's ``feedback``).

    Parameters
    ----------
    sys1 : DelayStateSpace or control LTI system
        The forward path.
    sys2 : DelayStateSpace, control LTI system or number, default 1
        The feedback path.
    sign : {-1, 1}, default -1
        Negative or positive feedback.
    """
    if sign not in (-1, 1):
        raise ParameterError("sign", f"must be -1 or 1, got {sign!r}")
    forward = as_delay_system(sys1)
    path = (_gain(sys2, forward.noutputs, forward.output_labels,
                  outputs=_channels("_fb", forward.noutputs))
            if _is_number(sys2) else as_delay_system(sys2))
    if (path.ninputs, path.noutputs) != (forward.noutputs, forward.ninputs):
        raise ParameterError("sys2", f"must map {forward.noutputs} outputs to "
                             f"{forward.ninputs} inputs, got {path.noutputs} x {path.ninputs}")
    ins, ys = _channels("_r", forward.ninputs), _channels("_y", forward.noutputs)
    es, fs = _channels("_e", forward.ninputs), _channels("_f", forward.ninputs)
    loop = [_renamed(forward, inputs=es, outputs=ys), _renamed(path, inputs=ys, outputs=fs),
            _static(np.hstack([np.eye(len(es)), sign * np.eye(len(es))]), [*ins, *fs], es)]
    joined = interconnect(loop, ins, ys)
    return _renamed(joined, inputs=forward.input_labels, outputs=forward.output_labels)


def append(*systems) -> DelayStateSpace:
    """``systems`` side by side, unconnected: their inputs and outputs in order.

    Parameters
    ----------
    *systems : DelayStateSpace or control LTI systems
        The systems.
    """
    parts = [as_delay_system(s) for s in systems]
    renamed = [_renamed(p, inputs=_channels(f"_in{k}_", p.ninputs),
                        outputs=_channels(f"_out{k}_", p.noutputs))
               for k, p in enumerate(parts)]
    joined = interconnect(renamed, [u for r in renamed for u in r.input_labels],
                          [y for r in renamed for y in r.output_labels])
    inputs = [u for p in parts for u in p.input_labels]
    outputs = [y for p in parts for y in p.output_labels]
    if len(set(inputs)) < len(inputs):  # python-control's generic names where they repeat
        inputs = [f"u[{k}]" for k in range(len(inputs))]
    if len(set(outputs)) < len(outputs):
        outputs = [f"y[{k}]" for k in range(len(outputs))]
    return _renamed(joined, inputs=inputs, outputs=outputs)


# -- helpers -----------------------------------------------------------------------------------

def _rational_response(P, s):
    """C (sI - A)^{-1} B + D at every s at once (one batched LU solve, 9x python-control's
    point-by-point evaluation on the rig); an s on a pole of P is refused by name."""
    n = P.nstates
    if n == 0:
        return np.broadcast_to(np.asarray(P.D, dtype=complex), (s.size, *P.D.shape)).copy()
    pencil = s[:, None, None] * np.eye(n) - np.asarray(P.A)
    with np.errstate(all="ignore"):
        try:
            X = np.linalg.solve(pencil, np.broadcast_to(np.asarray(P.B, dtype=complex),
                                                        (s.size, *P.B.shape)))
        except np.linalg.LinAlgError:
            X = np.full((s.size, n, P.ninputs), np.nan, dtype=complex)
    bad = ~np.all(np.isfinite(X), axis=(1, 2))
    if bad.any():
        raise ParameterError("s", f"{complex(s[bad][0]):g} is a pole of the system's rational "
                             "part (an integrator at s = 0: leave ω = 0 out)")
    return np.asarray(P.C) @ X + np.asarray(P.D)


def _channels(kind, n, first=0):
    """Names of n delay channels (``w``/``z``) or internal signals, from ``first``."""
    return [f"{kind}[{k}]" if kind in ("w", "z") else f"{kind}{k}"
            for k in range(first, first + n)]


def _clash(systems, state):
    return sum(state in s.state_labels for s in systems) > 1


def _renamed(system, *, inputs, outputs):
    P, n = system.P, system.tau.size
    sys = ct.ss(P.A, P.B, P.C, P.D, inputs=[*inputs, *_channels("w", n)],
                outputs=[*outputs, *_channels("z", n)], states=list(P.state_labels),
                name=system.name)
    return DelayStateSpace(sys, system.tau)


def _static(gain, inputs, outputs):
    gain = np.atleast_2d(np.asarray(gain, dtype=float))
    return DelayStateSpace(ct.ss(np.zeros((0, 0)), np.zeros((0, gain.shape[1])),
                                 np.zeros((gain.shape[0], 0)), gain, inputs=list(inputs),
                                 outputs=list(outputs), name="_gain"), np.zeros(0))


def _gain(value, n, inputs, *, outputs=None):
    """The static gain ``value`` · I on n channels (inputs and outputs named ``inputs``)."""
    value = _checks.real("gain", value)
    return _static(value * np.eye(n), inputs, inputs if outputs is None else outputs)


def _is_number(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)

