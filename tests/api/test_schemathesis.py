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
def _loaded_store(svc, api_store_n6, tmp_path_factory):
    from service.learn.model import train
    from service.ops.recognize import Recognizer
    from sim_fakes import fake_dataset

    d = tmp_path_factory.mktemp("schemathesis_model")
    fake_dataset(d / "poses.parquet", api_store_n6, episodes=8, size=16)
    train(d / "poses.parquet", d / "states.model", estimators=5)
    app.state.store.service = svc
    app.state.recognizer = Recognizer(str(d / "states.model"))  # POST /v1/recognize answers, not 503
    yield
    app.state.store.service = None


@schema.parametrize()
@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
def test_api(case):
    response = case.call()
    assert response.status_code < 500, (case.method, case.path, response.text)
    case.validate_response(response)
