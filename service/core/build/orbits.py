"""The stratification of n points held by its S_n orbits (n = 8: 6405 orbits for 257,847,120
strata), with every orbit's witness and certified flips, and its exact re-verification.

``build_orbit_stratification(n)`` lists the orbits (``service.core.strata.orbits``: complete by
two independent counts of the strata), grows integer witnesses for them
(``service.core.strata.orbitwitness``) and certifies or refutes every flip of every
representative (``service.core.strata.orbitflips``), which also realises the orbits growing
missed. A stratum is then any relabelling of a representative, and its walls the relabelled
walls of the representative: no table of all strata is needed.

>>> s = build_orbit_stratification(6)
>>> s.n_orbits, s.n_strata, s.n_adjacencies, s.degree_set()
(20, 11904, 36000, [5, 6, 7, 9, 10])
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from math import comb, factorial

import numpy as np

from ..errors import InvalidInput, WitnessError
from ..geometry.chirotope import valid_mask
from ..geometry.orientation import integer_signs
from ..geometry.signs import decode_many, encode_many, triples
from ..strata.enumerate import extend_codes, relations_hold
from ..strata.orbitflips import certify_flips
from ..strata.orbits import orbits
from ..strata.orbitwitness import grow_pools
from ..strata.relabel import sn_canonical

__all__ = ["OrbitStratification", "build_orbit_stratification", "verify_orbit_stratification", "ORBIT_ARRAYS"]

#: the stored arrays of an orbit stratification and their dtypes, in canonical order
ORBIT_ARRAYS = {
    "labels": "<i8",
    "stabiliser": "<i4",
    "witness": "<i8",
    "flip_orbit": "<i4",
    "flip_pos": "i1",
    "flip_target": "<i4",
    "flip_perm": "i1",
    "flip_wall": "<i8",
    "flip_middle": "i1",
}


@dataclass
class OrbitStratification:
    """Orbits (by their lowest members) with witnesses, and each representative's certified flips."""

    n: int
    labels: np.ndarray  # (O,) int64 ascending
    stabiliser: np.ndarray  # (O,) order in S_n
    witness: np.ndarray  # (O, n, 2) int64: realises labels[o] exactly
    flip_orbit: np.ndarray  # (F,) sorted
    flip_pos: np.ndarray  # (F,)
    flip_target: np.ndarray  # (F,) orbit of the flipped representative
    flip_perm: np.ndarray  # (F, n): act(perm, flipped) == labels[target]
    flip_wall: np.ndarray  # (F, n, 2) int64 wall witness in the representative's labelling
    flip_middle: np.ndarray  # (F,)
    count_by_extension: int
    refuted: int = 0
    timings: dict = field(default_factory=dict)

    @property
    def n_orbits(self) -> int:
        return int(self.labels.size)

    @property
    def sizes(self) -> np.ndarray:
        return factorial(self.n) // np.asarray(self.stabiliser, dtype=np.int64)

    @property
    def n_strata(self) -> int:
        return int(self.sizes.sum())

    @property
    def degree(self) -> np.ndarray:
        """(O,) degree of each representative (every member of an orbit has it)."""
        return np.bincount(self.flip_orbit, minlength=self.n_orbits)

    @property
    def n_adjacencies(self) -> int:
        return int((self.sizes * self.degree).sum()) // 2

    def degree_set(self) -> list[int]:
        return sorted(set(self.degree.tolist()))

    def degree_counts(self) -> dict[int, int]:
        """degree -> number of strata with it."""
        out: dict[int, int] = {}
        for d, s in zip(self.degree.tolist(), self.sizes.tolist()):
            out[d] = out.get(d, 0) + s
        return dict(sorted(out.items()))

    def flips_of(self, orbit: int) -> slice:
        lo, hi = np.searchsorted(self.flip_orbit, [orbit, orbit + 1])
        return slice(int(lo), int(hi))

    def arrays(self) -> list[tuple[str, np.ndarray]]:
        """(name, array in its stored dtype), in ``ORBIT_ARRAYS`` order."""
        out = []
        for name, dt in ORBIT_ARRAYS.items():
            a = np.asarray(getattr(self, name))
            b = np.ascontiguousarray(a.astype(dt))
            if not np.array_equal(a, b):
                raise ValueError(f"n={self.n}: {name} does not fit {dt}")
            out.append((name, b))
        return out

    @classmethod
    def from_arrays(cls, n: int, arrays: dict[str, np.ndarray], count_by_extension: int, refuted: int = 0):
        missing = [k for k in ORBIT_ARRAYS if k not in arrays]
        if missing:
            raise ValueError(f"n={n}: the orbit arrays lack {', '.join(missing)}")
        cols = {k: np.asarray(arrays[k]).astype(np.int64) for k in ORBIT_ARRAYS}
        return cls(n, count_by_extension=int(count_by_extension), refuted=int(refuted), **cols)


def build_orbit_stratification(n: int, pool_size: int = 4, progress=None) -> OrbitStratification:
    """List, realise and flip every S_n orbit of n points (4 <= n <= 8), then re-verify it all."""
    if not 4 <= n <= 8:
        raise InvalidInput(f"orbit stratifications are built for 4 <= n <= 8; got n={n}")
    timings: dict[str, float] = {}
    tick = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal tick
        now = time.perf_counter()
        timings[name] = round(now - tick, 3)
        tick = now

    orb = orbits(n)
    lap("orbits")
    pools, missing = grow_pools(n, pool_size)
    timings["grown_orbits"] = len(pools)
    lap("grow witnesses")
    flips, pools = certify_flips(n, pools, progress)
    lap("flips")
    witness = np.stack([pools[o][0] for o in range(orb.n_orbits)])
    s = OrbitStratification(
        n, orb.labels, orb.stabiliser, witness, flips.orbit, flips.pos, flips.target,
        flips.perm.astype(np.int64), flips.wall, flips.middle.astype(np.int64), orb.count_by_extension,
        flips.refuted, timings,
    )
    verify_orbit_stratification(s)
    lap("verify")
    return s


def verify_orbit_stratification(s: OrbitStratification, complete: bool = True) -> None:
    """WitnessError unless every fact of ``s`` re-checks exactly:

    - labels ascending, each its own S_n label with the stated stabiliser, each passing the
      relations and realised exactly by its integer witness;
    - the orbit sizes n!/|stabiliser| sum to the strata counted by extending n - 1, and (with
      ``complete``) the labels are exactly those of the extensions of n - 1's orbits;
    - every flip's wall witness has exactly its sign 0 and the others as the representative's,
      its middle point between the other two, its relabelling carries the flipped vector to the
      target's label; every flip passing the relations is listed, each once.
    """
    n, T = s.n, comb(s.n, 3)
    labels = np.asarray(s.labels, dtype=np.int64)
    if labels.size == 0 or not (np.diff(labels) > 0).all():
        raise WitnessError(f"n={n}: orbit labels are empty or not strictly ascending")
    signs = decode_many(labels, n)
    lab, _, stab = sn_canonical(signs, n)
    if not np.array_equal(lab, labels):
        raise WitnessError(f"n={n}: a stored label is not the lowest member of its orbit")
    if not np.array_equal(stab, s.stabiliser):
        raise WitnessError(f"n={n}: a stored stabiliser order is wrong")
    if not relations_hold(labels, n).all():
        raise WitnessError(f"n={n}: an orbit label breaks a 4- or 5-point relation")
    if not np.array_equal(encode_many(integer_signs(np.asarray(s.witness))), labels) or int(np.abs(s.witness).max()) >= 2**31:
        raise WitnessError(f"n={n}: an orbit witness does not realise its label")
    if s.n_strata != s.count_by_extension:
        raise WitnessError(f"n={n}: the orbits hold {s.n_strata} strata, the extension count is {s.count_by_extension}")
    if complete:
        prev = orbits(n - 1)
        if sum(prev.sizes * np.bincount(prev.index(extend_codes(prev.labels, n) >> comb(n - 1, 2)),
                                        minlength=prev.n_orbits)) != s.count_by_extension:
            raise WitnessError(f"n={n}: the extension count does not re-count")
        ext = extend_codes(prev.labels, n)
        if not np.array_equal(np.unique(sn_canonical(decode_many(ext, n), n)[0]), labels):
            raise WitnessError(f"n={n}: the labels are not those of the extensions of n - 1")
    _verify_flips(s, signs, T)


def _verify_flips(s: OrbitStratification, signs: np.ndarray, T: int) -> None:
    n = s.n
    fo, fp, ft = (np.asarray(x, dtype=np.int64) for x in (s.flip_orbit, s.flip_pos, s.flip_target))
    key = fo * T + fp
    if key.size and not (np.diff(key) > 0).all():
        raise WitnessError(f"n={n}: flips are not sorted by (orbit, position) or repeat")
    # every flip whose flipped vector and wall pass the relations, and nothing else
    ao, ap = np.divmod(np.arange(s.n_orbits * T), T)
    flipped = s.labels[ao] ^ (np.int64(1) << (T - 1 - ap))
    walls = signs[ao].copy()
    walls[np.arange(ao.size), ap] = 0
    want = relations_hold(flipped, n) & valid_mask(walls, n)
    if not np.array_equal(np.flatnonzero(want), key):
        raise WitnessError(f"n={n}: the flips listed are not every flip the relations allow")
    wall = np.asarray(s.flip_wall, dtype=np.int64)
    if wall.size and int(np.abs(wall).max()) >= 2**30:
        raise WitnessError(f"n={n}: a wall witness has a coordinate of 2**30 or more")
    if not (integer_signs(wall) == walls[key]).all():
        raise WitnessError(f"n={n}: a wall witness does not have exactly its signs")
    tri = np.asarray(triples(n), dtype=np.int64)[fp]
    mid = np.asarray(s.flip_middle, dtype=np.int64)
    is_mid = tri == mid[:, None]
    if not is_mid.any(axis=1).all():
        raise WitnessError(f"n={n}: a flip's middle point is not in its triple")
    others = np.sort(np.where(is_mid, -1, tri), axis=1)[:, 1:]
    rows = np.arange(len(fo))
    pm, p0, p1 = wall[rows, mid], wall[rows, others[:, 0]], wall[rows, others[:, 1]]
    if not (((p0 - pm) * (p1 - pm)).sum(axis=1) < 0).all():
        raise WitnessError(f"n={n}: a flip's middle point is not between the other two")
    # act(perm, flipped)[t] = flipped[src[t]] * sgn[t], with src/sgn of each relabelling
    perm = np.asarray(s.flip_perm, dtype=np.int64)
    if not (np.sort(perm, axis=1) == np.arange(n)).all():
        raise WitnessError(f"n={n}: a flip's relabelling is no permutation")
    fsigns = decode_many(flipped[key], n)
    tri_all = np.asarray(triples(n), dtype=np.int64)
    img = perm[:, tri_all]  # (F, T, 3)
    a, b, c = img[..., 0], img[..., 1], img[..., 2]
    inv = (a > b).astype(np.int8) + (a > c) + (b > c)
    sgn = (1 - 2 * (inv % 2)).astype(np.int8)
    srt = np.sort(img, axis=-1)
    lookup = np.zeros((n, n, n), dtype=np.int64)
    lookup[tri_all[:, 0], tri_all[:, 1], tri_all[:, 2]] = np.arange(T)
    src = lookup[srt[..., 0], srt[..., 1], srt[..., 2]]
    got = np.take_along_axis(fsigns, src, axis=1) * sgn
    if not np.array_equal(encode_many(got), s.labels[ft]):
        raise WitnessError(f"n={n}: a flip's relabelling does not carry it to its target's label")
