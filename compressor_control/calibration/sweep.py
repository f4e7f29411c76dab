"""Many simulations of a rig, through any ``concurrent.futures.Executor``.

A thread pool by default (the kernel releases the GIL while it steps), a process pool, or a
Dask cluster through ``dask.distributed.Client(...).get_executor()`` — how a user who outgrows
one machine runs the same sweep on many. Each case is a dict of dotted parameter names
(:mod:`.parameters`); its surge features come back as one row of a table, in the order of the
cases. A case that fails is reported (its row holds the error), never dropped.
"""

import itertools
import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from .. import _checks
from .._blas import one_blas_thread
from ..analysis.features import surge_features
from ..errors import ParameterError
from ..model.system import CompressionSystem
from .calibrate import into_surge
from .parameters import get_parameter, parameter_unit, with_parameters

__all__ = ["FEATURES", "FEATURE_UNITS", "MAX_CASES", "SweepResult", "grid", "sweep"]

#: The most cases one sweep may hold (each a simulation of seconds to minutes).
MAX_CASES = 1_000_000
#: The features of each case, in the table's order.
FEATURES = ("surge_frequency", "p_c_mean", "p_c_peak_to_peak", "p_c_first_harmonic")
#: Their units.
FEATURE_UNITS = dict(zip(FEATURES, ("Hz", "Pa", "Pa", "Pa"), strict=True))


def grid(axes: Mapping) -> list:
    """The cases of a full grid: every combination of the values of each dotted name.

    Parameters
    ----------
    axes : mapping of str to sequence of float
        Dotted names to their values.

    Examples
    --------
    >>> grid({"duct_length": [10.0, 11.0], "throttle_opening": [0.25, 0.3]})[1]
    {'duct_length': 10.0, 'throttle_opening': 0.3}
    """
    if not isinstance(axes, Mapping) or not axes:
        raise ParameterError("axes", "must map parameter names to sequences of values")
    names = list(axes)
    for name in names:
        if isinstance(axes[name], str) or not isinstance(axes[name], Sequence | np.ndarray) \
                or len(axes[name]) == 0:
            raise ParameterError("axes", f"{name!r}: needs a non-empty sequence of values")
    cases = math.prod(len(axes[n]) for n in names)
    if cases > MAX_CASES:
        raise ParameterError("axes", f"the grid has {cases:.3g} cases, more than MAX_CASES = "
                             f"{MAX_CASES:.0e}")
    values = {n: _checks.finite_values(f"axes[{n!r}]", axes[n]).tolist() for n in names}
    return [dict(zip(names, combination, strict=True))
            for combination in itertools.product(*(values[n] for n in names))]


def _submit(pool, *args):
    try:
        return pool.submit(_run_case, *args)
    except RuntimeError as exc:  # concurrent.futures' "cannot schedule ... after shutdown"
        raise ParameterError("executor", f"cannot take the cases: {exc}") from None


def _progress(total):
    """A progress reporter: one line rewritten on a terminal, a line per tenth in a log."""
    terminal = sys.stderr.isatty()
    step = max(1, total // 10)

    def report(done):
        if terminal:
            print(f"\r{done}/{total} cases", end="\n" if done == total else "",
                  file=sys.stderr, flush=True)
        elif done % step == 0 or done == total:
            print(f"{done}/{total} cases", file=sys.stderr, flush=True)

    return report


@dataclass(frozen=True, eq=False)
class SweepResult:
    """The table of a sweep: one row per case, in the order given.

    Parameters
    ----------
    cases : list of dict
        The parameter values of each case.
    rows : list of dict
        Per case: its parameters, the :data:`FEATURES` (None where it failed) and ``error``
        (None, or why it failed).
    seconds : float
        Wall time of the sweep.
    units : mapping, optional
        The SI unit of every column but ``error`` (parameters from the rig-file schema).
    """

    cases: list
    rows: list
    seconds: float
    units: Mapping = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "units", MappingProxyType(dict(self.units)))

    @property
    def failed(self) -> list:
        """(index, case, error) of every case that failed."""
        return [(k, self.cases[k], row["error"]) for k, row in enumerate(self.rows)
                if row["error"] is not None]

    def column(self, name: str) -> np.ndarray:
        """One column as an array (features of failed cases as NaN: see :attr:`failed`).

        Parameters
        ----------
        name : str
            A parameter or feature name.
        """
        if self.rows and name not in self.rows[0]:
            raise ParameterError("name", f"{name!r} is not a column ({list(self.rows[0])})")
        return np.array([np.nan if row[name] is None else row[name] for row in self.rows])

    def to_pandas(self):
        """The table as a ``pandas.DataFrame`` (pandas is optional), the columns' units in
        its ``attrs["units"]``."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas needs pandas (pip install pandas)") from exc
        frame = pd.DataFrame(self.rows)
        frame.attrs["units"] = dict(self.units)
        return frame


@one_blas_thread()
def _run_case(system, case, speed, throttle_opening, t_final, t_start):
    """One case's row (module level: picklable for process pools and Dask)."""
    row = dict(case)
    try:
        rig, opening = with_parameters(system, case, throttle_opening)
        response = rig.simulate(t_final, speed, into_surge(opening))
        found = surge_features(response, t_start=t_start, harmonics=1)
        row.update(surge_frequency=found.frequency, p_c_mean=found.mean,
                   p_c_peak_to_peak=found.peak_to_peak,
                   p_c_first_harmonic=float(found.harmonics[0]), error=None)
    except Exception as exc:  # any failure is the case's, reported in its row
        row.update(dict.fromkeys(FEATURES), error=f"{type(exc).__name__}: {exc}")
    return row


@one_blas_thread()
def sweep(system: CompressionSystem, cases, *, speed: float, throttle_opening: float,
          t_final: float = 128.0, t_start: float = 20.0, executor: Executor | None = None,
          progress: bool = False) -> SweepResult:
    """Simulate ``system`` for every case (surge driven by closing the throttle over 2 s).

    Parameters
    ----------
    system : CompressionSystem
        The rig.
    cases : sequence of dict
        Dotted parameter names to values per case (:func:`grid` builds a full grid);
        ``throttle_opening`` may be among them.
    speed : float
        Speed in rev/min.
    throttle_opening : float
        The opening of cases that do not set it.
    t_final : float, default 128.0
        Simulated time per case in s (the paper's record length).
    t_start : float, default 20.0
        Where each case's analysis starts (s).
    executor : concurrent.futures.Executor, optional
        Default a ``ThreadPoolExecutor`` with a thread per core, closed after the sweep; a
        given executor is left open.
    progress : bool, default False
        Write "k/n cases" to stderr as they finish.

    Returns
    -------
    SweepResult
    """
    _checks.instance("system", system, CompressionSystem)
    if isinstance(cases, Mapping) or not isinstance(cases, Sequence) or not cases or not all(
            isinstance(c, Mapping) for c in cases):
        raise ParameterError("cases", "must be a non-empty sequence of dicts of parameter "
                             "values (grid() builds a full grid)")
    speed = _checks.positive("speed", speed)
    throttle_opening = _checks.fraction("throttle_opening", throttle_opening)
    t_final = _checks.positive("t_final", t_final)
    if not 0.0 <= _checks.real("t_start", t_start) < t_final:
        raise ParameterError("t_start", f"must lie in [0, t_final = {t_final:g}) s")
    for case in cases:  # an unknown name is an error of the sweep, a bad value of its case
        for name in case:
            get_parameter(system, name, throttle_opening)
    names = dict.fromkeys(name for case in cases for name in case)
    units = {name: parameter_unit(system, name) for name in names} | FEATURE_UNITS
    own = executor is None
    if not own:
        _checks.instance("executor", executor, Executor)
    pool = ThreadPoolExecutor(os.cpu_count() or 1) if own else executor
    start = time.perf_counter()
    futures = {}
    try:
        for k, case in enumerate(cases):
            futures[_submit(pool, system, dict(case), speed, throttle_opening, t_final,
                            t_start)] = k
        rows = [None] * len(cases)
        report = _progress(len(cases)) if progress else None
        for done, future in enumerate(as_completed(futures), 1):
            rows[futures[future]] = future.result()
            if report:
                report(done)
    except BaseException:  # Ctrl-C or a failed submit: no case still waiting is started
        for future in futures:
            future.cancel()
        if own:
            pool.shutdown(wait=False, cancel_futures=True)
        raise
    if own:
        pool.shutdown()
    return SweepResult([dict(c) for c in cases], rows, time.perf_counter() - start, units)
