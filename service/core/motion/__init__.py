"""Motion plans that move one point at a time across walls, their cells and their exact verifier.

May import :mod:`service.core.geometry`, :mod:`service.core.strata` and
:mod:`service.core.graph`, nothing higher.
"""
