"""Schemathesis over the whole OpenAPI schema with every check: no input makes the server answer
5xx, and every answer conforms to the schema (documented status codes, content types, bodies;
schema-invalid input is refused, schema-valid input is accepted or refused with a documented
problem). The checks' settings are the repository's ``schemathesis.toml``, which
``schemathesis run --checks all`` against a live server reads too.

The schema is loaded when the module is imported (schemathesis' lazy fixture loader does not
work with pytest 9), from an app whose store is then injected by a fixture: the n <= 6 store,
loaded as the server loads it.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import schemathesis
import schemathesis.config
from hypothesis import HealthCheck, settings

from service.api import Settings, create_app

app = create_app(Settings(database_url="/nonexistent/clothstrata.sqlite", store_retry_seconds=3600))
config = schemathesis.config.SchemathesisConfig.from_path(str(Path(__file__).parents[2] / "schemathesis.toml"))
schema = schemathesis.openapi.from_asgi("/openapi.json", app, config=config)


@pytest.fixture(scope="module", autouse=True)
def _loaded_store(svc):
    app.state.store.service = svc
    yield
    app.state.store.service = None


@schema.parametrize()
@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
def test_api(case):
    response = case.call()
    assert response.status_code < 500, (case.method, case.path, response.text)
    case.validate_response(response)
