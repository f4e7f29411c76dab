"""Exact interconnection of named linear blocks, in state space and in frequency.

``control.interconnect`` builds a linear interconnection by finite-difference
linearisation of an I/O system and resolves algebraic loops by fixed-point
iteration, which fails for loops with feedthrough (bi-proper Padé delays in a
two-port). Here every block input is wired to the signal of the same name and
the static loop is solved exactly:

    u = M y + N w,   y = C x + D u   =>   y = (I - D M)^{-1} (C x + D N w).

The same wiring is closed two ways: here as a ``control.StateSpace`` with each
:class:`~compressor_control.delay.Delay` replaced by its Padé realisation, and by
:func:`~compressor_control.delays.from_blocks` as a
:class:`~compressor_control.delays.DelayStateSpace` with the delays exact (its frequency
response is the package's exact one).
"""

from collections.abc import Sequence

import control as ct
import numpy as np

from ..errors import ConvergenceError
from .delay import Delay

__all__ = ["linear_law_matrices", "read_only_copy", "state_space"]


def state_space(blocks: Sequence, inputs: Sequence[str], outputs: Sequence[str], *,
                pade_order: int, name: str | None = None) -> ct.StateSpace:
    """Interconnect ``blocks`` into one ``control.StateSpace``.

    Parameters
    ----------
    blocks : sequence of control.StateSpace or Delay
        Named blocks; a block input named like another block's output (or an
        external input) is connected to it.
    inputs, outputs : sequence of str
        External inputs and the block outputs to expose, in order.
    pade_order : int
        Padé order used for every :class:`Delay` block.
    name : str, optional
        Name of the resulting system.

    Returns
    -------
    control.StateSpace
        States named as in the blocks, in block order (names must be unique).
    """
    systems = [b.pade(pade_order) if isinstance(b, Delay) else b for b in blocks]
    M, N, out_index = _wiring(systems, inputs, outputs)
    A, B, C, D = (_block_diag([getattr(s, m) for s in systems]) for m in "ABCD")
    E = _loop_inverse(D @ M)
    Cy = E @ C
    Dy = E @ D @ N
    Au = A + B @ M @ Cy
    Bu = B @ (M @ Dy + N)
    states = [x for s in systems for x in s.state_labels]
    if len(set(states)) != len(states):
        raise ValueError(f"state names must be unique across blocks, got {states}")
    kwargs = {"name": name} if name is not None else {}
    return ct.ss(Au, Bu, Cy[out_index], Dy[out_index], 0, inputs=list(inputs),
                 outputs=list(outputs), states=states, **kwargs)


def _block_diag(matrices):
    """The block-diagonal matrix of ``matrices`` (empty blocks kept by their shapes): as
    scipy.linalg.block_diag, whose argument handling costs more than the copy for the small
    blocks here (a fifth of a linearisation's time)."""
    out = np.zeros((sum(m.shape[0] for m in matrices), sum(m.shape[1] for m in matrices)))
    row = col = 0
    for m in matrices:
        out[row:row + m.shape[0], col:col + m.shape[1]] = m
        row, col = row + m.shape[0], col + m.shape[1]
    return out


def read_only_copy(sys, *, inputs=None, outputs=None, states=None, name=None):
    """A copy of the state space ``sys`` whose matrices cannot be written to (a frozen object
    that holds it cannot be changed through it), its signals renamed where given; its time
    base (``dt``) kept.

    Parameters
    ----------
    sys : control.StateSpace
        The system.
    inputs, outputs, states : list of str, optional
        New names (default the system's).
    name : str, optional
        New system name (default the system's).
    """
    matrices = [np.array(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D)]
    copy = ct.ss(*matrices, sys.dt, inputs=list(sys.input_labels) if inputs is None else inputs,
                 outputs=list(sys.output_labels) if outputs is None else outputs,
                 states=list(sys.state_labels) if states is None else states,
                 name=sys.name if name is None else name)
    for matrix in (copy.A, copy.B, copy.C, copy.D):
        matrix.setflags(write=False)
    return copy


def _signals(block):
    """(input names, output names) of a block."""
    if isinstance(block, Delay):
        return [block.input], [block.output]
    return list(block.input_labels), list(block.output_labels)


def _wiring(blocks, inputs, outputs):
    """Connection matrices M (block inputs <- block outputs), N (<- external inputs)."""
    source = {}
    for k, b in enumerate(blocks):
        for label in _signals(b)[1]:
            if label in source or label in inputs:
                raise ValueError(f"signal {label!r} is driven twice (block {k})")
            source[label] = len(source)
    ext = {label: k for k, label in enumerate(inputs)}
    block_inputs = [label for b in blocks for label in _signals(b)[0]]
    M = np.zeros((len(block_inputs), len(source)))
    N = np.zeros((len(block_inputs), len(ext)))
    for row, label in enumerate(block_inputs):
        if label in source:
            M[row, source[label]] = 1.0
        elif label in ext:
            N[row, ext[label]] = 1.0
        else:
            raise ValueError(f"block input {label!r} is connected to nothing")
    missing = [label for label in outputs if label not in source]
    if missing:
        raise ValueError(f"outputs {missing!r} are not block outputs")
    return M, N, [source[label] for label in outputs]


def _loop_inverse(DM):
    """(I - D M)^{-1}, or a clear error when the static loop is singular."""
    lhs = np.eye(DM.shape[0]) - DM
    if np.linalg.cond(lhs) > 1e12:
        raise ConvergenceError("the interconnection's static loop is singular")
    return np.linalg.inv(lhs)


def linear_law_matrices(evaluate, n_states, n_inputs):
    """(A, B, C, D) of a linear law ``evaluate(x, u) -> (dx/dt, y)`` at unit vectors.

    Exact for a law that is linear in (x, u), as the line's and Greitzer's laws are: each
    column is the law's response to one unit state or input, so a block built this way has
    the law's own coefficients and no second copy of them.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x, u) -> (dx/dt, y)``, linear in (x, u).
    n_states, n_inputs : int
        Sizes of x and u.
    """
    eye_x, eye_u = np.eye(n_states), np.eye(n_inputs)
    zero_x, zero_u = np.zeros(n_states), np.zeros(n_inputs)
    columns_x = [evaluate(eye_x[k], zero_u) for k in range(n_states)]
    columns_u = [evaluate(zero_x, eye_u[k]) for k in range(n_inputs)]
    n_out = len(evaluate(zero_x, zero_u)[1])

    def stack(columns, part, rows):
        return np.array([c[part] for c in columns]).T.reshape(rows, len(columns))

    return (stack(columns_x, 0, n_states), stack(columns_u, 0, n_states),
            stack(columns_x, 1, n_out), stack(columns_u, 1, n_out))
