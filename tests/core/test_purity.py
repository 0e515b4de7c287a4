import subprocess
import sys


def test_core_imports_no_web_or_storage():
    code = (
        "import sys, importlib, pkgutil, service.core as c\n"
        "for m in pkgutil.walk_packages(c.__path__, 'service.core.'): importlib.import_module(m.name)\n"
        "bad = sorted(k for k in sys.modules if k.split('.')[0] in ('fastapi', 'starlette', 'sqlalchemy', 'alembic', 'sqlite3', 'pydantic'))\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
