"""compressor_control: centrifugal compressor surge models with piping acoustics.

Built on python-control: the Greitzer compression-system model of van Helvoirt
& de Jager (2007) coupled to its discharge line, a Krus transmission line with
exact and Padé delays.
"""

from .components.actuators import Actuator
from .components.characteristic import CompressorMap, SpeedLine
from .components.delay import Delay, pade_ss, pade_tf
from .components.gas import Gas
from .components.line import SwitchedCutoff, TransmissionLine, blasius_resistance
from .components.valves import IECValve, SquareRootThrottle
from .errors import ConvergenceError, ParameterError
from .model.stability import SurgeLine
from .model.system import CompressionSystem, OperatingPoint

__all__ = [
    "Actuator",
    "CompressionSystem",
    "CompressorMap",
    "ConvergenceError",
    "Delay",
    "Gas",
    "IECValve",
    "OperatingPoint",
    "ParameterError",
    "SpeedLine",
    "SquareRootThrottle",
    "SurgeLine",
    "SwitchedCutoff",
    "TransmissionLine",
    "blasius_resistance",
    "pade_ss",
    "pade_tf",
]

__version__ = "0.1.0.dev0"
