"""Shared fixtures: headless plotting, figures closed after every test."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import pytest

from compressor_control.rigs import van_helvoirt_2007, van_helvoirt_2007_line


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
