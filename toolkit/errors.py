"""The toolkit's own exception and warning types.

Every error raised for bad user input names the file, line, channel or parameter at fault.
"""

from __future__ import annotations


class ToolkitError(Exception):
    """Base class of every error the toolkit raises on purpose."""


class InputError(ToolkitError, ValueError):
    """Bad user input: a file, a column, a channel, a parameter or an option. The message names it."""


class SpecError(InputError):
    """An invalid TOML specification (case file, study spec, geometry, sensor suite)."""


class ConvergenceError(ToolkitError):
    """An iterative method did not converge and no usable result exists."""


class IdentifiabilityError(ToolkitError):
    """The information matrix is singular: some parameters cannot be told apart (named in the message)."""


class TrimError(ToolkitError):
    """The simulator could not trim at the requested condition (the message names condition and axis)."""


class LogError(InputError):
    """A flight log is unreadable or inconsistent (the message names the file and what is wrong)."""


class ToolkitWarning(UserWarning):
    """Warnings the toolkit issues on purpose (high correlation, not converged, data lost)."""


class OutputError(InputError):
    """An output path cannot be written (the message names the path, the option when known, and the cause)."""


class LimitError(InputError):
    """A request beyond a stated resource limit (duration, rate, sample count, memory); names option and limit."""
