"""Classification of one configuration: exact signs, stratum, states, occlusion and noise.

Batches and arrays are :mod:`service.ops.batch`."""

from __future__ import annotations

from contextvars import ContextVar
from typing import Mapping

import numpy as np

from ..core.geometry.chirotope import find_violation
from ..core.errors import CoincidentPoints, InvalidInput
from ..core.geometry.frames import exact_plane, plane_warnings, rows_to_points, to_plane
from ..core.graph.atlas import NotAStratum
from ..core.perception.noise import estimate, noise_factors
from ..core.geometry.orientation import coincident_pairs, near_walls, orientation_signs
from ..core.geometry.signs import MAX_CODE_N, encode, to_string, triples
from ..core.strata.symmetry import sn_label
from .base import NotStored, PayloadTooLarge, ServiceBase, listed_triples

__all__ = ["ClassifyOps"]

#: samples drawn when a noise request does not say
DEFAULT_SAMPLES = 10_000


#: in a batch: [consistent strata the batch may still list]; None outside one (see
#: :meth:`~service.ops.batch.BatchOps.classify_keys`)
_LISTED: ContextVar[list | None] = ContextVar("clothstrata_listed", default=None)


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


def relative_near_walls(q: np.ndarray, tolerance: float) -> np.ndarray:
    """:func:`near_walls` with ``tolerance`` relative to the size of each configuration: the
    diagonal of its bounding box in the table plane, as on the mesh routes (and as ``clearance``
    of a plan), so a cloth in metres and in millimetres gets the same answer. (..., n, 2) ->
    (..., C(n,3)) bool."""
    span = q.max(axis=-2) - q.min(axis=-2)
    diagonal = np.hypot(span[..., 0], span[..., 1])
    scale = np.where(diagonal > 0, diagonal, 1.0)[..., None, None]
    return near_walls(q / scale, tolerance)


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
        if p.size and float(np.abs(p).max()) >= 2.0**53:  # integers beyond 2**53 round to such floats
            exact = exact_plane(points, up, normal, row_format)
            if exact is not None:  # their exact values, not float64's roundings
                q = exact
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
        along ``normal`` (see :mod:`service.core.geometry.frames`). The answer's ``signs`` is a string of
        ``+``/``-``/``0`` in the paper's triple order (:func:`service.core.geometry.signs.triples`).
        ``noise`` (``{"sigma", "samples", "seed"}``, see :mod:`service.core.perception.noise`) adds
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
            out["probabilities"] = self._probabilities(q.astype(np.float64), noise_spec, out)
        return out

    def _classify_answer(self, n: int, signs: str, degenerate: np.ndarray, warnings: list[str], occluded: list[int]) -> dict:
        """The classify answer before the store is consulted: no stratum, nothing consistent yet."""
        tri = triples(n)
        return {
            "n": n,
            "signs": signs,
            "degenerate": listed_triples(degenerate, tri),
            "degenerate_count": int(np.count_nonzero(degenerate)),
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
        degenerate = (s == 0) | (relative_near_walls(q, tolerance) if tolerance > 0 else False)
        out = self._classify_answer(n, to_string(s), degenerate, warnings, [])
        if n not in self.atlases or degenerate.any():
            out["valid"] = find_violation(s) is None if n <= 12 else None
        else:
            out["valid"] = True  # a realised uniform vector: checked below against the store
        if n in self.orbit_graphs:  # held by its S_n orbits: the stratum by relabelling
            out["stored"] = True
            if degenerate.any():
                out["note"] = (f"{len(out['degenerate'])} triple(s) lie on a wall; n={n} is held by its S_n orbits, "
                               "which do not list the strata consistent with a degenerate configuration")
                return out
            code = encode(s)
            out["stratum"] = self._orbit_stratum_body(self.orbit_graphs[n], code)
            out["consistent"], out["consistent_count"] = [out["signs"]], 1
            out["states"] = out["stratum"]["states"]
            out["possible"] = {"strata": 1, "sn": 1}
            return out
        if n not in self.atlases:
            if n <= MAX_CODE_N and not degenerate.any():
                out["states"] = {"sn": to_string(sn_label(s))}
            out["note"] = f"no stored stratum exists for n={n}: the store holds {self._held(n)}"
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
            f"{out['degenerate_count']} triple(s) lie on a wall"
            + (f" or within {tolerance:g} x the points' diagonal of one" if tolerance > 0 else "")
            + "; "
            f"{found.size} stored strata resolve them"
            + (f" (the first {len(out['consistent'])} listed)" if len(out["consistent"]) < found.size else "")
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
            span = q[known].max(axis=0) - q[known].min(axis=0)
            diagonal = float(np.hypot(*span)) or 1.0  # the known points' size, as for relative_near_walls
            wall |= ~unknown & near_walls(q / diagonal, tolerance)
        chars = np.array(list(to_string(np.where(unknown, 1, s))))
        chars[unknown] = "?"
        names = ", ".join(f"p{i + 1}" for i in occluded)
        out = self._classify_answer(n, "".join(chars.tolist()), wall, warnings, [i + 1 for i in occluded])
        if n not in self.atlases:
            out["note"] = f"{names} occluded, and no stored stratum exists for n={n}: the store holds {self._held(n)}"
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
                + (f" (the first {len(out['consistent'])} listed)" if len(out["consistent"]) < found.size else "")
                + (f"; {out['degenerate_count']} known triple(s) on a wall or near one, resolved either way" if wall.any() else "")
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
            raise NotStored(f"noise needs the stored strata of n={n}: the store holds {self._held(n)}")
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
        cap = self.limits.max_consistent
        allowance = _LISTED.get()
        if allowance is not None:  # a batch: what is left of its listing allowance
            cap = min(cap, allowance[0])
            allowance[0] -= min(cap, int(found.size))
        out["consistent"] = [self._signs(c, n) for c in atlas.codes[found[:cap]]]
        out["possible"] = {"strata": int(found.size)}
        for kind, labels in atlas.strat.states.items():
            uniq = np.unique(np.asarray(labels)[found])
            out["possible"][kind] = int(uniq.size)
            if uniq.size == 1:
                out["states"][kind] = self._signs(uniq[0], n)
