"""The one exception hierarchy of the core; the edges (store, API, CLI) map it to their errors."""

__all__ = [
    "ClothstrataError",
    "InvalidInput",
    "InvalidSigns",
    "CoincidentPoints",
    "WitnessError",
    "NotRealisable",
    "NotAStratum",
    "NoPath",
    "NoPlan",
    "PayloadTooLarge",
]


class ClothstrataError(Exception):
    """Base class of every error the core raises on purpose."""


class InvalidInput(ClothstrataError, ValueError):
    """Input of the wrong shape, type or range."""


class InvalidSigns(InvalidInput):
    """A sign string that is malformed (wrong alphabet or a length that is no C(n,3))."""


class CoincidentPoints(InvalidInput):
    """Two or more points of a configuration coincide; ``pairs`` lists them (1-based)."""

    def __init__(self, message: str, pairs: list[tuple[int, int]]):
        super().__init__(message)
        self.pairs = pairs


class NotRealisable(InvalidInput):
    """A well-formed sign vector that no point configuration has; ``subset`` names the points."""

    def __init__(self, message: str, subset: tuple[int, ...], relation: str):
        super().__init__(message)
        self.subset = subset
        self.relation = relation


class WitnessError(ClothstrataError):
    """A stored or computed witness does not re-check with exact arithmetic."""


class NotAStratum(ClothstrataError, LookupError):
    """A code (or state label) that the stratification does not hold."""


class NoPath(ClothstrataError):
    """No sequence of allowed wall crossings joins the source to the target; ``reason`` says why."""

    def __init__(self, message: str, reason: str, reachable: int):
        super().__init__(message)
        self.reason = reason
        self.reachable = reachable


class NoPlan(ClothstrataError):
    """No single-point motion plan reaches the target from this configuration under the given
    movable points, box, clearance and step limit; ``reason`` says which constraint failed."""

    def __init__(self, message: str, reason: str, **extra):
        super().__init__(message)
        self.reason = reason
        self.extra = extra  # further members of the answer (e.g. the best probability found)


class PayloadTooLarge(ClothstrataError):
    """A request beyond the documented limits (vertices, points, configurations, file sizes)."""
