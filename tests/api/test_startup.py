"""What the server imports at start: the libraries only some requests need stay unloaded until then."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAZY = ["dask", "matplotlib", "networkx", "pandas", "pyarrow", "trimesh"]

PROBE = """
import json, sys
import service.api.server
supervisor = sorted(m for m in ("fastapi", "numpy", "service.api.app", "service.ops") if m in sys.modules)
from fastapi.testclient import TestClient
from service.api import Settings, create_app
lazy = json.loads(sys.argv[2])
with TestClient(create_app(Settings(database_url=sys.argv[1]))) as c:
    ready = c.get("/readyz").status_code
    at_ready = sorted(m for m in lazy if m in sys.modules)
    graph = c.get("/v1/states/graph", params={"n": 5, "kind": "sn"}).status_code
    after_graph = sorted(m for m in lazy if m in sys.modules)
print(json.dumps([supervisor, ready, at_ready, graph, after_graph]))
"""


def test_server_start_loads_no_lazy_library(api_store_n5):
    out = subprocess.run([sys.executable, "-c", PROBE, str(api_store_n5), json.dumps(LAZY)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    supervisor, ready, at_ready, graph, after_graph = json.loads(out.stdout.strip().splitlines()[-1])
    # a multi-worker supervisor imports service.api.server and never builds an app
    assert supervisor == []
    assert ready == 200 and at_ready == []
    # the state graph imports networkx on its first call, and only then
    assert graph == 200 and after_graph == ["networkx"]


def test_cli_parser_loads_neither_the_app_nor_the_labelling():
    probe = ("import json, sys; from service.cli import build_parser; build_parser(); "
             "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'fastapi', 'sqlalchemy') "
             "or m.startswith(('service.label.run', 'service.io', 'service.core')))))")
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == []
