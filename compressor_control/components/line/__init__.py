"""The discharge pipeline as a Krus transmission line, one concept in one place: the model
(:mod:`.model`, :class:`TransmissionLine`: parameters, LTI blocks, Padé forms), its compiled
law (:mod:`.law`, which the kernel steps and the blocks are built from, with the paper's §4
switched cut-off) and its responses (:mod:`.response`: in time alone, and the exact
two-port in frequency).
"""

from .law import SwitchedCutoff
from .model import TransmissionLine, blasius_resistance

__all__ = ["SwitchedCutoff", "TransmissionLine", "blasius_resistance"]
