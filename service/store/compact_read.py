"""Reading the compact layout (n = 7): per-orbit witnesses plus numpy arrays.

A compact n stores no row per stratum or adjacency: ``orbit_witnesses`` holds one integer
witness per S_n orbit, ``wall_witnesses`` one per orbit of walls, and ``arrays`` the codes, the
edges and the group elements that transport them (see ``service.store.models``).
:class:`CompactReads` is the part of :class:`~service.store.read.StoreReader` that answers for
such an n from the arrays, exactly as the row layout answers for the other n.
"""

from __future__ import annotations

import warnings

import numpy as np
from sqlalchemy import text

from service.core.strata.model import Stratification, Transported
from service.core.geometry.signs import triples

from .content import sign_strings
from .errors import StoreUnavailable

__all__ = ["CompactReads"]


class CompactReads:
    """Loads and lookups of compactly stored n (a mixin of StoreReader: uses its ``_info``,
    ``_connect`` and ``load``)."""

    def _load_compact(self, n: int) -> Stratification:
        info = self._info
        arrays = self._compact_arrays(n)
        with self._connect() as conn:
            orbits = conn.execute(
                text("SELECT witness FROM orbit_witnesses WHERE n = :n ORDER BY orbit"), {"n": n}
            ).all()
            walls = conn.execute(
                text("SELECT witness FROM wall_witnesses WHERE n = :n ORDER BY wall"), {"n": n}
            ).all()
        try:
            # int64 already (codes, state labels): read-only views of the stored bytes, no copy
            codes = arrays["codes"].astype(np.int64, copy=False)
            perm = arrays["witness_perm"]
            edge_a = arrays["edge_a"].astype(np.int64)
            states = {k.split(":", 1)[1]: v.astype(np.int64, copy=False) for k, v in arrays.items() if k.startswith("state:")}
            strat = Stratification(
                n=n,
                mode=info["parameters"]["mode"],
                codes=codes,
                witnesses=Transported(_points([r[0] for r in orbits], n), arrays["witness_orbit"], perm),
                edge_a=edge_a,
                edge_b=arrays["edge_b"].astype(np.int64),
                edge_triple=arrays["edge_triple"].astype(np.int64),
                edge_middle=arrays["edge_middle"].astype(np.int64),
                edge_witness=Transported(_points([r[0] for r in walls], n), arrays["edge_wall"], perm[edge_a]),
                states=states,
                timings=dict(info.get("timings", {}).get("core", {}).get(str(n), {})),
                extra=dict(info.get("extra", {}).get(str(n), {})),
                distances=arrays.get("orbit_distances"),  # None in stores built before it
            )
            table = strat.distances
            if table is not None and (table.dtype != np.uint8 or table.shape != (len(orbits), (codes.size + 3) // 4)):
                raise ValueError(f"orbit_distances has shape {table.shape}, not one row of "
                                 f"{(codes.size + 3) // 4} bytes for each of the {len(orbits)} orbits")
        except (KeyError, ValueError, IndexError) as exc:
            raise StoreUnavailable(f"the compact arrays of n={n} are incomplete ({exc})", "incomplete") from None
        return strat

    def _compact_arrays(self, n: int) -> dict[str, np.ndarray]:
        """The ``arrays`` rows of n by name (read once per reader)."""
        cache = self.__dict__.setdefault("_arrays", {})
        if n not in cache:
            arrays = {}
            with self._connect() as conn:
                result = conn.exec_driver_sql(
                    "SELECT name, dtype, shape, data FROM arrays WHERE n = %d ORDER BY idx" % int(n)
                )
                try:
                    for name, dt, shape, data in result.cursor.fetchall():
                        arrays[name] = _array(dt, shape, data)
                finally:
                    result.close()
            cache[n] = arrays
        return cache[n]

    def _compact_stratum(self, n: int, code: int) -> dict | None:
        s = self.load(n)
        i = s.index_of(int(code))
        if i < 0:
            return None
        states = {k: {r["label"]: r for r in self.states(n, k)} for k in s.states}
        return {
            "n": n,
            "code": int(code),
            "signs": sign_strings(s.codes[[i]], n)[0],
            "minus_count": int(code).bit_count(),
            "degree": int(np.count_nonzero(s.edge_a == i) + np.count_nonzero(s.edge_b == i)),
            "witness": s.witnesses[i].tolist(),
            "states": {
                k: {x: states[k][int(s.states[k][i])][x] for x in ("id", "label", "label_signs", "size")}
                for k in s.states
            },
        }

    def _compact_neighbours(self, n: int, code: int) -> list[dict]:
        s = self.load(n)
        i = s.index_of(int(code))
        if i < 0:
            return []
        T = triples(n)
        edges = np.concatenate([np.flatnonzero(s.edge_a == i), np.flatnonzero(s.edge_b == i)])
        other = np.where(s.edge_a[edges] == i, s.edge_b[edges], s.edge_a[edges])
        out = []
        for e, j in sorted(zip(edges.tolist(), other.tolist()), key=lambda x: int(s.codes[x[1]])):
            pos = int(s.edge_triple[e])
            out.append({
                "code": int(s.codes[j]),
                "signs": sign_strings(s.codes[[j]], n)[0],
                "triple": tuple(x + 1 for x in T[pos]),
                "triple_pos": pos,
                "middle": int(s.edge_middle[e]) + 1,
                "witness": s.edge_witness[e].tolist(),
            })
        return out


def _array(dtype: str, shape: str, data) -> np.ndarray:
    """One stored numpy array (read-only view of the row's bytes)."""
    dims = tuple(int(x) for x in shape.split(",")) if shape else ()
    return np.frombuffer(bytes(data), dtype=np.dtype(dtype)).reshape(dims)


_BRACKETS = str.maketrans("[]", "  ")


def _points(texts: list[str], n: int) -> np.ndarray:
    """Stored witnesses (JSON ``[[x,y],...]`` of integers) as one (S, n, 2) int64 array."""
    if not texts:
        return np.zeros((0, n, 2), dtype=np.int64)
    flat = ",".join(texts).translate(_BRACKETS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a malformed number is an error, not a short read
        try:
            values = np.fromstring(flat, dtype=np.int64, sep=",")
        except (DeprecationWarning, ValueError):
            values = None
    if values is None or values.shape[0] != len(texts) * n * 2:
        raise StoreUnavailable(f"a stored witness of n={n} is not {n} integer points", "incomplete")
    return values.reshape(len(texts), n, 2)
