"""Certified flips of every S_n orbit representative, and the orbits reached only across walls.

A flip of the representative r at sign position t is the stratum r' that differs from r in that
sign alone. It is *refuted* when r' or the wall between them (t's sign 0, every other as in r)
breaks a 4-point or Grassmann-Pluecker relation: no configuration can have it. Otherwise it is
*certified* by an integer wall witness (``service.core.strata.witness.find_wall``, searched from
r's realisations and then from r''s, relabelled), recorded with r''s orbit and the relabelling
``perm`` with ``act(perm, r') == label(orbit')``. Pushing the wall's middle point off the line
to the other side realises r' exactly, which gives witnesses to orbits that growing missed.

Every flip of every orbit must be certified or refuted (:class:`WitnessError` otherwise): with
the walls of one orbit relabelled to all its members, that is every adjacency of the strata.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb, gcd

import numpy as np

from ..errors import WitnessError
from ..geometry.chirotope import valid_mask
from ..geometry.orientation import integer_signs
from ..geometry.signs import decode_many, encode_many, triples
from .enumerate import relations_hold
from .orbits import orbits
from .relabel import sn_canonical
from .witness import find_wall, middle_point

__all__ = ["OrbitFlips", "certify_flips", "cross_wall", "shrink", "flips_near_sigma"]


@dataclass
class OrbitFlips:
    """The certified flips of every orbit representative, sorted by (orbit, pos)."""

    n: int
    orbit: np.ndarray  # (F,) orbit number of the representative flipped
    pos: np.ndarray  # (F,) sign position flipped
    target: np.ndarray  # (F,) orbit number of the flipped stratum
    perm: np.ndarray  # (F, n) int8: act(perm, flipped) == label(target)
    wall: np.ndarray  # (F, n, 2) int64 wall witness, in the representative's labelling
    middle: np.ndarray  # (F,) int8: the point of the triple between the other two
    refuted: int  # flips refused by a relation

    def degrees(self, n_orbits: int) -> np.ndarray:
        return np.bincount(self.orbit, minlength=n_orbits)


def cross_wall(wall: np.ndarray, pos: int, n: int, sign: int) -> np.ndarray:
    """An integer configuration with the wall's signs and ``sign`` at ``pos``: the wall scaled
    by 2^k with one point of the triple (the middle one first) moved by the shortest lattice
    step normal to the line through the other two, k as small as works (exact Python integers throughout; every
    coordinate of the answer below 2**31)."""
    tri = triples(n)[pos]
    m0 = middle_point(wall, tri)
    expect = integer_signs(wall[None])[0]
    keep = np.arange(len(expect)) != pos
    base = np.asarray(wall).astype(object)
    for k in range(0, 40):
        for m in (m0, *[x for x in tri if x != m0]):
            u, v = [x for x in tri if x != m]
            d = base[v] - base[u]
            g = gcd(int(d[0]), int(d[1])) or 1
            normal = np.asarray([-d[1] // g, d[0] // g], dtype=object)  # the shortest lattice step off the line
            for step in (normal, -normal):
                q = base * (1 << k)
                q[m] = q[m] + step
                s = integer_signs(q[None])[0]
                if s[pos] == sign and (s[keep] == expect[keep]).all():
                    q = _reduce_object(q)
                    if max(abs(int(x)) for x in q.ravel()) < 2**31:
                        return q.astype(np.int64)
    raise WitnessError(f"n={n}: a wall could not be crossed at position {pos}")


def shrink(x: np.ndarray) -> np.ndarray:
    """A realisation of the same stratum with small coordinates: ``x`` divided by the largest
    power of two for which rounding keeps every sign (re-checked exactly), else ``x``."""
    want = integer_signs(x[None])[0]
    top = int(np.abs(x).max()).bit_length()
    for j in range(top, 0, -1):
        y = np.rint(np.asarray(x, dtype=np.float64) / (1 << j)).astype(np.int64)
        if (integer_signs(y[None])[0] == want).all():
            return y
    return np.asarray(x, dtype=np.int64)


def _reduce_object(q: np.ndarray) -> np.ndarray:
    g = 0
    for x in q.ravel().tolist():
        g = gcd(g, abs(int(x)))
    return q // g if g > 1 else q


def _walls_from(pool: np.ndarray, target: np.ndarray, pos: int, n: int) -> np.ndarray | None:
    return find_wall(pool, target, pos, n) if pool is not None and len(pool) else None


def certify_flips(n: int, pools: dict[int, np.ndarray], progress=None) -> tuple[OrbitFlips, dict[int, np.ndarray]]:
    """(flips, pools): every flip of every orbit certified or refuted, and ``pools`` (orbit ->
    realisations of its representative) completed with the orbits first reached across a wall.

    Orbits without realisations are flipped into from their neighbours until none is left or
    no certified flip reaches them (WitnessError: the orbit list would be unproven)."""
    orb = orbits(n)
    T = comb(n, 3)
    labels = orb.labels
    signs = decode_many(labels, n)
    bits = np.int64(1) << np.arange(T - 1, -1, -1, dtype=np.int64)
    # every candidate flip: (orbit, pos) with the flipped vector and its wall passing the relations
    fo, fp = np.divmod(np.arange(labels.size * T), T)
    flipped = labels[fo] ^ bits[fp]
    walls = signs[fo].copy()
    walls[np.arange(fo.size), fp] = 0
    ok_wall = valid_mask(walls, n)
    ok_flip = relations_hold(flipped, n)
    refuted = int((ok_flip & ~ok_wall).sum())
    keep = ok_flip & ok_wall
    fo, fp, flipped, walls = fo[keep], fp[keep], flipped[keep], walls[keep]
    lab, perm, _ = sn_canonical(decode_many(flipped, n), n)
    target = orb.index(lab)
    pools = dict(pools)
    wall_w = np.zeros((fo.size, n, 2), dtype=np.int64)
    found = np.zeros(fo.size, dtype=bool)
    inv = np.argsort(perm, axis=1)
    for rnd in range(n * n):
        todo = np.flatnonzero(~found & np.isin(fo, list(pools)))
        new = 0
        for e in todo.tolist():
            w = _walls_from(pools.get(int(fo[e])), walls[e], int(fp[e]), n)
            if w is None and int(target[e]) in pools:
                # the flipped stratum's realisations: its representative's, relabelled back
                other = np.take_along_axis(pools[int(target[e])], inv[e][None, :, None], axis=1)
                w = _walls_from(other, walls[e], int(fp[e]), n)
            if w is None:
                continue
            wall_w[e], found[e] = w, True
            t = int(target[e])
            if t not in pools:
                x = shrink(cross_wall(w, int(fp[e]), n, -int(signs[fo[e], fp[e]])))
                pools[t] = x[perm[e]][None]
                new += 1
            if progress:
                progress("orbit walls", int(found.sum()), int(fo.size))
        if not new:
            break
    missing = np.setdiff1d(np.arange(labels.size), np.asarray(sorted(pools), dtype=np.int64))
    if missing.size:
        raise WitnessError(f"n={n}: no realisation reached orbits {missing[:10].tolist()} ({missing.size} in all)")
    if not found.all():
        e = int(np.flatnonzero(~found)[0])
        raise WitnessError(
            f"n={n}: {int((~found).sum())} flips are neither certified nor refuted "
            f"(first: orbit {int(fo[e])} at position {int(fp[e])})"
        )
    mid = np.asarray([middle_point(w, triples(n)[int(p)]) for w, p in zip(wall_w, fp)], dtype=np.int8)
    out = OrbitFlips(n, fo, fp, target, perm.astype(np.int8), wall_w, mid, refuted)
    return out, pools


def flips_near_sigma(n: int, k: int, pool_size: int = 4) -> tuple[np.ndarray, dict[int, np.ndarray], OrbitFlips, int]:
    """(labels, pools, flips, unsure): the S_n orbits within ``k`` certified flips of sigma*
    (all ``+``: points on a parabola), found without the orbit list of n, each with realisations
    of its representative, and the certified flips of the orbits within k - 1 (``orbit`` and
    ``target`` index ``labels``). ``unsure`` counts flips neither certified nor refuted.

    Small enough for a test at n = 8 (a certified part of the whole); with k large it closes the
    orbits under flips, which at n <= 7 reaches every orbit (the flip graph is connected)."""
    T = comb(n, 3)
    rng = np.random.default_rng(0)
    xs = [np.arange(n)] + [np.sort(rng.choice(np.arange(-40, 41), n, replace=False)) for _ in range(pool_size - 1)]
    pools: dict[int, np.ndarray] = {0: np.stack([np.stack([x, x * x], axis=1) for x in xs]).astype(np.int64)}
    order = [0]
    frontier = [0]
    rows: list[tuple] = []
    unsure = 0
    for _level in range(k):
        nxt = []
        for label in frontier:
            signs = decode_many(np.asarray([label], dtype=np.int64), n)[0]
            for pos in range(T):
                flipped = label ^ (1 << (T - 1 - pos))
                wall = signs.copy()
                wall[pos] = 0
                if not (relations_hold(np.asarray([flipped], dtype=np.int64), n)[0] and valid_mask(wall[None], n)[0]):
                    continue
                w = find_wall(pools[label], wall, pos, n)
                if w is None:
                    unsure += 1
                    continue
                x = shrink(cross_wall(w, pos, n, -int(signs[pos])))
                lab, perm, _ = sn_canonical(integer_signs(x[None]), n)
                t = int(lab[0])
                if t not in pools:
                    pools[t] = x[perm[0]][None]
                    order.append(t)
                    nxt.append(t)
                rows.append((label, pos, t, perm[0], w, middle_point(w, triples(n)[pos])))
        frontier = nxt
    labels = np.asarray(sorted(order), dtype=np.int64)
    idx = {int(v): i for i, v in enumerate(labels.tolist())}
    rows.sort(key=lambda r: (idx[r[0]], r[1]))
    flips = OrbitFlips(
        n,
        np.asarray([idx[r[0]] for r in rows], dtype=np.int64),
        np.asarray([r[1] for r in rows], dtype=np.int64),
        np.asarray([idx[r[2]] for r in rows], dtype=np.int64),
        np.asarray([r[3] for r in rows], dtype=np.int8).reshape(-1, n),
        np.asarray([r[4] for r in rows], dtype=np.int64).reshape(-1, n, 2),
        np.asarray([r[5] for r in rows], dtype=np.int8),
        0,
    )
    return labels, {idx[t]: p for t, p in pools.items()}, flips, unsure
