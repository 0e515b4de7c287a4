"""What every request pays: the project's GET /livez against a bare FastAPI /livez, and two real
routes (neighbours, shortest) against the project's own /livez, all with wrk in the same run.

Both servers run side by side, one worker each, on loopback; each round runs every row once for
``--seconds`` at ``--conns`` connections, and every ratio is taken inside one round (machine
noise between rounds cancels). Prints the median ratio of the rounds and their spread.

    O1  GET /livez (the project)             vs a bare FastAPI GET /livez (uvicorn, same flags)
    O2  GET /v1/strata/{signs}/neighbors     vs the project's GET /livez
    O3  POST /v1/transitions/shortest (n=6)  vs the project's GET /livez

Usage: python benchmarks/bench_overhead.py [--database-url PATH] [--seconds 3] [--rounds 5] [--conns 16]
(needs wrk: apt-get install -y wrk).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

from common import BARE_APP, Server, free_port, median, spread, store_url, wrk  # noqa: E402 - first: sys.path

from service.ops import Service  # noqa: E402


def _lua(path: Path, method: str, body: dict | None, paths: list[str] | None = None) -> Path:
    """A wrk script: one POST body, or GETs cycling over ``paths``."""
    script = path.with_suffix(".lua")
    if body is not None:
        path.write_text(json.dumps(body))
        script.write_text(
            f'wrk.method = "{method}"\nwrk.headers["Content-Type"] = "application/json"\n'
            f'local f = io.open("{path}", "r")\nwrk.body = f:read("*a")\nf:close()\n')
    else:
        listed = ", ".join(f'"{p}"' for p in paths)
        script.write_text(f"local paths = {{{listed}}}\nlocal i = 0\n"
                          "request = function()\n  i = i % #paths + 1\n  return wrk.format(\"GET\", paths[i])\nend\n")
    return script


def _wrk_script(url: str, seconds: float, script: Path, conns: int) -> float:
    import subprocess

    cmd = ["wrk", "-t2", f"-c{conns}", f"-d{max(1, round(seconds))}s", "-s", str(script), url]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 30).stdout
    line = next((x for x in out.splitlines() if x.startswith("Requests/sec:")), None)
    if line is None or "Non-2xx" in out:
        raise SystemExit(f"wrk failed: {out}")
    return float(line.split()[1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--database-url", default=None)
    ap.add_argument("--seconds", type=float, default=3)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--conns", type=int, default=16)
    args = ap.parse_args(argv)
    if shutil.which("wrk") is None:
        raise SystemExit("wrk is not installed (apt-get install -y wrk)")
    db = store_url(args.database_url)
    svc = Service.from_store(db)
    atlas = svc.atlas(6)
    signs = [svc._signs(int(atlas.codes[i]), 6) for i in range(0, atlas.n_strata, max(1, atlas.n_strata // 64))]
    tmp = Path(tempfile.mkdtemp(prefix="clothstrata-overhead-"))
    nb_script = _lua(tmp / "nb", "GET", None, [f"/v1/strata/{s}/neighbors" for s in signs])
    short_script = _lua(tmp / "short.json", "POST", {"source": {"signs": signs[3]}, "target": {"signs": signs[-5]}})
    port = free_port()
    bare = Server([sys.executable, "-c", BARE_APP, str(port)], port)
    port = free_port()
    # the access log as served (info: one line a request), written to /dev/null
    env = {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
    env["CLOTHSTRATA_LOG_LEVEL"] = "info"
    srv = Server([sys.executable, "-m", "service.api.server", "--host", "127.0.0.1", "--port", str(port),
                  "--database-url", db, "--workers", "1"], port, env)
    try:
        c = args.conns
        rows = {
            "bare livez": lambda: wrk(bare.base + "/livez", args.seconds, conns=c),
            "livez": lambda: wrk(srv.base + "/livez", args.seconds, conns=c),
            "neighbours": lambda: _wrk_script(srv.base + "/", args.seconds, nb_script, c),
            "shortest": lambda: _wrk_script(srv.base + "/v1/transitions/shortest", args.seconds, short_script, c),
        }
        for run in rows.values():  # warm-up
            run()
        got = {k: [] for k in rows}
        for _ in range(args.rounds):
            for k, run in rows.items():
                got[k].append(run())
    finally:
        srv.stop()
        bare.stop()
    ratio = {
        "O1 livez / bare livez": [a / b for a, b in zip(got["livez"], got["bare livez"])],
        "O2 neighbours / livez": [a / b for a, b in zip(got["neighbours"], got["livez"])],
        "O3 shortest / livez": [a / b for a, b in zip(got["shortest"], got["livez"])],
    }
    goals = {"O1": 0.8, "O2": 0.7, "O3": 0.7}
    print(f"requests/s at c={args.conns}, 1 worker, {args.rounds} rounds of {args.seconds:g} s (median, rounds min-max):")
    for k, v in got.items():
        print(f"  {k:<12} {median(v):8.0f} req/s   ({spread(v, pct=False)})")
    for k, v in ratio.items():
        print(f"  {k:<24} {median(v):5.2f}   (rounds {min(v):.2f}-{max(v):.2f}; goal >= {goals[k[:2]]})")


if __name__ == "__main__":
    main()
