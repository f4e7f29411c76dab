"""Compiled time-stepping kernel of :mod:`compressor_control.simulate` (numba).

Fixed-step classical Runge–Kutta (RK4) for the Greitzer states and the line's
filter states, with the line's delays exact: the waves leaving each end are
stored at every step and read back τ later by 4-point (cubic) Lagrange
interpolation, which is exact at full steps when the step divides τ. Only the
simulate module calls this; everything here is scalar code for numba.

State vector: ``[m_c, p_2]``; with a line then ``[lp_i, ll_i, h_i, lp_j, ll_j,
h_j]`` (the low-pass and lead-lag states of G and the state of H, for the wave
arriving at each end); then one position per dynamic valve actuator; then the
feedback controller's states.

Packed parameter vectors (built by :mod:`compressor_control.simulate`):

* ``g = [A_c/L_c, c_2²/V_2, p_1]``;
* ``valves``: rows throttle, bleed of ``[kind, a, F_γ x_T, R T, trim,
  rangeability]`` (kind 0 square root, 1 IEC, -1 absent; a the gain or Kv);
  the close-coupled valve is its square-root gain (0 when absent);
* ``lp = [ρ0, c0, A, L, R0, κ, γ, p0, pressure-dependent]`` of the line;
* ``act``: rows throttle, bleed, ccv of ``[state index or -1, T, opening rate,
  closing rate]``;
* controller: ``ctrl = [start time, output slot, bias, anti-windup]``, matrices
  ``KA, KB, KC, KD``, measurement codes (0 m_c, 1 p_c, 2 p_2, 3 m_t, 4 m_b,
  5 control-line deviation) with set-points, and the control-line table
  (Δp_c, ṁ) for code 5.
"""

import math

import numpy as np
from numba import njit

N_OUT = 10  # m_c, p_c, p_2, m_t, m_p, omega_l, m_b, three valve positions
OK, NONFINITE, BAD_PRESSURE, SHORT_DELAY = 0, 1, 2, 3


@njit(cache=True)
def _polyval(coeffs, x):
    y = 0.0
    for c in coeffs:
        y = y * x + c
    return y


@njit(cache=True)
def _speed_line(k, m, coeffs, peak_flow, peak_dp, shutoff, max_flow, reverse, cubic):
    """Δp of speed line k at mass flow m (the piecewise line of characteristic.SpeedLine)."""
    if cubic[k]:
        return _polyval(coeffs[k], m)
    if m < 0.0:
        return shutoff[k] + reverse[k] * m * m
    if m < peak_flow[k]:
        x = m / peak_flow[k]
        return shutoff[k] + (peak_dp[k] - shutoff[k]) * x * x * (3.0 - 2.0 * x)
    if m <= max_flow[k]:
        return _polyval(coeffs[k], m)
    # linear beyond the largest measured flow: value and slope at max_flow
    c = coeffs[k]
    n = c.shape[0]
    slope = 0.0
    for i in range(n - 1):
        slope = slope * max_flow[k] + c[i] * (n - 1 - i)
    return _polyval(c, max_flow[k]) + slope * (m - max_flow[k])


@njit(cache=True)
def _map(m, speed, weights, row, line_speed, coeffs, peak_flow, peak_dp, shutoff, max_flow,
         reverse, cubic):
    """Δp_c(m, N) = N² Σ c_k F_k(m/N), F_k(μ) = Δp_k(μ N_k)/N_k², weights from ``weights[row]``."""
    mu = m / speed
    f = 0.0
    for k in range(weights.shape[1]):
        if weights[row, k] != 0.0:
            nk = line_speed[k]
            f += weights[row, k] * _speed_line(k, mu * nk, coeffs, peak_flow, peak_dp, shutoff,
                                          max_flow, reverse, cubic) / (nk * nk)
    return speed * speed * f


@njit(cache=True)
def _valve(valves, k, p_up, p_down, opening):
    """Mass flow of valve row k: [kind, a, F_γ x_T, R T, trim, rangeability] (kind < 0: none).

    Rows are indexed, not sliced: in numba every array view costs atomic reference counting.
    """
    kind = int(valves[k, 0])
    if kind < 0:
        return 0.0
    return _throttle(p_up, p_down, opening, kind, valves[k, 1], valves[k, 2], valves[k, 3],
                     int(valves[k, 4]), valves[k, 5])


@njit(cache=True)
def _throttle(p_up, p_down, opening, kind, a, choked, rt, trim, rangeability):
    """Mass flow of the square-root law (kind 0) or the IEC 60534 valve (kind 1)."""
    if kind == 0:
        dp = p_up - p_down
        return a * opening * math.copysign(math.sqrt(abs(dp)), dp)
    kv = a * opening if trim == 0 else a * rangeability ** (opening - 1.0)
    hi = max(p_up, p_down)
    lo = min(p_up, p_down)
    x = min((hi - lo) / hi, choked)
    flow = 3.16 / 3600.0 / math.sqrt(1000.0) * kv * (1.0 - x / (3.0 * choked)) * math.sqrt(
        x * hi * hi / rt)
    return flow if p_up >= p_down else -flow


@njit(cache=True)
def _delayed(hist, q):
    """Cubic Lagrange interpolation of ``hist`` at fractional index q (exact at integers)."""
    i = math.floor(q)
    s = q - i
    if s == 0.0:
        return hist[i]
    a, b, c, d = hist[i - 1], hist[i], hist[i + 1], hist[i + 2]
    return (-s * (s - 1.0) * (s - 2.0) / 6.0 * a + (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0 * b
            - (s + 1.0) * s * (s - 2.0) / 2.0 * c + (s + 1.0) * s * (s - 1.0) / 6.0 * d)


@njit(cache=True)
def _line_parameters(p, lp):
    """(ρ, Z0, τ, R, ω_d, ω_d/ω_n) at pressure p; lp = line parameter vector.

    ω_d = 1/(κτ) is also the pole of H = R/(κτ s + 1).

    lp: [ρ0, c0, A, L, R0, κ, γ, p0, pressure_dependent]. Pressure dependence is
    isentropic from (p0, ρ0, c0) with R ∝ ρ^{3/4} (Blasius at fixed velocity).
    """
    rho, c, area, length, r0, kappa, gamma, p0, dependent = lp
    if dependent != 0.0:
        ratio = max(p, 1.0) / p0
        rho_p = rho * ratio ** (1.0 / gamma)
        c = c * ratio ** ((gamma - 1.0) / (2.0 * gamma))
        r0 = r0 * (rho_p / rho) ** 0.75
        rho = rho_p
    z0 = rho * c / area
    tau = length / c
    wd = 1.0 / (kappa * tau)
    return rho, z0, tau, r0, wd, math.exp(-r0 / (2.0 * z0))


@njit(cache=True)
def _g_output(x_lp, x_ll, delayed, ratio, has_lowpass):
    """G's output for the wave arriving at one end, and the low-pass output (lead-lag input)."""
    y_lp = x_lp if has_lowpass else delayed
    return (1.0 - ratio) * x_ll + ratio * y_lp, y_lp


@njit(cache=True)
def _outlet(psi, k, m_c, valves, p1, opening):
    """p_c = ψ + k (ṁ_c - ṁ_b(p_c)) by Newton's method (secant slope); returns (p_c, ṁ_b)."""
    p = psi + k * m_c
    if valves[1, 0] < 0:
        return p, 0.0
    for _ in range(30):
        m_b = _valve(valves, 1, p, p1, opening)
        dp = 1e-7 * abs(p) + 1e-3
        slope = (_valve(valves, 1, p + dp, p1, opening) - m_b) / dp
        step = (p - psi - k * (m_c - m_b)) / (1.0 + k * slope)
        p -= step
        if abs(step) < 1e-10 * abs(p):
            break
    return p, _valve(valves, 1, p, p1, opening)


@njit(cache=True)
def _measure(code, m_c, p_c, p_2, m_t, m_b, p1, scl_dp, scl_m):
    if code == 0:
        return m_c
    if code == 1:
        return p_c
    if code == 2:
        return p_2
    if code == 3:
        return m_t
    if code == 4:
        return m_b
    return np.interp(p_c - p1, scl_dp, scl_m) - m_c  # left of the control line: > 0


@njit(cache=True)
def _feedback(t, x, dx, sched, ci, work, m_c, p_c, p_2, m_t, m_b, p1, act, ctrl, KA, KB, KC,
              KD, meas, setpoint, scl_dp, scl_m, k0):
    """Controller and actuator derivatives: u = bias + C x_k + D (y - y0) from the start time.

    work[3:6] holds the valve commands, work[6:] the control errors.
    """
    for a in range(3):
        work[3 + a] = sched[a, ci]
    nk = KA.shape[0]
    active = t >= ctrl[0]
    if ctrl[0] < np.inf:
        for j in range(meas.shape[0]):
            work[6 + j] = (_measure(meas[j], m_c, p_c, p_2, m_t, m_b, p1, scl_dp, scl_m)
                           - setpoint[j])
        u = ctrl[2]
        for i in range(nk):
            u += KC[0, i] * x[k0 + i]
        for j in range(meas.shape[0]):
            u += KD[0, j] * work[6 + j]
        push = 0.0
        for i in range(nk):
            d = 0.0
            for m in range(nk):
                d += KA[i, m] * x[k0 + m]
            for j in range(meas.shape[0]):
                d += KB[i, j] * work[6 + j]
            dx[k0 + i] = d if active else 0.0
            push += KC[0, i] * dx[k0 + i]
        # Anti-windup by clamping: stop integrating while saturated and pushing further.
        if ctrl[3] != 0.0 and ((u > 1.0 and push > 0.0) or (u < 0.0 and push < 0.0)):
            for i in range(nk):
                dx[k0 + i] = 0.0
        if active:
            work[3 + int(ctrl[1])] = u
    for a in range(3):
        i = int(act[a, 0])
        if i >= 0:
            target = min(max(work[3 + a], 0.0), 1.0)
            dx[i] = min(max((target - x[i]) / act[a, 1], -act[a, 3]), act[a, 2])


@njit(cache=True)
def _rhs(t_index, x, dx, out, speed, weights, si, sched, ci, hist, model, wl_tau, p_c_guess,
         work):
    """Derivatives of x at fractional step index t_index; fills out[:]. Returns status.

    ``work`` is scratch space (6 + number of measurements): valve positions, commands,
    control errors. Inputs are indexed (row si of weights, column ci of sched), never
    sliced, so nothing is allocated or reference-counted here; the many parameters
    travel in two tuples, which numba passes far more cheaply than as separate arguments.
    """
    hist_i, hist_j, h, offset = hist
    g, mp, valves, ccv_gain, lp, has_lowpass, coupled, act, fb, k0 = model
    k_duct, k_plenum, p1 = g[0], g[1], g[2]
    m_c, p_2 = x[0], x[1]
    if not (p_2 > 0.0):
        return BAD_PRESSURE
    for a in range(3):
        i = int(act[a, 0])
        work[a] = min(max(x[i], 0.0), 1.0) if i >= 0 else sched[a, ci]
    m_t = _valve(valves, 0, p_2, p1, work[0])
    m_b = 0.0
    wl = 0.0
    if not coupled:
        p_c = p_2
        m_b = _valve(valves, 1, p_2, p1, work[1])
        m_p = m_c - m_b
    else:
        p_c = p_c_guess
        iterations = 3 if lp[8] != 0.0 else 1
        for _ in range(iterations):
            rho, z0, tau, r, wd, ratio = _line_parameters(p_c, lp)
            wl = wl_tau / tau
            q = t_index - tau / h + offset
            if tau < 4.0 * h:
                return SHORT_DELAY
            c_j_del, c_i_del = _delayed(hist_j, q), _delayed(hist_i, q)
            g_i, y_lp_i = _g_output(x[2], x[3], c_j_del, ratio, has_lowpass)
            p_c, m_b = _outlet(g_i + x[4], z0 / rho, m_c, valves, p1, work[1])
        q_i = (m_c - m_b) / rho
        g_j, y_lp_j = _g_output(x[5], x[6], c_i_del, ratio, has_lowpass)
        q_j = (p_2 - g_j - x[7]) / z0
        m_p = -rho * q_j
        dx[2] = wl * (c_j_del - x[2]) if has_lowpass else 0.0
        dx[3] = wd * (y_lp_i - x[3])
        dx[4] = wd * (r * q_i - x[4])
        dx[5] = wl * (c_i_del - x[5]) if has_lowpass else 0.0
        dx[6] = wd * (y_lp_j - x[6])
        dx[7] = wd * (r * q_j - x[7])
        out[10] = p_c + z0 * q_i  # wave leaving i
        out[11] = p_2 + z0 * q_j  # wave leaving j
    dp_c = _map(m_c, speed, weights, si, mp[0], mp[1], mp[2], mp[3], mp[4], mp[5], mp[6], mp[7])
    if ccv_gain > 0.0:
        dp_c -= math.copysign((m_c / (ccv_gain * work[2])) ** 2, m_c)
    dx[0] = k_duct * (dp_c - (p_c - p1))
    dx[1] = k_plenum * (m_p - m_t)
    if fb[0][0] < np.inf or act[0, 0] >= 0 or act[1, 0] >= 0 or act[2, 0] >= 0:
        _feedback(t_index * h, x, dx, sched, ci, work, m_c, p_c, p_2, m_t, m_b, p1, act, fb[0],
                  fb[1], fb[2], fb[3], fb[4], fb[5], fb[6], fb[7], fb[8], k0)
    out[0], out[1], out[2], out[3], out[4], out[5] = m_c, p_c, p_2, m_t, m_p, wl
    out[6], out[7], out[8], out[9] = m_b, work[0], work[1], work[2]
    return OK


@njit(cache=True)
def run(start, stop, h, X, OUT, hist_i, hist_j, offset, speeds, weights, sched, g, mp, valves,
        ccv_gain, lp, wl_tau, has_lowpass, coupled, switch, mode, act, ctrl, KA, KB, KC, KD, meas,
        setpoint, scl_dp, scl_m, k0):
    """Advance steps start..stop-1 in place; X[n], OUT[n] hold the state and outputs at step n.

    speeds, weights and the rows of sched (throttle, bleed, ccv commands) are
    sampled at half steps (index 2n) or constant (length 1). switch =
    [ω_l τ positive, ω_l τ negative, hysteresis, enabled]; mode[0] is the
    relay state (+1 / -1). Returns (status, step reached).
    """
    nx = X.shape[1]
    k1, k2, k3, k4 = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
    xs = np.empty(nx)
    out = np.empty(12)
    work = np.empty(6 + meas.shape[0])
    fb = (ctrl, KA, KB, KC, KD, meas, setpoint, scl_dp, scl_m)
    hist = (hist_i, hist_j, h, offset)
    model = (g, mp, valves, ccv_gain, lp, has_lowpass, coupled, act, fb, k0)
    const_speed, const_sched = speeds.shape[0] == 1, sched.shape[1] == 1
    if start == 0:  # outputs at the initial state
        status = _rhs(0.0, X[0], k1, out, speeds[0], weights, 0, sched, 0, hist, model, wl_tau,
                      OUT[0, 1], work)
        if status != OK:
            return status, 0
        for i in range(N_OUT):
            OUT[0, i] = out[i]
    for n in range(start, stop):
        x = X[n]
        if switch[3] != 0.0:  # relay with hysteresis on the line flow, updated once a step
            if mode[0] > 0 and x[0] < -switch[2]:
                mode[0] = -1
            elif mode[0] < 0 and x[0] > switch[2]:
                mode[0] = 1
            wl_tau = switch[0] if mode[0] > 0 else switch[1]
        p_guess = OUT[n, 1]
        for stage in range(4):
            frac = 0.0 if stage == 0 else (0.5 if stage < 3 else 1.0)
            if stage == 0:
                xs[:] = x
            elif stage < 3:
                kprev = k1 if stage == 1 else k2
                for i in range(nx):
                    xs[i] = x[i] + 0.5 * h * kprev[i]
            else:
                for i in range(nx):
                    xs[i] = x[i] + h * k3[i]
            half = 2 * n + (0 if stage == 0 else (1 if stage < 3 else 2))
            si = 0 if const_speed else half
            ci = 0 if const_sched else half
            kk = k1 if stage == 0 else (k2 if stage == 1 else (k3 if stage == 2 else k4))
            status = _rhs(n + frac, xs, kk, out, speeds[si], weights, si, sched, ci, hist, model,
                          wl_tau, p_guess, work)
            if status != OK:
                return status, n
        xn = X[n + 1]
        for i in range(nx):
            xn[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if not math.isfinite(xn[i]):
                return NONFINITE, n
        # Outputs and the waves leaving both ends at the new step.
        si = 0 if const_speed else 2 * n + 2
        ci = 0 if const_sched else 2 * n + 2
        status = _rhs(n + 1.0, xn, k4, out, speeds[si], weights, si, sched, ci, hist, model,
                      wl_tau, OUT[n, 1], work)
        if status != OK:
            return status, n
        for i in range(N_OUT):
            OUT[n + 1, i] = out[i]
        if coupled:
            hist_i[offset + n + 1] = out[10]
            hist_j[offset + n + 1] = out[11]
    return OK, stop
