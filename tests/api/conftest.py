"""Fixtures of the API tests: real stores, the loaded service, and a client over the real app.

Stores come from the store engineer's ``store_path_n5`` / ``store_path_n6`` fixtures
(``tests/conftest.py``) when they exist; otherwise they are built here the same way.
"""

from __future__ import annotations

import warnings

import pytest

from service.api import Settings, create_app
from service.ops import Service

warnings.filterwarnings("ignore", message=".*httpx2.*")
from fastapi.testclient import TestClient  # noqa: E402


def _store(request, tmp_path_factory, name: str, n_max: int):
    try:
        return request.getfixturevalue(name)
    except pytest.FixtureLookupError:
        from service.store.build import build_store

        path = tmp_path_factory.mktemp(name) / "clothstrata.sqlite"
        build_store(path, n_max=n_max, missed_dir=path.parent)
        return path


@pytest.fixture(scope="session")
def api_store_n5(request, tmp_path_factory):
    return _store(request, tmp_path_factory, "store_path_n5", 5)


@pytest.fixture(scope="session")
def api_store_n6(request, tmp_path_factory):
    return _store(request, tmp_path_factory, "store_path_n6", 6)


@pytest.fixture(scope="session")
def svc(api_store_n6) -> Service:
    """The n <= 6 store, loaded as the server loads it."""
    return Service.from_store(api_store_n6)


@pytest.fixture(scope="session")
def app(api_store_n6):
    """The real app: opens the n <= 6 store read-only in its lifespan."""
    return create_app(Settings(database_url=str(api_store_n6)))


@pytest.fixture(scope="session")
def client(app):
    with TestClient(app) as c:
        yield c
