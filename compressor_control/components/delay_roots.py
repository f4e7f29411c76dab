"""Characteristic roots of linear systems with exact delays (issue #25): the rightmost roots
of det M(s) = 0,

    M(s) = [[sI - A, -B2], [-Δ(s) C2, I - Δ(s) D22]],   Δ(s) = diag(e^{-s tau_k}),

of a :class:`~compressor_control.delays.DelayStateSpace`'s free dynamics (u = 0): x' = A x +
B2 w, w_k(t) = (C2 x + D22 w)_k(t - tau_k). Retarded (D22 = 0) and neutral alike.

The method (Breda, Maset & Vermiglio, *Stability of linear delay differential equations*,
Springer 2015): the infinitesimal generator of the solution semigroup on the history
[-tau_max, 0] of (x, w) is discretised by Chebyshev collocation on N + 1 nodes -- the
histories' derivatives by the Chebyshev differentiation matrix, the splicing conditions at
θ = 0 (x'(0) = A x(0) + B2 w(0) and w_k(0) = C2_k x(-tau_k) + D22_k w(-tau_k), the delayed
values by barycentric interpolation) as the boundary rows -- so that the characteristic
roots are approximated by the eigenvalues of a matrix, with an error that falls
faster than any power of N (spectral accuracy) for each root resolved by the mesh (abs(s) tau_max
well below N). Each candidate is then refined by Newton's method on the bordered nonlinear
eigenproblem M(s) v = 0, c^H v = 1 to rounding; what does not converge to a root of M is
dropped, coincident ones are merged (their count is the root's multiplicity).

Where roots can hide: for a retarded system every root with Re s >= σ has
abs(s) <= ‖A + Σ_k A_k e^{-s tau_k}‖ <= ‖A‖ + Σ_k ‖A_k‖ e^{-σ tau_k} (A_k = B2 e_k C2_k,
the norms after balancing), so a region with that ω_max misses none (:func:`root_bound`).
A neutral system has, besides, the roots of its difference equation det(I - Δ(s) D22) = 0,
infinitely many, whose real parts accumulate at the essential abscissa
(:func:`~.difference_operator.essential_abscissa`: for one delay ln ρ(D22)/tau); only those
with abs(Im s) <= ω_max are found.
"""

import math

import numpy as np
import scipy.linalg

from .. import _checks
from .._blas import one_blas_thread
from ..errors import ConvergenceError, ParameterError
from .difference_operator import essential_abscissa, strong_stability_radius

__all__ = ["characteristic_matrices", "characteristic_matrix", "characteristic_roots",
           "default_region", "lft_parts", "refine", "refine_many", "rhp_count", "root_bound"]

#: The most Chebyshev nodes of the discretisation (its matrix has (N + 1) n + N m rows).
MAX_NODES = 400

_NEWTON_STEPS = 40


def lft_parts(system):
    """(P, nu, ny, tau) of a DelayStateSpace: the arguments of this module's functions.

    Parameters
    ----------
    system : DelayStateSpace
        The system.

    Returns
    -------
    tuple
        Its rational part, its external inputs and outputs, and its delays in s.
    """
    return system.P, system.ninputs, system.noutputs, system.tau


def _blocks(P, nu, ny):
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    return A, B[:, nu:], C[ny:], D[ny:, nu:]


def characteristic_matrix(P, nu, ny, tau, s):
    """M(s) and dM/ds at one complex s (the free dynamics: the external inputs and outputs
    of the rational part P are not closed by the delays).

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        Its external inputs and outputs (the rest are the delay channels).
    tau : numpy.ndarray
        The delays in s.
    s : complex
        The point.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        M(s) and dM/ds, square of size n + m.
    """
    M, dM = characteristic_matrices(P, nu, ny, tau, np.atleast_1d(s))
    return M[0], dM[0]


def characteristic_matrices(P, nu, ny, tau, s, *, derivative=True):
    """M(s_i) and dM/ds(s_i) stacked, shape (len(s), n + m, n + m).

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        Its external inputs and outputs (the rest are the delay channels).
    tau : numpy.ndarray
        The delays in s.
    s : array_like
        The points (complex).
    derivative : bool, default True
        Whether dM/ds is computed (else None is returned in its place).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray or None)
        M and dM/ds at each point.
    """
    return _matrices(_blocks(P, nu, ny), tau, s, derivative)


def _matrices(blocks, tau, s, derivative):
    A, B2, C2, D22 = blocks
    n, m = A.shape[0], tau.size
    s = np.asarray(s, dtype=complex)
    delta = np.exp(-s[:, None] * tau)[:, :, None]  # (K, m, 1)
    M = np.zeros((s.size, n + m, n + m), dtype=complex)
    M[:, :n, :n] = s[:, None, None] * np.eye(n) - A
    M[:, :n, n:] = -B2
    M[:, n:, :n] = -delta * C2
    M[:, n:, n:] = np.eye(m) - delta * D22
    if not derivative:
        return M, None
    dM = np.zeros_like(M)
    dM[:, :n, :n] = np.eye(n)
    dM[:, n:, :n] = tau[:, None] * delta * C2
    dM[:, n:, n:] = tau[:, None] * delta * D22
    return M, dM


def root_bound(P, nu, ny, tau, sigma):
    """An upper bound of abs(s) for every root with Re s >= sigma of a retarded system
    (D22 = 0): ‖A‖ + Σ_k ‖B2_k C2_k‖ e^{-sigma tau_k}, in the 2-norm after balancing A
    (the bound holds in any basis; balancing makes it tight). inf for a neutral system.

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        Its external inputs and outputs (the rest are the delay channels).
    tau : numpy.ndarray
        The delays in s.
    sigma : float
        The least real part in 1/s.

    Returns
    -------
    float
        The bound in rad/s.
    """
    A, B2, C2, D22 = _blocks(P, nu, ny)
    if np.any(D22 != 0):
        return math.inf
    if A.size == 0:
        return 0.0
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    T, Ti = np.diag(scale), np.diag(1.0 / scale)
    bound = np.linalg.norm(Ti @ A @ T, 2)
    for k in range(tau.size):
        bound += np.linalg.norm(Ti @ np.outer(B2[:, k], C2[k]) @ T, 2) * math.exp(
            -sigma * tau[k])
    return float(bound)


def _chebyshev(N, length):
    """Nodes θ_j = length/2 (cos(jπ/N) - 1) on [-length, 0] (θ_0 = 0) and the
    differentiation matrix (Trefethen, Spectral Methods in MATLAB, cheb.m)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    X = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return 0.5 * length * (x - 1.0), D * (2.0 / length)


def _interpolation_row(nodes, point):
    """Barycentric weights of the Chebyshev nodes at ``point``: Σ_j ℓ_j f(θ_j)."""
    N = nodes.size - 1
    w = (-1.0) ** np.arange(N + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    gap = point - nodes
    hit = np.flatnonzero(np.abs(gap) < 1e-15 * max(1.0, abs(point)))
    if hit.size:
        row = np.zeros(N + 1)
        row[hit[0]] = 1.0
        return row
    terms = w / gap
    return terms / terms.sum()


def _generator(A, B2, C2, D22, tau, N):
    """The discretised generator G (G v = λ v) on the (x, w) histories at the nodes, w(0)
    eliminated, and the map R that recovers w(0) from the rest: w(0) = R v.

    Unknowns: x at θ_0..θ_N, then w at θ_1..θ_N (w(0) is not a state: the splicing
    condition w_k(0) = C2_k x(-tau_k) + D22_k w(-tau_k) fixes it, so the pencil's singular
    rows are solved for it instead of handing QZ a singular E -- a standard eigenproblem,
    5x cheaper)."""
    n, m = A.shape[0], tau.size
    nodes, D = _chebyshev(N, float(tau.max()))
    ell = np.array([_interpolation_row(nodes, -float(t)) for t in tau])  # (m, N + 1)
    # w(0) = Λ0 D22 w(0) + Σ_i ell_i (C2 x_i) + Σ_{i>=1} ell_i (D22 w_i), Λ0 = diag(ell[:, 0]).
    lhs = np.eye(m) - ell[:, :1] * D22
    rhs = np.zeros((m, (N + 1) * n + N * m))
    for i in range(N + 1):
        rhs[:, i * n:(i + 1) * n] = ell[:, i:i + 1] * C2
    for i in range(1, N + 1):
        rhs[:, (N + 1) * n + (i - 1) * m:(N + 1) * n + i * m] = ell[:, i:i + 1] * D22
    R = np.linalg.solve(lhs, rhs)
    size = rhs.shape[1]
    G = np.zeros((size, size))
    G[:n, :n] = A  # x'(0) = A x(0) + B2 w(0)
    G[:n] += B2 @ R
    eye_n, eye_m = np.eye(n), np.eye(m)
    for j in range(1, N + 1):  # the histories' derivatives, D applied node by node
        rows_x, rows_w = slice(j * n, (j + 1) * n), slice((N + 1) * n + (j - 1) * m,
                                                          (N + 1) * n + j * m)
        for i in range(N + 1):
            G[rows_x, i * n:(i + 1) * n] = D[j, i] * eye_n
        for i in range(1, N + 1):
            G[rows_w, (N + 1) * n + (i - 1) * m:(N + 1) * n + i * m] = D[j, i] * eye_m
        G[rows_w] += D[j, 0] * R  # the w(0) column folded in
    return G, R


def refine(P, nu, ny, tau, s, v=None):
    """Newton's method on the bordered problem M(s) v = 0, c^H v = 1 from (s, v).

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        Its external inputs and outputs (the rest are the delay channels).
    tau : numpy.ndarray
        The delays in s.
    s : complex
        The starting point.
    v : numpy.ndarray, optional
        The starting null vector (default: M(s)'s right singular vector of its smallest
        singular value).

    Returns
    -------
    (complex, bool)
        The root and whether Newton converged (steps below 1e-14 relative, or 1e-9 after
        the last one).
    """
    roots, converged = refine_many(P, nu, ny, tau, [s], None if v is None else [v])
    return roots[0], bool(converged[0])


def refine_many(P, nu, ny, tau, s, v=None):
    """:func:`refine` from many points at once, one batched solve per Newton step.

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        Its external inputs and outputs (the rest are the delay channels).
    tau : numpy.ndarray
        The delays in s.
    s : array_like
        The starting points (complex).
    v : numpy.ndarray, optional
        The starting null vectors, one row per point (default as :func:`refine`).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The roots and which converged.
    """
    blocks = _blocks(P, nu, ny)
    s = np.array(s, dtype=complex).reshape(-1)
    if s.size == 0:
        return s, np.zeros(0, bool)
    if v is None:
        M = _matrices(blocks, tau, s, False)[0]
        v = np.linalg.svd(M)[2][:, -1, :].conj()
    v = np.array(v, dtype=complex).reshape(s.size, -1)
    c = v / np.linalg.norm(v, axis=1, keepdims=True)
    v = v / np.sum(c.conj() * v, axis=1, keepdims=True)
    size = v.shape[1]
    active, converged = np.ones(s.size, bool), np.zeros(s.size, bool)
    last = np.full(s.size, np.inf)
    for _ in range(_NEWTON_STEPS):
        at = np.flatnonzero(active)
        if at.size == 0:
            break
        M, dM = _matrices(blocks, tau, s[at], True)
        J = np.zeros((at.size, size + 1, size + 1), dtype=complex)
        J[:, :size, :size] = M
        J[:, :size, size] = np.einsum("kij,kj->ki", dM, v[at])
        J[:, size, :size] = c[at].conj()
        rhs = -np.concatenate([np.einsum("kij,kj->ki", M, v[at]),
                               np.sum(c[at].conj() * v[at], axis=1, keepdims=True) - 1.0],
                              axis=1)
        step, solved = _solved(J, rhs)
        v[at] += step[:, :size]
        s[at] += step[:, size]
        last[at] = np.abs(step[:, size])
        small = last[at] <= 1e-14 * np.maximum(1.0, np.abs(s[at]))
        lost = ~solved | ~np.isfinite(s[at])
        converged[at[small & ~lost]] = True
        active[at[small | lost]] = False
    tail = active & (last <= 1e-9 * np.maximum(1.0, np.abs(s)))
    converged[tail] = True
    return s, converged


def _solved(J, rhs):
    """Solutions of the stacked systems J x = rhs and which were solvable (a singular one
    gives a zero step)."""
    try:
        return np.linalg.solve(J, rhs[..., None])[..., 0], np.ones(J.shape[0], bool)
    except np.linalg.LinAlgError:
        out, solved = np.zeros_like(rhs), np.ones(J.shape[0], bool)
        for k in range(J.shape[0]):
            try:
                out[k] = np.linalg.solve(J[k], rhs[k])
            except np.linalg.LinAlgError:
                solved[k] = False
        return out, solved


@one_blas_thread()
def characteristic_roots(P, nu, ny, tau, *, sigma_min, omega_max, nodes=None):
    """The characteristic roots with Re s >= sigma_min and abs(Im s) <= omega_max, sorted by
    real part (largest first), each to rounding, and their multiplicities.

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        The external inputs and outputs.
    tau : numpy.ndarray
        The delays in s.
    sigma_min, omega_max : float
        The region.
    nodes : int, optional
        Chebyshev nodes N (default from the region: every root in it resolved).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The roots (complex) and their multiplicities.
    """
    A, B2, C2, D22 = _blocks(P, nu, ny)
    n, m = A.shape[0], tau.size
    if m == 0:
        roots = np.linalg.eigvals(A) if n else np.zeros(0, complex)
        keep = (roots.real >= sigma_min) & (np.abs(roots.imag) <= omega_max)
        return _merged(roots[keep], roots[keep])
    t_max = float(tau.max())
    if nodes is None:  # e^{sθ} over [-t_max, 0]: ~|s| t_max / 2 nodes resolve it; margin
        nodes = int(min(MAX_NODES, 24 + math.ceil(
            0.75 * math.hypot(omega_max, max(-sigma_min, 0.0)) * t_max)))
    try:
        G, R = _generator(A, B2, C2, D22, tau, nodes)
    except np.linalg.LinAlgError:
        raise ParameterError("system", "the delay loop's splicing condition is singular at "
                             "the discretisation's nodes (I - ℓ0 D22 singular)") from None
    values, vectors = np.linalg.eig(G)
    margin = 0.1 * (abs(sigma_min) + 1.0)
    pick = np.flatnonzero((values.real >= sigma_min - margin)
                          & (np.abs(values.imag) <= omega_max * 1.1 + margin))
    heads = np.concatenate([vectors[:n, pick], R @ vectors[:, pick]]).T
    pick, heads = pick[np.any(heads != 0, axis=1)], heads[np.any(heads != 0, axis=1)]
    roots, ok = refine_many(P, nu, ny, tau, values[pick], heads)
    keep = ok & (roots.real >= sigma_min) & (np.abs(roots.imag) <= omega_max)
    return _merged(roots[keep], values)


def _merged(roots, approximations=None):
    """Coincident roots merged, conjugates made exact, sorted by real part (largest first,
    then by |Im|, positive Im first); each root's multiplicity is the number of the
    eigenvalues within 1e-5 of it (a multiple root's approximations split by about the
    square root of the discretisation's error), at least 1."""
    roots = np.asarray(roots, dtype=complex)
    if roots.size == 0:
        return np.zeros(0, complex), np.zeros(0, int)
    upper = np.where(roots.imag < 0, roots.conj(), roots)  # P is real: roots in pairs
    unique = []
    for s in upper:
        if not any(abs(s - u) <= 1e-8 * max(1.0, abs(u)) for u in unique):
            unique.append(s)
    unique = np.array(unique)
    unique.imag[np.abs(unique.imag) <= 1e-12 * np.maximum(1.0, np.abs(unique))] = 0.0
    unique = np.concatenate([unique, unique[unique.imag > 0].conj()])
    near = unique if approximations is None else approximations
    count = np.array([max(1, int(np.sum(np.abs(near - u) <= 1e-5 * max(1.0, abs(u)))))
                      for u in unique])
    order = np.lexsort((-unique.imag, np.abs(unique.imag), -np.round(unique.real, 10)))
    return unique[order], count[order]


def default_region(P, nu, ny, tau, sigma_min=None, omega_max=None):
    """The region's defaults: σ_min = -2/τ_min (the delays' own scale; for a neutral system
    halfway between the essential abscissa and 0 if that is higher), ω_max the smaller of
    :func:`root_bound` at σ_min and max(4 max abs(eig A), 20/τ_min); without delays the whole
    plane (the poles are finitely many).

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        Its external inputs and outputs (the rest are the delay channels).
    tau : numpy.ndarray
        The delays in s.
    sigma_min, omega_max : float, optional
        Given bounds, kept.

    Returns
    -------
    (float, float)
        σ_min in 1/s and ω_max in rad/s.
    """
    if tau.size == 0:
        return (-math.inf if sigma_min is None else float(sigma_min),
                math.inf if omega_max is None else float(omega_max))
    A, _, _, D22 = _blocks(P, nu, ny)
    tau_min = float(tau.min())
    if sigma_min is None:
        sigma_min = -2.0 / tau_min
        essential = essential_abscissa(D22, tau)
        if math.isfinite(essential) and essential < 0:
            sigma_min = max(sigma_min, 0.5 * essential)
    if omega_max is None:
        scale = np.max(np.abs(np.linalg.eigvals(A))) if A.size else 0.0
        omega_max = min(root_bound(P, nu, ny, tau, sigma_min),
                        max(4.0 * scale, 20.0 / tau_min))
    return float(sigma_min), float(omega_max)


@one_blas_thread()
def rhp_count(P, nu, ny, tau):
    """The number of characteristic roots in Re s > 0 by the argument principle, from
    M(iω) alone (independent of the discretisation): the phase of det M(iω)/(iω + a)^n,
    unwrapped from ω = 0 until it has settled, is -π times the count.

    Parameters
    ----------
    P : control.StateSpace
        The rational part (inputs [u, w], outputs [y, z]).
    nu, ny : int
        Its external inputs and outputs (the rest are the delay channels).
    tau : numpy.ndarray
        The delays in s.

    Returns
    -------
    int
        The count, with multiplicity.

    Raises
    ------
    ParameterError
        For a neutral system (D22 != 0: det(I - Δ D22) keeps turning), or a root on the
        imaginary axis.
    """
    A, _, _, D22 = _blocks(P, nu, ny)
    if np.any(D22 != 0):
        raise ParameterError("system", "neutral (D22 != 0): the argument principle's phase "
                             "does not settle; the strong stability radius decides")
    n = A.shape[0]
    tau_min = float(tau.min()) if tau.size else 1.0
    tau_max = float(tau.max()) if tau.size else 1.0
    scale = max(float(np.max(np.abs(np.linalg.eigvals(A)))) if n else 0.0, 1.0 / tau_min)

    def f(omega):  # in chunks: a long axis of stacked matrices would take 100 MB
        return np.concatenate([
            np.linalg.det(characteristic_matrices(P, nu, ny, tau, 1j * part,
                                                  derivative=False)[0])
            / (1j * part + scale) ** n for part in np.array_split(omega, omega.size // 4096 + 1)])

    if abs(f(np.zeros(1))[0]) == 0.0:
        raise ParameterError("system", "a characteristic root at s = 0: marginal")
    # A grid fine against the delays' turning (0.2/tau_max) and the rational part's
    # (5 % of ω), bisected wherever the phase still turns by more than 0.3 rad per interval.
    omega, end = [0.0], 200.0 * scale
    while omega[-1] < end:
        omega.append(omega[-1] + min(0.2 / tau_max, 0.05 * max(omega[-1], scale)))
    omega = np.array(omega)
    values = f(omega)
    for _ in range(60):
        if np.any(values == 0.0):
            at = omega[np.flatnonzero(values == 0.0)[0]]
            raise ParameterError("system", f"a characteristic root on the imaginary axis "
                                 f"at ω = {at:g} rad/s: marginal")
        turns = np.angle(values[1:] / values[:-1])
        fast = np.flatnonzero(np.abs(turns) > 0.3)
        if fast.size == 0:
            break
        middle = 0.5 * (omega[fast] + omega[fast + 1])
        omega = np.insert(omega, fast + 1, middle)
        values = np.insert(values, fast + 1, f(middle))
    else:
        raise ConvergenceError("the argument principle's phase did not settle: a root "
                               "within 1e-18 of the imaginary axis")
    phase = float(np.sum(turns)) + np.angle(1.0 / values[-1])  # f -> 1 beyond
    # Real P: f(-iω) = conj f(iω), so the whole axis turns twice as far as its upper half.
    return round(float(-phase / np.pi))


def roots_of(system, sigma_min=None, omega_max=None):
    """(roots, multiplicities) of a DelayStateSpace in its region (defaults filled in)."""
    args = lft_parts(system)
    if sigma_min is not None:
        sigma_min = _checks.real("sigma_min", sigma_min)
    if omega_max is not None:
        omega_max = _checks.real("omega_max", omega_max)
        if omega_max <= 0:
            raise ParameterError("omega_max", f"must be > 0 rad/s, got {omega_max!r}")
    sigma_min, omega_max = default_region(*args, sigma_min, omega_max)
    return characteristic_roots(*args, sigma_min=sigma_min, omega_max=omega_max)


def abscissa_of(system, sigma_min=None, omega_max=None):
    """max Re over the roots in the region and, if neutral, the essential abscissa."""
    roots, _ = roots_of(system, sigma_min, omega_max)
    D22 = _blocks(*lft_parts(system)[:3])[3]
    essential = essential_abscissa(D22, system.tau) if system.tau.size else -math.inf
    found = float(np.max(roots.real)) if roots.size else -math.inf
    return max(found, essential)


def stable(system):
    """Re s < 0 for every root (neutral: strongly); where the discretisation finds none in
    Re s > 0, that is checked against the argument principle's count (retarded systems)."""
    args = lft_parts(system)
    D22 = _blocks(*args[:3])[3]
    if system.tau.size and strong_stability_radius(D22, system.tau) >= 1.0:
        return False
    sigma_min, omega_max = default_region(*args, -1e-6)  # Re s > 0 is all the verdict needs
    roots, multiplicity = characteristic_roots(*args, sigma_min=sigma_min,
                                               omega_max=omega_max)
    found = int(np.sum(multiplicity[roots.real > 0]))
    if found:  # Newton-refined roots are roots: unstable whatever else the region misses
        return False
    if np.any(D22 != 0):  # neutral: no independent count
        return True
    counted = rhp_count(*args)
    if counted:
        raise ConvergenceError(f"is_stable: the argument principle counts {counted} roots in "
                               f"Re s > 0 and the discretisation found none within "
                               f"abs(Im s) <= {omega_max:.4g} rad/s; look further out with "
                               "poles(sigma_min=0, omega_max=...)")
    return True
