"""Inputs with many declared corners per simulation step: measured valve records at kHz
rates and dense ``piecewise_linear`` schedules. Every corner is a kink the kernel lands on
and echoes a delay later, so the samples the kernel keeps behind its last one (two delays'
worth) and the echoes it has queued grow with the corners' density: the kernel asks for
room and the simulator grows its arrays (these cases used to write past them and crash)."""

import numpy as np
import pytest

from compressor_control import piecewise_linear
from compressor_control.simulation import pack

SPEED = 15723.0


def dense_sine(t):
    """The issue's schedule: 1 % of throttle at 40 rad/s around 0.5 (stable)."""
    return 0.5 + 0.01 * np.sin(40.0 * t)


def test_dense_piecewise_linear_converges_to_the_smooth_input_it_samples(coupled):
    smooth = coupled.simulate(2.0, SPEED, dense_sine)
    errors = []
    for n in (4000, 8000):  # 2000 and 4000 corners per s: 1.4 and 2.8 per step of 0.69 ms
        t = np.linspace(0.0, 2.0, n)
        res = coupled.simulate(2.0, SPEED, piecewise_linear(t, dense_sine(t)))
        assert res.params["kinks"] > n  # every corner landed on, and echoes of them
        errors.append([np.max(np.abs(res.outputs[k] - smooth.outputs[k]))
                       / np.ptp(smooth.outputs[k]) for k in range(5)])
    errors = np.array(errors)
    # What remains is the polyline's own chord error, second order in its spacing: halving
    # the spacing divides it by 4 (measured 4.2-4.5; asserted 3.5-5), and at 8000 points it is
    # 6e-6 of each output's swing (asserted 2e-5).
    np.testing.assert_array_less(3.5, errors[0] / errors[1])
    np.testing.assert_array_less(errors[0] / errors[1], 5.0)
    np.testing.assert_array_less(errors[1], 2e-5)


def test_measured_record_at_10_khz_converges_under_step_halving(coupled):
    rng = np.random.default_rng(20261218)
    T = np.arange(0.0, 0.5 + 1e-12, 1e-4)  # 10 kHz: 7 samples per default step
    U = 0.5 + 0.01 * np.sin(40.0 * T) + 2e-3 * rng.standard_normal(T.size)
    coarse = coupled.simulate(T, SPEED, U)
    fine = coupled.simulate(T, SPEED, U, max_step=coupled.pipeline.tau / 128)
    assert np.all(np.isfinite(coarse.outputs))
    # Between its corners the record is linear and every corner is a step's end: RK4 keeps
    # its order, so halving the step (64 -> 128 per delay) moves each output by < 1e-6 of
    # its swing (measured 8.4e-7 at most, ṁ_c; asserted 1e-5).
    for k in range(5):
        swing = np.ptp(fine.outputs[k])
        assert np.max(np.abs(coarse.outputs[k] - fine.outputs[k])) < 1e-5 * swing


def test_growing_the_window_and_the_queue_changes_nothing(coupled, monkeypatch):
    t = np.linspace(0.0, 0.5, 1500)
    throttle = piecewise_linear(t, dense_sine(t))
    default = coupled.simulate(0.5, SPEED, throttle)
    grid, progress = pack.grid, pack.progress
    grown = {"grid": 0, "queue": 0}
    grown_grid, grown_queue = pack.grown_grid, pack.grown_queue

    def count(name, grow):
        def wrapper(arg):
            grown[name] += 1
            return grow(arg)
        return wrapper

    # Start from the smallest window that holds the initial history, and a queue of 4.
    monkeypatch.setattr(pack, "grid", lambda capacity, *a: grid((capacity - 1024) // 2 + 3,
                                                                  *a))
    monkeypatch.setattr(pack, "progress", lambda *a, **k: progress(*a, **k, fifo_capacity=4))
    monkeypatch.setattr(pack, "grown_grid", count("grid", grown_grid))
    monkeypatch.setattr(pack, "grown_queue", count("queue", grown_queue))
    small = coupled.simulate(0.5, SPEED, throttle)
    assert grown["grid"] >= 3 and grown["queue"] >= 3  # both grew, several times
    np.testing.assert_array_equal(small.outputs, default.outputs)  # bit-identical
    np.testing.assert_array_equal(small.states, default.states)
    assert small.params["kinks"] == default.params["kinks"]


@pytest.mark.parametrize("corners", [1, 2, 7])
def test_corners_closer_than_a_step_at_a_sample_time(coupled, corners):
    # Several corners within one step, one exactly at a grid point: the run lands on each.
    h = coupled.simulate(0.1, SPEED, 0.5).params["step"]
    t = 10 * h + np.linspace(0.0, 0.9 * h, corners + 1)
    t = np.concatenate(([0.0], t, [0.2]))
    values = 0.5 + 1e-3 * (np.arange(t.size) % 2)
    res = coupled.simulate(0.3, SPEED, piecewise_linear(t, values))
    assert np.all(np.isfinite(res.outputs))
    assert res.params["kinks"] >= corners + 2
