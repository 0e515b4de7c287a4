"""Pictures (matplotlib): the zone map of a mesh, a state graph, a distance-matrix heatmap.

matplotlib is the plotting library of the scientific Python ecosystem (the one a notebook user
already has), renders SVG and PNG headless with its Agg backend, and is driven here through its
object API (``Figure``, no pyplot state), so pictures can be drawn from the server's threads.
SVG keeps text as ``<text>`` (``svg.fonttype = none``) and every drawn group carries an id
(``zone-<label>``, ``on-wall``, ``corners``, ``node-<label>``, ``self-loop-<label>``, ``edges``,
``cell-<i>-<j>``; a state graph of more than 200 states draws its nodes and loops as one
``nodes`` and one ``self-loops`` group), so a test or a browser can find what was drawn; output is deterministic
(fixed hash salt, no date).

Every input that feeds the drawing is bounded, so that no picture draws for long or grows the
heap by much (each about 3 s of CPU at most on one core): :data:`MAX_PICTURE_VERTICES` for a
zone map, :data:`MAX_PICTURE_MESHES` and :data:`MAX_NAME` characters per name for a distance
heatmap, :data:`MAX_TITLE` characters per title, :data:`MAX_PICTURE_STATES` for a state graph
(its SVG; the PNG of up to that many is drawn as well). Under a request's deadline the drawing
runs in a renderer process that is killed when the deadline passes (:mod:`service.ops.render`).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from ..core.errors import InvalidInput, PayloadTooLarge
from ..core.geometry.frames import to_plane
from .deadline import checkpoint
from .mesh import MeshOps
from .render import render_figure

__all__ = ["PictureOps", "FORMATS", "MEDIA_TYPES", "MAX_PICTURE_STATES", "MAX_PICTURE_VERTICES",
           "MAX_PICTURE_MESHES", "MAX_NAME", "MAX_TITLE"]

FORMATS = ("svg", "png")
MEDIA_TYPES = {"svg": "image/svg+xml", "png": "image/png"}
_PALETTE = "tab20"
#: the most states a state-graph picture draws (one marker each): every kind of n <= 6 and the
#: smaller ones of n = 7 (sigma: 5696); cyclic at n = 7 (171228) would take minutes
MAX_PICTURE_STATES = 6_000
#: the most vertices a zone map draws (one marker each)
MAX_PICTURE_VERTICES = 10_000
#: the most meshes a distance heatmap draws (k x k cells with their values)
MAX_PICTURE_MESHES = 16
#: the longest name of a mesh on a heatmap's axes, and the longest title
MAX_NAME = 40
MAX_TITLE = 200
_PER_NODE_MAX = 200  # up to this many states, each node and self-loop is its own SVG group


def _figure(width: float, height: float):
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=100)


def _render(fig, fmt: str) -> bytes:
    if fmt not in FORMATS:
        raise InvalidInput(f"format is svg or png; got {fmt!r}")
    rc = {"svg.fonttype": "none", "svg.hashsalt": "clothstrata", "path.simplify": False}
    options = {"metadata": {"Date": None} if fmt == "svg" else {"Software": None}, "bbox_inches": "tight"}
    checkpoint()  # the work before the drawing may have used up the deadline
    return render_figure(fig, fmt, rc, options)


def _text(value, what: str, most: int) -> str:
    """A label drawn on a picture: a string of at most ``most`` printable characters."""
    if not isinstance(value, str):
        raise InvalidInput(f"{what} must be a string; got {type(value).__name__}")
    if len(value) > most:
        raise InvalidInput(f"{what} has {len(value):,} characters; a picture draws at most {most}")
    if not value.isprintable():
        raise InvalidInput(f"{what} holds control characters (line breaks, tabs...); give one printable line")
    return value


def _colours(k: int):
    from matplotlib import colormaps

    cmap = colormaps[_PALETTE]
    return [cmap(i % 20) for i in range(k)]


class PictureOps(MeshOps):
    def zones_picture(
        self, vertices, corners, kind: str = "sn", *, fmt: str = "svg", rest_vertices=None, title: str | None = None,
        **mesh_args,
    ) -> bytes:
        """The zone map of a mesh (Fig 11): each vertex coloured by its m = 5 zone, on-wall
        vertices marked x, corners labelled p1..p4, a legend of labels with counts.

        Drawn on the rest layout when there is one (``rest_vertices``, or an ``.npz``'s), else on
        the pose seen from above. ``mesh_args`` are those of :meth:`mesh_distribution`.
        """
        if title is not None:
            title = _text(title, "title", MAX_TITLE)
        md = self._mesh_data(vertices, mesh_args.pop("faces", None))
        if len(md.vertices) > MAX_PICTURE_VERTICES:
            raise PayloadTooLarge(
                f"a zone map draws at most {MAX_PICTURE_VERTICES:,} vertices; the mesh has {len(md.vertices):,} "
                "(POST /v1/mesh/distribution gives the zones of larger meshes)"
            )
        d = self.mesh_distribution(md, corners, kind=kind, m=5, faces=md.faces, **mesh_args)
        rest = rest_vertices if rest_vertices is not None else md.rest_vertices
        if rest is not None:
            layout = to_plane(np.asarray(rest, dtype=np.float64)) if np.shape(rest)[-1] != 2 else np.asarray(rest, float)
            if layout.shape[0] != d["n_vertices"]:
                raise InvalidInput(f"rest_vertices has {layout.shape[0]} rows; the mesh has {d['n_vertices']} vertices")
            where = "rest layout"
        else:
            layout = self._mesh_points(md.vertices, mesh_args.get("normal"), mesh_args.get("up"), mesh_args.get("row_format"))[0]
            where = "pose seen from above"
        zones = np.array(["" if z is None else z for z in d["zones"]])
        fig = _figure(7, 5.5)
        ax = fig.add_subplot()
        ax.set_aspect("equal")
        colours = _colours(len(d["labels"]))
        for i, (label, count) in enumerate(zip(d["labels"], d["counts"])):
            if not count:
                continue
            pts = layout[zones == label]
            ax.scatter(pts[:, 0], pts[:, 1], s=14, color=colours[i], label=f"{label} ({count})", gid=f"zone-{label}")
        wall = np.asarray(d["on_wall"], dtype=np.int64)
        if wall.size:
            ax.scatter(layout[wall, 0], layout[wall, 1], s=18, marker="x", color="black", linewidths=0.8,
                       label=f"on a wall ({wall.size})", gid="on-wall")
        c = np.asarray(d["corners"])
        ax.scatter(layout[c, 0], layout[c, 1], s=60, marker="s", facecolors="none", edgecolors="black", gid="corners")
        for k, idx in enumerate(c.tolist()):
            ax.annotate(f"p{k + 1}", layout[idx], textcoords="offset points", xytext=(6, 6), fontsize=10, gid=f"corner-p{k + 1}")
        ax.legend(title=f"{kind} state (vertices)", loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
        ax.set_title(title or f"zones ({kind}, m = 5): {d['binned']} binned, {len(wall)} on walls; {where}", fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
        return _render(fig, fmt)

    def state_graph_picture(self, n: int, kind: str = "sn", *, fmt: str = "svg") -> bytes:
        """The state graph (Figs 9, 10, 19, 20): states on a circle in label order, one edge per
        adjacent pair, a small loop beside each state with a self-loop, a legend of labels."""
        from matplotlib.patches import Circle

        atlas = self._kind(n, kind)
        k = int(atlas.state_labels(kind).size)
        if k > MAX_PICTURE_STATES:
            raise InvalidInput(
                f"the {kind} state graph of n={n} has {k} states; a picture draws at most {MAX_PICTURE_STATES} "
                "(GET /v1/states/graph gives its data, in pages)")
        g = atlas.state_graph(kind)
        labels = sorted(g.nodes())
        index = {lab: i for i, lab in enumerate(labels)}
        angle = np.pi / 2 - 2 * np.pi * np.arange(k) / max(k, 1)
        xy = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        fig = _figure(8 if k <= 40 else 11, 6 if k <= 40 else 9)
        ax = fig.add_subplot()
        ax.set_aspect("equal")
        segs = [(xy[index[a]], xy[index[b]]) for a, b in g.edges() if a != b]
        from matplotlib.collections import LineCollection

        ax.add_collection(LineCollection(segs, colors="0.55", linewidths=0.6 if k > 40 else 1.0, gid="edges"))
        loop_r = 0.06 if k <= 40 else 0.025
        looped = [lab for lab in labels if g.has_edge(lab, lab)]
        node_size = 160 if k <= 40 else 30
        if k <= _PER_NODE_MAX:  # one group per node and per loop, each with its own id
            for lab in looped:
                p = xy[index[lab]] * (1 + loop_r * 1.6)
                ax.add_patch(Circle(p, loop_r, fill=False, edgecolor="tab:red", linewidth=1.0, gid=f"self-loop-{self._signs(lab, n)}"))
            for lab in labels:
                i = index[lab]
                ax.scatter(*xy[i], s=node_size, color="tab:blue", zorder=3, gid=f"node-{self._signs(lab, n)}")
                if k <= 40:
                    ax.annotate(str(i + 1), xy[i], ha="center", va="center", color="white", fontsize=7, zorder=4)
        else:  # thousands of states (n = 7): one collection each, drawn in seconds, not minutes
            from matplotlib.collections import PatchCollection

            circles = [Circle(xy[index[lab]] * (1 + loop_r * 1.6), loop_r) for lab in looped]
            ax.add_collection(PatchCollection(circles, facecolor="none", edgecolor="tab:red", linewidth=0.6, gid="self-loops"))
            ax.scatter(xy[:, 0], xy[:, 1], s=node_size / 4, color="tab:blue", zorder=3, gid="nodes")
        if k <= 40:
            from matplotlib.lines import Line2D

            handles = [Line2D([], [], linestyle="none", marker="$" + str(i + 1) + "$", color="black") for i in range(k)]
            ax.legend(handles, [self._signs(lab, n) for lab in labels], title="states", loc="upper left",
                      bbox_to_anchor=(1.02, 1.0), fontsize=7, ncol=1 if k <= 24 else 2)
        loops = len(looped)
        ax.set_title(f"state graph, n = {n}, {kind}: {k} states, {len(segs)} edges, {loops} self-loops (red)", fontsize=10)
        ax.set_xlim(-1.3, 1.3)
        ax.set_ylim(-1.3, 1.3)
        ax.axis("off")
        return _render(fig, fmt)

    def distances_picture(
        self, meshes: Sequence[Mapping], kind: str = "sn", *, fmt: str = "svg", names: Sequence[str] | None = None,
        **mesh_args,
    ) -> bytes:
        """The distance matrix of several meshes as a heatmap with its values (Fig 13)."""
        if len(meshes) > MAX_PICTURE_MESHES:
            raise PayloadTooLarge(
                f"a distance heatmap draws at most {MAX_PICTURE_MESHES} meshes; got {len(meshes)} "
                "(POST /v1/mesh/distance gives the distances of more)"
            )
        if names is not None:
            if len(names) != len(meshes):
                raise InvalidInput(f"names has {len(names)} entries for {len(meshes)} meshes")
            names = [_text(x, f"names[{i}]", MAX_NAME) for i, x in enumerate(names)]
        d = self.mesh_distance(meshes, kind, **mesh_args)
        dist = np.asarray(d["distances"])
        k = dist.shape[0]
        names = names if names is not None else [f"mesh {i}" for i in range(k)]
        size = max(4.0, 1.0 + 0.7 * k)
        fig = _figure(size + 1.5, size)
        ax = fig.add_subplot()
        im = ax.imshow(dist, cmap="viridis", vmin=0, vmax=max(math.sqrt(2), float(dist.max())), gid="heatmap")
        fig.colorbar(im, ax=ax, label="Euclidean distance of histograms")
        top = float(dist.max()) or 1.0
        for i in range(k):
            for j in range(k):
                ax.text(j, i, f"{dist[i, j]:.3f}", ha="center", va="center", fontsize=8,
                        color="white" if dist[i, j] < 0.6 * top else "black", gid=f"cell-{i}-{j}")
        ax.set_xticks(range(k), names, rotation=45, ha="right", fontsize=8)
        ax.set_yticks(range(k), names, fontsize=8)
        ax.set_title(f"distances between distributions ({kind}, m = {d['m']})", fontsize=10)
        return _render(fig, fmt)
