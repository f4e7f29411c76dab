"""Exception classes of compressor_control.

Every invalid argument raises :class:`ParameterError` (a :class:`ValueError`)
whose message starts with the argument's name; numerical failures raise
:class:`ConvergenceError` (a :class:`RuntimeError`). A result that is an approximation the
user may not expect comes with an :class:`ApproximationWarning`.
"""

__all__ = ["ApproximationWarning", "ConfigError", "ConvergenceError", "ParameterError"]


class ParameterError(ValueError):
    """An argument or configuration value is invalid.

    Parameters
    ----------
    name : str
        Name of the offending argument or configuration key.
    message : str
        What was expected.
    """

    def __init__(self, name: str, message: str):
        self.name = name
        self.message = message
        super().__init__(f"{name}: {message}")


class ConfigError(ParameterError):
    """An invalid rig file.

    Parameters
    ----------
    name : str
        The key as written in the file (``line.kappa``), a section, or the file's path.
    message : str
        What was expected, and the value given.
    """


class ConvergenceError(RuntimeError):
    """A numerical solution (equilibrium, boundary, simulation) could not be found."""


class ApproximationWarning(UserWarning):
    """A result rests on an approximation the user may not expect: the compressor map
    continued beyond its largest measured flow, a Padé order too low for the frequencies
    asked for. ``warnings.simplefilter("error", ApproximationWarning)`` makes them errors."""
