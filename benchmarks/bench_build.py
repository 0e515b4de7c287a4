"""Benchmark (not a test): the full n <= 6 build against a naive enumeration, in one run.

    python benchmarks/bench_build.py [--n-max 6] [--repeat 1]

1. the full store build, as ``clothstrata build`` runs it: enumeration, every stratum and
   wall witness, states, the core's verification, the write into a temporary SQLite file and
   its re-verification from the file (``service.store.build.build_store``);
2. the core's enumeration alone (``service.core.strata.enumerate``: one point at a time, vectorised),
   for a like-for-like comparison with
3. a naive enumeration of the strata alone: every one of the 2^C(n,3) sign vectors (2^20 for
   n = 6) tested by a straightforward validity check written here in plain Python (4-point
   acyclicity patterns and 3-term Grassmann-Pluecker relations on 5-point subsets, with no
   pruning between vectors), for every n = 3..n_max.

The naive enumeration must find exactly the build's strata (checked). Prints both times and
their ratio.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from itertools import combinations
from pathlib import Path


def _triples(n):
    return [(i, j, k) for k in range(2, n) for i, j in combinations(range(k), 2)]


def _perm_parity(seq):
    seq, parity = list(seq), 0
    for i in range(len(seq)):
        for j in range(i + 1, len(seq)):
            parity ^= seq[i] > seq[j]
    return parity


def naive_relations(n):
    """Bit masks for the naive check of a code (bit set = '-' sign, first sign = top bit).

    - bad4: (mask, bad values) per 4-subset: the positive-circuit patterns +-+- and -+-+
      of (d_abc, d_abd, d_acd, d_bcd);
    - gp: per 5-subset and apex a, three (mask, flip) terms of
      [abc][ade] - [abd][ace] + [abe][acd] = 0; the sign bit of a term is
      popcount(code & mask) + flip (mod 2), and the vector is invalid when all three agree.
    """
    T = _triples(n)
    L = len(T)
    pos = {t: p for p, t in enumerate(T)}

    def bit(t):
        return 1 << (L - 1 - pos[tuple(sorted(t))])

    def chi(a, b, c):  # (mask of the sorted triple's bit, 1 if the permutation is odd)
        return bit((a, b, c)), _perm_parity((a, b, c))

    bad4 = []
    for a, b, c, d in combinations(range(n), 4):
        bits = [bit(t) for t in ((a, b, c), (a, b, d), (a, c, d), (b, c, d))]
        mask = sum(bits)
        bad4.append((mask, {bits[1] | bits[3], bits[0] | bits[2]}))  # +-+- and -+-+
    gp = []
    for five in combinations(range(n), 5):
        for a in five:
            b, c, d, e = [x for x in five if x != a]
            terms = []
            for (x1, x2, x3), (y1, y2, y3), minus in (
                ((a, b, c), (a, d, e), 0),
                ((a, b, d), (a, c, e), 1),
                ((a, b, e), (a, c, d), 0),
            ):
                m1, f1 = chi(x1, x2, x3)
                m2, f2 = chi(y1, y2, y3)
                terms.append((m1, m2, f1 ^ f2 ^ minus))
            gp.append(terms)
    return L, bad4, gp


def naive_strata(n):
    """Every code in 0 .. 2^C(n,3)-1 that passes the naive check, ascending."""
    L, bad4, gp = naive_relations(n)
    out = []
    for code in range(1 << L):
        ok = True
        for mask, bad in bad4:
            if code & mask in bad:
                ok = False
                break
        if not ok:
            continue
        for (a1, a2, f1), (b1, b2, f2), (c1, c2, f3) in gp:
            t1 = (((code & a1) != 0) ^ ((code & a2) != 0)) ^ f1
            t2 = (((code & b1) != 0) ^ ((code & b2) != 0)) ^ f2
            t3 = (((code & c1) != 0) ^ ((code & c2) != 0)) ^ f3
            if t1 == t2 == t3:
                ok = False
                break
        if ok:
            out.append(code)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n-max", type=int, default=6, choices=range(3, 7))
    p.add_argument("--repeat", type=int, default=1, help="best of this many runs of each")
    args = p.parse_args(argv)

    from service.store.build import build_store
    from service.store.read import open_store

    from service.core.strata import enumerate as core_enum

    build_times, naive_times, enum_times = [], [], []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "bench.sqlite"
            t0 = time.perf_counter()
            info = build_store(path, n_max=args.n_max, mode="exact")
            build_times.append(time.perf_counter() - t0)
            with open_store(path) as store:
                built = {n: store.load(n).codes.tolist() for n in store.n_values()}
        core_enum._strata.cache_clear()
        t0 = time.perf_counter()
        fast = {n: core_enum.enumerate_strata(n).tolist() for n in range(3, args.n_max + 1)}
        enum_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        naive = {n: naive_strata(n) for n in range(3, args.n_max + 1)}
        naive_times.append(time.perf_counter() - t0)
        if naive != built or fast != built:
            diff = [n for n in built if naive[n] != built[n]]
            print(f"naive enumeration disagrees with the build for n = {diff}", file=sys.stderr)
            return 1

    tb, tn, te = min(build_times), min(naive_times), min(enum_times)
    counts = ", ".join(f"n={n}: {len(c)}" for n, c in naive.items())
    t = info["timings"]
    print(f"strata (both agree): {counts}")
    print(
        f"full build n<={args.n_max} (witnesses, states, verification, write, re-verify): {tb:8.2f} s"
        f"   [compute {t['compute']:.2f} s, write {t['write']:.2f} s, verify store {t['verify_store']:.2f} s]"
    )
    print(f"naive enumeration n<={args.n_max} (2^C(n,3) sign vectors, strata only):     {tn:8.2f} s")
    print(f"core enumeration n<={args.n_max} (strata only, one point at a time):          {te:8.2f} s")
    print(f"ratio naive enumeration / full build:       {tn / tb:8.2f}x")
    print(f"ratio naive enumeration / core enumeration: {tn / te:8.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
