"""compressor_control: centrifugal compressor surge models with piping acoustics.

Built on python-control: the Greitzer compression-system model of van Helvoirt
& de Jager (2007) coupled to its discharge line, a Krus transmission line with
exact and Padé delays.
"""

from .actuators import Actuator
from .characteristic import CompressorMap, SpeedLine
from .delay import Delay, pade_ss, pade_tf
from .errors import ConvergenceError, ParameterError
from .gas import Gas
from .line import TransmissionLine, blasius_resistance
from .simulate import SwitchedCutoff
from .stability import SurgeLine
from .system import CompressionSystem, OperatingPoint
from .throttle import IECValve, SquareRootThrottle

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
