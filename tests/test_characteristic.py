import numpy as np
import pytest

from compressor_control import ParameterError
from compressor_control.components.characteristic import CompressorMap, SpeedLine
from compressor_control.rigs import MEASURED_SPEEDS, van_helvoirt_2007_map_points


def cubic_points(speed, scale=1.0):
    """Points on a cubic with its peak 6e4 Pa at m = 3 kg/s, left of the data; fan-law scaled."""
    m = np.linspace(3.3, 6.0, 5) * scale
    dp = (6e4 - 4e3 * (m / scale - 3.0) ** 2 - 300.0 * (m / scale - 3.0) ** 3) * scale**2
    return m, dp


@pytest.fixture
def cubic_line():
    m, dp = cubic_points(15000.0)
    return SpeedLine.fit(15000.0, m, dp, shutoff_pressure=4.5e4)


def test_fit_passes_through_points_of_an_exact_cubic(cubic_line):
    m, dp = cubic_points(15000.0)
    # Least squares of exact cubic data: only rounding (1e-10 relative) remains.
    np.testing.assert_allclose(cubic_line.pressure_rise(m), dp, rtol=1e-10)
    assert cubic_line.peak_flow == pytest.approx(3.0, rel=1e-9)
    assert cubic_line.peak_pressure == pytest.approx(6e4, rel=1e-12)


def test_preset_map_passes_through_its_reconstructed_points():
    points = van_helvoirt_2007_map_points()
    from compressor_control.rigs import van_helvoirt_2007_map

    cmap = van_helvoirt_2007_map()
    fitted = cmap.pressure_rise(points[:, 1], points[:, 0])
    # A cubic through 6 points of a smooth non-polynomial curve: residual 1.7e-4 at most,
    # 300 times below the rig's ±5 % probe accuracy; 3e-4 bounds it.
    np.testing.assert_allclose(fitted, points[:, 2], rtol=3e-4)


@pytest.mark.parametrize("where", ["peak_flow", "max_flow", "zero"])
def test_speed_line_is_c1_at_its_joins(cubic_line, where):
    x = 0.0 if where == "zero" else getattr(cubic_line, where)
    eps = 1e-7
    left, right = cubic_line.pressure_rise([x - eps, x + eps])
    s_left, s_right = cubic_line.slope([x - eps, x + eps])
    # Continuous value and slope: differences O(eps · slope) and O(eps · curvature).
    assert abs(left - right) < 1e-6 * cubic_line.peak_pressure
    assert abs(s_left - s_right) < 1e-2
    if where != "max_flow":
        assert abs(s_left) < 1e-2  # zero slope at the peak and at shut-off


def test_default_reverse_branch_matches_the_cubics_curvature(cubic_line):
    eps = 1e-4
    curv_left = (cubic_line.slope(0.0) - cubic_line.slope(-eps)) / eps
    curv_right = (cubic_line.slope(eps) - cubic_line.slope(0.0)) / eps
    # C² at ṁ = 0: one-sided curvatures agree to O(eps/ṁ_peak).
    assert curv_left == pytest.approx(curv_right, rel=1e-3)
    assert cubic_line.pressure_rise(-1.0) > cubic_line.shutoff_pressure


@pytest.mark.parametrize("m", [-1.5, 0.7, 2.9, 3.1, 4.2, 5.9, 7.5])
def test_slope_is_the_derivative_of_pressure_rise(cubic_line, m):
    h = 1e-6
    numeric = (cubic_line.pressure_rise(m + h) - cubic_line.pressure_rise(m - h)) / (2 * h)
    # Central difference: truncation O(h²), rounding ~1e-10·Δp/h ~ 1e-4 Pa/(kg/s).
    assert cubic_line.slope(m) == pytest.approx(numeric, rel=1e-6, abs=1e-3)


def test_moore_greitzer_cubic_has_its_textbook_shape():
    cmap = CompressorMap.moore_greitzer(speed=15000.0, shutoff_pressure=3e4, semi_height=1.5e4,
                                        semi_width=1.5)
    assert cmap.pressure_rise(0.0, 15000.0) == pytest.approx(3e4, rel=1e-14)
    assert cmap.pressure_rise(3.0, 15000.0) == pytest.approx(6e4, rel=1e-14)
    np.testing.assert_allclose(cmap.slope([0.0, 3.0], 15000.0), 0.0, atol=1e-9)
    # Fan laws: ṁ ∝ N, Δp ∝ N² exactly for a single-line map.
    r = 1.3
    assert cmap.pressure_rise(2.2 * r, 15000.0 * r) == pytest.approx(
        r**2 * cmap.pressure_rise(2.2, 15000.0), rel=1e-13)
    assert cmap.peak(15000.0 * r) == pytest.approx((3.0 * r, 6e4 * r**2), rel=1e-9)


def two_line_map(**kw):
    rows = []
    for speed, scale in ((15000.0, 1.0), (18000.0, 1.2)):
        m, dp = cubic_points(speed, scale)
        rows += [(speed, mi, pi) for mi, pi in zip(m, dp, strict=True)]
    return CompressorMap.from_points(rows, shutoff_pressure=4.5e4, **kw)


def test_interpolation_between_lines_follows_the_fan_laws():
    cmap = two_line_map()
    # The second line is the first scaled by r = 1.2 in the fan laws, so the interpolated
    # map equals the fan-law-scaled first line at every speed in between (up to fitting, 1e-9).
    for speed in (15000.0, 16000.0, 17500.0, 18000.0):
        r = speed / 15000.0
        m = np.array([1.0, 3.0, 4.0, 5.5]) * r
        np.testing.assert_allclose(cmap.pressure_rise(m, speed),
                                   r**2 * cmap.pressure_rise(m / r, 15000.0), rtol=1e-9)


def test_speed_derivative_is_analytic():
    cmap = two_line_map()
    h = 1e-2
    up, down = cmap.pressure_rise(4.0, 16500.0 + h), cmap.pressure_rise(4.0, 16500.0 - h)
    numeric = (up - down) / (2 * h)
    # Inside one interval the map is smooth in N: central difference O(h²) accurate.
    assert cmap.speed_derivative(4.0, 16500.0) == pytest.approx(numeric, rel=1e-7)


def test_speed_outside_the_map_raises_unless_extrapolating():
    cmap = two_line_map()
    with pytest.raises(ParameterError, match="^speed:"):
        cmap.pressure_rise(4.0, 20000.0)
    scaled = two_line_map(extrapolate=True)
    r = 20000.0 / 18000.0
    assert scaled.pressure_rise(4.0 * r, 20000.0) == pytest.approx(
        r**2 * scaled.pressure_rise(4.0, 18000.0), rel=1e-12)


def test_preset_map_covers_the_papers_speeds():
    from compressor_control.rigs import van_helvoirt_2007_map

    np.testing.assert_array_equal(van_helvoirt_2007_map().speeds, MEASURED_SPEEDS)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"m_dot": [1.0, 2.0], "pressure_rise": [1.0, 2.0]}, "points"),  # too few for a cubic
    ({"m_dot": [-1.0, 2.0, 3.0, 4.0], "pressure_rise": [5.0, 4.0, 3.0, 2.0]}, "points"),
    ({"m_dot": [1.0, 2.0, 3.0, 4.0], "pressure_rise": [4e4, 2e4, 1.33e4, 1e4]}, "points"),
    ({"m_dot": [1.0, 2.0, 3.0], "pressure_rise": [1.0, 2.0]}, "points"),
])
def test_invalid_points_name_the_argument(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        SpeedLine.fit(15000.0, shutoff_pressure=1.0, **kwargs)


def test_shutoff_above_peak_is_rejected():
    m, dp = cubic_points(15000.0)
    with pytest.raises(ParameterError, match="^shutoff_pressure:"):
        SpeedLine.fit(15000.0, m, dp, shutoff_pressure=7e4)


def test_from_points_rejects_bad_shapes_and_missing_shutoff():
    with pytest.raises(ParameterError, match="^points:"):
        CompressorMap.from_points([[1.0, 2.0]], shutoff_pressure=1.0)
    m, dp = cubic_points(15000.0)
    rows = [(15000.0, mi, pi) for mi, pi in zip(m, dp, strict=True)]
    with pytest.raises(ParameterError, match="^shutoff_pressure:"):
        CompressorMap.from_points(rows, shutoff_pressure={16000.0: 4e4})


def test_nonfinite_mass_flow_is_rejected(cubic_line):
    cmap = CompressorMap((cubic_line,))
    with pytest.raises(ParameterError, match="^m_dot:"):
        cmap.pressure_rise(np.nan, 15000.0)


def test_speed_derivative_is_continuous_at_a_measured_speed():
    from compressor_control.rigs import van_helvoirt_2007_map

    cmap = van_helvoirt_2007_map()
    # The Hermite interpolation in N is C¹: one-sided values 1e-3 rev/min either side of a
    # line speed differ by O(1e-3 · ∂²Δp/∂N²) ~ 1e-9 relative, not by the 2 % kink that
    # piecewise-linear interpolation would leave.
    left = cmap.speed_derivative(3.5, 15723.0 - 1e-3)
    right = cmap.speed_derivative(3.5, 15723.0 + 1e-3)
    assert left == pytest.approx(right, rel=1e-6)
    assert cmap.speed_derivative(3.5, 15723.0) == pytest.approx(left, rel=1e-6)


def test_two_line_map_is_linear_in_speed_between_scaled_lines():
    rows = []
    for speed, shift in ((15000.0, 0.0), (18000.0, 2e3)):
        m, dp = cubic_points(speed)
        rows += [(speed, mi, pi + shift) for mi, pi in zip(m, dp, strict=True)]
    cmap = CompressorMap.from_points(rows, shutoff_pressure={15000.0: 4.5e4, 18000.0: 4.5e4})
    speed, m = 16000.0, 4.0
    w = (speed - 15000.0) / 3000.0
    r0, r1 = speed / 15000.0, speed / 18000.0
    expected = ((1 - w) * r0**2 * cmap.pressure_rise(m / r0, 15000.0)
                + w * r1**2 * cmap.pressure_rise(m / r1, 18000.0))
    assert cmap.pressure_rise(m, speed) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("speed", [5000.0, 40000.0])
def test_fan_law_extrapolation_far_beyond_the_map_warns(speed):
    """An equilibrium at 5,000 or 40,000 rev/min on a 13,783-20,855 map gave a number and no
    warning; within 20 % of the measured speeds the scaling stays silent (above)."""
    import dataclasses

    from compressor_control import ApproximationWarning
    from compressor_control.rigs import van_helvoirt_2007

    rig = van_helvoirt_2007(pipeline=False)
    rig = dataclasses.replace(rig, compressor=dataclasses.replace(rig.compressor,
                                                                  extrapolate=True))
    with pytest.warns(ApproximationWarning, match="more than 20% beyond the measured speeds"):
        rig.compressor.pressure_rise(3.0 * speed / 15723.0, speed)
