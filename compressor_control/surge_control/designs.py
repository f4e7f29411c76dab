"""The standard surge-controller designs as :class:`~.controllers.FeedbackController`:
proportional, PI, lead-lag, a state space, and the industrial anti-surge PI on the distance
to a surge control line; each continuous, or sampled with ``dt=`` (discretised by Tustin's
method).
"""

import control as ct
import numpy as np

from .. import _checks
from ..errors import ParameterError
from .controllers import FeedbackController, SurgeControlLine

__all__ = [
    "anti_surge_controller",
    "lead_lag",
    "pi_controller",
    "proportional",
    "state_space_controller",
]


#: How proportional, pi_controller, lead_lag and anti_surge_controller discretise with dt=.
DISCRETISATION = "tustin"


def _controller(lti, measurement, actuator, setpoint, bias, dt=None, **options):
    """The continuous design ``lti`` as a FeedbackController; with ``dt``, discretised by
    Tustin's (bilinear) method: stable designs stay stable, an integrator stays at z = 1."""
    lti = ct.ss(lti)
    if dt is not None:
        lti = ct.c2d(lti, _checks.positive("dt", dt), method=DISCRETISATION)
    lti = ct.ss(lti.A, lti.B, lti.C, lti.D, lti.dt, inputs=[measurement], outputs=[actuator])
    return FeedbackController(lti, {measurement: setpoint}, bias, **options)


def proportional(gain, *, measurement, actuator, setpoint, bias, dt=None, **options):
    """u = bias + gain (y - setpoint). Options as for :class:`FeedbackController`.

    Parameters
    ----------
    gain : float
        K, opening per unit of the measurement.
    measurement : str
        The measured output (``"p_2"``, ``"p_c"``, ``"m_c"``, ``"m_t"``, ``"m_b"``).
    actuator : str
        The valve input it drives (``"bleed_opening"``, ...).
    setpoint : float
        y0, in the measurement's SI unit.
    bias : float
        The opening commanded at zero deviation.
    dt : float, optional
        A sample period in s: the controller is discretised by Tustin's (bilinear) method,
        ``ct.c2d(K, dt, method="tustin")``, and simulated sampled (zero-order hold).
    **options
        ``start_time``, ``anti_windup``, ``computation_delay`` (with ``dt``), as for
        :class:`FeedbackController`.
    """
    return _controller(ct.ss([], [], [], [[_checks.real("gain", gain)]]), measurement, actuator,
                       setpoint, bias, dt, **options)


def pi_controller(kp, ki, *, measurement, actuator, setpoint, bias, dt=None, **options):
    """u = bias + kp e + ki ∫e dt, e = y - setpoint (anti-windup by clamping).

    Parameters
    ----------
    kp : float
        Proportional gain, opening per unit of the measurement.
    ki : float
        Integral gain, opening per unit of the measurement and second.
    measurement : str
        The measured output (``"p_2"``, ``"p_c"``, ``"m_c"``, ``"m_t"``, ``"m_b"``).
    actuator : str
        The valve input it drives (``"bleed_opening"``, ...).
    setpoint : float
        y0, in the measurement's SI unit.
    bias : float
        The opening commanded at zero deviation.
    dt : float, optional
        A sample period in s: the controller is discretised by Tustin's (bilinear) method,
        ``ct.c2d(K, dt, method="tustin")``, and simulated sampled (zero-order hold).
    **options
        ``start_time``, ``anti_windup``, ``computation_delay`` (with ``dt``), as for
        :class:`FeedbackController`.
    """
    kp, ki = _checks.real("kp", kp), _checks.real("ki", ki)
    return _controller(ct.ss([[0.0]], [[1.0]], [[ki]], [[kp]]), measurement, actuator, setpoint,
                       bias, dt, **options)


def lead_lag(gain, zero, pole, *, measurement, actuator, setpoint, bias, dt=None, **options):
    """u = bias + gain (s/zero + 1)/(s/pole + 1) e; zero and pole in rad/s (> 0).

    Parameters
    ----------
    gain : float
        The static gain, opening per unit of the measurement.
    zero, pole : float
        In rad/s (> 0).
    measurement : str
        The measured output (``"p_2"``, ``"p_c"``, ``"m_c"``, ``"m_t"``, ``"m_b"``).
    actuator : str
        The valve input it drives (``"bleed_opening"``, ...).
    setpoint : float
        y0, in the measurement's SI unit.
    bias : float
        The opening commanded at zero deviation.
    dt : float, optional
        A sample period in s: the controller is discretised by Tustin's (bilinear) method,
        ``ct.c2d(K, dt, method="tustin")``, and simulated sampled (zero-order hold).
    **options
        ``start_time``, ``anti_windup``, ``computation_delay`` (with ``dt``), as for
        :class:`FeedbackController`.
    """
    gain = _checks.real("gain", gain)
    z, p = _checks.positive("zero", zero), _checks.positive("pole", pole)
    return _controller(ct.tf([gain / z, gain], [1.0 / p, 1.0]), measurement, actuator, setpoint,
                       bias, dt, **options)


def state_space_controller(A, B, C, D, *, inputs, actuator, setpoint, bias, dt=None,
                           **options):
    """A controller from the matrices of its state space: dx/dt = A x + B e (with ``dt``:
    x[k+1] = A x[k] + B e[k]), command = bias + C x + D e, e the measurements ``inputs``
    less their ``setpoint``.

    Parameters
    ----------
    A, B, C, D : array_like
        (n, n), (n, m), (1, n) and (1, m) for n states and m measurements (empty for n = 0).
    inputs : sequence of str
        The m measurements (:data:`MEASUREMENTS`).
    actuator : str
        The valve input driven.
    setpoint : mapping
        Each measurement's set-point.
    bias : float
        The command at zero error.
    dt : float, optional
        The sample period in s of a sampled controller (the matrices are then its discrete
        ones).
    **options
        As for :class:`FeedbackController`.

    Raises
    ------
    ParameterError
        Naming the matrix whose shape does not fit the others (``A``, ``B``, ``C``, ``D``).
    """
    inputs = list(inputs)
    A = _checks.frozen_array("A", A)
    n, m = (A.shape[0] if A.size else 0), len(inputs)
    expected = {"A": (n, n), "B": (n, m), "C": (1, n), "D": (1, m)}
    matrices = {}
    for name, value in (("A", A), ("B", B), ("C", C), ("D", D)):
        matrix = np.atleast_2d(_checks.frozen_array(name, value))
        if matrix.size == 0 and 0 in expected[name]:
            matrix = np.zeros(expected[name])  # no states: an empty matrix of any shape
        if matrix.shape != expected[name]:
            raise ParameterError(name, f"must have shape {expected[name]} for {n} states and "
                                 f"{m} measurements {inputs}, got {matrix.shape}")
        matrices[name] = matrix
    dt = 0 if dt is None else _checks.positive("dt", dt)
    system = ct.ss(*matrices.values(), dt, inputs=inputs, outputs=[actuator])
    return FeedbackController(system, setpoint, bias, **options)


def anti_surge_controller(control_line, kp, ki, *, actuator="bleed_opening", dt=None, **options):
    """The industrial anti-surge PI: opens the valve when the compressor flow falls below the
    surge control line.

    e = ṁ_SCL(Δp_c) - ṁ_c (kg/s, positive left of the line), u = kp e + ki ∫e
    (clamped to [0, 1] with anti-windup): the valve stays shut while the
    operating point is right of the line. Give the valve an
    :class:`~compressor_control.Actuator` with ``opening_rate`` ≫
    ``closing_rate`` for quick-open/slow-close.

    Parameters
    ----------
    control_line : SurgeControlLine
        The surge control line.
    kp : float
        Proportional gain, opening per kg/s of the distance to the line.
    ki : float
        Integral gain, opening per kg.
    actuator : str, default "bleed_opening"
        The valve it drives.
    dt : float, optional
        A sample period in s: the controller is discretised by Tustin's (bilinear) method,
        ``ct.c2d(K, dt, method="tustin")``, and simulated sampled (zero-order hold).
    **options
        ``start_time``, ``anti_windup``, ``computation_delay`` (with ``dt``), as for
        :class:`FeedbackController`.
    """
    if not isinstance(control_line, SurgeControlLine):
        raise ParameterError("control_line", "must be a SurgeControlLine")
    return _controller(ct.ss([[0.0]], [[1.0]], [[_checks.real("ki", ki)]],
                             [[_checks.real("kp", kp)]]), "scl_deviation", actuator, 0.0, 0.0,
                       dt, control_line=control_line, **options)
