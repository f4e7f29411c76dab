"""The closed-form model (``closed_form.py``) as a jitcdde problem: the independent reference.

jitcdde (an adaptive Bogacki–Shampine DDE solver that compiles the equations to C) is what a
user would pick instead of ``simulate()``, and at a tight tolerance it is the reference for the
accuracy of both. The equations are restated here from the paper's Fig. 8, not taken from
the package, so the reference is independent of it:

* with the low-pass (ω_l finite) the delayed waves are functions of the delayed state, a
  retarded DDE in the 8 states of ``minimal_loop.py``;
* without it (ω_l = ∞) the delayed waves feed the end equations directly, each end's wave
  depends on the other's a delay earlier, and the waves become states of a *neutral* DDE
  (jitcdde's ``dy``, the past derivative).

The start is the benchmark's kinked one: a constant past at the opening-0.5 equilibrium and
the throttle at 0.25 from t = 0. jitcdde represents the jump in the derivative at t = 0 by a
second anchor an instant ``shift`` before it (``adjust_diff``); its adaptive steps then
resolve the kinks the jump sends along the line.

Needs the ``bench`` extra (``pip install -e ".[bench]"``) and a C compiler.
"""

import contextlib
import math
import tempfile

import closed_form
import numpy as np
import symengine
from jitcdde import dy, jitcdde, t, y


def parameters(rig):
    """The model's parameters by name, from the rig and the closed-form fit."""
    line = rig.pipeline
    h_mg, w = (closed_form.PEAK - closed_form.SHUTOFF) / 2, closed_form.PEAK_FLOW / 2
    return {"kd": rig.duct_area / rig.duct_length, "kp": rig.sound_speed**2 / rig.plenum_volume,
            "p1": rig.p_ambient, "c3": -0.5 * h_mg / w**3, "c2": 1.5 * h_mg / w**2,
            "c0": closed_form.SHUTOFF, "gain": closed_form.GAIN * closed_form.OPENING,
            "rho": line.density, "z0": line.Z0, "r": line.resistance, "wd": line.omega_d,
            "ratio": line.omega_d / line.omega_n, "wl": line.omega_l, "tau": line.tau}


def _greitzer(p, m_c, p_2, p_c, q_j):
    """(ṁ_c, ṗ_2): duct and plenum, Moore–Greitzer cubic and square-root throttle."""
    rise = (p["c3"] * m_c + p["c2"]) * m_c**2 + p["c0"]
    dp = p_2 - p["p1"]
    m_t = p["gain"] * symengine.sign(dp) * symengine.sqrt(abs(dp))
    return p["kd"] * (rise - (p_c - p["p1"])), p["kp"] * (-p["rho"] * q_j - m_t)


def retarded(p):
    """ω_l finite. States: m_c, p_2, then per end the low-pass, the delay filter, the friction
    filter (inlet end first), as in ``minimal_loop.py``."""
    tau, a, z0 = p["tau"], p["ratio"], p["z0"]

    def ends(x):
        """(p_c, q_j, c_i, c_j) from the states ``x`` (all at one time)."""
        q_i = x[0] / p["rho"]
        p_c = (1 - a) * x[3] + a * x[2] + x[4] + z0 * q_i
        q_j = (x[1] - (1 - a) * x[6] - a * x[5] - x[7]) / z0
        return p_c, q_j, p_c + z0 * q_i, x[1] + z0 * q_j

    now = [y(k) for k in range(8)]
    past = [y(k, t - tau) for k in range(8)]
    p_c, q_j, _, _ = ends(now)
    _, _, ci_del, cj_del = ends(past)
    d_m, d_p = _greitzer(p, now[0], now[1], p_c, q_j)
    return [d_m, d_p,
            p["wl"] * (cj_del - now[2]), p["wd"] * (now[2] - now[3]),
            p["wd"] * (p["r"] * now[0] / p["rho"] - now[4]),
            p["wl"] * (ci_del - now[5]), p["wd"] * (now[5] - now[6]),
            p["wd"] * (p["r"] * q_j - now[7])]


def neutral(p):
    """ω_l = ∞. States: m_c, p_2, the inlet end's delay and friction filters, the outlet
    end's, then the waves c_i = p_c + Z0 q_i and c_j = p_2 + Z0 q_j."""
    tau, a, z0, wd, rho = p["tau"], p["ratio"], p["z0"], p["wd"], p["rho"]
    m_c, p_2, d_i, f_i, d_j, f_j = (y(k) for k in range(6))
    ci_del, cj_del = y(6, t - tau), y(7, t - tau)  # states 6 and 7: c_i and c_j
    q_i = m_c / rho
    p_c = (1 - a) * d_i + a * cj_del + f_i + z0 * q_i
    q_j = (p_2 - (1 - a) * d_j - a * ci_del - f_j) / z0
    d_m, d_p = _greitzer(p, m_c, p_2, p_c, q_j)
    dd_i, df_i = wd * (cj_del - d_i), wd * (p["r"] * q_i - f_i)
    dd_j, df_j = wd * (ci_del - d_j), wd * (p["r"] * q_j - f_j)
    # c_i and c_j differentiated: the other end's wave enters through its past derivative.
    dc_i = (1 - a) * dd_i + a * dy(7, t - tau) + df_i + 2 * z0 * d_m / rho
    dc_j = 2 * d_p - (1 - a) * dd_j - a * dy(6, t - tau) - df_j
    return [d_m, d_p, dd_i, df_i, dd_j, df_j, dc_i, dc_j]


def start(rig):
    """The kinked start's state in each formulation."""
    x0, c_i, c_j, *_ = closed_form.minimal_loop_arguments(rig, 1.0)
    if math.isfinite(rig.pipeline.omega_l):
        return x0
    return np.array([x0[0], x0[1], x0[3], x0[4], x0[6], x0[7], c_i, c_j])


def p_c_of(p, lowpass, state, delayed):
    """p_c from a sampled state (and, without a low-pass, the state a delay earlier)."""
    a, q_i = p["ratio"], state[0] / p["rho"]
    if lowpass:
        return (1 - a) * state[3] + a * state[2] + state[4] + p["z0"] * q_i
    return (1 - a) * state[2] + a * delayed[7] + state[3] + p["z0"] * q_i


class Reference:
    """The jitcdde problem of one rig, compiled once; :meth:`p_c` integrates it. A context
    manager: leaving it deletes jitcdde's build directory."""

    def __init__(self, rig):
        self.rig, self.p = rig, parameters(rig)
        self.lowpass = math.isfinite(rig.pipeline.omega_l)
        equations = retarded(self.p) if self.lowpass else neutral(self.p)
        self.dde = jitcdde(equations, max_delay=self.p["tau"], verbose=False)
        # jitcdde builds its C module with setuptools, which reads the working directory's
        # pyproject.toml: build elsewhere.
        with tempfile.TemporaryDirectory() as build, contextlib.chdir(build):
            self.dde.compile_C(simplify=False, do_cse=False, verbose=False)
        self.x0 = start(rig)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        # jitcdde deletes its temporary build directory in __del__; left to the garbage
        # collector, the directory's own finaliser may come first and warn.
        self.dde.__del__()

    def p_c(self, times, tolerance=1e-12, shift=1e-9):
        """p_c (Pa) at ``times`` (s, increasing, from 0), at rtol = atol = ``tolerance`` (the
        states are pressures of 1e5 Pa and flows of a few kg/s: rtol rules).

        The jump in the derivative at t = 0 is an anchor pair ``shift`` τ apart (its effect
        on the solution goes as that width), and its echoes at k τ (- ``shift`` τ) are step
        ends: no step straddles a kink (jitcdde's ``step_on_discontinuities`` does this for
        the first few echoes; a neutral line never smooths them).
        """
        times = np.asarray(times, dtype=float)
        tau = self.p["tau"]
        dde = self.dde
        dde.purge_past()
        dde.constant_past(self.x0, time=0.0)
        dde.set_integration_parameters(rtol=tolerance, atol=tolerance, first_step=tau / 1000,
                                       min_step=1e-15, max_step=tau / 4)
        dde.adjust_diff(shift_ratio=shift)
        width = dde.get_state()[-1][0] - dde.get_state()[-2][0]
        echoes = tau * np.arange(1, math.floor(times[-1] / tau) + 1)
        delayed = times - tau if not self.lowpass else []
        stops = np.union1d(np.union1d(times, delayed), np.union1d(echoes, echoes - width))
        states = {}
        for stop in stops[stops >= 0.0]:
            states[stop] = self.x0 if stop == 0.0 else _integrate_to(dde, stop)
        return np.array([p_c_of(self.p, self.lowpass, states[time],
                                states.get(time - tau, self.x0)) for time in times])


def _integrate_to(dde, stop):
    """The state at ``stop`` with jitcdde's adaptive steps, the last one ending on it."""
    while dde.DDE.get_t() < stop:
        if dde.try_single_step(min(dde.dt, stop - dde.DDE.get_t())):
            dde.DDE.accept_step()
    state = dde.DDE.get_recent_state(stop)
    dde.DDE.forget(dde.max_delay)
    return state
