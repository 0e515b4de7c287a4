"""Plans between distributions: the primitives that take a mesh's state distribution to a target.

Section 5 asks for "the optimal path between two different state-distribution vectors in R^k".
A plan here is a sequence of at most ``max_steps`` ideal primitives
(:mod:`service.core.mesh.primitives`) whose last pose's count vector is as close as the search
can find (Euclidean distance) to a target: one count vector, or a set of them (the distance is
then to the nearest, e.g. the near-degenerate realisations of a half fold).

**The candidate set** of one step, from the current pose (N, 2) seen from above, is finite and
documented:

- ``fold``: the directed lines through pairs of :data:`HULL_POINTS` points spaced evenly (by arc
  length) along the convex hull of the pose, both directions of each pair (16 points: 240 lines),
  keeping those that turn over some but not all of the cloth;
- ``corner-fold`` (and ``pick-place`` of a corner, the same in the ideal model): each corner laid
  at each point of a :data:`GRID` x :data:`GRID` grid over the pose's bounding box (11 x 11 x 4 =
  484, at tenths of its width and height), except where it already lies;
- ``flip``: the 4 axes through the bounding box's centre: horizontal, vertical, its 2 diagonals.

After each step's candidates are scored, the :data:`REFINE` best corner placements are refined
twice on a 5 x 5 grid of half the previous spacing around them (the best fold lines likewise, by
moving each end along the hull), which can only improve on the grid.

**The search** is a beam search: at each depth it keeps the ``beam`` closest distinct count vectors
(distinct: two primitives giving the same counts are one node) and expands each by the whole
candidate set. What it finds, and why:

- one step: the best primitive of the candidate set (an exhaustive scan), refined;
- k steps: the best sequence every prefix of which ranked among the ``beam`` closest at its depth.
  No admissible bound prunes more safely: one fold can move every vertex, so a pose far from the
  target may be one step from it, and an exact search over k steps costs (candidates)^k
  (about 5 10^5 poses for k = 2). Widening the beam only adds sequences, so the answer never gets
  worse with a wider beam, and it is never worse than the best shorter plan: the answer is the
  closest pose met at any depth, the shortest among equally close ones.

The search stops early when a pose is within ``tolerance`` of the target.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import InvalidInput
from .primitives import Primitive, bisector, fold_points, reflect

__all__ = [
    "HULL_POINTS",
    "GRID",
    "REFINE",
    "Candidates",
    "Plan",
    "convex_hull",
    "hull_points",
    "candidates",
    "search",
    "distances_to",
    "pose_of",
]

#: points along the convex hull through which fold lines pass
HULL_POINTS = 16
#: corner placements per side of the grid over the bounding box
GRID = 11
#: best candidates of a kind refined around, per expanded pose
REFINE = 2
_REFINE_ROUNDS = 2


@dataclass
class Candidates:
    """One step's candidates: the primitives, their directed lines (C, 2, 2), which are flips."""

    prims: list[Primitive]
    lines: np.ndarray
    flip: np.ndarray
    params: list = field(default_factory=list)  # per candidate: what refining varies


@dataclass
class Plan:
    """The plan found: primitives, the pose (N, 2) after each, the distance after each, the start
    distance, whether the target was reached, and how many poses were scored."""

    prims: list[Primitive]
    poses: list[np.ndarray]
    distances: list[float]
    start_distance: float
    reached: bool
    evaluated: int
    per_step: list[int]


def convex_hull(xy: np.ndarray) -> np.ndarray:
    """(H, 2) the convex hull's vertices, counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(xy, axis=0)
    if pts.shape[0] < 3:
        return pts
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))].tolist()

    def half(points):
        out: list = []
        for p in points:
            while len(out) >= 2 and (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1]) - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0]) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.asarray(lower[:-1] + upper[:-1], dtype=np.float64)


def hull_points(xy: np.ndarray, k: int, offset: float = 0.0) -> tuple[np.ndarray, float]:
    """(k points evenly spaced by arc length along the convex hull from ``offset`` (a fraction of
    the perimeter), the perimeter)."""
    hull = convex_hull(xy)
    ring = np.vstack([hull, hull[:1]])
    seg = np.hypot(*np.diff(ring, axis=0).T)
    total = float(seg.sum())
    return _along(ring, seg, total, (np.arange(k) / k + offset) % 1.0), total


def _along(ring, seg, total, fractions):
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.asarray(fractions) * total
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, seg.size - 1)
    t = np.where(seg[i] > 0, (s - cum[i]) / np.where(seg[i] > 0, seg[i], 1.0), 0.0)
    return ring[i] + (ring[i + 1] - ring[i]) * t[:, None]


def candidates(xy: np.ndarray, corners, types, hull_k: int = HULL_POINTS, grid: int = GRID) -> Candidates:
    """The candidate set of one step from pose ``xy`` (N, 2) (see the module)."""
    prims, lines, flip, params = [], [], [], []
    corners = [int(c) for c in corners]
    if "fold" in types:
        pts, _ = hull_points(xy, hull_k)
        i, j = np.nonzero(~np.eye(hull_k, dtype=bool))
        for a, b in zip(i.tolist(), j.tolist()):
            if (pts[a] == pts[b]).all():
                continue
            line = np.stack([pts[a], pts[b]])
            prims.append(Primitive("fold", line=line))
            lines.append(line)
            flip.append(False)
            params.append(("fold", a / hull_k, b / hull_k))
    grasp = "corner-fold" if "corner-fold" in types else ("pick-place" if "pick-place" in types else None)
    if grasp is not None:
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], grid), np.linspace(lo[1], hi[1], grid), indexing="ij")
        targets = np.stack([gx.ravel(), gy.ravel()], axis=1)
        for c, v in enumerate(corners):
            keep = ~(targets == xy[v]).all(axis=1)
            t = targets[keep]
            ls = bisector(np.broadcast_to(xy[v], t.shape), t)
            for to, line in zip(t, ls):
                prims.append(_grasp(grasp, c + 1, v, to))
                lines.append(line)
                flip.append(False)
                params.append(("grasp", c + 1, v))
    if "flip" in types:
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        mid = (lo + hi) / 2
        for d in ([1.0, 0.0], [0.0, 1.0], hi - lo, [hi[0] - lo[0], lo[1] - hi[1]]):
            line = np.stack([mid, mid + np.asarray(d, dtype=np.float64)])
            prims.append(Primitive("flip", line=line))
            lines.append(line)
            flip.append(True)
            params.append(("flip",))
    if not prims:
        raise InvalidInput("no primitive type to plan with: primitives lists none of fold, corner-fold, pick-place, flip")
    return Candidates(prims, np.asarray(lines, dtype=np.float64), np.asarray(flip, dtype=bool), params)


def _grasp(kind: str, corner: int, vertex: int, to: np.ndarray) -> Primitive:
    to = np.asarray(to, dtype=np.float64)
    return Primitive("corner-fold", corner=corner, to=to) if kind == "corner-fold" else Primitive("pick-place", vertex=vertex, to=to)


def _poses(xy: np.ndarray, lines: np.ndarray, flip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(poses (C, N, 2), useful (C,)): the candidates' lines applied to ``xy``; a fold that moves
    nothing or everything is not useful (the second is a flip, which has its own candidates)."""
    poses, moved = fold_points(xy, lines)
    useful = moved.any(axis=1) & ~moved.all(axis=1)
    if flip.any():
        poses[flip] = reflect(xy, lines[flip])
        useful[flip] = True
    return poses, useful


def pose_of(xy: np.ndarray, line: np.ndarray, flip: bool) -> np.ndarray:
    """One candidate's pose: bit for bit the row :func:`_poses` scored."""
    return reflect(xy, line[None])[0] if flip else fold_points(xy, line[None])[0][0]


def _scored(xy: np.ndarray, cand: Candidates, score, chunk: int):
    """(useful (C,), counts (C, K), distances (C,)) of every candidate, scoring at most ``chunk``
    poses at a time (memory: ``chunk`` x N points)."""
    parts = []
    for lo in range(0, len(cand.prims), chunk):
        poses, useful = _poses(xy, cand.lines[lo:lo + chunk], cand.flip[lo:lo + chunk])
        counts, dist = score(poses)
        parts.append((useful, counts, dist))
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))


def distances_to(counts: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(C,) the Euclidean distance of each count vector (C, K) to the nearest target row (T, K)."""
    diff = counts[:, None, :].astype(np.float64) - targets[None, :, :].astype(np.float64)
    return np.sqrt((diff * diff).sum(axis=2)).min(axis=1)


def _refinements(xy: np.ndarray, cand: Candidates, order: np.ndarray, useful: np.ndarray, grid: int, hull_k: int,
                 rounds_done: int) -> Candidates | None:
    """Local variations of the best few grasps and fold lines of ``cand`` (in score ``order``)."""
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    step = (hi - lo) / max(grid - 1, 1) / (2.0 ** (rounds_done + 1))
    prims, lines, params = [], [], []
    grasps = [i for i in order.tolist() if useful[i] and cand.params[i][0] == "grasp"][:REFINE]
    folds = [i for i in order.tolist() if useful[i] and cand.params[i][0] == "fold"][:REFINE]
    offsets = np.array([(dx, dy) for dx in (-2, -1, 0, 1, 2) for dy in (-2, -1, 0, 1, 2) if dx or dy], dtype=np.float64)
    for i in grasps:
        _, corner, v = cand.params[i]
        base = cand.prims[i].to
        t = base + offsets * step
        t = t[~(t == xy[v]).all(axis=1)]
        for to, line in zip(t, bisector(np.broadcast_to(xy[v], t.shape), t)):
            prims.append(_grasp(cand.prims[i].type, corner, v, to))
            lines.append(line)
            params.append(("grasp", corner, v))
    if folds:
        ring_hull = convex_hull(xy)
        ring = np.vstack([ring_hull, ring_hull[:1]])
        seg = np.hypot(*np.diff(ring, axis=0).T)
        total = float(seg.sum())
        ds = 1.0 / hull_k / (2.0 ** (rounds_done + 1))
        for i in folds:
            _, fa, fb = cand.params[i]
            fr = np.array([(fa + dx * ds, fb + dy * ds) for dx, dy in offsets]) % 1.0
            a, b = _along(ring, seg, total, fr[:, 0]), _along(ring, seg, total, fr[:, 1])
            for k in range(fr.shape[0]):
                if (a[k] == b[k]).all():
                    continue
                line = np.stack([a[k], b[k]])
                prims.append(Primitive("fold", line=line))
                lines.append(line)
                params.append(("fold", float(fr[k, 0]), float(fr[k, 1])))
    if not prims:
        return None
    return Candidates(prims, np.asarray(lines), np.zeros(len(prims), dtype=bool), params)


def _expand(xy, corners, types, score, grid, hull_k, chunk):
    """Every candidate of one step from ``xy``, refined: (candidates, useful, counts, distances)."""
    cand = candidates(xy, corners, types, hull_k, grid)
    useful, counts, dist = _scored(xy, cand, score, chunk)
    for r in range(_REFINE_ROUNDS):
        order = np.argsort(np.where(useful, dist, np.inf), kind="stable")
        ref = _refinements(xy, cand, order, useful, grid, hull_k, r)
        if ref is None:
            break
        u1, n1, d1 = _scored(xy, ref, score, chunk)
        cand = Candidates(cand.prims + ref.prims, np.concatenate([cand.lines, ref.lines]),
                          np.concatenate([cand.flip, ref.flip]), cand.params + ref.params)
        useful, counts, dist = np.concatenate([useful, u1]), np.concatenate([counts, n1]), np.concatenate([dist, d1])
    return cand, useful, counts, dist


def search(
    xy0: np.ndarray,
    corners,
    score: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    start_distance: float,
    types=("fold", "corner-fold", "flip"),
    max_steps: int = 3,
    beam: int = 3,
    tolerance: float = 0.0,
    checkpoint: Callable[[], None] | None = None,
    grid: int = GRID,
    hull_k: int = HULL_POINTS,
    chunk_points: int = 2_000_000,
) -> Plan:
    """The beam search of the module docstring. ``score(poses (C, N, 2))`` returns (counts (C, K),
    distances (C,)) to the target; it is called on at most ``chunk_points`` points at a time."""
    chunk = max(1, chunk_points // max(xy0.shape[0], 1))
    best = (start_distance, [], [], [])
    frontier = [([], [], [], xy0)]
    evaluated, per_step = 0, []
    for _depth in range(max_steps):
        if best[0] <= tolerance:
            break
        pool = []
        n_step = 0
        for prims, poses, dists, xy in frontier:
            if checkpoint is not None:
                checkpoint()
            cand, useful, counts, dist = _expand(xy, corners, types, score, grid, hull_k, chunk)
            n_step += int(useful.sum())
            for i in np.nonzero(useful)[0].tolist():
                pool.append((float(dist[i]), len(pool), counts[i].tobytes(), prims + [cand.prims[i]], poses, dists,
                             xy, cand.lines[i], bool(cand.flip[i])))
        evaluated += n_step
        per_step.append(n_step)
        if not pool:
            break
        pool.sort(key=lambda r: (r[0], r[1]))

        def node(r):
            pose = pose_of(r[6], r[7], r[8])
            return r[3], r[4] + [pose], r[5] + [r[0]], pose

        if pool[0][0] < best[0]:
            prims, poses, dists, _ = node(pool[0])
            best = (pool[0][0], prims, poses, dists)
        seen, frontier = set(), []
        for r in pool:
            if r[2] in seen:
                continue
            seen.add(r[2])
            frontier.append(node(r))
            if len(frontier) >= beam:
                break
    return Plan(best[1], best[2], best[3], start_distance, best[0] <= tolerance, evaluated, per_step)


#: the named goals, as ideal primitives from the start pose's corners P1..P4 (see :func:`goal_primitives`)
GOALS = ("half-fold", "quarter-fold", "diagonal-fold", "corner-fold")
#: the corner fold of the goal ``corner-fold``: p1 laid this far along the diagonal towards p3
CORNER_FOLD_FRACTION = 0.4


def goal_primitives(name: str) -> list[tuple]:
    """The goal as steps from the start pose's corners P1..P4: ``("corner", c, d, f)`` lays corner
    c at P_c + f (P_d - P_c) (a corner fold), ``("line", i, j)`` folds along P_i -> P_j.

    - ``half-fold``: p1 onto p2 (the fold along the perpendicular bisector of p1 p2, which lays p4
      on p3 when the cloth is a rectangle);
    - ``quarter-fold``: the half fold, then p2 (with p1 on it) onto p3;
    - ``diagonal-fold``: the p1 side turned over the diagonal p2 -> p4 (p1 lands on p3 when the
      cloth is square);
    - ``corner-fold``: p1 laid 40 % of the way along the diagonal towards p3 (clear of the
      degenerate 50 %, where p1 would land on the diagonal p2 p4).
    """
    table = {
        "half-fold": [("corner", 1, 2, 1.0)],
        "quarter-fold": [("corner", 1, 2, 1.0), ("corner", 2, 3, 1.0)],
        "diagonal-fold": [("line", 2, 4)],
        "corner-fold": [("corner", 1, 3, CORNER_FOLD_FRACTION)],
    }
    if name not in table:
        raise InvalidInput(f"goal must be one of {', '.join(GOALS)}; got {name!r}")
    return table[name]


def goal_poses(xy: np.ndarray, corners, name: str, sigma: float = 0.0, samples: int = 0, seed: int = 0):
    """(primitives, the goal pose (N, 2), noisy poses (samples, N, 2) or None): the named goal
    applied in the ideal model to pose ``xy``, and with every ``to`` (every end of a fold line)
    moved by an isotropic Gaussian of standard deviation ``sigma`` when ``samples`` > 0."""
    corners = [int(c) for c in corners]
    start = xy[corners]
    steps = goal_primitives(name)
    prims, pose = [], xy
    for step in steps:
        if step[0] == "corner":
            _, c, d, f = step
            to = start[c - 1] + f * (start[d - 1] - start[c - 1])
            prims.append(Primitive("corner-fold", corner=c, to=to))
            line = bisector(pose[corners[c - 1]], to)
        else:
            line = np.stack([start[step[1] - 1], start[step[2] - 1]])
            prims.append(Primitive("fold", line=line))
        pose, _ = fold_points(pose, line)
    noisy = None
    if samples > 0:
        rng = np.random.default_rng(seed)
        noisy = np.broadcast_to(xy, (samples,) + xy.shape).copy()
        for step in steps:
            if step[0] == "corner":
                _, c, d, f = step
                to = start[c - 1] + f * (start[d - 1] - start[c - 1]) + rng.normal(0.0, sigma, size=(samples, 2))
                lines = bisector(noisy[:, corners[c - 1]], to)
            else:
                ends = np.stack([start[step[1] - 1], start[step[2] - 1]])
                lines = ends[None] + rng.normal(0.0, sigma, size=(samples, 2, 2))
            noisy, _ = fold_points(noisy, lines)
    return prims, pose, noisy
