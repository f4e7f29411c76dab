"""The peer for the simulator's speed: a minimal hand-written numba loop of the closed-form model.

This file is deliberately independent of the package (it restates the equations instead of
calling them): it is what a user would write by hand for one fixed model, and so the
yardstick for ``compressor_control.simulate``. The model is the one of
``benchmarks/closed_form.py``: a Moore–Greitzer cubic characteristic, a square-root throttle
and the Krus line of Fig. 8 with its two delays exact, classical RK4 at h = τ/N with the
delayed waves read back exactly at full steps and by 4-point Lagrange interpolation at the
half steps. Nothing else: no valves, actuators, controllers, variants, checks or kink
tracking, constant inputs.
"""

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _rhs(x, dx, cj_del, ci_del, p):
    (kd, kp, p1, c3, c2, c0, gain, rho, z0, r, wd, ratio, wl, lowpass) = p
    m_c, p_2 = x[0], x[1]
    y_lp_i = x[2] if lowpass else cj_del
    q_i = m_c / rho
    p_c = (1.0 - ratio) * x[3] + ratio * y_lp_i + x[4] + z0 * q_i
    y_lp_j = x[5] if lowpass else ci_del
    q_j = (p_2 - (1.0 - ratio) * x[6] - ratio * y_lp_j - x[7]) / z0
    dp = p_2 - p1
    m_t = gain * math.copysign(math.sqrt(abs(dp)), dp)
    rise = (c3 * m_c + c2) * m_c * m_c + c0
    dx[0] = kd * (rise - (p_c - p1))
    dx[1] = kp * (-rho * q_j - m_t)
    dx[2] = wl * (cj_del - x[2]) if lowpass else 0.0
    dx[3] = wd * (y_lp_i - x[3])
    dx[4] = wd * (r * q_i - x[4])
    dx[5] = wl * (ci_del - x[5]) if lowpass else 0.0
    dx[6] = wd * (y_lp_j - x[6])
    dx[7] = wd * (r * q_j - x[7])
    return p_c + z0 * q_i, p_2 + z0 * q_j, p_c


@njit(cache=True, nogil=True)
def _half(h, k):
    """Delayed wave half a step after sample k: 4-point Lagrange at s = 1/2."""
    return (-h[k - 1] + 9.0 * h[k] + 9.0 * h[k + 1] - h[k + 2]) / 16.0


@njit(cache=True, nogil=True)
def run(x0, hist_i0, hist_j0, n_steps, n_delay, h, p):
    """RK4 over n_steps; returns p_c and m_c at every step. hist_*0: steady waves before
    t = 0."""
    n = x0.size
    x = x0.copy()
    xs, k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    off = n_delay + 2
    hi = np.empty(off + n_steps + 1)
    hj = np.empty(off + n_steps + 1)
    hi[: off + 1] = hist_i0
    hj[: off + 1] = hist_j0
    p_c = np.empty(n_steps + 1)
    m_c = np.empty(n_steps + 1)
    _, _, p_c[0] = _rhs(x, k1, hj[off - n_delay], hi[off - n_delay], p)
    m_c[0] = x[0]
    for s in range(n_steps):
        k = off + s - n_delay  # the sample τ before t_s
        _rhs(x, k1, hj[k], hi[k], p)
        for i in range(n):
            xs[i] = x[i] + 0.5 * h * k1[i]
        cj, ci = _half(hj, k), _half(hi, k)
        _rhs(xs, k2, cj, ci, p)
        for i in range(n):
            xs[i] = x[i] + 0.5 * h * k2[i]
        _rhs(xs, k3, cj, ci, p)
        for i in range(n):
            xs[i] = x[i] + h * k3[i]
        _rhs(xs, k4, hj[k + 1], hi[k + 1], p)
        for i in range(n):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        c_i, c_j, p_c[s + 1] = _rhs(x, k1, hj[k + 1], hi[k + 1], p)
        m_c[s + 1] = x[0]
        hi[off + s + 1] = c_i
        hj[off + s + 1] = c_j
    return p_c, m_c


@njit(cache=True, nogil=True)
def at_rate(p_c, h, rate, t_final):
    """p_c resampled from the steps to ``rate`` Hz by 4-point Lagrange interpolation."""
    n_out = int(t_final * rate + 1e-9) + 1
    out = np.empty(n_out)
    last = p_c.size - 1
    for r in range(n_out):
        q = r / rate / h
        k = min(max(math.floor(q), 1), last - 2)
        s = q - k
        out[r] = (-s * (s - 1.0) * (s - 2.0) / 6.0 * p_c[k - 1]
                  + (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0 * p_c[k]
                  - (s + 1.0) * s * (s - 2.0) / 2.0 * p_c[k + 1]
                  + (s + 1.0) * s * (s - 1.0) / 6.0 * p_c[k + 2])
    return out


def record(x0, hist_i0, hist_j0, n_steps, n_delay, h, p, *, rate=256.0, t_final=128.0):
    """The records a user analyses, p_c and m_c at ``rate`` Hz (the paper's acquisition)."""
    p_c, m_c = run(x0, hist_i0, hist_j0, n_steps, n_delay, h, p)
    return at_rate(p_c, h, rate, t_final), at_rate(m_c, h, rate, t_final)
