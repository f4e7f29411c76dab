import math

import numpy as np
import pytest
from fluids.control_valve import size_control_valve_g

from compressor_control import ParameterError
from compressor_control.components.valves import IECValve, SquareRootThrottle

R_UNIVERSAL = 8314.462618  # J/(kmol K)


def test_square_root_law_values_and_symmetric_reverse_flow():
    t = SquareRootThrottle(gain=2e-3)
    assert t.mass_flow(2e5, 1e5, 0.5) == pytest.approx(2e-3 * 0.5 * math.sqrt(1e5), rel=1e-15)
    assert t.mass_flow(1e5, 2e5, 0.5) == pytest.approx(-t.mass_flow(2e5, 1e5, 0.5), rel=1e-15)
    assert t.upstream_pressure(t.mass_flow(1.7e5, 1e5, 0.3), 1e5, 0.3) == pytest.approx(1.7e5)


def central_differences(throttle, p_up, p_down, y):
    h, hy = 1e-2, 1e-7
    f = throttle.mass_flow
    return ((f(p_up + h, p_down, y) - f(p_up - h, p_down, y)) / (2 * h),
            (f(p_up, p_down + h, y) - f(p_up, p_down - h, y)) / (2 * h),
            (f(p_up, p_down, y + hy) - f(p_up, p_down, y - hy)) / (2 * hy))


VALVES = [IECValve(kv=1500.0, x_t=0.4, temperature=302.6),
          IECValve(kv=800.0, x_t=0.7, characteristic="equal_percentage", rangeability=30.0)]


@pytest.mark.parametrize("throttle", [SquareRootThrottle(gain=2e-3), *VALVES])
@pytest.mark.parametrize(("p_up", "y"), [(1.3e5, 0.4), (2.6e5, 0.7)])  # sub-critical, choked
def test_analytic_derivatives_match_finite_differences(throttle, p_up, y):
    analytic = throttle.flow_derivatives(p_up, 1.01325e5, y)
    numeric = central_differences(throttle, p_up, 1.01325e5, y)
    # Central differences with h = 0.01 Pa: O(h²) truncation, ~1e-9 relative rounding.
    for a, n in zip(analytic, numeric, strict=True):
        assert a == pytest.approx(n, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("valve", VALVES)
@pytest.mark.parametrize(("p_up", "p_down", "y"), [
    (1.05e5, 1.0e5, 0.5),    # x = 0.05: sub-critical
    (1.6e5, 1.01325e5, 0.3),  # x = 0.37
    (2.5e5, 1.01325e5, 0.8),  # x = 0.59: choked for both valves' F_γ x_T
    (6.0e5, 1.0e5, 1.0),
])
def test_iec_valve_agrees_with_fluids_sizing(valve, p_up, p_down, y):
    gas = valve.gas
    mw = R_UNIVERSAL / gas.gas_constant
    rho_normal = 101325.0 * mw / (R_UNIVERSAL * 273.15)  # fluids' Q is at 0 °C, 1 atm
    m = valve.mass_flow(p_up, p_down, y)
    kv = size_control_valve_g(T=valve.temperature, MW=mw, mu=1.8e-5, gamma=gas.gamma, Z=1.0,
                              P1=p_up, P2=p_down, Q=m / rho_normal, xT=valve.x_t,
                              allow_laminar=False)
    # The bound: Kv back from our mass flow within 0.5 % (measured: 0.15 %, from
    # IEC's rounded N6 = 3.16 against fluids' N9 form).
    assert kv == pytest.approx(valve.flow_coefficient(y), rel=5e-3)


def test_iec_valve_chokes_at_f_gamma_x_t():
    valve = VALVES[0]
    p_up = 3e5
    p_choke = p_up * (1 - valve.choked_ratio)
    choked = valve.mass_flow(p_up, p_choke, 0.6)
    # Past the choke point lowering p_down changes nothing; Y = 2/3 there.
    assert valve.mass_flow(p_up, 0.5 * p_choke, 0.6) == pytest.approx(choked, rel=1e-15)
    rho = p_up / (valve.gas.gas_constant * valve.temperature)
    expected = 3.16 / 3600 * valve.flow_coefficient(0.6) * (2 / 3) * math.sqrt(
        valve.choked_ratio * p_up / 1000 * rho)
    assert choked == pytest.approx(expected, rel=1e-12)
    assert valve.mass_flow(p_choke, p_up, 0.6) == pytest.approx(-choked, rel=1e-15)


@pytest.mark.parametrize("valve", VALVES)
def test_iec_upstream_pressure_inverts_mass_flow(valve):
    for m in (0.5, 3.0, 9.0):
        p_up = valve.upstream_pressure(m, 1.01325e5, 0.6)
        assert valve.mass_flow(p_up, 1.01325e5, 0.6) == pytest.approx(m, rel=1e-10)


@pytest.mark.parametrize("throttle", [SquareRootThrottle(gain=1e-3), VALVES[0]])
@pytest.mark.parametrize("opening", [-0.1, 1.01, np.nan])
def test_opening_outside_unit_interval_names_the_argument(throttle, opening):
    with pytest.raises(ParameterError, match="^opening:"):
        throttle.mass_flow(2e5, 1e5, opening)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"kv": 0.0}, "kv"), ({"kv": 10.0, "x_t": 1.5}, "x_t"), ({"kv": 10.0, "temperature": -1.0},
                                                              "temperature"),
    ({"kv": 10.0, "characteristic": "quick"}, "characteristic"),
    ({"kv": 10.0, "rangeability": 1.0}, "rangeability"),
])
def test_invalid_valve_parameters_name_the_argument(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        IECValve(**kwargs)


def test_invalid_pressures_name_the_argument():
    with pytest.raises(ParameterError, match="^p_up:"):
        SquareRootThrottle(gain=1.0).mass_flow(-1.0, 1e5, 0.5)
    with pytest.raises(ParameterError, match="^p_down:"):
        VALVES[0].mass_flow(2e5, np.inf, 0.5)
    with pytest.raises(ParameterError, match="^gain:"):
        SquareRootThrottle(gain=0.0)
