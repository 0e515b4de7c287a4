"""Strata of Conf_n(R^2): enumeration, witnesses, relabelling symmetry, states, the paper's tables.

May import :mod:`service.core.geometry` (and :mod:`service.core.errors`), nothing higher.
"""
