"""compressor_control: centrifugal compressor surge models with piping acoustics.

Built on python-control: the discharge line of van Helvoirt & de Jager (2007)
as a Krus transmission line, with exact and Padé delays.
"""

from .delay import Delay, pade_ss, pade_tf
from .errors import ConvergenceError, ParameterError
from .gas import Gas
from .line import TransmissionLine, blasius_resistance

__all__ = [
    "ConvergenceError",
    "Delay",
    "Gas",
    "ParameterError",
    "TransmissionLine",
    "blasius_resistance",
    "pade_ss",
    "pade_tf",
]

__version__ = "0.1.0.dev0"
