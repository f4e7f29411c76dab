"""The Greitzer compression system, optionally coupled to a discharge line (§2.2, §3.2).

Greitzer model (Eqs. 1-2, :mod:`compressor_control.components.greitzer`), in full
dimensions::

    (L_c/A_c) dṁ_c/dt = Δp_c(ṁ_c, N) - Δp_ccv(ṁ_c, u_ccv) - (p_c - p_1)
    (V_2/c_2²) dp_2/dt = ṁ_p - ṁ_t(p_2, p_1, y) - ṁ_r(p_2, p_s, y_r)

Without a line, p_c = p_2 and ṁ_p = ṁ_c - ṁ_b. With a line (Figs. 9-12) the
duct prescribes the line's inlet flow q_i = (ṁ_c - ṁ_b)/ρ_2, the plenum
prescribes its far pressure p_j = p_2, the line returns p_c = p_i, and the
flow delivered into the plenum is ṁ_p = -ρ_2 q_j (flows entering the line are
positive). ṁ_b is the optional blow-off (bleed) valve at the compressor outlet,
Δp_ccv the optional close-coupled valve in series with the compressor, ṁ_r the optional
recycle valve from the plenum back to a volume at the compressor inlet (at pressure p_s).

:class:`CompressionSystem` holds the parts and finds equilibria; the nonlinear I/O system
(:mod:`~compressor_control.model.nonlinear`), the linearisation and its frequency responses
(:mod:`~compressor_control.model.linear`), the surge line
(:mod:`~compressor_control.model.stability`) and the exact-delay simulation
(:mod:`compressor_control.simulation`) are reached through its methods. Every one of them
evaluates the same compiled laws.
"""

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import control as ct
import numpy as np

from .. import _checks, simulation
from ..components import piping
from ..components.actuators import Actuator, position_state
from ..components.characteristic import CompressorMap
from ..components.delay import checked_order
from ..components.gas import Gas
from ..components.greitzer import GreitzerLaw
from ..components.line import TransmissionLine
from ..components.rotor import NO_ROTOR, Rotor, RotorLaw
from ..components.valves import NO_VALVE, VALVE_LAWS, SquareRootThrottle
from ..errors import ParameterError
from ..signals import ABSENT_VALVE_COMMANDS, ROTOR_STATE, VALVE_INPUTS, state_names
from . import linear, nonlinear, stability
from .operating_point import OperatingPoint, solve_equilibrium

__all__ = ["CompressionSystem", "OperatingPoint"]

#: The field of :class:`CompressionSystem` (and the rig file's section) of each valve input.
VALVE_FIELDS = {"throttle_opening": "throttle", "bleed_opening": "bleed_valve",
                "ccv_opening": "close_coupled_valve", "recycle_opening": "recycle_valve"}
#: The fields of the valves a system may lack (those with an absent valve's command).
OPTIONAL_VALVES = tuple(VALVE_FIELDS[name] for name in ABSENT_VALVE_COMMANDS)


@dataclass(frozen=True, kw_only=True)
class CompressionSystem:
    """A compressor duct, plenum and throttle (Greitzer), with an optional discharge line.

    Parameters
    ----------
    duct_length : float
        L_c in m.
    duct_area : float
        A_c in m².
    plenum_volume : float or None
        V_2 in m³; ``None`` for a discharge chain that ends in the throttle to the reservoir
        without a plenum (the paper's Sect. 3.3): p_2 is then no state but the pressure
        upstream of the throttle, and ω_H and B are undefined.
    sound_speed : float
        c_2, speed of sound in the plenum, in m/s (not used without a plenum).
    p_ambient : float
        p_1, suction and throttle-exit pressure, in Pa.
    compressor : CompressorMap
        Δp_c(ṁ, N).
    throttle : SquareRootThrottle or IECValve
        Plenum to ambient (subclasses too; the compiled laws know these two kinds).
    pipeline : TransmissionLine or sequence of TransmissionLine and Volume, optional
        Discharge piping from the compressor outlet to the plenum (a chain, see
        :mod:`compressor_control.components.piping`); ``None`` for the Greitzer model.
    impeller_diameter : float, optional
        Impeller tip diameter in m, for the Greitzer B parameter.
    gas : Gas, optional
        Working fluid (air by default): γ for the pressure-dependent line.
    bleed_valve : SquareRootThrottle or IECValve, optional
        Blow-off valve from the compressor outlet (p_c) to ambient; adds the
        input ``bleed_opening`` and the output ``m_b``.
    close_coupled_valve : SquareRootThrottle, optional
        Valve in series with the compressor (its loss Δp_ccv is subtracted from
        Δp_c); adds the input ``ccv_opening`` (> 0).
    actuators : mapping of str to Actuator, optional
        Dynamics per valve input (``"throttle_opening"``, ``"bleed_opening"``,
        ``"ccv_opening"``, ``"recycle_opening"``); inputs without an entry act at once.
    suction_line : TransmissionLine or sequence of TransmissionLine and Volume, optional
        Suction piping from the inlet reservoir (p_1) to the compressor inlet: the compressor's
        pressure rise then acts between its end and the discharge side.
    rotor : Rotor, optional
        A free spool (:mod:`compressor_control.components.rotor`): the speed becomes the
        state ``speed`` (rev/min, also an output) and the input ``speed`` is replaced by
        ``drive_torque`` (N·m). Its tip radius defaults to half ``impeller_diameter``.
    recycle_valve : SquareRootThrottle or IECValve, optional
        The anti-surge recycle line: a valve from the plenum back to the suction volume at
        the compressor inlet (``suction_line`` must end in a :class:`Volume` there, and the
        system needs a plenum); adds the input ``recycle_opening`` and the output ``m_r``.
        The recycled gas returns at the suction gas's state (the model is isothermal).
    """

    duct_length: float
    duct_area: float
    plenum_volume: float | None
    sound_speed: float
    p_ambient: float
    compressor: CompressorMap
    throttle: object
    pipeline: object = None
    impeller_diameter: float | None = None
    gas: Gas = field(default_factory=Gas)
    bleed_valve: object | None = None
    close_coupled_valve: SquareRootThrottle | None = None
    actuators: Mapping = field(default_factory=dict)
    rotor: Rotor | None = None
    suction_line: object = None
    recycle_valve: object | None = None

    def __post_init__(self):
        for name in ("duct_length", "duct_area", "plenum_volume", "sound_speed", "p_ambient"):
            if name != "plenum_volume" or self.has_plenum:
                object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))
        if not self.has_plenum and self.pipeline is None:
            raise ParameterError("plenum_volume", "None (the discharge line ends in the "
                                 "throttle) needs a pipeline: give the plenum's volume")
        if not isinstance(self.compressor, CompressorMap):
            raise ParameterError("compressor", f"must be a CompressorMap, got {self.compressor!r}")
        for name in ("throttle", "bleed_valve", "recycle_valve"):
            valve = getattr(self, name)
            if valve is None and name != "throttle":
                continue
            if not isinstance(valve, VALVE_LAWS):
                raise ParameterError(name, f"must be one of the valve laws "
                                     f"{[law.__name__ for law in VALVE_LAWS]}, got "
                                     f"{type(valve).__name__}")
        if self.close_coupled_valve is not None and not isinstance(self.close_coupled_valve,
                                                                   SquareRootThrottle):
            raise ParameterError("close_coupled_valve", "must be a SquareRootThrottle or None")
        for name in ("pipeline", "suction_line"):
            value = getattr(self, name)
            elements = piping.chain(name, value, plenum=self.has_plenum)  # raises by name
            if value is not None and not isinstance(value, TransmissionLine):
                object.__setattr__(self, name, elements)  # a chain: kept as a tuple
        if len(self.delays) > 8:
            raise ParameterError("pipeline", "the chains hold more than 8 lines")
        if self.recycle_valve is not None:
            self._check_recycle_line()
        if self.impeller_diameter is not None:
            _checks.positive("impeller_diameter", self.impeller_diameter)
        _checks.instance("gas", self.gas, Gas)
        if not isinstance(self.actuators, Mapping):
            raise ParameterError("actuators", f"must map valve inputs to Actuators, got "
                                 f"{self.actuators!r}")
        for name, actuator in self.actuators.items():
            if name not in self.valve_inputs:
                raise ParameterError("actuators", f"{name!r} is not a valve input of this "
                                     f"system ({list(self.valve_inputs)})")
            if not isinstance(actuator, Actuator):
                raise ParameterError("actuators", f"{name!r} must map to an Actuator")
        object.__setattr__(self, "actuators", MappingProxyType(dict(self.actuators)))
        if self.rotor is not None:
            _checks.instance("rotor", self.rotor, Rotor)
            try:
                self.rotor_law()
            except ParameterError as exc:
                raise ParameterError("rotor", exc.message) from None

    def _check_recycle_line(self):
        """The recycle valve draws from the plenum and returns into a suction volume."""
        if not self.has_plenum:
            raise ParameterError("recycle_valve", "draws from the plenum: the system has none "
                                 "(plenum_volume=None); give the plenum's volume")
        suction = self.suction
        if not suction or not isinstance(suction[-1], piping.Volume):
            got = type(suction[-1]).__name__ if suction else "no suction_line"
            raise ParameterError("recycle_valve", "returns its flow into a volume at the "
                                 f"compressor inlet: end suction_line in a Volume (got {got})")

    def __reduce__(self):
        """Pickle by the init fields (a read-only mapping does not pickle): process pools
        and clusters receive a system rebuilt, and validated, from them."""
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        fields["actuators"] = dict(self.actuators)
        return _rebuild, (type(self), fields)

    # -- signals and parameters ---------------------------------------------------------
    @property
    def has_plenum(self) -> bool:
        """Whether the discharge side ends in a plenum (else a line ends in the throttle)."""
        return self.plenum_volume is not None

    @property
    def discharge(self) -> tuple:
        """The discharge chain's elements, outlet to plenum (empty for the Greitzer model)."""
        return piping.chain("pipeline", self.pipeline, plenum=self.has_plenum)

    @property
    def suction(self) -> tuple:
        """The suction chain's elements, reservoir to inlet (empty without one)."""
        return piping.chain("suction_line", self.suction_line)

    @property
    def delays(self) -> tuple:
        """τ in s of every line of the piping, suction first (empty without piping)."""
        return tuple(line.tau for _, line in self.piping_nodes[0])

    @property
    def piping_nodes(self) -> tuple:
        """(lines, nodes) of the piping (:func:`compressor_control.components.piping.nodes`)."""
        return piping.nodes(self.suction, self.discharge, plenum=self.has_plenum)

    @property
    def single_line(self) -> bool:
        """Whether the piping is the paper's: one discharge line to a plenum, no suction
        chain."""
        return (isinstance(self.pipeline, TransmissionLine) and not self.suction
                and self.has_plenum)

    @property
    def chain_signals(self) -> list:
        """With a chain (more than the paper's one line): the outputs at every element end,
        ``<element>_p_i``, ``<element>_m_i`` (into the line), ``<element>_p_j``,
        ``<element>_m_j`` (out of it) per line and ``<element>_p`` per volume (Pa, kg/s)."""
        return [] if self.single_line else piping.end_signals(self.suction, self.discharge)

    @property
    def valve_inputs(self) -> tuple:
        """The valve inputs this system has, in order."""
        return tuple(name for name in VALVE_INPUTS
                     if getattr(self, VALVE_FIELDS[name]) is not None)

    def check_valve_commands(self, *, bleed_opening=0.0, ccv_opening=1.0,
                             recycle_opening=0.0) -> None:
        """Refuse commands for valves the system does not have (a ParameterError naming the
        command): only the defaults, 0 for a bleed or recycle valve and 1 for a close-coupled
        valve, stand for an absent one.

        Parameters
        ----------
        bleed_opening : float or callable, default 0.0
            The bleed valve's command.
        ccv_opening : float or callable, default 1.0
            The close-coupled valve's command.
        recycle_opening : float or callable, default 0.0
            The recycle valve's command.
        """
        given = {"bleed_opening": bleed_opening, "ccv_opening": ccv_opening,
                 "recycle_opening": recycle_opening}
        for name, default in ABSENT_VALVE_COMMANDS.items():
            value = given[name]
            if name not in self.valve_inputs and (callable(value) or value != default):
                valve = name.removesuffix("_opening").replace("ccv", "close-coupled")
                raise ParameterError(name, f"the system has no {valve} valve, got {value!r}")

    @property
    def inputs(self) -> list:
        """Input names of :meth:`nonlinear_system` and :meth:`linearize`: ``speed`` (rev/min)
        or, with a rotor, ``drive_torque`` (N·m); then the valve openings."""
        return ["speed" if self.rotor is None else "drive_torque", *self.valve_inputs]

    @property
    def outputs(self) -> list:
        """Output names of :meth:`nonlinear_system` and :meth:`linearize`."""
        return ["m_c", "p_c", "p_2", "m_t", *(["m_b"] if self.bleed_valve is not None else []),
                *(["m_r"] if self.recycle_valve is not None else []),
                *([ROTOR_STATE] if self.rotor is not None else []), *self.chain_signals]

    def states(self, pade_order: int | None = None) -> list:
        """State names of the models, in their order (:mod:`compressor_control.signals`).

        With ``pade_order`` those of :meth:`nonlinear_system` and :meth:`linearize` (the
        line's Padé delay states included); without, those :meth:`simulate` shares with
        them (it adds its controller's states after these).

        Parameters
        ----------
        pade_order : int, optional
            Padé order of the line's delays (their states included), or none.
        """
        lines, points = self.piping_nodes
        return state_names(
            plenum=self.has_plenum,
            lines=[(name, math.isfinite(line.omega_l), line.friction_count)
                   for name, line in lines],
            volumes=[p.volume for p in points if p.volume is not None],
            rotor=self.rotor is not None,
            positions=[position_state(name) for name in self.valve_inputs
                       if self.actuator(name).is_dynamic],
            pade_order=checked_order(pade_order) if pade_order is not None and lines else 0)

    def actuator(self, name: str) -> Actuator:
        """The actuator of valve input ``name`` (an instantaneous one if none was given).

        Parameters
        ----------
        name : str
            A valve input (``"throttle_opening"``, ``"bleed_opening"``, ``"ccv_opening"``,
            ``"recycle_opening"``).
        """
        _checks.choice("name", name, VALVE_INPUTS)
        return self.actuators.get(name, Actuator())

    def law(self) -> GreitzerLaw:
        """The Greitzer block's parameters as the compiled laws take them."""
        ccv = self.close_coupled_valve
        plenum = self.sound_speed**2 / self.plenum_volume if self.has_plenum else 0.0
        return GreitzerLaw(
            duct=self.duct_area / self.duct_length, plenum=plenum,
            p_ambient=float(self.p_ambient), compressor=self.compressor.law(),
            throttle=self.throttle.law(),
            bleed=NO_VALVE if self.bleed_valve is None else self.bleed_valve.law(),
            ccv_gain=0.0 if ccv is None else float(ccv.gain),
            recycle=NO_VALVE if self.recycle_valve is None else self.recycle_valve.law())

    def rotor_law(self) -> RotorLaw:
        """The rotor's parameters as the compiled laws take them (a null law without one)."""
        return NO_ROTOR if self.rotor is None else self.rotor.law(self._impeller_radius)

    @property
    def _impeller_radius(self):
        return None if self.impeller_diameter is None else 0.5 * self.impeller_diameter

    def compressor_torque(self, m_dot, speed):
        """The rotor's load τ_c(ṁ, N) in N·m (:mod:`~compressor_control.components.rotor`).

        Parameters
        ----------
        m_dot : float or array_like
            Compressor mass flow in kg/s.
        speed : float or array_like
            Rotor speed in rev/min.
        """
        if self.rotor is None:
            raise ParameterError("rotor", "the system has no rotor: give it one")
        return self.rotor.torque(m_dot, speed, self._impeller_radius)

    @property
    def helmholtz_frequency(self) -> float:
        """ω_H = c_2 √(A_c/(V_2 L_c)) in rad/s (a system without a plenum has none)."""
        if not self.has_plenum:
            raise ParameterError("plenum_volume", "the system has no plenum (None): the "
                                 "Helmholtz frequency and Greitzer's B need one")
        return self.sound_speed * math.sqrt(
            self.duct_area / (self.plenum_volume * self.duct_length))

    def greitzer_b(self, speed: float) -> float:
        """Greitzer's B = U/(2 ω_H L_c), U = π D N/60 the impeller tip speed.

        Parameters
        ----------
        speed : float
            Rotor speed in rev/min.
        """
        if self.impeller_diameter is None:
            raise ParameterError("impeller_diameter", "is needed for B; give it to the system")
        tip = math.pi * self.impeller_diameter * _checks.positive("speed", speed) / 60.0
        return tip / (2.0 * self.helmholtz_frequency * self.duct_length)

    def line_drop(self, m_dot):
        """Steady drop Σ R ṁ/ρ over the discharge piping in Pa at mass flow ``m_dot`` (kg/s).

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow through the piping in kg/s.
        """
        return piping.steady_drop(self.discharge, m_dot)

    def suction_drop(self, m_dot):
        """p_1 less the compressor-inlet pressure in Pa at steady mass flow ``m_dot`` (kg/s).

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow through the piping in kg/s.
        """
        return piping.steady_drop(self.suction, m_dot)

    # -- equilibria -----------------------------------------------------------------------
    def equilibrium(self, speed: float, throttle_opening: float, *, bleed_opening: float = 0.0,
                    ccv_opening: float = 1.0, recycle_opening: float = 0.0) -> OperatingPoint:
        """The operating point at ``speed`` (rev/min) and the valve openings.

        For each plenum pressure p_2 (without a plenum: the pressure upstream of
        the throttle) the throttle passes ṁ_t(p_2), the line
        drops R ṁ_t/ρ_2 so p_c = p_2 + R ṁ_t/ρ_2, the bleed takes ṁ_b(p_c) and
        the compressor delivers ṁ_c = ṁ_t + ṁ_b; the equilibrium is where
        Δp_c(ṁ_c) - Δp_ccv(ṁ_c) = p_c - p_s, p_s = p_1 less the suction chain's drop,
        solved for p_2 on
        [p_1, p_1 + max Δp_c]. Where the load line crosses the characteristic
        more than once, the crossing with the largest flow is returned. A recycle valve
        takes ṁ_r(p_2, p_s) from the plenum back to the suction volume: the discharge chain
        carries ṁ_t + ṁ_r, the suction chain ṁ_t + ṁ_b, and ṁ_c = ṁ_t + ṁ_b + ṁ_r (with a
        bleed valve too, ṁ_b and ṁ_r are found by fixed-point iteration to 1e-13).

        Parameters
        ----------
        speed : float
            Rotor speed in rev/min.
        throttle_opening : float
            Throttle opening in [0, 1].
        bleed_opening : float, default 0.0
            Bleed valve opening (with a bleed valve).
        ccv_opening : float, default 1.0
            Close-coupled valve opening (with one).
        recycle_opening : float, default 0.0
            Recycle valve opening (with one).

        Raises
        ------
        ParameterError
            For a speed outside the map or an opening outside [0, 1].
        ConvergenceError
            If no equilibrium with non-negative flow exists.

        Warns
        -----
        ApproximationWarning
            If the compressor flow lies beyond the map's largest measured flow.
        """
        op = self._equilibrium(speed, throttle_opening, bleed_opening, ccv_opening,
                               recycle_opening)
        self.compressor.warn_beyond_measured(op.m_dot, op.speed, "equilibrium")
        return op

    def _equilibrium(self, speed, throttle_opening, bleed_opening, ccv_opening,
                     recycle_opening=0.0):
        """:meth:`equilibrium` without its warning (simulate checks its whole run)."""
        return solve_equilibrium(self, speed, throttle_opening, bleed_opening, ccv_opening,
                                 recycle_opening)

    # -- models ---------------------------------------------------------------------------
    def greitzer_block(self, inlet_impedance: float | None = None) -> ct.NonlinearIOSystem:
        """The nonlinear Greitzer block (Eqs. 1-2) as a ``control.NonlinearIOSystem``.

        See :func:`compressor_control.model.nonlinear.greitzer_block`.

        Parameters
        ----------
        inlet_impedance : float, optional
            Z in Pa·s/m³ of the line's inlet feedthrough moved into the block (with a line).
        """
        return nonlinear.greitzer_block(self, inlet_impedance)

    def nonlinear_system(self, pade_order: int = 8):
        """The whole system as a python-control I/O system (Padé delays of ``pade_order``).

        See :func:`compressor_control.model.nonlinear.nonlinear_system`.

        Parameters
        ----------
        pade_order : int, default 8
            Padé order of the line's delays.
        """
        return nonlinear.nonlinear_system(self, pade_order)

    def steady_state(self, op: OperatingPoint, pade_order: int = 8) -> np.ndarray:
        """State vector of :meth:`nonlinear_system` at the equilibrium ``op``.

        Parameters
        ----------
        op : OperatingPoint
            The equilibrium, from :meth:`equilibrium`.
        pade_order : int, default 8
            Padé order of the line's delays.
        """
        return nonlinear.steady_state(self, op, pade_order)

    def linearize(self, op: OperatingPoint, pade_order: int = 8, *, delay: str = "pade"):
        """Linearisation around ``op``: a ``control.StateSpace`` with Padé delays, or with
        ``delay="exact"`` a :class:`~compressor_control.delays.DelayStateSpace`.

        See :func:`compressor_control.model.linear.linearize`.

        Parameters
        ----------
        op : OperatingPoint
            The equilibrium, from :meth:`equilibrium`.
        pade_order : int, default 8
            Padé order of the line's delays.
        delay : {"pade", "exact"}, default "pade"
            The delays by Padé approximants, or exact.
        """
        return linear.linearize(self, op, pade_order, delay=delay)

    def frequency_response(self, op: OperatingPoint, omega, *, delay: str = "exact",
                           pade_order: int = 8) -> ct.FrequencyResponseData:
        """Frequency response of the linearisation around ``op``, delays exact by default.

        See :func:`compressor_control.model.linear.frequency_response`.

        Parameters
        ----------
        op : OperatingPoint
            The equilibrium, from :meth:`equilibrium`.
        omega : array_like
            Angular frequencies in rad/s (>= 0, increasing).
        delay : {"exact", "pade"}
            The line's delays exact, or by Padé approximants.
        pade_order : int, default 8
            Padé order for ``delay="pade"``.
        """
        return linear.frequency_response(self, op, omega, delay=delay, pade_order=pade_order)

    def poles(self, op: OperatingPoint, pade_order: int = 8) -> np.ndarray:
        """Poles of the linearisation around ``op`` in rad/s, sorted by real part (descending).

        Parameters
        ----------
        op : OperatingPoint
            The equilibrium, from :meth:`equilibrium`.
        pade_order : int, default 8
            Padé order of the line's delays.
        """
        poles = np.linalg.eigvals(self.linearize(op, pade_order=pade_order).A)
        return poles[np.argsort(-poles.real, kind="stable")]

    def simulate(self, t_final, speed, throttle_opening, **options) -> ct.TimeResponseData:
        """Time simulation with the line's delays exact (no Padé).

        See :func:`compressor_control.simulate` for the options.

        Parameters
        ----------
        t_final : float or array_like
            End time in s, or the output times T.
        speed, throttle_opening : float, callable or array_like
            Rotor speed (rev/min) and throttle command.
        **options
            As for :func:`compressor_control.simulate`.
        """
        return simulation.simulate(self, t_final, speed, throttle_opening, **options)

    def surge_line(self, speeds, pade_order: int = 8, **kwargs):
        """The stability boundary over ``speeds``.

        See :func:`compressor_control.model.stability.surge_line` for the method and options.

        Parameters
        ----------
        speeds : array_like
            Rotor speeds in rev/min.
        pade_order : int, default 8
            Padé order of the line's delays.
        **kwargs
            As for :func:`compressor_control.model.stability.surge_line` (``openings``,
            ``recycle_opening``).
        """
        return stability.surge_line(self, speeds, pade_order=pade_order, **kwargs)


def _rebuild(cls, fields):
    """A system from its init fields (the other half of ``CompressionSystem.__reduce__``)."""
    return cls(**fields)
