"""Classification of configurations: exact signs, stratum, states; batches and arrays."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..core.chirotope import find_violation
from ..core.errors import (
    ClothstrataError,
    CoincidentPoints,
    InvalidInput,
)
from ..core.graph import NotAStratum
from ..core.mesh import project
from ..core.orientation import coincident_pairs, near_walls, orientation_signs
from ..core.signs import (
    MAX_CODE_N,
    encode,
    encode_many,
    to_string,
    triples,
)
from ..core.symmetry import sn_label
from .base import PayloadTooLarge, ServiceBase

__all__ = ["ClassifyOps"]


class ClassifyOps(ServiceBase):
    def _points(self, points, normal=None) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64) if not isinstance(points, np.ndarray) else points
        if p.ndim != 2 or p.shape[1] not in (2, 3):
            raise InvalidInput(f"points must be a list of [x, y] or [x, y, z]; got shape {list(p.shape)}")
        if p.shape[0] > self.limits.max_points:
            raise PayloadTooLarge(
                f"a configuration has at most {self.limits.max_points} points; got {p.shape[0]}"
            )
        if p.shape[0] < 3:
            raise InvalidInput(f"a configuration needs at least 3 points; got {p.shape[0]}")
        q = project(p, normal)
        pairs = coincident_pairs(q)
        if pairs:
            named = [(a + 1, b + 1) for a, b in pairs]
            raise CoincidentPoints(
                "coincident points: "
                + ", ".join(f"p{a} = p{b}" for a, b in named)
                + (" (after projection onto the table plane)" if p.shape[1] == 3 else ""),
                named,
            )
        return q

    def classify(self, points, tolerance: float = 0.0, normal=None) -> dict:
        """The sign vector of a configuration, its stratum and states (see the API docs)."""
        if not (isinstance(tolerance, (int, float)) and np.isfinite(tolerance) and tolerance >= 0):
            raise InvalidInput("tolerance must be a finite number >= 0")
        q = self._points(points, normal)
        n = q.shape[0]
        s = orientation_signs(q)
        degenerate = (s == 0) | (near_walls(q, tolerance) if tolerance > 0 else False)
        tri = triples(n)
        out: dict[str, Any] = {
            "n": n,
            "signs": to_string(s),
            "degenerate": [[a + 1 for a in tri[t]] for t in np.nonzero(degenerate)[0].tolist()],
            "stored": n in self.atlases,
            "stratum": None,
            "consistent": [],
            "consistent_count": 0,
            "states": {},
            "valid": None,
            "note": None,
        }
        if n not in self.atlases or degenerate.any():
            out["valid"] = find_violation(s) is None if n <= 12 else None
        else:
            out["valid"] = True  # a realised uniform vector: checked below against the store
        if n not in self.atlases:
            if n <= MAX_CODE_N and not degenerate.any():
                out["states"] = {"sn": to_string(sn_label(s))}
            out["note"] = f"no stored stratum exists for n={n}: the store holds {self._held()}"
            return out
        atlas = self.atlases[n]
        if not degenerate.any():
            index = atlas.strat.index_of(encode(s))
            if index < 0:  # a realised uniform vector is always a stratum of a complete store
                raise NotAStratum(f"{out['signs']} is missing from the store for n={n}")
            out["stratum"] = self._stratum_body(atlas, index)
            out["consistent"] = [out["signs"]]
            out["consistent_count"] = 1
            out["states"] = out["stratum"]["states"]
            return out
        found = atlas.consistent(s, degenerate)
        out["consistent_count"] = int(found.size)
        out["consistent"] = [self._signs(c, n) for c in atlas.codes[found[: self.limits.max_consistent]]]
        for kind, labels in atlas.strat.states.items():
            uniq = np.unique(np.asarray(labels)[found])
            if uniq.size == 1:
                out["states"][kind] = self._signs(uniq[0], n)
        out["note"] = (
            f"{len(out['degenerate'])} triple(s) lie on a wall"
            + (f" or within {tolerance} of one" if tolerance > 0 else "")
            + "; "
            f"{found.size} stored strata resolve them"
            + (f" (the first {self.limits.max_consistent} listed)" if found.size > self.limits.max_consistent else "")
            + "; states listed are those all of them share"
        )
        return out

    def classify_many(self, configurations: Sequence, tolerance: float = 0.0, normal=None) -> list[dict]:
        """:meth:`classify` for each configuration; errors name the configuration's index."""
        if len(configurations) > self.limits.max_configurations:
            raise PayloadTooLarge(
                f"a batch has at most {self.limits.max_configurations} configurations; got {len(configurations)}"
            )
        out = []
        for i, pts in enumerate(configurations):
            try:
                out.append(self.classify(pts, tolerance, normal))
            except ClothstrataError as exc:
                exc.args = (f"configurations[{i}]: {exc.args[0]}",) + exc.args[1:]
                raise
        return out

    def classify_array(self, points: np.ndarray) -> dict[str, np.ndarray]:
        """Vectorised exact classification of a (B, n, 2) array, for notebooks and benchmarks.

        Returns ``signs`` (B, C(n,3)) int8, ``index`` (B,) stratum indices (-1 where some sign
        is 0) and, per state kind, (B,) label codes (-1 likewise). No coincidence check.
        """
        p = np.asarray(points)
        if p.ndim != 3 or p.shape[-1] != 2:
            raise InvalidInput(f"points must have shape (B, n, 2); got {list(p.shape)}")
        atlas = self.atlas(p.shape[1])
        s = orientation_signs(p)
        wall = (s == 0).any(axis=1)
        index = atlas.indices_of(encode_many(s))
        index[wall] = -1
        out = {"signs": s, "index": index}
        for kind, labels in atlas.strat.states.items():
            out[kind] = np.where(index >= 0, np.asarray(labels)[np.maximum(index, 0)], -1)
        return out

