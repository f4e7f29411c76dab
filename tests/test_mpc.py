"""Offset-free linear MPC of the bleed valve from p_2, solved by OSQP each sample."""

import dataclasses

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from compressor_control import IECValve, ParameterError, piecewise_linear
from compressor_control import surge_control as sc
from compressor_control.analysis import flow_reversals

pytest.importorskip("osqp")  # the mpc extra

SPEED = 15723.0
WEIGHTS = {"output": 1e-6, "input": 1.0}
NOISE = {"process_noise": {"throttle_opening": 1e-6}, "sensor_noise": {"p_2": 1.0}}


@pytest.fixture(scope="session")
def rig(bleed_rig):
    return bleed_rig


@pytest.fixture(scope="session")
def op(bleed_op):
    return bleed_op


def mpc(rig, op, **options):
    given = {"actuator": "bleed_opening", "measurement": "p_2", "dt": 0.01, "horizon": 30,
             "weights": WEIGHTS, **NOISE, **options}
    return sc.mpc_controller(rig, op, **given)


def test_without_active_constraints_the_first_move_is_the_lqr(rig, op):
    """The terminal cost is the Riccati solution of the stage weights: with no bound
    active, u_0 = u_op - K x for K the discrete LQR gain computed here (scipy), to the QP's
    tolerance."""
    ctrl = mpc(rig, op, bounds=(0.0, 1.0))
    M = ctrl.estimator.model
    plant = [k for k in range(M.nstates) if not M.state_labels[k].endswith("_offset")]
    A = np.asarray(M.A)[np.ix_(plant, plant)]
    B = np.asarray(M.B)[plant][:, [M.input_labels.index("bleed_opening")]]
    C = np.asarray(M.C)[[M.output_labels.index("p_2")]][:, plant]
    Q = 1e-6 * C.T @ C
    Q = 0.5 * (Q + Q.T) + 1e-12 * np.trace(Q) * np.eye(len(plant))
    P = solve_discrete_are(A, B, Q, np.array([[1.0]]))
    K = np.linalg.solve(1.0 + B.T @ P @ B, B.T @ P @ A)
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = np.zeros(M.nstates)
        x[plant] = 1e-4 * rng.standard_normal(len(plant))
        x[M.state_labels.index("m_c")] = 0.02 * rng.standard_normal()
        ctrl.reset()
        ctrl.state = x.copy()
        outputs = {"p_2": op.p_2, "speed": SPEED, "throttle_command": 0.3}
        command = ctrl.update(0.0, outputs)
        expected = 0.1 - (K @ x[plant]).item()
        assert 0.0 < expected < 1.0  # no bound active
        assert abs(command - expected) < 1e-6  # OSQP at eps 1e-8 on a 30-move QP


def test_mpc_holds_the_point_beyond_the_surge_line_inside_the_valve_bounds(rig, op):
    """Throttle ramped from 0.34 to 0.30 (3 % of flow beyond the surge line) in 3 s; without
    control 6 flow reversals. Measured: none, p_2 on its set-point to 0.006 Pa after 20 s,
    the valve within [0, 0.14], every move within the rate limit."""
    ctrl = mpc(rig, op, bounds=(0.0, 0.6), rate_limit=2.0)
    ramp = piecewise_linear([0.0, 3.0], [0.34, 0.30])
    start = rig.equilibrium(SPEED, 0.34, bleed_opening=0.1)
    times = np.arange(2001) * 0.01  # the samples: the commands as sent
    res = rig.simulate(times, SPEED, ramp, bleed_opening=0.1, controller=ctrl,
                       initial_state=start)
    assert flow_reversals(res).to_reverse.size == 0
    assert abs(res.outputs[2][-1] - op.p_2) < 1.0
    command = res.outputs[res.output_labels.index("bleed_command")]
    assert command.min() >= 0.0 and command.max() <= 0.6
    assert np.max(np.abs(np.diff(command[1:]))) <= 2.0 * 0.01 + 1e-9
    uncontrolled = rig.simulate(20.0, SPEED, ramp, bleed_opening=0.1, initial_state=start)
    assert flow_reversals(uncontrolled).to_reverse.size > 3


def test_mpc_is_offset_free_under_a_model_error(rig, op):
    """Designed on a model whose bleed valve's Kv is 10 % low (its equilibrium p_2 is 26 Pa
    below the rig's), asked for the rig's p_2: the offset state and the steady-state target
    take the model's error out (measured 0.0188 Pa after 15 s, below 1e-6 after 30 s)."""
    model = dataclasses.replace(rig, bleed_valve=IECValve(kv=270.0, x_t=0.7,
                                                          temperature=302.6))
    model_op = model.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    assert abs(model_op.p_2 - op.p_2) > 20.0
    ctrl = mpc(model, model_op, setpoint=op.p_2)
    res = rig.simulate(30.0, SPEED, 0.30, bleed_opening=0.1, controller=ctrl,
                       initial_state=op)
    assert abs(res.outputs[2][-1] - op.p_2) < 1e-3
    assert len(ctrl.solve_times) == 3001  # one QP per sample


@pytest.mark.parametrize(("options", "name"), [
    ({"weights": {"output": 1.0}}, "weights"),
    ({"weights": {"output": 1.0, "input": 0.0}}, r"weights\['input'\]"),
    ({"bounds": (0.5, 0.2)}, "bounds"),
    ({"horizon": 0}, "horizon"),
    ({"rate_limit": -1.0}, "rate_limit"),
    ({"sensor_noise": {"p_c": 1.0}}, "sensor_noise"),
])
def test_bad_mpc_options_are_refused_by_name(rig, op, options, name):
    with pytest.raises(ParameterError, match=f"^{name}"):
        mpc(rig, op, **options)
