"""Schemathesis over the whole OpenAPI schema: no input makes the server answer 5xx, and every
answer conforms to the schema (documented status codes, content types, bodies; schema-invalid
input is refused).

The schema is loaded when the module is imported (schemathesis' lazy fixture loader does not
work with pytest 9), from an app whose store is then injected by a fixture: the n <= 6 store,
loaded as the server loads it.
"""

from __future__ import annotations

import pytest
import schemathesis
import schemathesis.config
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance

from service.api import Settings, create_app

app = create_app(Settings(database_url="/nonexistent/clothstrata.sqlite", store_retry_seconds=3600))
# a refusal is any documented 4xx: 413 (over a limit) and 404 (no such stratum) included
config = schemathesis.config.SchemathesisConfig.from_dict(
    {"checks": {"negative_data_rejection": {"expected-statuses": ["400", "404", "405", "413", "422"]}}}
)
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
    # A schema-valid request can still be refused with a problem (coincident points, corner
    # indices out of range, a sign vector no configuration has): the schema cannot say all
    # that, so "schema-valid data is accepted" is the one check left out.
    case.validate_response(response, excluded_checks=[positive_data_acceptance])
