"""Classification of configurations: exact signs, stratum, states; batches and arrays."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ..core.chirotope import find_violation
from ..core.errors import (
    ClothstrataError,
    CoincidentPoints,
    InvalidInput,
)
from ..core.frames import check_up, plane_basis, plane_warnings, rows_to_points, to_plane
from ..core.graph import NotAStratum
from ..core.noise import estimate, noise_factors
from ..core.orientation import CCW_ERRBOUND_A, coincident_pairs, near_walls, orientation_signs
from ..core.signs import (
    MAX_CODE_N,
    encode,
    encode_many,
    to_string,
    triples,
)
from ..core.symmetry import sn_label
from .base import NotStored, PayloadTooLarge, ServiceBase
from .deadline import checkpoint

__all__ = ["ClassifyOps"]

_ANSWER_CACHE_MAX = 1 << 17
#: samples drawn when a noise request does not say
DEFAULT_SAMPLES = 10_000


def _shape_groups(configurations: Sequence):
    """(rows, (B, n, d) float64 array) per group of configurations of one shape; configurations
    that are no rectangular array of numbers are left out (:meth:`classify` reports them).
    Integer arrays are left out too: :meth:`classify` keeps them exact beyond 2**53."""
    if isinstance(configurations, np.ndarray):
        if configurations.dtype.kind != "f":
            return
    elif any(isinstance(c, np.ndarray) and c.dtype.kind != "f" for c in configurations):
        return
    try:
        arr = np.asarray(configurations, dtype=np.float64)
        if arr.ndim == 3:
            yield np.arange(arr.shape[0]), arr
            return
    except (ValueError, TypeError):
        pass
    groups: dict[tuple, list[int]] = {}
    for i, c in enumerate(configurations):
        try:
            groups.setdefault((len(c), len(c[0])), []).append(i)
        except (TypeError, IndexError, KeyError):
            continue
    for rows in groups.values():
        try:
            arr = np.asarray([configurations[i] for i in rows], dtype=np.float64)
        except (ValueError, TypeError):
            continue
        if arr.ndim == 3:
            yield np.asarray(rows), arr


#: below this the float filter's products may have underflowed (as in service.core.orientation)
_TINY = 2.0**-400


def _sure_code(q: list, tri: list) -> int | None:
    """The code of one configuration's signs (rows [x, y]) when the float filter decides every
    triple (the same filter and bound as :func:`~service.core.orientation.orientation_signs`,
    in Python floats: for a few points cheaper than numpy's per-call cost), else None (a zero,
    an undecided or an overflowed determinant: the exact path decides)."""
    code = 0
    for i, j, k in tri:
        ax, ay = q[i]
        bx, by = q[j]
        cx, cy = q[k]
        left = (ax - cx) * (by - cy)
        right = (ay - cy) * (bx - cx)
        det = left - right
        detsum = abs(left) + abs(right)
        if not (detsum > _TINY and abs(det) > CCW_ERRBOUND_A * detsum):  # NaN and inf fail too
            return None
        code = 2 * code + (det < 0)
    return code


def _occluded(points) -> list[int]:
    """0-based indices of unknown points: ``None`` rows (lists) or all-NaN rows (float arrays)."""
    if isinstance(points, np.ndarray):
        if points.ndim == 2 and points.dtype.kind == "f":
            return np.nonzero(np.isnan(points).all(axis=1))[0].tolist()
        return []
    try:
        return [i for i, p in enumerate(points) if p is None]
    except TypeError:
        return []


class ClassifyOps(ServiceBase):
    def _points(
        self, points, normal=None, up=None, row_format=None, labels=None, min_points: int = 3
    ) -> tuple[np.ndarray, list[str]]:
        """(table coordinates (n, 2), warnings) of one configuration, checked.

        ``labels`` (1-based) name the rows in errors when they are a subset (the known points).
        """
        p = rows_to_points(points, row_format)
        if p.ndim != 2:
            raise InvalidInput(f"points must be a list of [x, y] or [x, y, z]; got shape {list(p.shape)}")
        if p.shape[0] > self.limits.max_points:
            raise PayloadTooLarge(
                f"a configuration has at most {self.limits.max_points} points; got {p.shape[0]}"
            )
        if p.shape[0] < min_points:
            raise InvalidInput(f"a configuration needs at least 3 points; got {p.shape[0]}")
        q = to_plane(p, up, normal)
        warnings = plane_warnings(p, up, normal)
        if q.shape[0] >= 3:
            pairs = coincident_pairs(q)
        else:  # the known points of an occluded configuration
            pairs = [(0, 1)] if q.shape[0] == 2 and (q[0] == q[1]).all() else []
        if pairs:
            lab = labels if labels is not None else list(range(1, p.shape[0] + 1))
            named = [(lab[a], lab[b]) for a, b in pairs]
            raise CoincidentPoints(
                "coincident points: "
                + ", ".join(f"p{a} = p{b}" for a, b in named)
                + (" (after projection onto the table plane)" if p.shape[1] == 3 else "")
                + "".join(f"; {w}" for w in warnings),
                named,
            )
        return q, warnings

    def classify(
        self,
        points,
        tolerance: float = 0.0,
        normal=None,
        *,
        up: str | None = None,
        row_format: str | None = None,
        noise: Mapping | None = None,
    ) -> dict:
        """The sign vector of a configuration, its stratum and states (see the API docs).

        ``points``: rows [x, y] or [x, y, z] (a list or a numpy array); rows of 4 need
        ``row_format="xyzw"``. 3D points are seen from above along ``up`` (default ``"z"``) or
        along ``normal`` (see :mod:`service.core.frames`). The answer's ``signs`` is a string of
        ``+``/``-``/``0`` in the paper's triple order (:func:`service.core.signs.triples`).
        ``noise`` (``{"sigma", "samples", "seed"}``, see :mod:`service.core.noise`) adds
        ``probabilities``.
        """
        if not (isinstance(tolerance, (int, float)) and np.isfinite(tolerance) and tolerance >= 0):
            raise InvalidInput("tolerance must be a finite number >= 0")
        occluded = _occluded(points)
        if occluded:
            if noise is not None:
                raise InvalidInput(
                    "noise with occluded (null) points is not supported: give every point, or leave out noise"
                )
            return self._classify_occluded(points, occluded, tolerance, normal, up, row_format)
        q, warnings = self._points(points, normal, up, row_format)
        noise_spec = self._noise_spec(noise, q.shape[0]) if noise is not None else None
        out = self._classify_plane(q, warnings, tolerance)
        if noise_spec is not None:
            out["probabilities"] = self._probabilities(q, noise_spec, out)
        return out

    def _classify_answer(self, n: int, signs: str, degenerate: np.ndarray, warnings: list[str], occluded: list[int]) -> dict:
        """The classify answer before the store is consulted: no stratum, nothing consistent yet."""
        tri = triples(n)
        return {
            "n": n,
            "signs": signs,
            "degenerate": [[a + 1 for a in tri[t]] for t in np.nonzero(degenerate)[0].tolist()],
            "stored": n in self.atlases,
            "stratum": None,
            "consistent": [],
            "consistent_count": 0,
            "states": {},
            "possible": {},
            "valid": None,
            "note": None,
            "warnings": warnings,
            "occluded": occluded,
            "probabilities": None,
        }

    def _classify_plane(self, q: np.ndarray, warnings: list[str], tolerance: float) -> dict:
        n = q.shape[0]
        s = orientation_signs(q)
        degenerate = (s == 0) | (near_walls(q, tolerance) if tolerance > 0 else False)
        out = self._classify_answer(n, to_string(s), degenerate, warnings, [])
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
            out["possible"] = {"strata": 1, **{kind: 1 for kind in atlas.strat.states}}
            return out
        found = atlas.consistent(s, degenerate)
        self._summarise(out, atlas, found)
        out["note"] = (
            f"{len(out['degenerate'])} triple(s) lie on a wall"
            + (f" or within {tolerance} of one" if tolerance > 0 else "")
            + "; "
            f"{found.size} stored strata resolve them"
            + (f" (the first {self.limits.max_consistent} listed)" if found.size > self.limits.max_consistent else "")
            + "; states listed are those all of them share"
        )
        return out

    def _classify_occluded(self, points, occluded: list[int], tolerance, normal, up, row_format) -> dict:
        """:meth:`classify` with unknown points: every stored stratum agreeing with the known ones."""
        n = len(points)
        if n > self.limits.max_points:
            raise PayloadTooLarge(f"a configuration has at most {self.limits.max_points} points; got {n}")
        if n < 3:
            raise InvalidInput(f"a configuration needs at least 3 points; got {n}")
        hidden = set(occluded)
        known = [i for i in range(n) if i not in hidden]
        rows = [points[i] for i in known]
        q = np.zeros((n, 2))
        warnings: list[str] = []
        if known:
            qk, warnings = self._points(rows, normal, up, row_format, labels=[i + 1 for i in known], min_points=1)
            q[known] = qk
        tri = triples(n)
        unknown = np.array([bool(hidden.intersection(t)) for t in tri])
        s = np.where(unknown, 0, orientation_signs(q)).astype(np.int8)
        wall = ~unknown & (s == 0)
        if tolerance > 0 and len(known) >= 3:
            wall |= ~unknown & near_walls(q, tolerance)
        chars = np.array(list(to_string(np.where(unknown, 1, s))))
        chars[unknown] = "?"
        names = ", ".join(f"p{i + 1}" for i in occluded)
        out = self._classify_answer(n, "".join(chars.tolist()), wall, warnings, [i + 1 for i in occluded])
        if n not in self.atlases:
            out["note"] = f"{names} occluded, and no stored stratum exists for n={n}: the store holds {self._held()}"
            return out
        atlas = self.atlases[n]
        found = atlas.consistent(s, unknown | wall)
        self._summarise(out, atlas, found)
        out["valid"] = bool(found.size)
        if found.size == atlas.n_strata:
            out["note"] = (
                f"nothing can be said: {names} occluded, and all {found.size} stored strata of n={n} agree with "
                f"the {len(known)} known point(s)"
            )
        else:
            out["note"] = (
                f"{names} occluded: {found.size} of {atlas.n_strata} stored strata agree with the signs of the "
                f"{len(known)} known points"
                + (f" (the first {self.limits.max_consistent} listed)" if found.size > self.limits.max_consistent else "")
                + (f"; {len(out['degenerate'])} known triple(s) on a wall or near one, resolved either way" if wall.any() else "")
                + "; states listed are those all of them share"
            )
        if out["states"] and found.size == atlas.n_strata:
            out["note"] += "; states listed are those all of them share"
        return out

    def _noise_spec(self, noise: Mapping, n: int) -> tuple[np.ndarray, int, int]:
        """(factors, samples, seed) of a noise request, checked."""
        if not isinstance(noise, Mapping) or "sigma" not in noise:
            raise InvalidInput('noise is {"sigma": s | [s_1..s_n] | [[[a, b], [b, d]], ...], "samples": N, "seed": k}')
        extra = set(noise) - {"sigma", "samples", "seed"}
        if extra:
            raise InvalidInput(f"noise takes sigma, samples and seed; got {', '.join(sorted(extra))}")
        samples, seed = noise.get("samples", DEFAULT_SAMPLES), noise.get("seed", 0)
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
            raise InvalidInput(f"noise.samples must be an integer >= 1; got {samples!r}")
        if samples > self.limits.max_samples:
            raise PayloadTooLarge(f"noise.samples is at most {self.limits.max_samples}; got {samples}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InvalidInput(f"noise.seed must be an integer >= 0; got {seed!r}")
        return noise_factors(noise["sigma"], n), int(samples), int(seed)

    def _probabilities(self, q: np.ndarray, spec: tuple[np.ndarray, int, int], out: dict) -> dict:
        """The ``probabilities`` member of a classify answer under noise."""
        n = q.shape[0]
        if n not in self.atlases:
            raise NotStored(f"noise needs the stored strata of n={n}: the store holds {self._held()}")
        atlas = self.atlases[n]
        factors, samples, seed = spec
        est = estimate(q, factors, samples, seed, atlas.strat)
        cap = self.limits.max_consistent
        strata = [
            {"signs": self._signs(atlas.codes[i], n), "p": float(p)} for i, p in zip(est.index[:cap].tolist(), est.p[:cap])
        ]
        reported = out["stratum"]["signs"] if out["stratum"] is not None else None
        p_reported = 0.0
        if reported is not None:
            at = np.nonzero(est.index == atlas.index_of(encode(orientation_signs(q))))[0]
            p_reported = float(est.p[at[0]]) if at.size else 0.0
        return {
            "strata": strata,
            "strata_count": int(est.index.size),
            "states": {
                kind: [{"label": self._signs(c, n), "p": float(p)} for c, p in zip(codes.tolist(), probs)]
                for kind, (codes, probs) in est.states.items()
            },
            "most_likely": strata[0]["signs"] if strata else None,
            "reported": reported,
            "p_wrong": None if reported is None else 1.0 - p_reported,
            "p_reported": None if reported is None else p_reported,
            "wall": est.wall,
            "method": est.method,
            "samples": est.samples,
            "seed": seed,
            "interval": est.interval,
        }

    def _summarise(self, out: dict, atlas, found: np.ndarray) -> None:
        """consistent (capped), consistent_count, states all agree on, possible counts."""
        n = atlas.n
        out["consistent_count"] = int(found.size)
        out["consistent"] = [self._signs(c, n) for c in atlas.codes[found[: self.limits.max_consistent]]]
        out["possible"] = {"strata": int(found.size)}
        for kind, labels in atlas.strat.states.items():
            uniq = np.unique(np.asarray(labels)[found])
            out["possible"][kind] = int(uniq.size)
            if uniq.size == 1:
                out["states"][kind] = self._signs(uniq[0], n)

    def classify_many(
        self, configurations: Sequence, tolerance: float = 0.0, normal=None, *, up=None, row_format=None
    ) -> list[dict]:
        """:meth:`classify` for each configuration; errors name the configuration's index.

        Vectorised: see :meth:`classify_keys`; every answer is a fresh dict.
        """
        return [
            self._answer_copy(self.stratum_answer(*r)) if isinstance(r, tuple) else r
            for r in self.classify_keys(configurations, tolerance, normal, up=up, row_format=row_format)
        ]

    def stratum_answer(self, n: int, index: int) -> dict:
        """The :meth:`classify` answer of a configuration lying in stored stratum ``index``.

        Cached per (n, index) and shared: treat it as read-only.
        """
        cache = self.__dict__.setdefault("_stratum_answers", {})
        key = (n, index)
        hit = cache.get(key)
        if hit is None:
            atlas = self.atlases[n]
            body = self._stratum_body(atlas, index)
            hit = {
                "n": n,
                "signs": body["signs"],
                "degenerate": [],
                "stored": True,
                "stratum": body,
                "consistent": [body["signs"]],
                "consistent_count": 1,
                "states": body["states"],
                "possible": {"strata": 1, **{kind: 1 for kind in atlas.strat.states}},
                "valid": True,
                "note": None,
                "warnings": [],
                "occluded": [],
                "probabilities": None,
            }
            if len(cache) < _ANSWER_CACHE_MAX:
                cache[key] = hit
        return hit

    @staticmethod
    def _answer_copy(a: dict) -> dict:
        st = a["stratum"]
        states = dict(st["states"])
        stratum = {**st, "witness": [list(w) for w in st["witness"]], "states": states}
        return {
            **a,
            "degenerate": [],
            "stratum": stratum,
            "consistent": list(a["consistent"]),
            "states": states,
            "possible": dict(a["possible"]),
            "warnings": [],
            "occluded": [],
        }

    def classify_keys(
        self, configurations: Sequence, tolerance: float = 0.0, normal=None, *, up=None, row_format=None
    ) -> list:
        """The batch behind :meth:`classify_many`: per configuration, ``(n, index)`` when it lies
        in stored stratum ``index`` (its answer is :meth:`stratum_answer`), else the answer dict.

        Configurations of one shape are classified at once (exact signs, stratum lookup); those needing more (a wall or near one, an n beyond the store, any
        error) take :meth:`classify` one by one, in index order, so the first failing
        configuration's error is raised, prefixed with ``configurations[i]``.
        """
        if len(configurations) > self.limits.max_configurations:
            raise PayloadTooLarge(
                f"a batch has at most {self.limits.max_configurations} configurations; got {len(configurations)}"
            )
        out: list = [None] * len(configurations)
        ok_tolerance = isinstance(tolerance, (int, float)) and np.isfinite(tolerance) and tolerance >= 0
        if ok_tolerance:
            for rows, arr in _shape_groups(configurations):
                for r, key in zip(rows.tolist(), self._keys_of(arr, tolerance, normal, up, row_format)):
                    out[r] = key
        for i, r in enumerate(out):
            if r is None:
                checkpoint()  # the request's deadline, or its client gone: stop here
                try:
                    out[i] = self.classify(configurations[i], tolerance, normal, up=up, row_format=row_format)
                except ClothstrataError as exc:
                    exc.args = (f"configurations[{i}]: {exc.args[0]}",) + exc.args[1:]
                    raise
        return out

    def stratum_indices(
        self, configurations: np.ndarray, tolerance: float = 0.0, normal=None, *, up=None, row_format=None
    ) -> np.ndarray:
        """Per configuration of a (B, n, d) float array, the index of the stored stratum it lies
        in (its :meth:`classify` answer is ``stratum_answer(n, index)``), or -1 where
        :meth:`classify` must decide (a wall or near one, a plane warning, coincident points, no
        stored stratum, any error). Vectorised; never raises for such configurations."""
        ok = isinstance(tolerance, (int, float)) and np.isfinite(tolerance) and tolerance >= 0
        arr = np.asarray(configurations)
        if not ok or arr.ndim != 3 or arr.dtype.kind != "f":
            return np.full(len(arr) if arr.ndim else 0, -1, dtype=np.int64)
        return self._indices_of(arr, tolerance, normal, up, row_format)

    def _keys_of(self, arr: np.ndarray, tolerance: float, normal, up=None, row_format=None) -> list:
        """(n, index) per configuration of a (B, n, d) float array, None where :meth:`classify`
        must decide (an error, a warning, a wall or near one, no stored stratum)."""
        n = arr.shape[1]
        return [(n, x) if x >= 0 else None for x in self._indices_of(arr, tolerance, normal, up, row_format).tolist()]

    def _indices_of(self, arr: np.ndarray, tolerance: float, normal, up=None, row_format=None) -> np.ndarray:
        b, n, d = arr.shape
        none = np.full(b, -1, dtype=np.int64)
        if n not in self.atlases or n > self.limits.max_points:
            return none
        try:
            arr = rows_to_points(arr, row_format)
            frame = check_up(up, normal)
            d = arr.shape[2]
            if d == 2:
                if normal is not None or frame != "z":
                    return none
                q = arr
            elif isinstance(frame, str):
                q = to_plane(np.nan_to_num(arr), frame)
            else:  # the same projection as classify, one configuration at a time
                q = np.stack([to_plane(c, normal=normal) for c in np.nan_to_num(arr)])
        except ClothstrataError:
            return none
        fine = np.isfinite(arr).all(axis=(1, 2))
        q = np.where(fine[:, None, None], q, 0.0)
        if d == 3:  # configurations that would carry a plane warning take classify's path
            coords = np.where(fine[:, None, None], arr, 0.0) @ plane_basis(frame).T
            spread = coords.max(axis=1) - coords.min(axis=1)
            fine &= ~(spread[:, 2] > np.minimum(spread[:, 0], spread[:, 1]))
        # every sign nonzero: this also excludes coincident points (p_i = p_j makes d_ijk exactly
        # 0 for every k), which classify reports as an error
        if b == 1 and tolerance == 0 and fine[0]:
            code = _sure_code(q[0].tolist(), triples(n))
            if code is not None:
                return np.array([self.atlases[n].strat.index_of(code)], dtype=np.int64)
        s = orientation_signs(q)
        fine &= (s != 0).all(axis=1)
        if tolerance > 0:
            fine &= ~near_walls(q, tolerance).any(axis=1)
        index = self.atlases[n].indices_of(encode_many(s))
        return np.where(fine & (index >= 0), index, -1)

    def classify_array(
        self, points, *, up: str | None = None, normal=None, row_format: str | None = None, strings: bool = False
    ) -> dict[str, Any]:
        """Vectorised exact classification of a (B, n, 2) array, for notebooks and benchmarks.

        3D arrays (B, n, 3) are seen from above along ``up`` or ``normal``; (B, n, 4) rows need
        ``row_format="xyzw"`` (see :mod:`service.core.frames`).

        Returns ``signs`` (B, C(n,3)) int8, ``index`` (B,) stratum indices (-1 where some sign
        is 0) and, per state kind, (B,) label codes (-1 likewise). No coincidence check.
        Codes are bit masks of the ``-`` signs, first sign most significant:
        ``service.core.signs.decode(code, n)`` gives the int8 vector and
        ``service.ops.base._code_string(code, C(n, 3))`` the string; with ``strings=True`` the
        answer also holds ``strings`` (the B sign strings, ``0`` on a wall) and ``state_strings``
        (kind -> B labels, None where on a wall).
        """
        p = to_plane(points, up, normal, row_format)
        if p.ndim != 3:
            raise InvalidInput(f"points must have shape (B, n, 2), (B, n, 3) or (B, n, 4); got {list(np.shape(points))}")
        atlas = self.atlas(p.shape[1])
        s = orientation_signs(p)
        wall = (s == 0).any(axis=1)
        index = atlas.indices_of(encode_many(s))
        index[wall] = -1
        out = {"signs": s, "index": index}
        for kind, labels in atlas.strat.states.items():
            out[kind] = np.where(index >= 0, np.asarray(labels)[np.maximum(index, 0)], -1)
        if strings:
            n = p.shape[1]
            out["strings"] = [to_string(row) for row in s]
            out["state_strings"] = {
                kind: [None if c < 0 else self._signs(c, n) for c in out[kind].tolist()] for kind in atlas.strat.states
            }
        return out
