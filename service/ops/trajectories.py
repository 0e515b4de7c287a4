"""Trajectories: per-frame strata and every wall crossing between frames; mesh trajectories."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..core.errors import ClothstrataError, InvalidInput
from ..core.geometry.frames import plane_warnings, rows_to_points, to_plane
from ..core.graph.atlas import alignment
from ..core.geometry.signs import encode_many, n_triples, to_string, triples
from ..core.perception.trajectory import crossings
from .base import PayloadTooLarge, ServiceBase, listed_triples

__all__ = ["TrajectoryOps"]

#: frames x C(n, 3) signs held at once (int8): 10^5 frames of 6 points, 2400 frames of 64 points
_MAX_SIGNS = 4_000_000


def _check_list_frames(frames, what: str = "frames") -> None:
    """Clear errors for ragged frames and nulls before numpy sees them."""
    if isinstance(frames, np.ndarray):
        return
    size = None
    for f, frame in enumerate(frames):
        if frame is None:
            raise InvalidInput(f"{what}[{f}] is null: every frame holds every point")
        if size is None:
            size = len(frame)
        elif len(frame) != size:
            raise InvalidInput(
                f"{what}[{f}] has {len(frame)} points; {what}[0] has {size}: every frame holds the same labelled points"
            )
        for i, row in enumerate(frame):
            if row is None:
                raise InvalidInput(
                    f"{what}[{f}][{i}] is null: occluded points are accepted by /v1/classify only, not in trajectories"
                )


class TrajectoryOps(ServiceBase):
    def _frames(self, frames, up, normal, row_format, what: str = "frames") -> tuple[np.ndarray, list[str]]:
        if len(frames) == 0:
            raise InvalidInput(f"{what} needs at least one frame")
        if len(frames) > self.limits.max_frames:
            raise PayloadTooLarge(f"a trajectory has at most {self.limits.max_frames} frames; got {len(frames)}")
        _check_list_frames(frames, what)
        try:
            p = rows_to_points(frames, row_format)
        except ValueError as exc:  # numpy: inhomogeneous rows
            if isinstance(exc, ClothstrataError):
                raise
            raise InvalidInput(f"{what}: every point must have the same number of coordinates") from None
        if p.ndim != 3:
            raise InvalidInput(f"{what} must have shape (T, n, 2|3); got {list(p.shape)}")
        if not np.isfinite(p).all():
            raise InvalidInput(f"{what}: coordinates must be finite numbers")
        warnings = plane_warnings(p.reshape(-1, p.shape[-1]), up, normal) if p.shape[1] >= 1 else []
        return to_plane(p, up, normal), warnings

    def label_trajectory(
        self, frames, times: Sequence[float] | None = None, *, up=None, normal=None, row_format=None
    ) -> dict:
        """Per frame its stratum and states; every wall crossing between frames, in time order.

        ``frames`` (T, n, 2|3) (lists or an array; rows of 4 with ``row_format="xyzw"``);
        ``times`` optional, strictly increasing. Points move linearly between frames; event
        times are exact (correctly rounded), see :mod:`service.core.perception.trajectory`.
        """
        q, warnings = self._frames(frames, up, normal, row_format)
        n = q.shape[1]
        if n < 3:
            raise InvalidInput(f"a configuration needs at least 3 points; got {n}")
        if n > self.limits.max_points:
            raise PayloadTooLarge(f"a configuration has at most {self.limits.max_points} points; got {n}")
        if q.shape[0] * n_triples(n) > _MAX_SIGNS:
            raise PayloadTooLarge(
                f"a trajectory of {n} points has at most {_MAX_SIGNS // n_triples(n)} frames "
                f"({_MAX_SIGNS} signs in all); got {q.shape[0]}"
            )
        result = crossings(q, times)
        atlas = self.atlases.get(n)
        tri = triples(n)
        signs = result.signs
        wall = (signs == 0).any(axis=1)
        out_frames = self._frame_bodies(signs, wall, atlas, n, tri)
        events = self._event_bodies(result, atlas, n)
        touches = [{"t": e.t, "frame": e.frame, "triple": [v + 1 for v in e.triple]} for e in result.touches]
        return {
            "n": n,
            "stored": atlas is not None,
            "frames": out_frames,
            "events": events,
            "touches": touches,
            "summary": {
                "frames": int(signs.shape[0]),
                "events": len(events),
                "simultaneous": sum(e["simultaneous"] for e in events),
                "codimension2": sum(e["codimension2"] for e in events),
                "touches": len(touches),
            },
            "warnings": warnings,
        }

    def _frame_bodies(self, signs, wall, atlas, n, tri) -> list[dict]:
        if atlas is None:  # no stored strata (and n may be beyond the 63-bit codes)
            return [
                {
                    "signs": to_string(row),
                    "stratum": None,
                    "states": {},
                    "degenerate": listed_triples(row == 0, tri),
                    "degenerate_count": int(np.count_nonzero(row == 0)),
                }
                for row in signs
            ]
        codes = encode_many(np.where(signs == 0, 1, signs))
        index = atlas.indices_of(codes) if atlas is not None else np.full(codes.shape, -1)
        index = np.where(wall, -1, index)
        states: dict[int, dict[str, str]] = {}  # per stratum index, built once
        out = []
        for f, (code, idx) in enumerate(zip(codes.tolist(), index.tolist())):
            if wall[f]:
                row = signs[f]
                out.append({
                    "signs": to_string(row),
                    "stratum": None,
                    "states": {},
                    "degenerate": listed_triples(row == 0, tri),
                    "degenerate_count": int(np.count_nonzero(row == 0)),
                })
                continue
            s = self._signs(code, n)
            if idx >= 0 and idx not in states:
                states[idx] = self._states_of(atlas, idx)
            out.append({
                "signs": s,
                "stratum": s if idx >= 0 else None,
                "states": dict(states[idx]) if idx >= 0 else {},
                "degenerate": [],
                "degenerate_count": 0,
            })
        return out

    def _edges(self, atlas) -> set[tuple[int, int]]:
        """The stored adjacencies of one n as index pairs (a < b), built once."""
        cache = self.__dict__.setdefault("_edge_sets", {})
        if atlas.n not in cache:
            cache[atlas.n] = set(zip(np.asarray(atlas.strat.edge_a).tolist(), np.asarray(atlas.strat.edge_b).tolist()))
        return cache[atlas.n]

    def _event_bodies(self, result, atlas, n) -> list[dict]:
        current = result.start.copy()
        events = result.events
        edges = self._edges(atlas) if atlas is not None else set()
        states = {kind: np.asarray(lab) for kind, lab in atlas.strat.states.items()} if atlas is not None else {}
        out: list[dict] = []
        g = 0
        while g < len(events):
            h = g + 1
            while (
                h < len(events)
                and events[g].simultaneous
                and events[h].frame == events[g].frame
                and events[h].s.compare(events[g].s) == 0
            ):
                h += 1
            group = events[g:h]
            before = current.copy()
            for e in group:
                current[e.position] = e.after
            after = current.copy()
            adjacent, changed = None, {}
            if atlas is not None and not (before == 0).any() and not (after == 0).any():
                cb, ca = (int(x) for x in encode_many(np.stack([before, after])))
                b_s, a_s = self._signs(cb, n), self._signs(ca, n)
                ib, ia = (int(x) for x in atlas.indices_of(np.array([cb, ca])))
                if ib >= 0 and ia >= 0:
                    adjacent = (min(ib, ia), max(ib, ia)) in edges
                    for kind, lab in states.items():
                        if lab[ib] != lab[ia]:
                            changed[kind] = {"before": self._signs(lab[ib], n), "after": self._signs(lab[ia], n)}
            else:
                b_s, a_s = to_string(before), to_string(after)
            for e in group:
                kind = "cross" if e.before and e.after else ("enter" if e.after == 0 else "leave")
                out.append({
                    "t": e.t,
                    "frame": e.frame,
                    "triple": [v + 1 for v in e.triple],
                    "alignment": alignment(e.triple, e.middle) if e.middle is not None else None,
                    "kind": kind,
                    "before": b_s,
                    "after": a_s,
                    "simultaneous": len(group) > 1,
                    "adjacent": adjacent,
                    "codimension2": len(group) > 1 or adjacent is False,
                    "states_changed": {k: dict(v) for k, v in changed.items()},
                })
            g = h
        return out

    def label_mesh_trajectory(
        self,
        frames,
        corners,
        kind: str = "sn",
        m: int = 5,
        *,
        up=None,
        normal=None,
        row_format=None,
        tolerance: float | None = None,
    ) -> dict:
        """The state distribution of a mesh per frame (T, V, 2|3), and the frames where it changes."""
        q, warnings = self._frames(frames, up, normal, row_format, "frames")
        if q.shape[0] * q.shape[1] > self.limits.max_vertices * 10:
            raise PayloadTooLarge(
                f"a mesh trajectory has at most {self.limits.max_vertices * 10} vertices over all frames; "
                f"got {q.shape[0] * q.shape[1]}"
            )
        extra = {"tolerance": tolerance} if tolerance is not None else {}
        per: list[dict[str, Any]] = []
        for f, v in enumerate(q):
            try:
                d = self.mesh_distribution(v, corners, kind, m, **extra)
            except ClothstrataError as exc:
                exc.args = (f"frames[{f}]: {exc.args[0]}",) + exc.args[1:]
                raise
            per.append(d)
        labels = per[0]["labels"]
        changes = [f for f in range(1, len(per)) if per[f]["counts"] != per[f - 1]["counts"]]
        return {
            "kind": kind,
            "m": m,
            "labels": labels,
            "frames": [
                {"counts": d["counts"], "histogram": d["histogram"], "binned": d["binned"], "on_wall": len(d["on_wall"])}
                for d in per
            ],
            "changes": changes,
            "warnings": warnings,
        }
