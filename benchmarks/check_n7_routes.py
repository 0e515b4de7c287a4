"""On-demand check (not a test): every route of a live server answers for n = 7, and right.

    python benchmarks/check_n7_routes.py --database-url sqlite:////tmp/n7/store7b/clothstrata.sqlite \
        [--base-url http://127.0.0.1:PORT] [--plans 20] [--seed 7] [--out FILE.json]

Without ``--base-url`` it starts ``clothstrata serve --workers 1`` on the store (a random
loopback port) and stops it at the end. Each route is called over HTTP with n = 7 bodies and
its answer is checked by a route independent of the server where one exists:

- classify (points, batch, occluded, noise), trajectories: signs against
  :func:`~service.core.geometry.orientation.orientation_signs` computed here;
- strata and neighbours: every witness re-checked with integers (exactly the crossed triple
  collinear, every other sign as in both strata; the alignment's middle point between the others);
- shortest transitions (stratum and state targets, ``over`` every kind): each crossing's wall
  witness re-checked, the path's end in the target (state memberships read back);
- states and state graphs of every kind: counts and sizes against ``/v1/meta``'s build counts,
  answer size and latency (pages where the graph is large);
- motion plans to random n = 7 strata and states: each plan re-checked with
  :func:`~service.core.motion.planverify.verify_plan` (rational arithmetic);
- mesh distributions with m = 7 for every kind, pictures.

It prints one line per check (route, HTTP status, latency of the first and of a repeated call,
answer size, verification) and exits 1 if any failed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from math import comb
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import httpx  # noqa: E402

from bench_serve_n7 import _command, _free_port, _ready, stop  # noqa: E402
from service.core.geometry.orientation import integer_signs, orientation_signs  # noqa: E402
from service.core.motion.planverify import verify_plan  # noqa: E402
from service.core.geometry.signs import triples  # noqa: E402

N = 7
T = triples(N)
PLUS = "+" * comb(N, 3)


def sstr(signs) -> str:
    return "".join("+" if s > 0 else "-" if s < 0 else "0" for s in np.asarray(signs).tolist())


class Checker:
    def __init__(self, base: str):
        self.http = httpx.Client(base_url=base, timeout=600)
        self.rows: list[dict] = []
        self.failed = 0

    def call(self, method: str, path: str, **kw) -> tuple[httpx.Response, float]:
        t = time.perf_counter()
        r = self.http.request(method, path, **kw)
        return r, (time.perf_counter() - t) * 1000

    def check(self, name: str, method: str, path: str, verify=None, repeat: int = 1, expect: int = 200, **kw):
        """Call once (cold), verify the answer, then ``repeat`` more times (warm latency)."""
        r, first = self.call(method, path, **kw)
        warm = [self.call(method, path, **kw)[1] for _ in range(repeat)] if r.status_code == 200 else []
        result, ok = "", r.status_code == expect
        if ok and verify is not None:
            try:
                result = verify(r) or "ok"
            except AssertionError as exc:
                ok, result = False, f"FAIL {exc}"
            except Exception as exc:  # noqa: BLE001 - a verifier crash is a failed check too
                ok, result = False, f"FAIL {type(exc).__name__}: {exc}"
        elif not ok:
            result = f"FAIL {r.text[:200]}"
        self.failed += not ok
        row = {"check": name, "status": r.status_code, "first_ms": round(first, 1),
               "warm_ms": round(statistics.median(warm), 1) if warm else None, "bytes": len(r.content),
               "result": result}
        self.rows.append(row)
        warm_s = f"{row['warm_ms']:>9.1f}" if warm else f"{'-':>9}"
        print(f"{name:<44}{r.status_code:>5}{first:>10.1f}{warm_s}{len(r.content):>11}  {result}", flush=True)
        return r


# ------------------------------------------------------------------------------ verifiers


def check_wall(witness, triple, before: str, after: str) -> None:
    """The integer witness has exactly ``triple`` (1-based) collinear, all else as in both."""
    w = np.asarray(witness, dtype=np.int64)
    s = integer_signs(w)
    pos = T.index(tuple(x - 1 for x in triple))
    assert s[pos] == 0, f"wall witness: d{''.join(map(str, triple))} is not zero"
    diff = [q for q in range(len(T)) if before[q] != after[q]]
    assert diff == [pos], f"{before} and {after} differ at {diff}, not only at {triple}"
    other = np.delete(s, pos)
    want = np.asarray([1 if c == "+" else -1 for i, c in enumerate(before) if i != pos])
    assert (other == want).all(), "wall witness: another sign differs from both strata"


def check_alignment(witness, triple, alignment: str) -> None:
    i, mid, k = (int(x) - 1 for x in alignment.split("-"))
    assert sorted((i, mid, k)) == [x - 1 for x in triple], f"alignment {alignment} is not of {triple}"
    w = np.asarray(witness, dtype=object)
    d = (w[i] - w[mid]) @ (w[k] - w[mid])  # exact integers: the middle point lies between
    assert d < 0, f"p{mid + 1} is not between p{i + 1} and p{k + 1} in the wall witness"


def check_path(body: dict, source: str) -> str:
    path = body["path"]
    assert path[0]["signs"] == source or body["over"] != "strata", "the path does not start at the source"
    assert body["length"] == len(path) - 1, "length is not the number of crossings"
    for a, b in zip(path, path[1:]):
        c = b["crossed"]
        check_wall(c["witness"], c["triple"], c["from"], c["to"])
        check_alignment(c["witness"], c["triple"], c["alignment"])
        if body["over"] == "strata":
            assert c["from"] == a["signs"] and c["to"] == b["signs"], "a crossing does not join its steps"
    return f"length {body['length']}, {len(path) - 1} walls re-checked"


# ------------------------------------------------------------------------------ the checks


def run_checks(ck: Checker, rng, n_plans: int) -> None:
    meta = ck.http.get("/v1/meta").json()
    counts = meta["store"]["counts"][str(N)]
    kinds = list(counts["states"])
    print(f"n = 7 in the store: {counts['strata']} strata, {counts['adjacencies']} adjacencies, kinds {kinds}")
    print(f"\n{'check':<44}{'HTTP':>5}{'first ms':>10}{'warm ms':>9}{'bytes':>11}  verification")

    P = rng.uniform(-1, 1, size=(N, 2))
    S = sstr(orientation_signs(P))

    def v_classify(r):
        b = r.json()
        assert b["signs"] == S and b["stratum"]["signs"] == S, "signs differ from orientation_signs"
        assert sorted(b["states"]) == sorted(kinds), f"states of kinds {sorted(b['states'])}"
        assert sstr(integer_signs(np.asarray(b["stratum"]["witness"]))) == S, "the witness has other signs"
        return "signs, states of every kind, witness exact"

    ck.check("classify points", "POST", "/v1/classify", v_classify, repeat=5, json={"points": P.tolist()})

    B = rng.uniform(-1, 1, size=(200, N, 2))
    want = [sstr(orientation_signs(c)) for c in B]

    def v_batch(r):
        got = [x["signs"] for x in r.json()["results"]]
        assert got == want, "a batch result differs from orientation_signs"
        return f"{len(got)} configurations"

    ck.check("classify batch (200)", "POST", "/v1/classify", v_batch, repeat=3, json={"configurations": B.tolist()})

    occluded = [None] + P[1:].tolist()

    def v_occluded(r):
        b = r.json()
        assert S in b["consistent"], "the true stratum is not among the consistent ones"
        real = ck.http.post("/v1/classify", json={"points": P.tolist()}).json()["states"]
        for k, lab in b["states"].items():
            assert real[k] == lab, f"kind {k}: the agreed state is not the true one"
        return f"{len(b['consistent'])} consistent incl. the true one; {len(b['states'])} kinds agreed"

    ck.check("classify occluded p1", "POST", "/v1/classify", v_occluded, repeat=3, json={"points": occluded})

    def v_noise(r):
        p = r.json()["probabilities"]
        total = sum(x["p"] for x in p["strata"])
        assert abs(total - 1) < 1e-9, f"stratum probabilities sum to {total}"
        assert sorted(p["states"]) == sorted(kinds)
        return f"{p['method']}, {len(p['strata'])} strata, sum 1"

    ck.check("classify noise (500 samples)", "POST", "/v1/classify", v_noise, repeat=3,
             json={"points": P.tolist(), "noise": {"sigma": 0.02, "samples": 500, "seed": 1}})

    def v_stratum(r):
        b = r.json()
        assert b["signs"] == S and sstr(integer_signs(np.asarray(b["witness"]))) == S
        nb = ck.http.get(f"/v1/strata/{S}/neighbors").json()["neighbors"]
        assert b["degree"] == len(nb), f"degree {b['degree']} but {len(nb)} neighbours"
        return f"witness exact, degree {b['degree']} = neighbours"

    ck.check("strata/{signs}", "GET", f"/v1/strata/{S}", v_stratum, repeat=5)

    def v_neighbours(r):
        nb = r.json()["neighbors"]
        for x in nb:
            check_wall(x["witness"], x["triple"], S, x["signs"])
            check_alignment(x["witness"], x["triple"], x["alignment"])
        return f"{len(nb)} wall witnesses exact"

    ck.check("strata/{signs}/neighbors", "GET", f"/v1/strata/{S}/neighbors", v_neighbours, repeat=5)

    Q = rng.uniform(-1, 1, size=(N, 2))
    S2 = sstr(orientation_signs(Q))
    body = {"source": {"signs": S}, "target": {"signs": S2}}

    def v_short(r):
        b = r.json()
        assert b["path"][-1]["signs"] == S2
        hamming = sum(x != y for x, y in zip(S, S2))
        assert b["length"] >= hamming, "shorter than the Hamming distance"
        return check_path(b, S) + f" (Hamming {hamming})"

    ck.check("transitions shortest -> stratum", "POST", "/v1/transitions/shortest", v_short, repeat=5, json=body)
    ck.check("transitions shortest points -> points", "POST", "/v1/transitions/shortest", v_short, repeat=2,
             json={"source": {"points": P.tolist()}, "target": {"points": Q.tolist()}})
    for kind in kinds:
        label = ck.http.post("/v1/classify", json={"points": Q.tolist()}).json()["states"][kind]

        def v_state(r, kind=kind, label=label):
            b = r.json()
            end = b["path"][-1]["signs"]
            if b["over"] == "strata":
                got = ck.http.get(f"/v1/strata/{end}").json()["states"][kind]
                assert got == label, f"the path ends in {kind} state {got}, not {label}"
            else:
                assert end == label, f"the path over {kind} ends at state {end}, not {label}"
            return check_path(b, S)

        ck.check(f"transitions -> {kind} state", "POST", "/v1/transitions/shortest", v_state, repeat=2,
                 json={"source": {"signs": S}, "target": {"state": label, "kind": kind}})
        ck.check(f"transitions over {kind}", "POST", "/v1/transitions/shortest", v_state, repeat=2,
                 json={"source": {"signs": S}, "target": {"state": label, "kind": kind}, "over": kind})

    for kind in kinds:
        def v_states(r, kind=kind):
            b = r.json()
            total = b.get("total", b["count"])
            assert total == counts["states"][kind], f"{total} states, the build says {counts['states'][kind]}"
            return f"{len(b['states'])} of {total} states"

        ck.check(f"states {kind}", "GET", "/v1/states", v_states, repeat=1, params={"n": N, "kind": kind})

    for kind in kinds:
        def v_graph(r, kind=kind):
            b = r.json()
            total = b.get("total_nodes", len(b["nodes"]))
            assert total == counts["states"][kind], f"{total} nodes, the build says {counts['states'][kind]}"
            return f"{len(b['nodes'])} of {total} nodes, {len(b['links'])} links"

        ck.check(f"states/graph {kind}", "GET", "/v1/states/graph", v_graph, repeat=1, params={"n": N, "kind": kind})

    # trajectories: p7 slides along a segment
    frames = []
    for t in np.linspace(0, 1, 40):
        X = P.copy()
        X[6] = (1 - t) * P[6] + t * Q[6]
        frames.append(X)

    def v_traj(r):
        b = r.json()
        got = [f["signs"] for f in b["frames"]]
        assert got == [sstr(orientation_signs(X)) for X in frames], "a frame's signs differ"
        changes = sum(1 for a, c in zip(got, got[1:]) for x, y in zip(a, c) if x != y)
        assert sum(len(e["triple"]) // 3 for e in b["events"]) <= changes + 1 and (b["events"] or not changes)
        return f"{len(got)} frames exact, {len(b['events'])} events"

    ck.check("trajectories/label (40 frames)", "POST", "/v1/trajectories/label", v_traj, repeat=3,
             json={"frames": [X.tolist() for X in frames]})

    # motion plans to random strata and states, each verified exactly
    for i in range(n_plans):
        X = rng.uniform(-1, 1, size=(N, 2))
        Y = rng.uniform(-1, 1, size=(N, 2))
        movable = None if i % 4 != 3 else [1, 3, 5, 7]
        if movable:  # a target the movable points can reach: the others stay where they are
            Y[[1, 3, 5]] = X[[1, 3, 5]]
        if i % 3 == 2:
            kind = kinds[i % len(kinds)]
            label = ck.http.post("/v1/classify", json={"points": Y.tolist()}).json()["states"][kind]
            target, what = {"state": label, "kind": kind}, f"{kind} state"
        else:
            target, what = {"signs": sstr(orientation_signs(Y))}, "stratum"
        body = {"points": X.tolist(), "target": target}
        if movable:
            body["movable"] = movable

        def v_plan(r, X=X, target=target, movable=movable):
            b = r.json()
            crossings = [None if s["crosses"] is None else tuple(p - 1 for p in s["crosses"]["triple"])
                         for s in b["steps"]]
            fixed = () if movable is None else tuple(p for p in range(N) if p + 1 not in movable)
            if "signs" in target:
                targets = [int(target["signs"].replace("+", "0").replace("-", "1"), 2)]
            else:
                end = b["target"]
                st = ck.http.get(f"/v1/strata/{end}").json()["states"][target["kind"]]
                assert st == target["state"], "the plan ends outside the target state"
                targets = [int(end.replace("+", "0").replace("-", "1"), 2)]
            verify_plan(X, b["waypoints"], crossings, fixed, targets, b["clearance"] * (1 - 1e-9))
            return f"{b['length']} crossings ({'minimal' if b['minimal'] else 'not minimal'}), verify_plan ok"

        ck.check(f"plans/motion #{i + 1} -> {what}{' movable 1,3,5,7' if movable else ''}", "POST",
                 "/v1/plans/motion", v_plan, json=body)

    # mesh distributions with m = 7 for every kind (a small mesh: every subset, exactly)
    g = np.linspace(0, 1, 5)
    V = np.array([[x, y, 0.05 * np.sin(3 * x + 2 * y)] for x in g for y in g])
    corners = [0, 4, 24, 20]
    for kind in kinds:
        def v_mesh(r, kind=kind):
            b = r.json()
            assert len(b["labels"]) == counts["states"][kind], f"{len(b['labels'])} labels"
            assert sum(b["counts"]) + b["on_wall_count"] == b["subsets"] == comb(21, 3)
            return f"{b['method']}: {b['subsets']} subsets, {sum(1 for c in b['counts'] if c)} states hit"

        ck.check(f"mesh/distribution m=7 {kind}", "POST", "/v1/mesh/distribution", v_mesh, repeat=1,
                 json={"vertices": V.tolist(), "corners": corners, "m": 7, "kind": kind})

    ck.check("mesh/distance m=7", "POST", "/v1/mesh/distance", None,
             json={"meshes": [{"vertices": V.tolist(), "corners": corners}, {"vertices": (V * 1.1).tolist(),
                                                                             "corners": corners}], "m": 7})
    def svg(r):
        assert r.headers["content-type"].startswith("image/svg+xml") and r.content.startswith(b"<?xml"), "not an SVG"
        return "svg"

    ck.check("pictures/zones m=7", "POST", "/v1/pictures/zones", svg,
             json={"vertices": V.tolist(), "corners": corners, "m": 7})
    ck.check("pictures/plan", "POST", "/v1/pictures/plan", svg, json={"points": P.tolist(), "target": {"signs": PLUS}})
    for kind in kinds:
        big = counts["states"][kind] > 6000  # ops.pictures.MAX_PICTURE_STATES: refused with a clear 422
        def v_picture(r, kind=kind, big=big):
            if big:
                assert r.status_code == 422 and r.json()["detail"].startswith(
                    f"the {kind} state graph of n=7 has {counts['states'][kind]} states; a picture draws at most")
                return "422 as documented (too many states to draw)"
            assert r.headers["content-type"].startswith("image/svg+xml") and r.content.startswith(b"<?xml")
            return "svg"

        ck.check(f"pictures/state-graph {kind}", "GET", "/v1/pictures/state-graph", v_picture,
                 expect=422 if big else 200, params={"n": N, "kind": kind})


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--database-url", help="the n <= 7 store (a server is started on it)")
    p.add_argument("--base-url", help="a running server instead")
    p.add_argument("--plans", type=int, default=20)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--out", help="write the rows as JSON here")
    args = p.parse_args(argv)
    if not (args.base_url or args.database_url):
        p.error("give --database-url or --base-url")
    proc = None
    base = args.base_url
    if base is None:
        port = _free_port()
        env = dict(os.environ)
        env.pop("CLOTHSTRATA_DATABASE_URL", None)
        proc = subprocess.Popen(_command() + ["serve", "--host", "127.0.0.1", "--port", str(port), "--workers", "1",
                                              "--database-url", args.database_url],
                                cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.perf_counter()
        while not _ready(port):
            if proc.poll() is not None or time.perf_counter() - t0 > 180:
                raise SystemExit("the server did not become ready")
            time.sleep(0.2)
        print(f"server ready after {time.perf_counter() - t0:.1f} s")
        base = f"http://127.0.0.1:{port}"
    try:
        ck = Checker(base)
        run_checks(ck, np.random.default_rng(args.seed), args.plans)
    finally:
        if proc is not None:
            stop(proc)
    print(f"\n{len(ck.rows) - ck.failed} of {len(ck.rows)} checks passed")
    if args.out:
        Path(args.out).write_text(json.dumps(ck.rows, indent=1))
    return 1 if ck.failed else 0


if __name__ == "__main__":
    sys.exit(main())
