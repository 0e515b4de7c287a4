"""The picture of a motion plan (matplotlib, Agg/SVG, no pyplot): points, walls crossed, moves.

Every drawn element carries an id in the SVG (``point-<i>``, ``start-<i>``, ``move-<k>``,
``wall-<k>``) so that a client (and the tests) can find the moves and points in the file.
"""

from __future__ import annotations

import io

import numpy as np

__all__ = ["draw_plan", "FORMATS"]

#: format -> media type
FORMATS = {"svg": "image/svg+xml", "png": "image/png"}

_MOVED, _FIXED, _WALL, _REPOS = "#1f6fb4", "#7a7a7a", "#c0392b", "#8e44ad"


def draw_plan(start: np.ndarray, waypoints: list, steps: list, movable, title: str, fmt: str = "svg") -> bytes:
    """Render a plan in table coordinates: ``steps`` are :class:`service.core.motion.plan.Step`."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyArrowPatch

    start = np.asarray(start, dtype=np.float64)
    end = np.asarray(waypoints[-1], dtype=np.float64) if waypoints else start
    n = start.shape[0]
    allpts = np.concatenate([start[None]] + [np.asarray(w)[None] for w in waypoints]).reshape(-1, 2)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    pad = 0.08 * max(float(np.hypot(*(hi - lo))), 1e-9)
    lo, hi = lo - pad, hi + pad
    with matplotlib.rc_context({"svg.hashsalt": "clothstrata", "svg.fonttype": "none", "font.size": 9}):
        fig = Figure(figsize=(6.0, 6.0 * float((hi[1] - lo[1]) / (hi[0] - lo[0])) if hi[0] > lo[0] else 6.0))
        ax = fig.add_subplot(1, 1, 1)
        ax.set_aspect("equal")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_title(title)
        prev = start
        for k, (s, w) in enumerate(zip(steps, waypoints), start=1):
            w = np.asarray(w, dtype=np.float64)
            if s.triple is not None:
                u, v = [t for t in s.triple if t != s.move]
                a, b = prev[u], prev[v]
                d = b - a
                span = 3.0 * float(np.hypot(*(hi - lo))) / max(float(np.hypot(*d)), 1e-300)
                line = ax.plot([a[0] - span * d[0], b[0] + span * d[0]], [a[1] - span * d[1], b[1] + span * d[1]],
                               color=_WALL, lw=0.8, ls=":", zorder=1)[0]
                line.set_gid(f"wall-{k}")
            arrow = FancyArrowPatch(tuple(prev[s.move]), tuple(w[s.move]), arrowstyle="-|>", mutation_scale=12,
                                    color=_REPOS if s.triple is None else _MOVED, lw=1.4,
                                    ls="--" if s.triple is None else "-", zorder=3)
            arrow.set_gid(f"move-{k}")
            ax.add_patch(arrow)
            mid = (prev[s.move] + w[s.move]) / 2.0
            label = f"{k}" if s.triple is None else f"{k}: {s.alignment}"
            ax.annotate(label, mid, fontsize=7, color=_WALL if s.triple is not None else _REPOS,
                        xytext=(3, 3), textcoords="offset points")
            prev = w
        mov = set(movable)
        for i in range(n):
            c = _MOVED if i in mov else _FIXED
            if not np.array_equal(start[i], end[i]):
                ghost = ax.plot(*start[i], marker="o", ms=6, mfc="white", mec=c, zorder=4)[0]
                ghost.set_gid(f"start-{i + 1}")
            dot = ax.plot(*end[i], marker="o", ms=7, color=c, zorder=5)[0]
            dot.set_gid(f"point-{i + 1}")
            ax.annotate(f"p{i + 1}", end[i], xytext=(5, -10), textcoords="offset points", color=c)
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=110, metadata={"Date": None} if fmt == "svg" else None)
    return buf.getvalue()
