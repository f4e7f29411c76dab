import math

import pytest

from compressor_control import Gas, ParameterError


def test_ideal_gas_density_and_speed_of_sound_match_hand_values():
    air = Gas()
    # ρ = p/(RT), c = √(γRT): exact formulas, so only float rounding (1e-12) is allowed.
    assert air.density(101325.0, 288.15) == pytest.approx(101325.0 / (287.05 * 288.15), rel=1e-12)
    assert air.speed_of_sound(288.15) == pytest.approx(math.sqrt(1.4 * 287.05 * 288.15), rel=1e-12)
    assert air.temperature_for_speed_of_sound(air.speed_of_sound(300.0)) == pytest.approx(300.0)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"gas_constant": 0.0}, "gas_constant"),
    ({"gamma": 1.0}, "gamma"),
    ({"gamma": math.nan}, "gamma"),
])
def test_invalid_gas_names_the_argument(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        Gas(**kwargs)


@pytest.mark.parametrize(("p", "T", "name"), [(-1.0, 300.0, "p"), (1e5, 0.0, "T"),
                                               (1e5, math.inf, "T")])
def test_invalid_state_names_the_argument(p, T, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        Gas().density(p, T)
