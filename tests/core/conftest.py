"""Shared n = 7 fixtures of the core tests (enumeration and orbits are computed once)."""

import pytest


@pytest.fixture(scope="session")
def n7_orbits():
    """(codes, rep, perm) of the n = 7 strata under S_7 (``orbit_labels``)."""
    from service.core.enumerate import enumerate_strata
    from service.core.states import orbit_labels, sn_generators

    codes = enumerate_strata(7)
    _, rep, perm = orbit_labels(codes, 7, sn_generators(7))
    return codes, rep, perm
