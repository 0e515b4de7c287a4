"""`clothstrata serve` serves the built documentation site at /guide (static files, open like /docs)."""

from __future__ import annotations

import warnings

warnings.filterwarnings("ignore", message=".*httpx2.*")
from fastapi.testclient import TestClient  # noqa: E402

from service.api import Settings, create_app  # noqa: E402


def _app(monkeypatch, site):
    monkeypatch.setenv("CLOTHSTRATA_GUIDE_DIR", str(site))
    return create_app(Settings(database_url="/nonexistent/clothstrata.sqlite", store_retry_seconds=3600, api_keys="k1"))


def test_the_built_site_is_served_at_guide(monkeypatch, tmp_path):
    (tmp_path / "index.html").write_text("<html><body>clothstrata guide</body></html>")
    (tmp_path / "how-to").mkdir()
    (tmp_path / "how-to" / "softgym.html").write_text("<html>softgym</html>")
    with TestClient(_app(monkeypatch, tmp_path), follow_redirects=False) as c:
        r = c.get("/guide")
        assert r.status_code == 307 and r.headers["location"] == "/guide/"
        r = c.get("/guide/")  # no API key needed, as for /docs
        assert r.status_code == 200 and "clothstrata guide" in r.text and r.headers["x-frame-options"] == "DENY"
        assert c.get("/guide/how-to/softgym.html").text == "<html>softgym</html>"
        assert c.get("/guide/missing.html").status_code == 404
        assert c.get("/v1/meta").status_code == 401  # the API itself still wants the key


def test_without_a_built_site_there_is_no_guide(monkeypatch, tmp_path):
    with TestClient(_app(monkeypatch, tmp_path / "nothing-built"), follow_redirects=False) as c:
        assert c.get("/guide").status_code == 404 and c.get("/guide/").status_code == 404
