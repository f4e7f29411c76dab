"""The package's small dense algebra: one BLAS thread while it runs (restored after, across
threads), and the harmonic fit's closed-form normal equations."""

import threading

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from compressor_control import _blas
from compressor_control.analysis import periodic


def blas_threads():
    return sorted({lib["num_threads"] for lib in threadpool_info()
                   if lib["user_api"] == "blas"})


def test_features_run_on_one_blas_thread_and_restore_the_users(coupled, monkeypatch):
    before = blas_threads()
    seen = []
    fit = periodic._fit

    def recording(*args):
        seen.append(blas_threads())
        return fit(*args)

    monkeypatch.setattr(periodic, "_fit", recording)
    t = np.arange(0.0, 20.0, 1.0 / 256.0)
    response = type("R", (), {"time": t, "output_labels": ["p_c"],
                              "outputs": np.sin(2 * np.pi * 0.7 * t)[None, :]})()
    features = periodic.periodic_features(response, harmonics=4)
    assert features.frequency == pytest.approx(0.7, rel=1e-9)
    assert seen and all(threads == [1] for threads in seen)
    assert blas_threads() == before


def test_the_limit_is_counted_across_threads(monkeypatch):
    # OpenBLAS takes its thread count from the main thread, so the counting is tested on a
    # controller that records what it is asked: the first caller in sets the limit, the
    # last one out restores it, in whichever order threads leave.
    calls = []

    class Limiter:
        def restore_original_limits(self):
            calls.append("restore")

    class Controller:
        def limit(self, *, limits, user_api):
            calls.append(("limit", limits, user_api))
            return Limiter()

    monkeypatch.setattr(_blas, "_controller", Controller)
    inside, release = threading.Barrier(3), threading.Event()

    def worker(hold):
        with _blas.one_blas_thread():
            inside.wait()
            if hold:
                release.wait()

    early, late = (threading.Thread(target=worker, args=(hold,)) for hold in (False, True))
    early.start(), late.start()
    inside.wait()
    early.join()
    assert calls == [("limit", 1, "blas")]  # the first out restores nothing ...
    release.set()
    late.join()
    assert calls == [("limit", 1, "blas"), "restore"]  # ... the last one does
    assert _blas._depth == 0


@pytest.mark.parametrize("theta", [0.0147, 0.37, 2 * np.pi / 5, np.pi / 16 + 1e-13, 1.9])
def test_closed_form_gram_matrix_equals_the_explicit_one(theta):
    # The normal equations' Gram matrix from the geometric series (with its limit where
    # m θ is a multiple of 2π: θ = 2π/5 at m = 5, 10, ...) against basisᵀ·basis summed
    # sample by sample: equal to rounding. The explicit sums evaluate cos and sin at
    # arguments up to 2Kθn ≈ 6e4 rad, so they are taken in extended precision (x87 long
    # double, 2^11 finer). The closed form agrees to 1e-13 of n (the largest entry; measured
    # 5e-15); where mθ is a multiple of 2π the sine sums are ill-conditioned: the rounding
    # of mθ/2 (~1e-15 rad) times their derivative (~n²/2) allows n²·1e-15 more (measured
    # 4e-9 of the allowed 9e-9). The solution is compared at 1e-9.
    n, count = 3001, 8
    y = np.random.default_rng(3).standard_normal(n)
    coefficients, rest = periodic._fit(y, theta, count)
    phase = theta * np.arange(n)
    k = np.arange(1, count + 1)
    basis = np.column_stack([np.ones(n)] + [f(j * phase) for j in k for f in (np.cos, np.sin)])
    gram = basis.T @ basis
    if np.linalg.cond(gram) < 1e8:  # (θ = 2π/5 aliases harmonics 5 and up: singular)
        expected = np.linalg.solve(gram, basis.T @ y)
        np.testing.assert_allclose(coefficients, expected, rtol=1e-9, atol=1e-12)
        assert rest == pytest.approx(np.sum((y - basis @ expected) ** 2), rel=1e-9)
    C, S = periodic._harmonic_sums(theta, n, 2 * count)
    m = np.arange(2 * count + 1)
    arguments = np.outer(m, np.arange(n)).astype(np.longdouble) * np.longdouble(theta)
    aliased = np.any(np.abs(np.sin(0.5 * theta * m[1:])) < 1e-12)
    atol = 1e-13 * n + (1e-15 * n**2 if aliased else 0.0)
    np.testing.assert_allclose(C, np.cos(arguments).sum(axis=1).astype(float), rtol=0,
                               atol=atol)
    np.testing.assert_allclose(S, np.sin(arguments).sum(axis=1).astype(float), rtol=0,
                               atol=atol)
