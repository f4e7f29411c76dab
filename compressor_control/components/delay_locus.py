"""Root loci with exact delays (issue #25 item 5): the characteristic roots of a family of
delay systems along a path of gains, traced by continuation.

At the first gain, and at a few check gains along the path, every root in the region comes
from the spectral discretisation (:func:`.delay_roots.characteristic_roots`); between them
all roots are carried from one gain to the next together by Newton's method on the
characteristic matrix (:func:`.delay_roots.refine_many`) from a linear prediction, the gain
step halved wherever a root would move by more than a quarter of its distance to its nearest
neighbour or two would land on one. A root the checks find that is not traced (it entered
the region) is traced back to the previous check; a root that leaves the region ends its
locus. So every locus is continuous in the gain and each gain costs a few small Newton
solves, not an eigenvalue problem of the discretisation's size.
"""

import numpy as np

from .._blas import one_blas_thread
from .delay_roots import characteristic_roots, lft_parts, refine, refine_many

__all__ = ["trace"]

_HALVINGS = 8
_CHECKS = 8


def _all_roots(system, sigma_min, omega_max):
    roots, multiplicity = characteristic_roots(*lft_parts(system), sigma_min=sigma_min,
                                               omega_max=omega_max)
    return np.repeat(roots, multiplicity)


def _inside(s, sigma_min, omega_max):
    return s.real >= sigma_min and abs(s.imag) <= omega_max


def _near(s, roots):
    """How many of ``roots`` lie within 1e-8 (relative) of s."""
    return int(np.sum(np.abs(np.asarray(roots) - s) <= 1e-8 * max(1.0, abs(s))))


def _solve(system, start, taken, repeats):
    """The root from ``start`` (or from it pushed off the real axis, where two real roots
    have met and left it as a pair) that ``taken`` holds at most ``repeats`` times already
    (a multiple root that the gain does not move is traced once per multiplicity); None
    if none."""
    args = lft_parts(system)
    scale = max(1.0, abs(start))
    for offset in (0.0, 1e-3, -1e-3, 1e-2, -1e-2, 1e-1, -1e-1):
        s, ok = refine(*args, start + 1j * offset * scale)
        if ok and _near(s, taken) <= repeats:
            return s
    return None


def _step(system_at, k0, k1, previous, before, depth=0):
    """The roots at gain k1 carried from ``previous`` at k0 (``before``: one gain earlier,
    for the prediction, or None); a NaN-free array or None where continuation failed."""
    system = system_at(k1)
    predicted = previous if before is None else 2.0 * previous - before
    newton, converged = refine_many(*lft_parts(system), predicted)  # all at once
    out = []
    for i, (start, guess) in enumerate(zip(previous, predicted, strict=True)):
        others = previous[np.abs(previous - start) > 1e-8 * max(1.0, abs(start))]
        gap = np.min(np.abs(others - start)) if others.size else max(1.0, abs(start))
        repeats = _near(start, previous[:i])
        s = (newton[i] if converged[i] and _near(newton[i], out) <= repeats
             else _solve(system, guess, out, repeats))
        if s is None or abs(s - start) > max(0.25 * gap, 1e-9 * max(1.0, abs(start))):
            if depth >= _HALVINGS:  # this close, what Newton gives
                if s is None:
                    return None
            else:
                middle = 0.5 * (k0 + k1)
                half = _step(system_at, k0, middle, previous, None, depth + 1)
                if half is None:
                    return None
                return _step(system_at, middle, k1, half, previous, depth + 1)
        out.append(s)
    return np.array(out, dtype=complex)


def _continue(system_at, gains, loci, active, start, stop, step, sigma_min, omega_max):
    """Carry the ``active`` loci from gain index ``start`` to ``stop`` (exclusive) by
    ``step`` (+1 or -1), ending those that leave the region."""
    for i in range(start + step, stop, step):
        cols = [c for c in active if np.isfinite(loci[i - step, c])]
        if not cols:
            return
        previous = loci[i - step, cols]
        earlier = (loci[i - 2 * step, cols] if 0 <= i - 2 * step < len(gains)
                   and np.all(np.isfinite(loci[i - 2 * step, cols])) else None)
        roots = _step(system_at, gains[i - step], gains[i], previous, earlier)
        if roots is None:  # continuation lost: restart these loci from the discretisation
            return
        for c, s in zip(cols, roots, strict=True):
            loci[i, c] = s if _inside(s, sigma_min, omega_max) else np.nan
            if not np.isfinite(loci[i, c]):
                active.discard(c)


@one_blas_thread()
def trace(system_at, gains, *, sigma_min, omega_max, checks=_CHECKS):
    """The characteristic roots of ``system_at(k)`` for each gain k in ``gains``, as loci.

    Parameters
    ----------
    system_at : callable
        k -> DelayStateSpace, its roots continuous in k.
    gains : numpy.ndarray
        The path of gains (in order).
    sigma_min, omega_max : float
        The region (rad/s).
    checks : int
        The gains, besides the first, at which the whole region is searched.

    Returns
    -------
    numpy.ndarray
        Complex, shape (len(gains), number of loci); NaN where a locus is outside the
        region.
    """
    n = len(gains)
    marks = sorted({0, n - 1, *np.linspace(0, n - 1, checks + 1).round().astype(int)})
    loci = np.full((n, 0), np.nan, dtype=complex)
    active = set()
    for index, (here, there) in enumerate(zip(marks, [*marks[1:], None], strict=True)):
        found = _all_roots(system_at(gains[here]), sigma_min, omega_max)
        known = [c for c in active if np.isfinite(loci[here, c])]
        new = [s for s in found if not any(abs(s - loci[here, c]) <= 1e-6 * max(1.0, abs(s))
                                           for c in known)]
        if new:
            extra = np.full((n, len(new)), np.nan, dtype=complex)
            extra[here] = new
            first = loci.shape[1]
            loci = np.concatenate([loci, extra], axis=1)
            back = set(range(first, first + len(new)))
            if index > 0:  # they entered the region since the last check
                _continue(system_at, gains, loci, set(back), here, marks[index - 1] - 1, -1,
                          sigma_min, omega_max)
            active |= back
        if there is not None:
            _continue(system_at, gains, loci, active, here, there + 1, +1, sigma_min,
                      omega_max)
    return loci

