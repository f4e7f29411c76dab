"""Padé approximants of high order: the exact approximant, stable, finite, and the orders
beyond double precision refused by name.

Each test here failed on main before the fix it guards.
"""

import math
from fractions import Fraction
from math import factorial

import numpy as np
import pytest

from compressor_control import ParameterError
from compressor_control.components.delay import MAX_ORDER, pade_ss, pade_tf
from compressor_control.rigs import van_helvoirt_2007, van_helvoirt_2007_line

SPEED = 15723.0


def exact_pade(order, omega):
    """The exact [n/n] Padé approximant of e^{-s} at s = jω: Q(-jω)/Q(jω) for the
    denominator Q with rational coefficients, its phase -2 arg Q(jω) evaluated in fractions."""
    c = [Fraction(factorial(2 * order - k) * factorial(order),
                  factorial(2 * order) * factorial(k) * factorial(order - k))
         for k in range(order + 1)]
    values = []
    for w in omega:
        x = Fraction(w)
        re = sum(c[k] * (-1) ** (k // 2) * x**k for k in range(0, order + 1, 2))
        im = sum(c[k] * (-1) ** ((k - 1) // 2) * x**k for k in range(1, order + 1, 2))
        scale = max(abs(re), abs(im))
        values.append(np.exp(-2j * math.atan2(float(im / scale), float(re / scale))))
    return np.array(values)


@pytest.mark.parametrize("order", [8, 40, 80, 150, MAX_ORDER])
def test_high_pade_orders_are_the_exact_approximant_and_stable(order):
    # Poles from the monomial coefficients lost all accuracy by order 30 and turned unstable
    # near 80; from the Bessel recurrence the realisation stays on the exact approximant.
    omega = np.linspace(0.05, 1.5 * order, 25)
    delay = pade_ss(1.0, order)
    response = np.array([complex(delay(1j * w)) for w in omega])
    np.testing.assert_allclose(response, exact_pade(order, omega), rtol=0, atol=1e-12)
    assert np.max(np.linalg.eigvals(delay.A).real) < 0


def test_pade_orders_beyond_double_precision_are_refused_by_name():
    with pytest.raises(ParameterError, match="^order:.*<= 20"):
        pade_tf(0.05, 80)  # the transfer-function form: poles from 1 to 1e51 coefficients
    with pytest.raises(ParameterError, match="^order:"):
        van_helvoirt_2007_line().delay(80)
    with pytest.raises(ParameterError, match="^order:"):
        pade_ss(0.05, MAX_ORDER + 1)
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, 0.5)
    for call in (lambda n: rig.linearize(op, pade_order=n),
                 lambda n: rig.pipeline.two_port(pade_order=n),
                 lambda n: rig.steady_state(op, pade_order=n),
                 lambda n: rig.frequency_response(op, [1.0], delay="pade", pade_order=n),
                 lambda n: rig.nonlinear_system(pade_order=n)):
        with pytest.raises(ParameterError, match="^pade_order:"):
            call(MAX_ORDER + 1)


def test_high_pade_orders_give_finite_stable_models():
    """Orders >= 76 returned NaN from linearize, two_port and steady_state."""
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, 0.5)
    omega = np.linspace(0.5, 60.0, 30)
    exact = rig.frequency_response(op, omega).frdata
    lin = rig.linearize(op, pade_order=80)
    assert np.all(np.isfinite(lin.A)) and np.all(np.isfinite(rig.steady_state(op, pade_order=80)))
    assert np.max(np.linalg.eigvals(lin.A).real) < 0  # below the surge line: stable
    pade = rig.frequency_response(op, omega, delay="pade", pade_order=80).frdata
    np.testing.assert_allclose(pade, exact, rtol=0, atol=1e-8 * np.max(np.abs(exact)))
    assert np.all(np.isfinite(rig.pipeline.two_port(pade_order=100).A))
