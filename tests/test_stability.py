import numpy as np
import pytest

from compressor_control import ConvergenceError, ParameterError
from compressor_control.model.stability import spectral_abscissa
from compressor_control.rigs import van_helvoirt_2007

SPEEDS = [15723.0, 19512.0]


def test_greitzer_boundary_is_where_trace_vanishes(greitzer):
    line = greitzer.surge_line(SPEEDS)
    for speed, y in zip(line.speed, line.throttle_opening, strict=True):
        op = greitzer.equilibrium(speed, y)
        critical = (greitzer.duct_length / greitzer.duct_area
                    * greitzer.sound_speed**2 / greitzer.plenum_volume * op.throttle_slope)
        # a = (L_c/A_c)(c²/V) g; Brent's |Δy| < 1e-10 leaves ~1e-7 relative in a.
        assert op.compressor_slope == pytest.approx(critical, rel=1e-6)


def test_greitzer_boundary_oscillates_at_the_jacobians_frequency(greitzer):
    line = greitzer.surge_line(SPEEDS)
    ka = greitzer.duct_area / greitzer.duct_length
    kp = greitzer.sound_speed**2 / greitzer.plenum_volume
    for speed, y, w in zip(line.speed, line.throttle_opening, line.frequency, strict=True):
        op = greitzer.equilibrium(speed, y)
        # With zero trace the poles are ±j√det, det = k_a k_p (1 - a g).
        det = ka * kp * (1 - op.compressor_slope * op.throttle_slope)
        assert w == pytest.approx(np.sqrt(det), rel=1e-6)


@pytest.mark.parametrize("pipeline", [False, True])
def test_surge_line_separates_stable_from_unstable_left_of_the_peak(pipeline):
    rig = van_helvoirt_2007(pipeline=pipeline)
    line = rig.surge_line(SPEEDS)
    for speed, y, m in zip(line.speed, line.throttle_opening, line.m_dot, strict=True):
        assert spectral_abscissa(rig, speed, y + 1e-4) < 0 < spectral_abscissa(rig, speed,
                                                                                y - 1e-4)
        peak_flow, _ = rig.compressor.peak(speed)
        assert m < peak_flow  # instability needs a positive compressor slope


def test_surge_line_without_a_bracket_raises(greitzer):
    with pytest.raises(ConvergenceError, match="stable down to"):
        greitzer.surge_line([15723.0], openings=[1.0, 0.9])
    with pytest.raises(ConvergenceError, match="unstable already"):
        greitzer.surge_line([15723.0], openings=[0.2, 0.1])


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"speeds": []}, "speeds"), ({"speeds": [15723.0], "openings": [0.5, 0.9]}, "openings"),
    ({"speeds": [15723.0], "pade_order": 0}, "pade_order"),
])
def test_invalid_surge_line_arguments_name_the_argument(coupled, kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        coupled.surge_line(**kwargs)
