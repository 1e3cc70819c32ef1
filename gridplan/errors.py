"""The library's exception types: every bad input raises one of these with a message naming it."""


class GridplanError(ValueError):
    """Base class: a bad input or an impossible request, with a one-line message that names it."""


class MapError(GridplanError):
    """A map file or map array that cannot be used (names the file and the problem)."""


class ParamError(GridplanError):
    """A parameter value that cannot be used (names the parameter and its value)."""
