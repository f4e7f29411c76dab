"""The exact two-port of a uniform line (the paper's Eq. 8) with the F(s) of a friction law."""

import numpy as np

from .friction import LinearFriction, friction_factor

__all__ = ["exact_two_port"]


def exact_two_port(line, omega, friction=None):
    """Eq. 8 solved for (p_i, q_j): [[Zc tanh Γ, 1/cosh Γ], [-1/cosh Γ, tanh Γ/Zc]], with
    Γ = τ s √F and Zc = Z0 √F, as a complex array of shape (2, 2, len(omega)).

    Parameters
    ----------
    line : TransmissionLine
        The line (L, A, ρ, Z0, τ; its own friction law or resistance by default).
    omega : numpy.ndarray
        Angular frequencies in rad/s, >= 0 (at 0 the DC gain [[R, 1], [-1, 0]]).
    friction : LinearFriction, ZielkeFriction or VardyBrownFriction, optional
        The law whose F(s) to take instead of the line's.
    """
    law = friction or line.friction or LinearFriction(line.resistance)
    resp = np.empty((2, 2, omega.size), dtype=complex)
    s = 1j * omega[omega > 0]
    f, resistance = friction_factor(law, s, length=line.length, area=line.area,
                                    density=line.density, z0=line.Z0, tau=line.tau)
    resp[:, :, omega == 0] = np.array([[resistance, 1.0], [-1.0, 0.0]])[:, :, None]
    sqrt_f = np.sqrt(f)
    gamma = line.tau * s * sqrt_f
    zc = line.Z0 * sqrt_f
    tanh, sech = np.tanh(gamma), 1.0 / np.cosh(gamma)
    resp[:, :, omega > 0] = np.array([[zc * tanh, sech], [-sech, tanh / zc]])
    return resp
