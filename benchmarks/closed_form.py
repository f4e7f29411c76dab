"""The closed-form benchmark model, shared by the benchmarks in this folder.

A Moore–Greitzer cubic fitted to the preset's 15,723 rev/min speed line (shut-off 45.6 kPa,
peak 60.77 kPa at 3.24 kg/s), a square-root throttle (k = 0.04 kg/(s √Pa)) at a constant
opening of 0.25, inside surge, and the preset's Table 2 line. The run starts from the
equilibrium at opening 0.5 with the throttle already at 0.25: the derivative jumps at t = 0,
a kink that returns at every multiple of τ.
"""

import dataclasses
import math

import numpy as np

from compressor_control import CompressorMap, SquareRootThrottle
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0
OPENING = 0.25
START_OPENING = 0.5
GAIN = 0.04
SHUTOFF, PEAK, PEAK_FLOW = 45600.57557595118, 60774.526958483664, 3.239643996744908


def system(omega_l_tau=2.0):
    """The closed-form rig; ``omega_l_tau`` = ω_l τ (``math.inf``: no low-pass)."""
    rig = van_helvoirt_2007(pipeline=True)
    cmap = CompressorMap.moore_greitzer(speed=SPEED, shutoff_pressure=SHUTOFF,
                                        semi_height=(PEAK - SHUTOFF) / 2,
                                        semi_width=PEAK_FLOW / 2)
    line = dataclasses.replace(rig.pipeline, omega_l=omega_l_tau / rig.pipeline.tau)
    return dataclasses.replace(rig, compressor=cmap, throttle=SquareRootThrottle(gain=GAIN),
                               pipeline=line)


def initial_state(rig):
    """[m_c, p_2] of the equilibrium at the start opening (the kinked start)."""
    op = rig.equilibrium(SPEED, START_OPENING)
    return np.array([op.m_dot, op.p_2])


def minimal_loop_arguments(rig, t_final, steps_per_delay=23):
    """Arguments of ``minimal_loop.run`` for the same model, step and start."""
    line = rig.pipeline
    h = line.tau / steps_per_delay
    h_mg = (PEAK - SHUTOFF) / 2
    w = PEAK_FLOW / 2
    c3, c2, c0 = -0.5 * h_mg / w**3, 1.5 * h_mg / w**2, SHUTOFF
    ratio = line.omega_d / line.omega_n
    lowpass = math.isfinite(line.omega_l)
    p = (rig.duct_area / rig.duct_length, rig.sound_speed**2 / rig.plenum_volume, rig.p_ambient,
         c3, c2, c0, GAIN * OPENING, line.density, line.Z0, line.resistance, line.omega_d,
         ratio, line.omega_l if lowpass else 0.0, lowpass)
    m_c, p_2 = initial_state(rig)
    q = m_c / line.density
    c_i, c_j = p_2 + line.resistance * q + line.Z0 * q, p_2 - line.Z0 * q
    x0 = np.array([m_c, p_2, c_j, c_j, line.resistance * q, c_i, c_i, -line.resistance * q])
    n_steps = math.ceil(t_final / h - 1e-9)
    return x0, c_i, c_j, n_steps, steps_per_delay, h, p
