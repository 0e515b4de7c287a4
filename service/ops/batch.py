"""Classification of many configurations at once: batches and (B, n, d) arrays.

Configurations of one shape are classified vectorised (exact signs, one stratum lookup); those
lying in a stored stratum share one cached answer per stratum (:meth:`BatchOps.stratum_answer`),
and the rest take :meth:`~service.ops.classify.ClassifyOps.classify` one by one.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..core.errors import ClothstrataError, InvalidInput
from ..core.geometry.frames import check_up, plane_basis, rows_to_points, to_plane
from ..core.geometry.orientation import CCW_ERRBOUND_A, near_walls, orientation_signs
from ..core.geometry.signs import encode_many, to_string, triples
from .base import PayloadTooLarge, ServiceBase
from .classify import _LISTED, relative_near_walls
from .deadline import checkpoint

__all__ = ["BatchOps"]

_ANSWER_CACHE_MAX = 1 << 17
#: a batch lists at most this many times ``max_consistent`` consistent strata in all (the first
#: configurations on walls list theirs; later ones list fewer, down to none, and say so in
#: ``note``; ``consistent_count`` always counts them all): with the sign budget and
#: DEGENERATE_LISTED this bounds a batch's answer
LISTED_PER_BATCH = 50


def _float_exact(rows: np.ndarray, arr: np.ndarray):
    """(rows, arr) without the configurations holding a magnitude >= 2**53: integers given
    there may have been rounded by the float64 conversion, so :meth:`classify` takes them
    one by one, exactly (floats given there are left to it too: it is exact for them as well)."""
    with np.errstate(invalid="ignore"):
        big = (np.abs(arr) >= 2.0**53).any(axis=(1, 2))
    if big.any():
        return rows[~big], arr[~big]
    return rows, arr


def _shape_groups(configurations: Sequence):
    """(rows, (B, n, d) float64 array) per group of configurations of one shape; configurations
    that are no rectangular array of numbers are left out (:meth:`classify` reports them).
    Integer arrays are left out too, and any configuration with a magnitude >= 2**53 (where
    float64 may have rounded an integer): :meth:`classify` keeps integers exact beyond 2**53."""
    if isinstance(configurations, np.ndarray):
        if configurations.dtype.kind != "f":
            return
    elif any(isinstance(c, np.ndarray) and c.dtype.kind != "f" for c in configurations):
        return
    try:
        arr = np.asarray(configurations, dtype=np.float64)
        if arr.ndim == 3:
            yield _float_exact(np.arange(arr.shape[0]), arr)
            return
    except (ValueError, TypeError, OverflowError):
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
        except (ValueError, TypeError, OverflowError):
            continue
        if arr.ndim == 3:
            yield _float_exact(np.asarray(rows), arr)


#: below this the float filter's products may have underflowed (as in service.core.geometry.orientation)
_TINY = 2.0**-400


def _sure_code(q: list, tri: list) -> int | None:
    """The code of one configuration's signs (rows [x, y]) when the float filter decides every
    triple (the same filter and bound as :func:`~service.core.geometry.orientation.orientation_signs`,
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


class BatchOps(ServiceBase):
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
                "degenerate_count": 0,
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
            "degenerate_count": 0,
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
        token = _LISTED.set([LISTED_PER_BATCH * self.limits.max_consistent])
        try:
            for i, r in enumerate(out):
                if r is None:
                    checkpoint()  # the request's deadline, or its client gone: stop here
                    try:
                        out[i] = self.classify(configurations[i], tolerance, normal, up=up, row_format=row_format)
                    except ClothstrataError as exc:
                        exc.args = (f"configurations[{i}]: {exc.args[0]}",) + exc.args[1:]
                        raise
        finally:
            _LISTED.reset(token)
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
            fine &= ~relative_near_walls(q, tolerance).any(axis=1)
        index = self.atlases[n].indices_of(encode_many(s))
        return np.where(fine & (index >= 0), index, -1)

    def classify_array(
        self, points, *, up: str | None = None, normal=None, row_format: str | None = None, strings: bool = False
    ) -> dict[str, Any]:
        """Vectorised exact classification of a (B, n, 2) array, for notebooks and benchmarks.

        3D arrays (B, n, 3) are seen from above along ``up`` or ``normal``; (B, n, 4) rows need
        ``row_format="xyzw"`` (see :mod:`service.core.geometry.frames`).

        Returns ``signs`` (B, C(n,3)) int8, ``index`` (B,) stratum indices (-1 where some sign
        is 0) and, per state kind, (B,) label codes (-1 likewise). No coincidence check.
        Codes are bit masks of the ``-`` signs, first sign most significant:
        ``service.core.geometry.signs.decode(code, n)`` gives the int8 vector and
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
