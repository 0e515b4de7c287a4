"""clothstrata: exact topological states of a cloth from a few distinctive points."""

__version__ = "0.1.0"
