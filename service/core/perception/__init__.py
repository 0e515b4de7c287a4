"""What a sensor gives: strata under Gaussian noise and the exact sign changes of trajectories.

May import :mod:`service.core.geometry` and :mod:`service.core.strata`, nothing higher.
"""
