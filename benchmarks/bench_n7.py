"""Benchmark and on-demand check (not a test) of the n = 7 store.

    python benchmarks/bench_n7.py --database-url STORE [--build] [--samples 20000] [--queries 300]

``--build`` first runs ``build_store(STORE, n_max=7)`` (what ``clothstrata build --n-max 7``
runs; run it under ``/usr/bin/time -v`` for the peak memory). Then, in one process:

1. opens the store as the server does (``Service.from_store``: schema, counts, content sha256,
   every n loaded) and reports the time and the resident memory;
2. checks the n = 7 stratification by routes independent of the build:
   - every n = 7 stratum restricts, on each of its 7 six-point subsets, to a stored n = 6
     stratum;
   - random configurations (uniform, and near-degenerate: one point within 1e-9 of the line
     through two others) classify into stored strata;
   - moving one point of a random configuration along a segment crosses walls one at a time;
     consecutive strata along it must be stored neighbours through exactly that triple;
   - the S_7 orbit count by Burnside's lemma equals the stored S_n-state count;
3. times classify, neighbours and shortest transitions (to a stratum, to a state of every kind
   both n have, over the cyclic states) for n = 6 and n = 7 side by side, and prints the ratios (target: n = 7
   within 2x of n = 6);
   (n = 6 and n = 7 queries interleaved), and the n = 7 shortest paths to a stratum and over
   the cyclic states with the distance table against the search (lengths equal);
   ``--before GIT_REF`` also times the shortest rows
   with service/core as of GIT_REF, query by query in the same process. ``--latency-only``
   skips step 2.
"""

from __future__ import annotations

import argparse
import gc
import resource
import sys
import time
from itertools import permutations
from math import comb, factorial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from service.core.graph.atlas import internal_mask  # noqa: E402
from service.core.geometry.orientation import orientation_signs  # noqa: E402
from service.core.geometry.signs import decode_many, encode_many, to_string, triples  # noqa: E402
from service.core.strata.symmetry import act_many  # noqa: E402


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def current_rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def check_restrictions(a7, a6) -> int:
    signs = decode_many(a7.codes, 7)
    shift = comb(7, 3) - comb(6, 3)
    for d in range(7):
        perm = tuple([x for x in range(7) if x != d] + [d])
        sub = encode_many(act_many(perm, signs)) >> shift
        if (a6.indices_of(sub) < 0).any():
            raise SystemExit(f"FAIL: deleting p{d + 1} gives a sign vector that is no stored n = 6 stratum")
    return 7 * a7.n_strata


def check_random(svc, a7, rng, samples: int) -> tuple[int, int]:
    P = rng.uniform(-1, 1, size=(samples, 7, 2))
    near = P.copy()
    i, j, k = (rng.integers(0, 7, size=(3, samples)))
    ok = (i != j) & (j != k) & (i != k)
    t = rng.uniform(-2, 2, size=samples)
    near[np.arange(samples), k] = (1 - t)[:, None] * near[np.arange(samples), i] + t[:, None] * near[np.arange(samples), j]
    near[np.arange(samples), k] += rng.normal(scale=1e-9, size=(samples, 2))
    near = near[ok]
    landed = 0
    for conf in (P, near):
        s = np.stack([orientation_signs(c) for c in conf])
        general = (s != 0).all(axis=1)
        idx = a7.indices_of(encode_many(s[general]))
        if (idx < 0).any():
            raise SystemExit("FAIL: a random configuration's signs are no stored n = 7 stratum")
        landed += int(general.sum())
    return landed, int(len(P) + len(near))


def check_perturbations(a7, rng, samples: int) -> int:
    """Move one point along a segment; every single wall crossing is a stored adjacency."""
    T = triples(7)
    pos_of = {t: p for p, t in enumerate(T)}
    checked = 0
    for _ in range(samples):
        P = rng.uniform(-1, 1, size=(7, 2))
        m = int(rng.integers(0, 7))
        Q = rng.uniform(-1, 1, size=2)
        # d_{m j k}(t) is affine in t: the crossing parameters of the lines through pairs j, k
        others = [(j, k) for j in range(7) for k in range(j + 1, 7) if m not in (j, k)]
        ts = []
        for j, k in others:
            a, b = P[j], P[k]
            f = lambda x: (b[0] - a[0]) * (x[1] - a[1]) - (b[1] - a[1]) * (x[0] - a[0])  # noqa: E731
            f0, f1 = f(P[m]), f(Q)
            if (f0 > 0) != (f1 > 0):
                ts.append(f0 / (f0 - f1))
        ts = sorted(ts)
        if len(ts) < 1 or (len(ts) > 1 and np.min(np.diff(ts)) < 1e-6):
            continue
        mids = [ts[0] / 2] + [(x + y) / 2 for x, y in zip(ts, ts[1:])] + [(ts[-1] + 1) / 2]
        codes = []
        for t in mids:
            C = P.copy()
            C[m] = (1 - t) * P[m] + t * Q
            s = orientation_signs(C)
            if (s == 0).any():
                break
            codes.append(int(encode_many(s[None])[0]))
        else:
            idx = a7.indices_of(np.asarray(codes))
            if (idx < 0).any():
                raise SystemExit("FAIL: a perturbed configuration is no stored stratum")
            for u, v in zip(idx.tolist(), idx[1:].tolist()):
                diff = int(a7.codes[u]) ^ int(a7.codes[v])
                pos = 34 - (diff.bit_length() - 1)
                nbrs = {(nb.index, nb.triple) for nb in a7.neighbors(u)}
                if diff.bit_count() != 1 or (v, T[pos]) not in nbrs or m not in T[pos]:
                    raise SystemExit("FAIL: one wall crossing is not a stored adjacency through its triple")
                assert pos_of[T[pos]] == pos
                checked += 1
    return checked


def burnside(a7) -> int:
    signs = decode_many(a7.codes, 7)
    classes: dict = {}
    for p in permutations(range(7)):
        seen, cyc = set(), []
        for x in range(7):
            if x in seen:
                continue
            k, y = 0, x
            while y not in seen:
                seen.add(y)
                y, k = p[y], k + 1
            cyc.append(k)
        key = tuple(sorted(cyc))
        classes.setdefault(key, [p, 0])[1] += 1
    fixed = 0
    for p, size in classes.values():
        fixed += size * int((act_many(p, signs) == signs).all(axis=1).sum())
    return fixed // factorial(7)


def timed_pair(f, args6, args7) -> tuple[float, float]:
    """ms per query of ``f`` on the n = 6 and the n = 7 arguments, interleaved query by query
    (alternating which goes first) so that the shared machine's load hits both alike."""
    t = [0.0, 0.0]
    for q, pair in enumerate(zip(args6, args7)):
        for k in ((0, 1) if q % 2 else (1, 0)):
            t0 = time.perf_counter()
            f(*pair[k])
            t[k] += time.perf_counter() - t0
    return t[0] / len(args6) * 1e3, t[1] / len(args7) * 1e3


def before_atlas_class(ref: str):
    """``Atlas`` as service/core was at git ``ref`` (the whole package, so that graph.py gets
    the search.py of its own time), imported as a separate package for a side-by-side timing."""
    import importlib.util
    import subprocess
    import tarfile
    import tempfile

    root = Path(__file__).resolve().parents[1]
    tmp = Path(tempfile.mkdtemp())
    archive = subprocess.run(["git", "-C", str(root), "archive", ref, "service/core"], check=True, capture_output=True).stdout
    import io

    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(tmp, filter="data")
    core = tmp / "service" / "core"
    spec = importlib.util.spec_from_file_location("_core_before", core / "__init__.py", submodule_search_locations=[str(core)])
    pkg = importlib.util.module_from_spec(spec)
    sys.modules["_core_before"] = pkg
    spec.loader.exec_module(pkg)
    import importlib

    mod = importlib.import_module("_core_before.graph")
    return mod


def timed_ab(svc, n, before, f, args_list) -> tuple[float, float]:
    """ms per query of ``f`` with the current atlas of ``n`` and with ``before``, alternating
    which goes first query by query so that load and warm caches hit both alike."""
    now, t = svc.atlases[n], [0.0, 0.0]
    for q, a in enumerate(args_list):
        for k in ((0, 1) if q % 2 else (1, 0)):
            svc.atlases[n] = (now, before)[k]
            t0 = time.perf_counter()
            f(*a)
            t[k] += time.perf_counter() - t0
    svc.atlases[n] = now
    return t[0] / len(args_list) * 1e3, t[1] / len(args_list) * 1e3


ROWS = ("classify", "neighbours", "shortest", "to an sn state", "over cyclic")


def queries(svc, rng, n: int, count: int) -> dict:
    a = svc.atlas(n)
    name = lambda code: to_string(decode_many(np.asarray([code]), n)[0])  # noqa: E731
    signs = [name(a.codes[i]) for i in rng.integers(0, a.n_strata, size=count)]
    other = [name(a.codes[j]) for j in rng.integers(0, a.n_strata, size=count)]
    sn = a.state_labels("sn")
    return {
        "classify": [(rng.uniform(-1, 1, size=(n, 2)).tolist(),) for _ in range(count)],
        "neighbours": [(s,) for s in signs],
        "shortest": [({"signs": s}, {"signs": d}) for s, d in zip(signs, other)],
        "to an sn state": [({"signs": s}, {"state": name(sn[k]), "kind": "sn"})
                           for s, k in zip(signs, rng.integers(0, sn.size, size=count))],
        "over cyclic": [({"signs": s}, {"signs": d}, "cyclic") for s, d in zip(signs, other)],
        **{f"to a {kind} state": [({"signs": s}, {"state": name(k), "kind": kind}) for s, k in
                                  zip(signs, rng.choice(a.state_labels(kind), size=count))]
           for kind in sorted(set(svc.atlas(6).strat.states) - {"sn"})},  # the kinds both n have
    }


def table_against_search(svc, q7) -> None:
    """The n = 7 random-pair and over-cyclic queries in the core with the per-orbit distance
    table and without it (the searches), interleaved query by query; every table path as short
    as the search's (an independent route to the same lengths)."""
    a = svc.atlas(7)
    table = a._distances
    if table is None:
        print("this store has no n = 7 distance table (built before it): the searches answer")
        return
    of = a.state_of("cyclic")
    pair = [(svc.lookup(s["signs"])[1], svc.lookup(t["signs"])[1]) for s, t in q7["shortest"]]
    rows = {
        "path": (lambda u, v: a.shortest_path(u, np.asarray([v])).length, pair, "crossings"),
        "over cyclic": (lambda u, v: a.shortest_state_path("cyclic", u, v).length,
                        [(int(of[u]), int(of[v])) for u, v in pair], "steps"),
    }
    for row, (run, ends, unit) in rows.items():
        lengths, t = [[], []], [0.0, 0.0]
        try:
            for q, (u, v) in enumerate(ends):
                for k in ((0, 1) if q % 2 else (1, 0)):
                    a._distances = (table, None)[k]
                    t0 = time.perf_counter()
                    lengths[k].append(run(u, v))
                    t[k] += time.perf_counter() - t0
        finally:
            a._distances = table
        if lengths[0] != lengths[1]:
            bad = sum(x != y for x, y in zip(*lengths))
            raise SystemExit(f"FAIL: {bad} {row} table paths differ in length from the search's")
        print(f"n = 7 core {row}, table {t[0] / len(ends) * 1e3:.3f} ms vs search {t[1] / len(ends) * 1e3:.3f} ms "
              f"({t[1] / t[0]:.1f}x); all {len(ends)} lengths equal (mean {np.mean(lengths[0]):.1f} {unit})")


def _lengths_and_walks(svc, f, queries) -> tuple[float, float]:
    """Mean answer length of ``f`` over the queries, and walks down the n = 7 distance table
    per query (0 where the searches answer)."""
    table = svc.atlas(7)._distances
    walks = [0]
    if table is not None:
        descend = table._descend

        def counted(*a, **k):
            walks[0] += 1
            return descend(*a, **k)

        table._descend = counted
    try:
        total = sum(f(*args)["length"] for args in queries)
    finally:
        if table is not None:
            del table._descend
    return total / len(queries), walks[0] / len(queries)


def latency(svc, rng, count: int, before_ref: str | None = None) -> None:
    ops = {"classify": svc.classify, "neighbours": svc.neighbors, "shortest": svc.shortest,
           "to an sn state": svc.shortest, "over cyclic": svc.shortest}
    q = {n: queries(svc, rng, n, count) for n in (6, 7)}
    built = "internal" in svc.atlas(7).__dict__  # by the checks of step 2
    t0 = time.perf_counter()
    ops["classify"](*q[7]["classify"][0])
    first = time.perf_counter() - t0
    t1 = time.perf_counter()
    internal_mask(svc.atlas(7).codes, 7)
    print(f"first n = 7 classify {first * 1e3:.1f} ms{' (internal mask already built)' if built else ''}; "
          f"the internal mask of every n = 7 stratum, which one answer no longer builds: "
          f"{time.perf_counter() - t1:.2f} s")
    t0 = time.perf_counter()
    for n in (6, 7):  # warm the per-n caches (state indices, quotient graphs)
        for row in ROWS:
            ops[row](*q[n][row][0])
    print(f"first calls (caches: state indices, the n = 7 cyclic quotient graph): {time.perf_counter() - t0:.2f} s")
    print(f"{'':<22} {'n = 6':>8} {'n = 7':>8} {'n7/n6':>7}   (ms per query, n = 6 and n = 7 interleaved; target <= 2x)"
          "   mean length n = 6, n = 7; table walks per n = 7 query; n7/n6 per crossing answered")
    for row in ROWS[:4] + tuple(r for r in q[6] if r not in ROWS) + ROWS[4:]:
        f = ops.get(row, svc.shortest)
        if row not in ROWS:
            f(*q[6][row][0]), f(*q[7][row][0])  # the kind's state index, once
        t6, t7 = timed_pair(f, q[6][row], q[7][row])
        extra = ""
        if f == svc.shortest:  # an untimed pass: path lengths, and the walks of the table
            (l6, _), (l7, walks) = (_lengths_and_walks(svc, f, q[n][row]) for n in (6, 7))
            per = (t7 / t6) / (l7 / l6) if l6 > 0 and l7 > 0 else float("nan")
            extra = f"   {l6:5.1f} {l7:5.1f}  {walks:4.2f}   {per:5.2f}x"
        print(f"{row:<22} {t6:8.3f} {t7:8.3f} {t7 / t6:6.2f}x{extra}")
    table_against_search(svc, q[7])
    if not before_ref:
        return
    mod = before_atlas_class(before_ref)
    cls = mod.Atlas
    if not hasattr(cls, "member_codes"):  # older atlases: the ops' newer calls, answered the old way

        class cls(mod.Atlas):  # noqa: N801
            def shortest_path(self, source, targets, *, codes=None, **kw):
                return super().shortest_path(source, targets, **kw)

            def member_codes(self, kind, label):
                return self.codes[self.members(kind, label)]

    before = {n: cls(svc.atlas(n).strat) for n in (6, 7)}
    for atlas in before.values():
        if hasattr(mod, "link_sub_atlases"):
            mod.link_sub_atlases({atlas.n - 1: svc.atlas(atlas.n - 1), atlas.n: atlas})
    print(f"now against service/core as of {before_ref} (ms per query, interleaved query by query)")
    print(f"{'':<15} {'n=6 now':>8} {'before':>8} {'n=7 now':>8} {'before':>8} {'n7 now / n6 before':>19}")
    for row in ROWS[2:]:
        if row == "over cyclic" and count > 50:
            args = {n: q[n][row][:50] for n in (6, 7)}  # the one-sided BFS of older refs: ~0.4 s a query
        else:
            args = {n: q[n][row] for n in (6, 7)}
        for n in (6, 7):
            svc.atlases[n], keep = before[n], svc.atlases[n]
            ops[row](*args[n][0])  # warm the old atlas's caches
            svc.atlases[n] = keep
        (n6, b6), (n7, b7) = (timed_ab(svc, n, before[n], ops[row], args[n]) for n in (6, 7))
        print(f"{row:<15} {n6:8.3f} {b6:8.3f} {n7:8.3f} {b7:8.3f} {n7 / b6:18.2f}x")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--database-url", required=True)
    p.add_argument("--build", action="store_true")
    p.add_argument("--samples", type=int, default=20000)
    p.add_argument("--queries", type=int, default=200)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--latency-only", action="store_true", help="skip the checks of step 2")
    p.add_argument("--before", metavar="GIT_REF",
                   help="also time the shortest rows with service/core as of GIT_REF, interleaved")
    a = p.parse_args(argv)
    if a.build:
        from service.store.build import build_store

        t0 = time.perf_counter()
        info = build_store(a.database_url, n_max=7)
        print(f"build n <= 7: {time.perf_counter() - t0:.1f} s, timings {info['timings']}")
    from service.ops import Service

    path = Path(a.database_url)
    if path.exists():
        print(f"store file: {path.stat().st_size / 1e6:.1f} MB")
    base = current_rss_mb()
    t0 = time.perf_counter()
    svc = Service.from_store(a.database_url)
    a7 = svc.atlas(7)
    # as a server worker does after loading (service/api/deps.py): otherwise each full
    # collection walks the loaded lists (40 ms at n <= 7) inside whichever query it lands on
    gc.collect()
    gc.freeze()
    print(f"ready (open, verify counts + sha256, load n = 3..7): {time.perf_counter() - t0:.2f} s, "
          f"RSS {current_rss_mb():.0f} MB (python + imports before: {base:.0f} MB)")
    rng = np.random.default_rng(a.seed)
    c = svc.build_info["counts"]["7"]
    print(f"n = 7: {c['strata']} strata, {c['adjacencies']} adjacencies, degree set {c['degree_set']}, "
          f"states {c['states']}")
    if a.latency_only:
        latency(svc, rng, a.queries, a.before)
        return 0
    t0 = time.perf_counter()
    print(f"restrictions: {check_restrictions(a7, svc.atlas(6))} six-point restrictions are stored n = 6 strata")
    landed, total = check_random(svc, a7, rng, a.samples)
    print(f"random + near-degenerate: {landed} of {total} in general position, all in stored strata")
    print(f"one-point perturbations: {check_perturbations(a7, rng, a.samples // 20)} wall crossings, all stored adjacencies")
    orbits = burnside(a7)
    if orbits != c["states"]["sn"]:
        raise SystemExit(f"FAIL: Burnside gives {orbits} S_7 orbits, the store {c['states']['sn']} S_n-states")
    print(f"Burnside: {orbits} S_7 orbits = stored S_n-states  (checks {time.perf_counter() - t0:.1f} s)")
    latency(svc, rng, a.queries, a.before)
    print(f"peak RSS of this process: {rss_mb():.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
