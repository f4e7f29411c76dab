"""Shared fixtures: headless plotting, figures closed after every test."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import pytest

from compressor_control.rigs import van_helvoirt_2007_line


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture
def table2_line():
    """The paper's Table 2 discharge line at the preset's discharge conditions."""
    return van_helvoirt_2007_line()
