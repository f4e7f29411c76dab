"""Figures a person checks: the package's plotting helpers label every axis with
its unit, and no legend sits on the data it explains."""

import re

import matplotlib

matplotlib.use("Agg")

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest

from compressor_control import piecewise_linear
from compressor_control.analysis import (
    compressor_map_plot,
    input_impedance_plot,
    label_bode_axes,
    limit_cycle_plot,
    power_spectrum,
    power_spectrum_plot,
    surge_figure,
    surge_line_plot,
    throttle_lines_plot,
)
from compressor_control.rigs import van_helvoirt_2007, van_helvoirt_2007_line

SPEED = 15723.0
UNIT = re.compile(r"\((?:[^()]*\s)?(?:kg/s|kPa|Pa|s|Hz|rad/s|deg|dB/Hz|dB re [^)]*|"
                  r"Pa per unit|kg/s per rev/min)\)|/Z_0|Z_0\$")


@pytest.fixture(scope="module")
def surge():
    rigs = {"Greitzer": van_helvoirt_2007(pipeline=False),
            "Greitzer + line": van_helvoirt_2007(pipeline=True)}
    closing = piecewise_linear([0.0, 2.0], [0.6, 0.25])
    return rigs, {label: rig.simulate(30.0, SPEED, closing) for label, rig in rigs.items()}


def data_under_legend(ax):
    """Samples of the axes' data lines (drawn in data coordinates) inside its legend's box."""
    legend = ax.get_legend()
    if legend is None:
        return 0
    ax.figure.canvas.draw()
    box = legend.get_window_extent()
    covered = 0
    for line in ax.get_lines():
        if line.get_transform() != ax.transData:  # reference lines (axvline) span the axes
            continue
        x, y = ax.transData.transform(line.get_xydata()).T
        covered += int(np.sum((x > box.x0) & (x < box.x1) & (y > box.y0) & (y < box.y1)))
    return covered


def figures(surge):
    rigs, responses = surge
    coupled = rigs["Greitzer + line"]
    line = van_helvoirt_2007_line()
    yield "input impedance", input_impedance_plot({"Krus": line}, exact=line)
    ax = compressor_map_plot(coupled.compressor)
    throttle_lines_plot(coupled, [0.3, 0.6], ax=ax)
    surge_line_plot(coupled.surge_line([13783.0, SPEED, 19512.0]), ax=ax)
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    yield "map", ax
    yield "limit cycle", limit_cycle_plot(responses["Greitzer"], label="Greitzer")
    yield "spectrum", power_spectrum_plot(power_spectrum(responses["Greitzer"], t_start=10.0))
    for ax in surge_figure(responses, t_window=(20.0, 28.0)).axes:
        yield f"surge figure: {ax.get_title()}", ax
    frd = coupled.frequency_response(coupled.equilibrium(SPEED, 0.5), np.logspace(-1, 2, 50))
    plt.figure()  # ct.bode_plot draws into the current figure
    cplt = label_bode_axes(ct.bode_plot(frd["p_c", "throttle_opening"]), "p_c",
                           "throttle_opening")
    for ax in cplt.axes.reshape(-1):
        yield "bode", ax


def test_every_axis_has_a_label_with_its_unit_and_no_legend_hides_data(surge):
    checked = 0
    for name, ax in figures(surge):
        ax.figure.canvas.draw()
        # The x axis of a stack's upper panels shows no ticks and needs no label.
        shows_x = any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
        for label in [ax.get_ylabel()] + ([ax.get_xlabel()] if shows_x else []):
            assert UNIT.search(label), (name, label)
        assert data_under_legend(ax) == 0, name
        checked += 1
    plt.close("all")
    assert checked >= 8


def test_the_legend_check_sees_a_legend_on_the_data():
    _, ax = plt.subplots()
    x = np.linspace(0.0, 1.0, 200)
    ax.plot(x, 1.0 - x, label="through the upper left corner")
    ax.legend(loc="upper left")
    assert data_under_legend(ax) > 0
    plt.close("all")


def test_load_lines_lie_on_the_throttle_law_and_reach_the_axes_flow():
    """Each drawn load line is Δp(ṁ) = p_2(ṁ) - p_1 + the line's drop, p_2 the throttle's
    inverse flow law: checked against the scalar root solve at every 20th point (rtol 1e-9:
    the solve's own tolerance is 1e-12 of its bracket), and it ends at m_max."""
    coupled = van_helvoirt_2007(pipeline=True)
    ax = throttle_lines_plot(coupled, [0.3, 0.6], m_max=8.0)
    p1 = coupled.p_ambient
    for y, line in zip([0.3, 0.6], ax.get_lines(), strict=True):
        m, dp = line.get_data()
        assert m[0] == 0.0 and m[-1] == pytest.approx(8.0, rel=1e-9)
        for mi, dpi in zip(m[::20], dp[::20], strict=True):
            p2 = coupled.throttle.upstream_pressure(mi, p1, y)
            expected = (p2 - p1 + float(coupled.line_drop(mi))) / 1e3
            assert dpi == pytest.approx(expected, rel=1e-9, abs=1e-9)
    plt.close("all")
