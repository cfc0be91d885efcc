"""The library's own error types.

Every problem a user can cause (a bad scenario file, an unknown parameter name, an
unreachable point) is raised as a :class:`JaxgaError` whose message names the field and the
value, so the command line can print it as one readable line.
"""


class JaxgaError(ValueError):
    """Base class of every error jaxga raises on bad input."""


class ScenarioError(JaxgaError):
    """A scenario file (or a scenario built in code) is invalid."""


class RouteError(JaxgaError):
    """A route set given for evaluation names unknown points or is malformed."""


class ParameterError(JaxgaError):
    """A parameter override has an unknown name or a value out of range."""
