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
from math import comb

import numpy as np

from ..errors import WitnessError
from ..geometry.chirotope import valid_mask
from ..geometry.orientation import integer_signs
from ..geometry.signs import decode_many, encode_many, triples
from .enumerate import relations_hold
from .orbits import orbits
from .relabel import sn_canonical
from .witness import find_wall, middle_point

__all__ = ["OrbitFlips", "certify_flips", "cross_wall"]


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
    by 2^k with its middle point moved by one unit normal to the line (k as small as works)."""
    i, j, k = triples(n)[pos]
    m = middle_point(wall, (i, j, k))
    u, v = [x for x in (i, j, k) if x != m]
    d = wall[v] - wall[u]
    normal = np.asarray([-d[1], d[0]], dtype=np.int64)
    expect = integer_signs(wall[None])[0]
    for scale in (1 << s for s in range(1, 40)):
        for step in (normal, -normal):
            q = wall * scale
            q[m] = q[m] + step
            s = integer_signs(q[None])[0]
            if s[pos] == sign and (np.delete(s, pos) == np.delete(expect, pos)).all():
                return q
    raise WitnessError(f"n={n}: a wall could not be crossed at position {pos}")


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
                x = cross_wall(w, int(fp[e]), n, -int(signs[fo[e], fp[e]]))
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
