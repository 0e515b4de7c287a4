#!/usr/bin/env bash
# HTTP load on loopback with wrk (Debian: apt-get install wrk): for 1 and 2 uvicorn workers,
# req/s and p99 of /livez, classify (6 points), neighbours, shortest and mesh (a 60x60 grid);
# then /livez p99 while 64 connections keep mesh requests in flight; and the error count
# (non-2xx answers and socket errors over every run). Bounded: about 3 s per row, ~1.5 min.
# Hostile and unlucky requests (upload bombs, unbounded pictures, idle floods, large answers),
# their worst-case CPU and RSS, and RSS over a soak: benchmarks/hostile.py [--soak SECONDS].
#
#   benchmarks/load.sh [--database-url PATH] [--seconds S]
#
# Uses .venv (scripts/bootstrap). Without a store at PATH (default data/clothstrata.sqlite)
# an n <= 6 store is built into a temporary directory first.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DB="${CLOTHSTRATA_DATABASE_URL:-$ROOT/data/clothstrata.sqlite}"
SECS=3
while [ "$#" -gt 0 ]; do
    case "$1" in
        --database-url) DB="$2"; shift 2 ;;
        --seconds) SECS="$2"; shift 2 ;;
        *) echo "usage: benchmarks/load.sh [--database-url PATH] [--seconds S]" >&2; exit 2 ;;
    esac
done
command -v wrk >/dev/null || { echo "load.sh: needs wrk (apt-get install -y wrk)" >&2; exit 2; }
source "$ROOT/scripts/bootstrap" >/dev/null
PY="$VENV/bin/python"
WORK="$(mktemp -d -t clothstrata-load.XXXXXX)"
PID=""
cleanup() { [ -n "$PID" ] && kill "$PID" 2>/dev/null && wait "$PID" 2>/dev/null; rm -rf "$WORK"; }
trap cleanup EXIT

if [ ! -f "$DB" ] && [[ "$DB" != *"://"* ]]; then
    DB="$WORK/clothstrata.sqlite"
    echo "building an n <= 6 store in $WORK ..." >&2
    "$VENV/bin/clothstrata" build --quiet --database-url "$DB" >/dev/null
fi

# request bodies and their wrk scripts
"$PY" - "$WORK" <<'PY'
import json, sys
work = sys.argv[1]
n = 60  # a 60 x 60 cloth: 3600 vertices, corners at the grid's corners
verts = [[i / (n - 1), j / (n - 1), 0.01 * ((i * 7 + j * 3) % 5)] for j in range(n) for i in range(n)]
bodies = {
    "classify": {"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1], [1, 2.5]]},
    "shortest": {"source": {"signs": "++++++++++"}, "target": {"signs": "----------"}},
    "mesh": {"vertices": verts, "corners": [0, n - 1, n * n - 1, n * (n - 1)], "kind": "sn"},
}
for name, body in bodies.items():
    with open(f"{work}/{name}.json", "w") as f:
        json.dump(body, f)
    with open(f"{work}/{name}.lua", "w") as f:
        f.write(f'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\n'
                f'local f = io.open("{work}/{name}.json", "rb")\nwrk.body = f:read("*a")\nf:close()\n')
PY

PORT=$(( 20000 + RANDOM % 40000 ))
BASE="http://127.0.0.1:$PORT"
ERRORS=0

# one wrk run: prints "req/s p99_ms" and adds its errors to ERRORS
run_wrk() {  # conns secs path [script]
    local conns="$1" secs="$2" path="$3" script="${4:-}" out
    out="$(wrk -t1 -c"$conns" -d"${secs}s" --timeout 10s --latency ${script:+-s "$script"} "$BASE$path")"
    "$PY" - "$out" <<'PY'
import re, sys
out = sys.argv[1]
rps = float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1))
m = re.search(r"99%\s+([\d.]+)(us|ms|s)\b", out)
p99 = float(m.group(1)) * {"us": 1e-3, "ms": 1, "s": 1e3}[m.group(2)]
errs = sum(int(x) for x in re.findall(r"(?:connect|read|write|timeout) (\d+)", out))
non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
errs += int(non2xx.group(1)) if non2xx else 0
print(f"{rps:.0f} {p99:.2f} {errs}")
PY
}

row() {  # label conns path [script]
    local label="$1" res
    res="$(run_wrk "$2" "$SECS" "$3" "${4:-}")"
    read -r rps p99 errs <<<"$res"
    ERRORS=$(( ERRORS + errs ))
    printf "  %-26s %8s req/s   p99 %8s ms   errors %s\n" "$label" "$rps" "$p99" "$errs"
}

echo "wrk on loopback, ${SECS} s per row, $(nproc) CPUs (shared machine: compare rows of one run)"
for W in 1 2; do
    CLOTHSTRATA_ACCESS_LOG=true "$VENV/bin/clothstrata" serve --port "$PORT" --workers "$W" --database-url "$DB" \
        >"$WORK/server-$W.log" 2>&1 &
    PID=$!
    for _ in $(seq 1 300); do
        curl -sf "$BASE/readyz" >/dev/null 2>&1 && break
        sleep 0.2
    done
    curl -sf "$BASE/readyz" >/dev/null || { echo "server did not start"; tail -5 "$WORK/server-$W.log"; exit 1; }
    for r in classify:classify shortest:transitions/shortest mesh:mesh/distribution; do  # warm each route once
        curl -sf -o /dev/null -H 'content-type: application/json' --data-binary "@$WORK/${r%%:*}.json" "$BASE/v1/${r#*:}"
    done
    echo "workers = $W"
    row "GET /livez" 8 /livez
    row "POST /v1/classify (n=6)" 8 /v1/classify "$WORK/classify.lua"
    row "GET neighbors (n=6)" 8 "/v1/strata/++++++++++++++++++++/neighbors"
    row "POST shortest (n=5)" 8 /v1/transitions/shortest "$WORK/shortest.lua"
    row "POST mesh (3600 vertices)" 8 /v1/mesh/distribution "$WORK/mesh.lua"
    # /livez from one connection while 64 connections keep mesh requests in flight
    run_wrk 64 $(( SECS + 2 )) /v1/mesh/distribution "$WORK/mesh.lua" >"$WORK/bg.txt" &
    BG=$!
    sleep 1
    res="$(run_wrk 1 "$SECS" /livez)"
    wait "$BG"
    read -r rps p99 errs <<<"$res"
    read -r mrps mp99 merrs <"$WORK/bg.txt"
    ERRORS=$(( ERRORS + errs + merrs ))
    printf "  %-26s %8s req/s   p99 %8s ms   (mesh beside it: %s req/s, p99 %s ms)\n" \
        "GET /livez under mesh x64" "$rps" "$p99" "$mrps" "$mp99"
    kill "$PID"; wait "$PID" 2>/dev/null || true; PID=""
    sleep 0.5
done
echo "errors (non-2xx answers and socket errors, all runs): $ERRORS"
