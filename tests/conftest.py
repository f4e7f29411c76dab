"""Shared fixtures: headless plotting, figures closed after every test."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from compressor_control.rigs import van_helvoirt_2007, van_helvoirt_2007_line

#: The random-state tests' draws: 25 per test, the same every run, no deadline (a first draw
#: compiles the kernel).
DRAWS = settings(max_examples=25, deadline=None, derandomize=True,
                 suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture
def table2_line():
    """The paper's Table 2 discharge line at the preset's discharge conditions."""
    return van_helvoirt_2007_line()


@pytest.fixture(scope="session")
def greitzer():
    """The Greitzer model of the rig (Table 1); frozen, so one instance serves every test."""
    return van_helvoirt_2007(pipeline=False)


@pytest.fixture(scope="session")
def coupled():
    """The combined Greitzer-pipeline model of the rig (Table 2)."""
    return van_helvoirt_2007(pipeline=True)


@pytest.fixture(scope="session")
def bleed_rig(coupled):
    """The coupled rig with a bleed valve at the compressor outlet on a quick-open,
    slow-close actuator: the plant of the surge-control tests."""
    import dataclasses

    from compressor_control import Actuator, IECValve

    valve = Actuator(time_constant=0.02, opening_rate=5.0, closing_rate=0.1)
    return dataclasses.replace(coupled, bleed_valve=IECValve(kv=300.0, x_t=0.7,
                                                             temperature=302.6),
                               actuators={"bleed_opening": valve})


@pytest.fixture(scope="session")
def bleed_op(bleed_rig):
    """Its equilibrium at 15,723 rev/min, throttle 0.30 (3 % of flow beyond the natural
    surge line), bleed 0.1."""
    return bleed_rig.equilibrium(15723.0, 0.30, bleed_opening=0.1)


def central_jacobian(sys, x0, u0, rel=1e-6):
    """∂f/∂x of a python-control system's right-hand side at (x0, u0) by central differences
    of relative step ``rel`` (truncation ~rel² relative; rounding ~1e-16/rel of the scale)."""
    n = x0.size
    A = np.empty((n, n))
    for j in range(n):
        dx = np.zeros(n)
        dx[j] = rel * max(abs(x0[j]), 1.0)
        A[:, j] = (sys._rhs(0, x0 + dx, u0) - sys._rhs(0, x0 - dx, u0)) / (2 * dx[j])
    return A
