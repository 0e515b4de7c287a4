"""The picture of a plan between distributions (Fig 14): a strip of poses, each with its histogram.

Panels run left to right, the start first: on top the pose seen from above with each vertex in
its zone's colour (the same colour for a state in every panel), on-wall vertices as small grey
crosses and the corners named p1..p4; beneath it the histogram over the states any panel meets.
Every drawn group has an id in the SVG: ``zone-<k>-<label>``, ``on-wall-<k>``, ``histogram-<k>``,
``corner-<k>-p<i>`` (k = 0 is the start).
"""

from __future__ import annotations

import numpy as np

__all__ = ["draw_mesh_plan", "MAX_PANELS"]

#: the most panels a picture has (the start and 6 steps)
MAX_PANELS = 7
_PANEL_W, _HIST_H = 3.0, 1.6


def _short(text: str, width: int = 48) -> str:
    return text if len(text) <= width else text[: width - 1] + "..."


def draw_mesh_plan(panels: list[dict], labels: list[str], title: str, fmt: str = "svg") -> bytes:
    """``panels``: dicts with ``uv`` (N, 2), ``zones`` (N,) of labels or None, ``histogram`` (K,),
    ``corners`` (4,), ``caption``; ``labels`` the K state labels."""
    from .pictures import _colours, _figure, _render

    panels = panels[:MAX_PANELS]
    hist = np.asarray([p["histogram"] for p in panels], dtype=np.float64)
    shown = np.nonzero(hist.max(axis=0) > 0)[0] if hist.size else np.zeros(0, dtype=np.int64)
    colours = _colours(len(labels))
    k = len(panels)
    allpts = np.concatenate([p["uv"] for p in panels])
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    pad = 0.06 * max(float(np.hypot(*(hi - lo))), 1e-12)
    span = (hi - lo) + 2 * pad
    top = _PANEL_W * float(np.clip(span[1] / span[0], 0.3, 3.0))  # the poses' own aspect, no blank
    fig = _figure(_PANEL_W * k + 0.6, top + _HIST_H + 0.8)
    index = {lab: i for i, lab in enumerate(labels)}
    grid = fig.add_gridspec(2, k, height_ratios=[top, _HIST_H])
    for col, panel in enumerate(panels):
        ax = fig.add_subplot(grid[0, col])
        ax.set_aspect("equal")
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_xticks([])
        ax.set_yticks([])
        uv = np.asarray(panel["uv"])
        zones = np.array(["" if z is None else z for z in panel["zones"]]) if panel["zones"] is not None else None
        if zones is not None:
            for lab in np.unique(zones).tolist():
                if not lab:
                    continue
                pts = uv[zones == lab]
                ax.scatter(pts[:, 0], pts[:, 1], s=5, color=colours[index[lab]], gid=f"zone-{col}-{lab}")
            wall = uv[zones == ""]
            ax.scatter(wall[:, 0], wall[:, 1], s=6, marker="x", color="0.6", linewidths=0.5, gid=f"on-wall-{col}")
        c = np.asarray(panel["corners"])
        for i, idx in enumerate(c.tolist()):
            ax.annotate(f"p{i + 1}", uv[idx], textcoords="offset points", xytext=(3, 3), fontsize=7, gid=f"corner-{col}-p{i + 1}")
        ax.set_title(_short(panel["caption"]), fontsize=7)
        hx = fig.add_subplot(grid[1, col])
        hx.bar(np.arange(shown.size), hist[col, shown], color=[colours[i] for i in shown.tolist()], gid=f"histogram-{col}")
        hx.set_ylim(0, 1)
        hx.set_xticks(np.arange(shown.size), [str(i + 1) for i in shown.tolist()], fontsize=6)
        hx.tick_params(axis="y", labelsize=6)
        if col == 0:
            hx.set_ylabel("share of vertices", fontsize=7)
        hx.set_xlabel(panel.get("footer", ""), fontsize=6)
    legend = ", ".join(f"{i + 1}: {labels[i]}" for i in shown.tolist()[:12]) + (" ..." if shown.size > 12 else "")
    fig.suptitle(_short(title, 160) + "\n" + legend, fontsize=7)
    return _render(fig, fmt)
