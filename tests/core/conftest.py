"""Shared fixtures of the core tests (the n = 7 orbits are in ``tests/conftest.py``)."""
