"""A baseline that learns cloth states from depth images (the ``[learn]`` extra: scikit-learn).

- :mod:`service.learn.features`: rotation- and shift-tolerant features of a depth image;
- :mod:`service.learn.model`: :func:`train` (``clothstrata learn``), :func:`load_model`, and
  :class:`StateModel` whose ``predict`` serves ``POST /v1/recognize``.

Approximate by nature: every prediction carries the model's held-out error.
"""

__all__ = ["train", "load_model", "StateModel", "ModelFileError", "VERSION"]


def __getattr__(name: str):
    if name in __all__:
        from . import model

        return getattr(model, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
